/// @brief Level sets through OpenVDB: narrow-band surface grids and their meshes, mesh
/// conversion, .vdb loading.
#include "fabsim/io/Vdb.h"
#include "fabsim/io/VdbCommon.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

namespace fabsim::io {

namespace {

using detail::initialiseOpenVdb;

/// Copy a level set into a dense SampledSdf over its active bounding box plus padding; a band
/// narrower than `minHalfWidth` (m) is continued by fast sweeping across that much padding.
std::shared_ptr<SampledSdf> toSampled(const openvdb::FloatGrid& grid, const std::string& source, double minHalfWidth = 0.0)
{
    const openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
    if (active.empty()) throw InputError(source, "the level set has no active voxels (empty shape)");
    const double h = grid.voxelSize()[0];
    const float background = std::abs(grid.background());
    const bool widen = minHalfWidth > double(background);
    const int pad = widen ? int(std::ceil(minHalfWidth / h)) + 1 : 2;
    const openvdb::Coord lo = active.min() - openvdb::Coord(pad), hi = active.max() + openvdb::Coord(pad);
    const Vec3i n(hi.x() - lo.x() + 1, hi.y() - lo.y() + 1, hi.z() - lo.z() + 1);
    if (double(n[0]) * n[1] * n[2] > 512.0 * 512 * 512)
        throw InputError(source, "the level set spans more than 512^3 voxels; coarsen it or give a larger voxel_size");
    Array3<float> values(n);
    auto accessor = grid.getConstAccessor();
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) values(i, j, k) = accessor.getValue(lo.offsetBy(i, j, k));
    if (widen) extendSignedDistance(values, h, background * (1.0f - 1e-5f));
    const openvdb::Vec3d origin = grid.indexToWorld(lo);
    auto sdf = std::make_shared<SampledSdf>(std::move(values), Vec3d(origin.x(), origin.y(), origin.z()), h);
    if (sdf->bounds().isEmpty()) throw InputError(source, "the level set has no inside (no negative values): is it closed?");
    return sdf;
}

} // namespace

SurfaceMesh writeBandLevelSets(const std::filesystem::path& vdbPath, double voxelSize, const Vec3d& origin,
                               const std::vector<Vec3i>& voxels, const std::vector<BandGrid>& grids, bool mesh)
{
    initialiseOpenVdb();
    const float halfWidth = float(3.0 * voxelSize); // OpenVDB's default narrow band: 3 voxels
    openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(voxelSize);
    transform->postTranslate(openvdb::Vec3d(origin[0], origin[1], origin[2]));
    openvdb::GridPtrVec written;
    openvdb::FloatGrid::Ptr first;
    for (const BandGrid& g : grids) {
        openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(halfWidth);
        grid->setTransform(transform);
        grid->setName(g.name);
        grid->setGridClass(openvdb::GRID_LEVEL_SET);
        auto accessor = grid->getAccessor();
        for (size_t n = 0; n < voxels.size(); ++n) {
            const float v = (*g.values)[n];
            if (std::abs(v) >= halfWidth) continue; // the band only; signs elsewhere by flood fill
            accessor.setValue(openvdb::Coord(voxels[n][0], voxels[n][1], voxels[n][2]), v);
        }
        openvdb::tools::signedFloodFill(grid->tree());
        written.push_back(grid);
        if (!first) first = grid;
    }
    if (!vdbPath.empty()) detail::writeGridsAtomically(vdbPath, written);
    SurfaceMesh out;
    if (mesh && first && first->activeVoxelCount() > 0) {
        std::vector<openvdb::Vec3s> points;
        std::vector<openvdb::Vec3I> triangles;
        std::vector<openvdb::Vec4I> quads;
        openvdb::tools::volumeToMesh(*first, points, triangles, quads, 0.0, 0.0);
        out.vertices.reserve(points.size());
        for (const auto& p : points) out.vertices.push_back({p.x(), p.y(), p.z()});
        // OpenVDB winds faces clockwise seen from outside; flip for the OBJ convention.
        for (const auto& t : triangles) out.triangles.push_back({t.x(), t.z(), t.y()});
        for (const auto& q : quads) out.quads.push_back({q.x(), q.w(), q.z(), q.y()});
    }
    return out;
}

std::shared_ptr<SampledSdf> meshToSdf(const std::vector<Vec3d>& vertices,
                                      const std::vector<std::array<uint32_t, 3>>& triangles, double voxelSize,
                                      const std::string& source, double minHalfWidth)
{
    initialiseOpenVdb();
    std::vector<openvdb::Vec3s> points;
    points.reserve(vertices.size());
    for (const Vec3d& v : vertices) points.emplace_back(float(v[0]), float(v[1]), float(v[2]));
    std::vector<openvdb::Vec3I> tris;
    tris.reserve(triangles.size());
    for (const auto& t : triangles) tris.emplace_back(t[0], t[1], t[2]);
    const auto transform = openvdb::math::Transform::createLinearTransform(voxelSize);
    // A wide interior band keeps distances (not just signs) correct deep inside thin-ish solids.
    openvdb::FloatGrid::Ptr grid = openvdb::tools::meshToSignedDistanceField<openvdb::FloatGrid>(
        *transform, points, tris, std::vector<openvdb::Vec4I>(),
        std::max(4.0f, float(std::ceil(minHalfWidth / voxelSize))), 1e6f);
    return toSampled(*grid, source);
}

std::shared_ptr<SampledSdf> loadLevelSetVdb(const std::filesystem::path& path, const std::string& gridName,
                                            double minHalfWidth)
{
    initialiseOpenVdb();
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path);
    std::string available;
    for (const auto& g : *grids) {
        detail::listGrid(available, *g, true);
        if (!gridName.empty() && g->getName() != gridName) continue;
        const auto fgrid = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
        if (!fgrid || g->getGridClass() != openvdb::GRID_LEVEL_SET) {
            if (!gridName.empty())
                throw InputError(path.string(), "grid \"" + gridName + "\" is not a float level set; convert it (e.g. "
                                                "Houdini's VDB Convert, class: SDF) or pick another grid");
            continue;
        }
        detail::requireCubicVoxels(*fgrid, path);
        return toSampled(*fgrid, path.string(), minHalfWidth);
    }
    throw InputError(path.string(), (gridName.empty() ? std::string("holds no float level set") : "has no grid \"" + gridName + "\"") +
                                        "; grids in the file: " + (available.empty() ? "none" : available));
}

namespace {

/// `shape` sampled at the voxels of `box` as a narrow-band (3 voxels) level set.
openvdb::FloatGrid::Ptr sampleLevelSet(const Shape& shape, const Aabb& box, double voxelSize, const std::string& name)
{
    openvdb::FloatGrid::Ptr grid = openvdb::createLevelSet<openvdb::FloatGrid>(float(voxelSize), 3.0f);
    grid->setName(name);
    const float background = 3.0f * float(voxelSize);
    auto accessor = grid->getAccessor();
    const openvdb::CoordBBox voxels = detail::voxelsCovering(box, voxelSize);
    const openvdb::Coord lo = voxels.min(), hi = voxels.max();
    for (int k = lo.z(); k <= hi.z(); ++k)
        for (int j = lo.y(); j <= hi.y(); ++j)
            for (int i = lo.x(); i <= hi.x(); ++i) {
                const double d = shape.signedDistance(Vec3d(i, j, k) * voxelSize);
                if (std::abs(d) < background) accessor.setValue(openvdb::Coord(i, j, k), float(d));
                else if (d < 0) accessor.setValueOff(openvdb::Coord(i, j, k), -background);
            }
    openvdb::tools::signedFloodFill(grid->tree());
    return grid;
}

} // namespace

void writeLevelSetVdb(const std::filesystem::path& path, const Shape& shape, const Aabb& box, double voxelSize,
                      const std::string& gridName)
{
    writeLevelSetsVdb(path, {{gridName, &shape, box}}, voxelSize);
}

void writeLevelSetsVdb(const std::filesystem::path& path, const std::vector<NamedShape>& shapes, double voxelSize)
{
    initialiseOpenVdb();
    openvdb::GridPtrVec grids;
    for (const NamedShape& s : shapes) grids.push_back(sampleLevelSet(*s.shape, s.box, voxelSize, s.name));
    detail::writeGridsAtomically(path, grids);
}

} // namespace fabsim::io
