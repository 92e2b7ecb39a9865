/// @brief Particles to and from OpenVDB points (P, v) [Museth 2013; OpenVDB points API].
#include "fabsim/io/Vdb.h"
#include "fabsim/io/VdbCommon.h"

#include <openvdb/points/PointConversion.h>

#include <sstream>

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

namespace {

template <typename T>
void appendAttribute(const openvdb::points::PointDataTree::LeafNodeType& leaf, size_t index,
                     const openvdb::math::Transform* transform, std::vector<Vec3d>& out)
{
    openvdb::points::AttributeHandle<openvdb::math::Vec3<T>> handle(leaf.constAttributeArray(index));
    for (auto it = leaf.beginIndexOn(); it; ++it) {
        openvdb::Vec3d v(handle.get(*it));
        if (transform) v = transform->indexToWorld(v + it.getCoord().asVec3d());
        out.push_back({v.x(), v.y(), v.z()});
    }
}

} // namespace

void readPointsVdb(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities,
                   const std::string& gridName, const std::string& velocityAttribute)
{
    detail::initialiseOpenVdb();
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path);
    openvdb::points::PointDataGrid::Ptr points;
    std::string available;
    for (const auto& g : *grids) {
        detail::listGrid(available, *g);
        if (!points && (gridName.empty() || g->getName() == gridName))
            points = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(g);
    }
    if (!points)
        throw InputError(path.string(), (gridName.empty() ? std::string("holds no point grid") : "has no point grid \"" + gridName + "\"") +
                                            "; grids in the file: " + (available.empty() ? "none" : available));
    positions.clear();
    velocities.clear();
    for (auto leaf = points->tree().cbeginLeaf(); leaf; ++leaf) {
        const auto& descriptor = leaf->attributeSet().descriptor();
        const size_t p = descriptor.find("P"), v = descriptor.find(velocityAttribute);
        if (v == openvdb::points::AttributeSet::INVALID_POS) {
            std::ostringstream names;
            for (const auto& [name, index] : descriptor.map()) names << (names.tellp() > 0 ? ", " : "") << name;
            throw InputError(path.string(), "the points have no attribute \"" + velocityAttribute + "\" (they have: " +
                                                names.str() + "); name the velocity attribute with \"attribute\"");
        }
        const std::string type = descriptor.valueType(v);
        if (type != "vec3s" && type != "vec3d")
            throw InputError(path.string(), "point attribute \"" + velocityAttribute + "\" is " + type +
                                                "; a velocity must be a float or double vector (vec3s, vec3d)");
        if (descriptor.valueType(p) == "vec3d") appendAttribute<double>(*leaf, p, &points->transform(), positions);
        else appendAttribute<float>(*leaf, p, &points->transform(), positions);
        if (type == "vec3d") appendAttribute<double>(*leaf, v, nullptr, velocities);
        else appendAttribute<float>(*leaf, v, nullptr, velocities);
    }
    if (positions.empty()) throw InputError(path.string(), "the point grid holds no points");
}

} // namespace fabsim::io
