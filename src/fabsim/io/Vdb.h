/// @brief OpenVDB input and output. The only place that includes OpenVDB headers (in Vdb*.cc).
///
/// Houdini and Blender read the files written here: particles as a PointDataGrid named
/// "points" with attributes P and v, and the liquid surface as a FloatGrid level set named
/// "surface" (grid class GRID_LEVEL_SET).
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"
#include "fabsim/core/VectorSamples.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fabsim::io {

/// Particles as VDB points with position P and velocity v (float32). `voxelSize` sets the
/// point grid's leaf size (use the simulation dx).
void writeParticlesVdb(const std::filesystem::path& path, const std::vector<Vec3d>& positions,
                       const std::vector<Vec3d>& velocities, double voxelSize);

struct SurfaceMesh {
    std::vector<Vec3d> vertices;
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<std::array<uint32_t, 4>> quads;
};

/// One narrow-band level set over shared voxels: `values[n]` belongs to voxel `voxels[n]`.
struct BandGrid {
    std::string name;
    const std::vector<float>* values = nullptr;
};

/// Write level sets (class SDF, band half width 3 voxels) sampled at `voxels` (index (i, j, k)
/// centred at origin + voxelSize (i, j, k)) to `vdbPath` (if not empty), one grid per entry, and
/// return the mesh of the first grid's zero level when `mesh` is asked for. The samples must
/// cover the zero level with 3 voxels to spare; signs elsewhere come from a flood fill.
SurfaceMesh writeBandLevelSets(const std::filesystem::path& vdbPath, double voxelSize, const Vec3d& origin,
                               const std::vector<Vec3i>& voxels, const std::vector<BandGrid>& grids, bool mesh);

/// Convert a closed triangle mesh (world units) to a signed distance sampled at `voxelSize`,
/// exact at least `minHalfWidth` (m, and 4 voxels) outside the surface and throughout the inside.
/// Throws InputError (naming `source`) if the mesh encloses no volume.
std::shared_ptr<SampledSdf> meshToSdf(const std::vector<Vec3d>& vertices,
                                      const std::vector<std::array<uint32_t, 3>>& triangles, double voxelSize,
                                      const std::string& source, double minHalfWidth = 0.0);

/// Load a level-set FloatGrid from a .vdb file (the first level set, or the grid named `gridName`).
/// A narrow band thinner than `minHalfWidth` (m) is continued that far by fast sweeping
/// (`extendSignedDistance`), so that distances (not only signs) hold as deep as the FAB seeding
/// band reaches, while the file's own band values (and sharp features) stay as they are.
/// Throws InputError naming the file when it is missing, unreadable or holds no level set.
std::shared_ptr<SampledSdf> loadLevelSetVdb(const std::filesystem::path& path, const std::string& gridName = "",
                                            double minHalfWidth = 0.0);

/// Write a signed distance (sampled on a box) as a VDB level set; used by tests and tools.
void writeLevelSetVdb(const std::filesystem::path& path, const Shape& shape, const Aabb& box, double voxelSize,
                      const std::string& gridName = "surface");

struct NamedShape {
    std::string name;
    const Shape* shape = nullptr;
    Aabb box; ///< where to sample it
};

/// Several shapes as level sets (one grid each, named), in one file: the FAB shapes per frame.
void writeLevelSetsVdb(const std::filesystem::path& path, const std::vector<NamedShape>& shapes, double voxelSize);

/// Load a vector grid (vec3s or vec3d) as node samples over its active voxels plus 2 of padding;
/// inactive voxels are marked unknown (to be filled by nearest neighbour). Staggered grids
/// (OpenVDB GRID_STAGGERED: component c on the voxel's lower c face) are averaged to voxel centres.
/// Throws InputError naming the file when it is missing, holds no such grid (listing the grids it
/// has), has no active voxels or is rotated/sheared.
VectorSamples loadVectorGridVdb(const std::filesystem::path& path, const std::string& gridName = "");

/// Write `field` sampled over `box` as a vec3s grid (tests and tools): at voxel centres, or, when
/// `staggered`, component c at the voxel's lower c face (class GRID_STAGGERED).
void writeVectorGridVdb(const std::filesystem::path& path, const std::function<Vec3d(const Vec3d&)>& field,
                        const Aabb& box, double voxelSize, const std::string& gridName = "v", bool staggered = false);

/// Read VDB points: world positions and the vec3 attribute `velocityAttribute` (float or double)
/// of the first point grid (or the one named `gridName`). Throws InputError naming the file.
void readPointsVdb(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities,
                   const std::string& gridName = "", const std::string& velocityAttribute = "v");

} // namespace fabsim::io
