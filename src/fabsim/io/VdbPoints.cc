/// @brief Particles to OpenVDB points (P, v) [Museth 2013; OpenVDB points API].
#include "fabsim/io/Vdb.h"
#include "fabsim/io/VdbCommon.h"

#include <openvdb/points/PointConversion.h>

namespace fabsim::io {

void writeParticlesVdb(const std::filesystem::path& path, const std::vector<Vec3d>& positions,
                       const std::vector<Vec3d>& velocities, double voxelSize)
{
    detail::initialiseOpenVdb();
    std::vector<openvdb::Vec3R> p(positions.size());
    std::vector<openvdb::Vec3f> v(velocities.size());
    for (size_t n = 0; n < positions.size(); ++n) p[n] = openvdb::Vec3R(positions[n][0], positions[n][1], positions[n][2]);
    for (size_t n = 0; n < velocities.size(); ++n)
        v[n] = openvdb::Vec3f(float(velocities[n][0]), float(velocities[n][1]), float(velocities[n][2]));

    const openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(voxelSize);
    const openvdb::points::PointAttributeVector<openvdb::Vec3R> positionWrapper(p);
    const auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(positionWrapper, *transform);
    auto grid = openvdb::points::createPointDataGrid<openvdb::points::NullCodec, openvdb::points::PointDataGrid>(
        *index, positionWrapper, *transform);
    using VelocityArray = openvdb::points::TypedAttributeArray<openvdb::Vec3f, openvdb::points::NullCodec>;
    openvdb::points::appendAttribute(grid->tree(), "v", VelocityArray::attributeType());
    const openvdb::points::PointAttributeVector<openvdb::Vec3f> velocityWrapper(v);
    openvdb::points::populateAttribute<openvdb::points::PointDataTree, openvdb::tools::PointIndexTree,
                                       openvdb::points::PointAttributeVector<openvdb::Vec3f>>(
        grid->tree(), index->tree(), "v", velocityWrapper);
    grid->setName("points");

    detail::writeGridsAtomically(path, {grid});
}

} // namespace fabsim::io
