/// @brief Vector grids (velocity volumes) to and from .vdb files, in a z-up or y-up file frame.
#include "fabsim/io/Vdb.h"
#include "fabsim/io/VdbCommon.h"

namespace fabsim::io {

namespace {

template <typename GridT>
VectorSamples toSamples(const GridT& grid, const std::filesystem::path& path, UpAxis up)
{
    const openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
    if (active.empty()) throw InputError(path.string(), "grid \"" + grid.getName() + "\" has no active voxels (no velocities)");
    const openvdb::Coord lo = active.min() - openvdb::Coord(2), hi = active.max() + openvdb::Coord(2);
    const Vec3i n(hi.x() - lo.x() + 1, hi.y() - lo.y() + 1, hi.z() - lo.z() + 1);
    if (double(n[0]) * n[1] * n[2] > 512.0 * 512 * 512)
        throw InputError(path.string(), "grid \"" + grid.getName() + "\" spans more than 512^3 voxels; coarsen it");
    const bool staggered = grid.getGridClass() == openvdb::GRID_STAGGERED;
    VectorSamples s;
    s.values.resize(n);
    s.known.resize(n, 0);
    s.h = grid.voxelSize()[0];
    const openvdb::Vec3d origin = grid.indexToWorld(lo);
    s.origin = {origin.x(), origin.y(), origin.z()};
    auto accessor = grid.getConstAccessor();
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                const openvdb::Coord c = lo.offsetBy(i, j, k);
                if (!accessor.isValueOn(c)) continue;
                const auto v = accessor.getValue(c);
                Vec3d value(v.x(), v.y(), v.z());
                bool complete = true;
                if (staggered) // component a lives on the lower a face: average it with the upper one
                    for (int a = 0; a < 3; ++a) {
                        openvdb::Coord up = c;
                        up[a] += 1;
                        complete = complete && accessor.isValueOn(up);
                        value[a] = 0.5 * (value[a] + double(accessor.getValue(up)[a]));
                    }
                if (!complete) continue; // left to the nearest-neighbour extension
                s.values(i, j, k) = value;
                s.known(i, j, k) = 1;
            }
    // Staggered components were averaged in the file's lattice; now turn nodes and vectors.
    Vec3d knownOrigin = s.origin;
    samplesFromFile(up, s.values, s.origin, s.h, [up](const Vec3d& v) { return fromFile(up, v); });
    samplesFromFile(up, s.known, knownOrigin, s.h, [](uint8_t k) { return k; });
    return s;
}

} // namespace

VectorSamples loadVectorGridVdb(const std::filesystem::path& path, const std::string& gridName, UpAxis up)
{
    detail::initialiseOpenVdb();
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path);
    std::string available;
    for (const auto& g : *grids) {
        detail::listGrid(available, *g);
        if (!gridName.empty() && g->getName() != gridName) continue;
        if (const auto vs = openvdb::gridPtrCast<openvdb::Vec3SGrid>(g)) {
            detail::requireCubicVoxels(*vs, path);
            return toSamples(*vs, path, up);
        }
        if (const auto vd = openvdb::gridPtrCast<openvdb::Vec3DGrid>(g)) {
            detail::requireCubicVoxels(*vd, path);
            return toSamples(*vd, path, up);
        }
        if (!gridName.empty())
            throw InputError(path.string(), "grid \"" + gridName + "\" is " + g->valueType() +
                                                "; a velocity grid must hold vectors (vec3s or vec3d)");
    }
    throw InputError(path.string(), (gridName.empty() ? std::string("holds no vector grid") : "has no grid \"" + gridName + "\"") +
                                        "; grids in the file: " + (available.empty() ? "none" : available));
}

void writeVectorGridVdb(const std::filesystem::path& path, const std::function<Vec3d(const Vec3d&)>& field,
                        const Aabb& box, double voxelSize, const std::string& gridName, bool staggered, UpAxis up)
{
    detail::initialiseOpenVdb();
    openvdb::Vec3SGrid::Ptr grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
    grid->setTransform(openvdb::math::Transform::createLinearTransform(voxelSize));
    grid->setName(gridName);
    grid->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
    if (staggered) grid->setGridClass(openvdb::GRID_STAGGERED);
    grid->insertMeta("fabsim_up_axis", openvdb::StringMetadata(std::string(upAxisName(up))));
    auto accessor = grid->getAccessor();
    // The file's voxels covering the box turned into the file frame; the field is read at the
    // scene point of each file sample and turned into the file frame.
    const Vec3d a = toFile(up, box.min), b = toFile(up, box.max);
    const Aabb fileBox{Vec3d(std::min(a[0], b[0]), std::min(a[1], b[1]), std::min(a[2], b[2])),
                       Vec3d(std::max(a[0], b[0]), std::max(a[1], b[1]), std::max(a[2], b[2]))};
    const auto fileField = [&](const Vec3d& fileX) { return toFile(up, field(fromFile(up, fileX))); };
    const openvdb::CoordBBox voxels = detail::voxelsCovering(fileBox, voxelSize);
    const openvdb::Coord lo = voxels.min(), hi = voxels.max();
    for (int k = lo.z(); k <= hi.z(); ++k)
        for (int j = lo.y(); j <= hi.y(); ++j)
            for (int i = lo.x(); i <= hi.x(); ++i) {
                const Vec3d centre = Vec3d(i, j, k) * voxelSize;
                Vec3d v = fileField(centre);
                if (staggered)
                    for (int c = 0; c < 3; ++c) {
                        Vec3d face = centre;
                        face[c] -= 0.5 * voxelSize;
                        v[c] = fileField(face)[c];
                    }
                accessor.setValue(openvdb::Coord(i, j, k), openvdb::Vec3s(float(v[0]), float(v[1]), float(v[2])));
            }
    detail::writeGridsAtomically(path, {grid});
}

} // namespace fabsim::io
