/// @brief OpenVDB input and output. The only place that includes OpenVDB headers (in Vdb*.cc).
///
/// Houdini and Blender read the files written here: particles as a PointDataGrid named
/// "points" with attributes P and v, and the liquid surface as a FloatGrid level set named
/// "surface" (grid class GRID_LEVEL_SET).
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"

#include <array>
#include <cstdint>
#include <filesystem>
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

/// Rasterise particles to a narrow-band level set (spheres, then a morphological closing so the
/// surface sits a quarter of the particle spacing above the outermost particles) and write it
/// to `vdbPath` (if not empty). Returns the mesh of its zero level when `mesh` is requested.
/// `spacing` is the nominal particle spacing (dx / cbrt(particles per cell)).
SurfaceMesh writeSurfaceVdb(const std::filesystem::path& vdbPath, const std::vector<Vec3d>& positions, double spacing,
                            bool mesh);

/// Convert a closed triangle mesh (world units) to a signed distance sampled at `voxelSize`.
/// Throws InputError (naming `source`) if the mesh encloses no volume.
std::shared_ptr<SampledSdf> meshToSdf(const std::vector<Vec3d>& vertices,
                                      const std::vector<std::array<uint32_t, 3>>& triangles, double voxelSize,
                                      const std::string& source);

/// Load a level-set FloatGrid from a .vdb file (the first level set, or the grid named `gridName`).
/// Throws InputError naming the file when it is missing, unreadable or holds no level set.
std::shared_ptr<SampledSdf> loadLevelSetVdb(const std::filesystem::path& path, const std::string& gridName = "");

/// Write a signed distance (sampled on a box) as a VDB level set; used by tests and tools.
void writeLevelSetVdb(const std::filesystem::path& path, const Shape& shape, const Aabb& box, double voxelSize,
                      const std::string& gridName = "surface");

} // namespace fabsim::io
