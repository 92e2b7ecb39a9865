/// @brief Level sets through OpenVDB: narrow-band surface grids (with a velocity grid) and their
/// meshes with normals, mesh conversion, .vdb loading; each in a z-up or y-up file frame.
///
/// Threading: the band grids are filled sequentially (OpenVDB accessors), meshing and vertex
/// normals in parallel (OpenVDB, TBB).
#include "fabsim/io/Vdb.h"
#include "fabsim/io/VdbCommon.h"

#include <openvdb/tools/Interpolation.h>

#include <tbb/parallel_for.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>

namespace fabsim::io {

namespace {

using detail::initialiseOpenVdb;

/// Copy a level set into a dense SampledSdf over its active bounding box plus padding; a band
/// narrower than `minHalfWidth` (m) is continued by fast sweeping across that much padding.
/// `grid` as a dense SampledSdf. An empty level set (no active voxels, or no inside) is an
/// InputError, or null when `emptyIsNull` (a frame without liquid).
std::shared_ptr<SampledSdf> toSampled(const openvdb::FloatGrid& grid, const std::string& source, double minHalfWidth = 0.0,
                                      UpAxis up = UpAxis::Z, bool emptyIsNull = false)
{
    const openvdb::CoordBBox active = grid.evalActiveVoxelBoundingBox();
    if (active.empty() && emptyIsNull) return nullptr;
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
    const openvdb::Vec3d o = grid.indexToWorld(lo);
    Vec3d origin(o.x(), o.y(), o.z());
    samplesFromFile(up, values, origin, h, [](float v) { return v; });
    auto sdf = std::make_shared<SampledSdf>(std::move(values), origin, h);
    if (sdf->bounds().isEmpty() && emptyIsNull) return nullptr;
    if (sdf->bounds().isEmpty()) throw InputError(source, "the level set has no inside (no negative values): is it closed?");
    return sdf;
}

} // namespace

namespace {

/// Mesh the zero level of `phi` (a grid in the file frame `up`) and return it in scene
/// coordinates, with unit normals from the level set's gradient at each vertex.
SurfaceMesh meshZeroLevel(const openvdb::FloatGrid& phi, UpAxis up)
{
    std::vector<openvdb::Vec3s> points;
    std::vector<openvdb::Vec3I> triangles;
    std::vector<openvdb::Vec4I> quads;
    openvdb::tools::volumeToMesh(phi, points, triangles, quads, 0.0, 0.0);
    SurfaceMesh out;
    out.vertices.resize(points.size());
    out.normals.resize(points.size());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, points.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
        const openvdb::FloatGrid::ConstAccessor accessor = phi.getConstAccessor(); // one per task: not thread-safe
        const openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor, openvdb::tools::BoxSampler> sampler(
            accessor, phi.transform());
        const double h = phi.voxelSize()[0];
        for (size_t n = r.begin(); n != r.end(); ++n) {
            const openvdb::Vec3d x(points[n]);
            openvdb::Vec3d g;
            for (int a = 0; a < 3; ++a) { // central differences over one voxel
                openvdb::Vec3d step(0.0);
                step[a] = 0.5 * h;
                g[a] = sampler.wsSample(x + step) - sampler.wsSample(x - step);
            }
            const double norm = g.length();
            const Vec3d normal = norm > 0.0 ? Vec3d(g.x(), g.y(), g.z()) / norm : Vec3d(0.0, 0.0, 1.0);
            out.vertices[n] = fromFile(up, {x.x(), x.y(), x.z()});
            out.normals[n] = fromFile(up, normal);
        }
    });
    // OpenVDB winds faces clockwise seen from outside; flip for the OBJ convention. A rotation
    // keeps the winding, so the faces are the same in either frame.
    out.triangles.reserve(triangles.size());
    out.quads.reserve(quads.size());
    for (const auto& t : triangles) out.triangles.push_back({t.x(), t.z(), t.y()});
    for (const auto& q : quads) out.quads.push_back({q.x(), q.w(), q.z(), q.y()});
    return out;
}

} // namespace

SurfaceMesh writeBandLevelSets(const std::filesystem::path& vdbPath, double voxelSize, const Vec3d& origin,
                               const std::vector<Vec3i>& voxels, const std::vector<BandGrid>& grids, bool mesh,
                               const std::vector<BandVectorGrid>& vectors, UpAxis up)
{
    initialiseOpenVdb();
    const float halfWidth = float(3.0 * voxelSize); // OpenVDB's default narrow band: 3 voxels
    // Voxel v is at origin + h v in the scene: at toFile(origin) + h toFileIndex(v) in the file.
    const Vec3d fileOrigin = toFile(up, origin);
    openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(voxelSize);
    transform->postTranslate(openvdb::Vec3d(fileOrigin[0], fileOrigin[1], fileOrigin[2]));
    const auto coord = [up](const Vec3i& v) {
        const Vec3i c = toFileIndex(up, v);
        return openvdb::Coord(c[0], c[1], c[2]);
    };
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
            accessor.setValue(coord(voxels[n]), v);
        }
        openvdb::tools::signedFloodFill(grid->tree());
        written.push_back(grid);
        if (!first) first = grid;
    }
    for (const BandVectorGrid& g : vectors) {
        openvdb::Vec3SGrid::Ptr grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0.0f));
        grid->setTransform(transform);
        grid->setName(g.name);
        grid->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
        auto accessor = grid->getAccessor();
        for (size_t n = 0; n < voxels.size(); ++n) {
            if (!grids.empty() && std::abs((*grids.front().values)[n]) >= halfWidth) continue; // the band only
            const Vec3f& s = (*g.values)[n];
            const Vec3d f = toFile(up, Vec3d(s[0], s[1], s[2]));
            accessor.setValue(coord(voxels[n]), openvdb::Vec3s(float(f[0]), float(f[1]), float(f[2])));
        }
        written.push_back(grid);
    }
    for (const auto& g : written) g->insertMeta("fabsim_up_axis", openvdb::StringMetadata(std::string(upAxisName(up))));
    if (!vdbPath.empty()) detail::writeGridsAtomically(vdbPath, written);
    if (mesh && first && first->activeVoxelCount() > 0) return meshZeroLevel(*first, up);
    return {};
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

namespace {

/// The level set `loadLevelSetVdb` reads of `grids` (the file's, with or without their trees):
/// the first float level set, or the grid named `gridName`; InputError naming the file otherwise.
openvdb::FloatGrid::Ptr chooseLevelSet(const openvdb::GridPtrVec& grids, const std::string& gridName,
                                       const std::filesystem::path& path)
{
    std::string available;
    for (const auto& g : grids) {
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
        return fgrid;
    }
    throw InputError(path.string(), (gridName.empty() ? std::string("holds no float level set") : "has no grid \"" + gridName + "\"") +
                                        "; grids in the file: " + (available.empty() ? "none" : available));
}

} // namespace

std::shared_ptr<SampledSdf> loadLevelSetVdb(const std::filesystem::path& path, const std::string& gridName,
                                            double minHalfWidth, UpAxis up)
{
    initialiseOpenVdb();
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path);
    return toSampled(*chooseLevelSet(*grids, gridName, path), path.string(), minHalfWidth, up);
}

double checkLevelSetVdb(const std::filesystem::path& path, const std::string& gridName)
{
    initialiseOpenVdb();
    if (!std::filesystem::exists(path))
        throw InputError(path.string(), "file not found (relative paths are relative to the scene file)");
    openvdb::GridPtrVecPtr grids;
    try {
        openvdb::io::File file(path.string());
        file.open();
        grids = file.readAllGridMetadata();
        file.close();
    } catch (const openvdb::Exception& e) {
        throw InputError(path.string(), std::string("not a readable OpenVDB file: ") + e.what());
    }
    return chooseLevelSet(*grids, gridName, path)->voxelSize()[0];
}

std::vector<std::shared_ptr<SampledSdf>> loadLevelSetsVdb(const std::filesystem::path& path,
                                                          const std::vector<std::string>& gridNames, UpAxis up)
{
    initialiseOpenVdb();
    const openvdb::GridPtrVecPtr grids = detail::readGrids(path);
    std::vector<std::shared_ptr<SampledSdf>> out(gridNames.size());
    for (size_t n = 0; n < gridNames.size(); ++n)
        for (const auto& g : *grids) {
            if (g->getName() != gridNames[n]) continue;
            const auto fgrid = openvdb::gridPtrCast<openvdb::FloatGrid>(g);
            if (!fgrid || g->getGridClass() != openvdb::GRID_LEVEL_SET)
                throw InputError(path.string(), "grid \"" + gridNames[n] + "\" is not a float level set");
            detail::requireCubicVoxels(*fgrid, path);
            out[n] = toSampled(*fgrid, path.string(), 0.0, up, true);
            break;
        }
    return out;
}

namespace {

/// `shape` sampled at the voxels of `box` as a narrow-band (3 voxels) level set in the file
/// frame `up` (scene voxel (i, j, k) is file voxel toFileIndex(i, j, k)). The box is visited in
/// tiles of 4^3 voxels: a distance is 1-Lipschitz (kLipschitz covers the first-order distance of
/// wave-deformed shapes and interpolated level sets, as fab::FabBand assumes), so one query at a
/// tile's centre bounds the tile, and a tile farther than the band plus kLipschitz times its
/// radius from the surface is wholly inside or outside without querying its voxels (blocks of
/// 2^3 are bounded the same way in the rest): the band's values are those of querying every
/// voxel, for a fraction of the queries (a wave FAB inverts its map per query). Every voxel past
/// the band is written as an inactive voxel of its side.
openvdb::FloatGrid::Ptr sampleLevelSet(const Shape& shape, const Aabb& box, double voxelSize, const std::string& name,
                                       UpAxis up)
{
    constexpr int kTile = 4;
    constexpr double kLipschitz = 1.5; // fab::FabBand::kLipschitz's safety (io does not depend on fab)
    openvdb::FloatGrid::Ptr grid = openvdb::createLevelSet<openvdb::FloatGrid>(float(voxelSize), 3.0f);
    grid->setName(name);
    const float background = 3.0f * float(voxelSize);
    auto accessor = grid->getAccessor();
    // The box's voxels, widened to whole leaves of the file's tree (8^3 voxels): the flood fill
    // carries a side along scanlines through a leaf, so every voxel of a leaf is sampled.
    const openvdb::CoordBBox voxels = detail::voxelsCovering(box, voxelSize);
    openvdb::Coord lo, hi;
    {
        constexpr int kLeaf = int(openvdb::FloatTree::LeafNodeType::DIM);
        const Vec3i a = toFileIndex(up, {voxels.min().x(), voxels.min().y(), voxels.min().z()});
        const Vec3i b = toFileIndex(up, {voxels.max().x(), voxels.max().y(), voxels.max().z()});
        Vec3i fileLo, fileHi;
        for (int axis = 0; axis < 3; ++axis) {
            const auto floorTo = [](int v) { return v >= 0 ? v / kLeaf * kLeaf : -((-v + kLeaf - 1) / kLeaf) * kLeaf; };
            fileLo[axis] = floorTo(std::min(a[axis], b[axis]));
            fileHi[axis] = floorTo(std::max(a[axis], b[axis])) + kLeaf - 1;
        }
        // Back to the scene's voxels: toFileIndex is (x, y, z) or, y-up, (x, z, -y).
        const Vec3i sceneLo = up == UpAxis::Y ? Vec3i(fileLo[0], -fileHi[2], fileLo[1]) : fileLo;
        const Vec3i sceneHi = up == UpAxis::Y ? Vec3i(fileHi[0], -fileLo[2], fileHi[1]) : fileHi;
        lo = openvdb::Coord(sceneLo[0], sceneLo[1], sceneLo[2]);
        hi = openvdb::Coord(sceneHi[0], sceneHi[1], sceneHi[2]);
    }
    // The distances in parallel (a wave FAB's costs a Newton inversion each), the tree serially.
    const openvdb::Coord n = hi - lo + openvdb::Coord(1);
    const size_t layer = size_t(n.x()) * size_t(n.y());
    std::vector<float> distance(layer * size_t(n.z()));
    const int tiles[3] = {(n.x() + kTile - 1) / kTile, (n.y() + kTile - 1) / kTile, (n.z() + kTile - 1) / kTile};
    const auto at = [&](double i, double j, double k) { return Vec3d(lo.x() + i, lo.y() + j, lo.z() + k) * voxelSize; };
    // Outside the shape's bounds the distance to them is a lower bound of the shape's: taken
    // where the shape's own value is less (high over a wave FAB, where its map folds and its
    // value is no distance, it may even be negative), and without a query for a box of voxels
    // that lies wholly farther out than the band.
    const Aabb bounds = shape.bounds();
    const auto distanceAt = [&](const Vec3d& x) {
        const double outside = bounds.distanceTo(x);
        return outside > 0.0 ? std::max(shape.signedDistance(x), outside) : shape.signedDistance(x);
    };
    const auto index = [&](int i, int j, int k) { return size_t(k) * layer + size_t(j) * n.x() + i; };
    // The voxels [first, end) all take the bound of one query at their centre (or of the
    // distance to the shape's bounds) when it puts them past the band: true, and written.
    const auto bounded = [&](const int* first, const int* end) {
        double mid[3], r2 = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double half = 0.5 * (end[a] - 1 - first[a]);
            mid[a] = first[a] + half;
            r2 += half * half;
        }
        const Vec3d x = at(mid[0], mid[1], mid[2]);
        const double outside = bounds.distanceTo(x), radius = std::sqrt(r2) * voxelSize;
        const bool beyond = outside - radius >= double(background);
        const double centre = beyond ? outside : distanceAt(x);
        const double bound = beyond ? outside - radius : std::abs(centre) - kLipschitz * radius;
        if (bound < double(background)) return false;
        for (int k = first[2]; k < end[2]; ++k)
            for (int j = first[1]; j < end[1]; ++j)
                for (int i = first[0]; i < end[0]; ++i) distance[index(i, j, k)] = float(std::copysign(bound, centre));
        return true;
    };
    const auto queried = [&](const int* first, const int* end) {
        for (int k = first[2]; k < end[2]; ++k)
            for (int j = first[1]; j < end[1]; ++j)
                for (int i = first[0]; i < end[0]; ++i) distance[index(i, j, k)] = float(distanceAt(at(i, j, k)));
    };
    // Tiles of 4^3 voxels, then, in a tile not bounded whole, blocks of 2^3, then voxels.
    tbb::parallel_for(tbb::blocked_range<int>(0, tiles[2] * tiles[1]), [&](const tbb::blocked_range<int>& r) {
        for (int row = r.begin(); row < r.end(); ++row)
            for (int ti = 0; ti < tiles[0]; ++ti) {
                const int first[3] = {ti * kTile, (row % tiles[1]) * kTile, (row / tiles[1]) * kTile};
                const int end[3] = {std::min(first[0] + kTile, n.x()), std::min(first[1] + kTile, n.y()),
                                    std::min(first[2] + kTile, n.z())};
                if (bounded(first, end)) continue;
                if (end[0] - first[0] <= 2 && end[1] - first[1] <= 2 && end[2] - first[2] <= 2) {
                    queried(first, end);
                    continue;
                }
                for (int bk = first[2]; bk < end[2]; bk += 2)
                    for (int bj = first[1]; bj < end[1]; bj += 2)
                        for (int bi = first[0]; bi < end[0]; bi += 2) {
                            const int lo[3] = {bi, bj, bk}, hi[3] = {std::min(bi + 2, end[0]), std::min(bj + 2, end[1]), std::min(bk + 2, end[2])};
                            if (!bounded(lo, hi)) queried(lo, hi);
                        }
            }
    });
    for (int k = 0; k < n.z(); ++k)
        for (int j = 0; j < n.y(); ++j)
            for (int i = 0; i < n.x(); ++i) {
                const float d = distance[index(i, j, k)];
                const Vec3i f = toFileIndex(up, {lo.x() + i, lo.y() + j, lo.z() + k});
                const openvdb::Coord c(f[0], f[1], f[2]);
                if (std::abs(d) < background) {
                    accessor.setValue(c, d);
                    continue;
                }
                // Beyond the band an inactive voxel of its side, in an allocated leaf (setting an
                // inactive background tile's own value allocates nothing): the flood fill keeps
                // the side of a leaf without band voxels, but gives an unallocated one the side
                // its neighbour in scan order ends on. Leaves of one inactive value are pruned to
                // tiles after.
                accessor.touchLeaf(c);
                accessor.setValueOff(c, d < 0 ? -background : background);
            }
    openvdb::tools::signedFloodFill(grid->tree());
    openvdb::tools::pruneLevelSet(grid->tree());
    grid->insertMeta("fabsim_up_axis", openvdb::StringMetadata(std::string(upAxisName(up))));
    return grid;
}

} // namespace

void writeLevelSetVdb(const std::filesystem::path& path, const Shape& shape, const Aabb& box, double voxelSize,
                      const std::string& gridName, UpAxis up)
{
    writeLevelSetsVdb(path, {{gridName, &shape, box}}, voxelSize, up);
}

void writeLevelSetsVdb(const std::filesystem::path& path, const std::vector<NamedShape>& shapes, double voxelSize,
                       UpAxis up)
{
    initialiseOpenVdb();
    openvdb::GridPtrVec grids;
    for (const NamedShape& s : shapes) grids.push_back(sampleLevelSet(*s.shape, s.box, voxelSize, s.name, up));
    detail::writeGridsAtomically(path, grids);
}

} // namespace fabsim::io
