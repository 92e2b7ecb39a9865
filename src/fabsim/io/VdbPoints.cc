/// @brief Particles to and from OpenVDB points (P, v, id, age, fab, speed, vorticity)
/// [Museth 2013; OpenVDB points API].
///
/// The writer hands OpenVDB views that convert each particle's value as it is read (turned to
/// the file's frame, narrowed to float32), so no per-particle copies are made.
#include "fabsim/io/Vdb.h"
#include "fabsim/io/VdbCommon.h"

#include <openvdb/points/PointConversion.h>

#include <sstream>

namespace fabsim::io {

namespace {

/// The interface of openvdb::points::PointAttributeVector over a function of the index.
template <typename T, typename Get>
class AttributeView {
public:
    using PosType = T;
    using value_type = T;
    AttributeView(size_t count, Get get) : mCount(count), mGet(std::move(get)) {}
    size_t size() const { return mCount; }
    void getPos(size_t n, T& xyz) const { xyz = mGet(n); }
    void get(T& value, size_t n) const { value = mGet(n); }
    void get(T& value, size_t n, openvdb::Index) const { value = mGet(n); }

private:
    size_t mCount;
    Get mGet;
};

template <typename T, typename Get>
AttributeView<T, Get> makeView(size_t count, Get get)
{
    return AttributeView<T, Get>(count, std::move(get));
}

/// Append attribute `name` (values from `view`) to the points of `grid` (NullCodec: stored as is).
template <typename View>
void addAttribute(openvdb::points::PointDataGrid& grid, const openvdb::tools::PointIndexGrid& index,
                  const std::string& name, const View& view)
{
    using Array = openvdb::points::TypedAttributeArray<typename View::value_type, openvdb::points::NullCodec>;
    openvdb::points::appendAttribute(grid.tree(), name, Array::attributeType());
    openvdb::points::populateAttribute<openvdb::points::PointDataTree, openvdb::tools::PointIndexTree, View>(
        grid.tree(), index.tree(), name, view);
}

openvdb::Vec3f toFileVec3f(UpAxis up, const Vec3d& v)
{
    const Vec3d f = toFile(up, v);
    return {float(f[0]), float(f[1]), float(f[2])};
}

} // namespace

void writeParticlesVdb(const std::filesystem::path& path, const ParticleAttributes& particles, double voxelSize,
                       UpAxis up)
{
    particles.checkSizes();
    detail::initialiseOpenVdb();
    const size_t n = particles.position.size();
    const auto positions = makeView<openvdb::Vec3R>(n, [&](size_t p) {
        const Vec3d x = toFile(up, particles.position[p]);
        return openvdb::Vec3R(x[0], x[1], x[2]);
    });
    const openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(voxelSize);
    const auto index = openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(positions, *transform);
    auto grid = openvdb::points::createPointDataGrid<openvdb::points::NullCodec, openvdb::points::PointDataGrid>(
        *index, positions, *transform);
    addAttribute(*grid, *index, "v", makeView<openvdb::Vec3f>(n, [&](size_t p) { return toFileVec3f(up, particles.velocity[p]); }));
    if (!particles.id.empty()) {
        if (particles.idsFitInt32())
            addAttribute(*grid, *index, "id", makeView<int32_t>(n, [&](size_t p) { return int32_t(particles.id[p]); }));
        else
            addAttribute(*grid, *index, "id", makeView<int64_t>(n, [&](size_t p) { return particles.id[p]; }));
    }
    const auto addFloat = [&](const char* name, std::span<const float> values) {
        if (!values.empty()) addAttribute(*grid, *index, name, makeView<float>(n, [values](size_t p) { return values[p]; }));
    };
    addFloat("age", particles.age);
    if (!particles.fab.empty())
        addAttribute(*grid, *index, "fab", makeView<int32_t>(n, [&](size_t p) { return particles.fab[p]; }));
    addFloat("speed", particles.speed);
    addFloat("vorticity", particles.vorticity);
    grid->setName("points");
    grid->insertMeta("fabsim_up_axis", openvdb::StringMetadata(std::string(upAxisName(up))));

    detail::writeGridsAtomically(path, {grid});
}

namespace {

template <typename T>
void appendAttribute(const openvdb::points::PointDataTree::LeafNodeType& leaf, size_t index,
                     const openvdb::math::Transform* transform, UpAxis up, std::vector<Vec3d>& out)
{
    openvdb::points::AttributeHandle<openvdb::math::Vec3<T>> handle(leaf.constAttributeArray(index));
    for (auto it = leaf.beginIndexOn(); it; ++it) {
        openvdb::Vec3d v(handle.get(*it));
        if (transform) v = transform->indexToWorld(v + it.getCoord().asVec3d());
        out.push_back(fromFile(up, {v.x(), v.y(), v.z()}));
    }
}

} // namespace

void readPointsVdb(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities,
                   const std::string& gridName, const std::string& velocityAttribute, UpAxis up)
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
        if (descriptor.valueType(p) == "vec3d") appendAttribute<double>(*leaf, p, &points->transform(), up, positions);
        else appendAttribute<float>(*leaf, p, &points->transform(), up, positions);
        if (type == "vec3d") appendAttribute<double>(*leaf, v, nullptr, up, velocities);
        else appendAttribute<float>(*leaf, v, nullptr, up, velocities);
    }
    if (positions.empty()) throw InputError(path.string(), "the point grid holds no points");
}

namespace {

openvdb::points::PointDataGrid::Ptr findPointGrid(const openvdb::GridPtrVec& grids, const std::filesystem::path& path,
                                                  const std::string& gridName)
{
    std::string available;
    for (const auto& g : grids) {
        detail::listGrid(available, *g);
        if (gridName.empty() || g->getName() == gridName)
            if (auto points = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(g)) return points;
    }
    throw InputError(path.string(), (gridName.empty() ? std::string("holds no point grid") : "has no point grid \"" + gridName + "\"") +
                                        "; grids in the file: " + (available.empty() ? "none" : available));
}

template <typename T>
void appendScalars(const openvdb::points::PointDataTree::LeafNodeType& leaf, size_t index, std::vector<double>& out)
{
    openvdb::points::AttributeHandle<T> handle(leaf.constAttributeArray(index));
    for (auto it = leaf.beginIndexOn(); it; ++it) out.push_back(double(handle.get(*it)));
}

} // namespace

std::vector<double> readPointsAttribute(const std::filesystem::path& path, const std::string& attribute,
                                        const std::string& gridName)
{
    detail::initialiseOpenVdb();
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path);
    const openvdb::points::PointDataGrid::Ptr points = findPointGrid(*grids, path, gridName);
    std::vector<double> out;
    for (auto leaf = points->tree().cbeginLeaf(); leaf; ++leaf) {
        const auto& descriptor = leaf->attributeSet().descriptor();
        const size_t a = descriptor.find(attribute);
        if (a == openvdb::points::AttributeSet::INVALID_POS) {
            std::ostringstream names;
            for (const auto& [name, index] : descriptor.map()) names << (names.tellp() > 0 ? ", " : "") << name;
            throw InputError(path.string(), "the points have no attribute \"" + attribute + "\" (they have: " + names.str() + ")");
        }
        const std::string type = descriptor.valueType(a);
        if (type == "int32") appendScalars<int32_t>(*leaf, a, out);
        else if (type == "int64") appendScalars<int64_t>(*leaf, a, out);
        else if (type == "float") appendScalars<float>(*leaf, a, out);
        else if (type == "double") appendScalars<double>(*leaf, a, out);
        else throw InputError(path.string(), "point attribute \"" + attribute + "\" is " + type + ", not a scalar");
    }
    return out;
}

std::vector<VdbGridInfo> describeVdb(const std::filesystem::path& path)
{
    detail::initialiseOpenVdb();
    std::vector<VdbGridInfo> out;
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path); // held: the loop reads through it
    for (const auto& g : *grids) {
        VdbGridInfo info;
        info.name = g->getName();
        info.valueType = g->valueType();
        info.gridClass = openvdb::GridBase::gridClassToString(g->getGridClass());
        if (const auto meta = g->getMetadata<openvdb::StringMetadata>("fabsim_up_axis")) info.upAxis = meta->value();
        const auto map = g->transform().baseMap();
        info.axisAligned = map->isType<openvdb::math::UniformScaleMap>() || map->isType<openvdb::math::UniformScaleTranslateMap>();
        info.voxelSize = g->voxelSize()[0];
        const openvdb::Vec3d t = g->indexToWorld(openvdb::Vec3d(0.0));
        info.translation = {t.x(), t.y(), t.z()};
        info.activeVoxels = g->activeVoxelCount();
        if (const auto points = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(g)) {
            info.points = openvdb::points::pointCount(points->tree());
            if (const auto leaf = points->tree().cbeginLeaf()) {
                const auto& descriptor = leaf->attributeSet().descriptor();
                for (const auto& [name, index] : descriptor.map())
                    info.pointAttributes.push_back(name + " (" + descriptor.valueType(index) + ")");
            }
        }
        out.push_back(info);
    }
    return out;
}

} // namespace fabsim::io
