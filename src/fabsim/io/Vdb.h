/// @brief OpenVDB input and output. The only place that includes OpenVDB headers (in Vdb*.cc).
///
/// Houdini and Blender read the files written here: particles as a PointDataGrid named
/// "points" (attributes in ParticleAttributes.h), the liquid surface as a FloatGrid level set
/// named "surface" (grid class GRID_LEVEL_SET) with its velocity "vel". Every writer takes the
/// file's up axis (Orientation.h) and every reader the up axis of the file it reads; data in
/// and out of these functions is in the scene's z-up frame. Grids of y-up files are the z-up
/// grids with their voxels permuted (no resampling): axis-aligned, cubic, same voxel size.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"
#include "fabsim/core/VectorSamples.h"
#include "fabsim/io/Orientation.h"
#include "fabsim/io/ParticleAttributes.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace fabsim::io {

/// Particles as VDB points (float32 P and v, and the optional attributes of `particles`), in a
/// file whose up axis is `up`. `voxelSize` sets the point grid's leaf size (use the simulation
/// dx). Threading: conversion and attribute population run in parallel (OpenVDB, TBB).
void writeParticlesVdb(const std::filesystem::path& path, const ParticleAttributes& particles, double voxelSize,
                       UpAxis up = UpAxis::Z);

/// A triangle/quad mesh with unit vertex normals (outward), in scene coordinates.
struct SurfaceMesh {
    std::vector<Vec3d> vertices;
    std::vector<Vec3d> normals; ///< one per vertex (the level set's gradient there)
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<std::array<uint32_t, 4>> quads;
};

/// One narrow-band level set over shared voxels: `values[n]` belongs to voxel `voxels[n]`.
struct BandGrid {
    std::string name;
    const std::vector<float>* values = nullptr;
};

/// A vector grid over the same voxels (scene-frame vectors, e.g. the velocity for motion blur):
/// written as a vec3s grid active where the first level set's band is (|phi| < 3 voxels).
struct BandVectorGrid {
    std::string name;
    const std::vector<Vec3f>* values = nullptr;
};

/// Write level sets (class SDF, band half width 3 voxels) sampled at `voxels` (index (i, j, k)
/// centred at origin + voxelSize (i, j, k)) and `vectors` to `vdbPath` (if not empty), one grid
/// per entry, in a file whose up axis is `up`, and return the mesh of the first grid's zero level
/// (with normals) when `mesh` is asked for. The samples must cover the zero level with 3 voxels
/// to spare; signs elsewhere come from a flood fill.
SurfaceMesh writeBandLevelSets(const std::filesystem::path& vdbPath, double voxelSize, const Vec3d& origin,
                               const std::vector<Vec3i>& voxels, const std::vector<BandGrid>& grids, bool mesh,
                               const std::vector<BandVectorGrid>& vectors = {}, UpAxis up = UpAxis::Z);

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
/// `up`: the file's up axis (a y-up file is turned into the scene's z-up frame).
std::shared_ptr<SampledSdf> loadLevelSetVdb(const std::filesystem::path& path, const std::string& gridName = "",
                                            double minHalfWidth = 0.0, UpAxis up = UpAxis::Z);

/// What `loadLevelSetVdb` would refuse that a file's header shows, without reading its voxels:
/// a missing or unreadable file, no such grid, not a float level set, voxels not cubic. (A file
/// cut short inside its voxels passes, and fails when loaded.) Returns the grid's voxel size (m).
double checkLevelSetVdb(const std::filesystem::path& path, const std::string& gridName = "");

/// Several level sets of one file, read once (the grids of `surface/surface.NNNN.vdb`, for
/// re-rendering previews): one entry per name of `gridNames`, null when the file has no grid of
/// that name or its level set is empty (a frame without liquid). Narrow bands are kept as they
/// are (the background beyond them is a lower bound of the distance). Throws InputError naming
/// the file when it is missing or unreadable, or a named grid is not a float level set.
std::vector<std::shared_ptr<SampledSdf>> loadLevelSetsVdb(const std::filesystem::path& path,
                                                          const std::vector<std::string>& gridNames, UpAxis up = UpAxis::Z);

/// Write a signed distance (sampled on a box) as a VDB level set; used by tests and tools.
void writeLevelSetVdb(const std::filesystem::path& path, const Shape& shape, const Aabb& box, double voxelSize,
                      const std::string& gridName = "surface", UpAxis up = UpAxis::Z);

struct NamedShape {
    std::string name;
    const Shape* shape = nullptr;
    Aabb box; ///< where to sample it
};

/// Several shapes as level sets (one grid each, named), in one file: the FAB shapes per frame.
void writeLevelSetsVdb(const std::filesystem::path& path, const std::vector<NamedShape>& shapes, double voxelSize,
                       UpAxis up = UpAxis::Z);

/// Load a vector grid (vec3s or vec3d) as node samples over its active voxels plus 2 of padding;
/// inactive voxels are marked unknown (to be filled by nearest neighbour). Staggered grids
/// (OpenVDB GRID_STAGGERED: component c on the voxel's lower c face) are averaged to voxel centres.
/// Throws InputError naming the file when it is missing, holds no such grid (listing the grids it
/// has), has no active voxels or is rotated/sheared. `up`: the file's up axis (positions and
/// vectors of a y-up file are turned into the scene's z-up frame).
VectorSamples loadVectorGridVdb(const std::filesystem::path& path, const std::string& gridName = "",
                                UpAxis up = UpAxis::Z);

/// Write `field` (a scene-frame function of scene positions) sampled over the scene box `box` as
/// a vec3s grid in a file with up axis `up` (tests and tools): at voxel centres, or, when
/// `staggered`, component c at the voxel's lower c face of the file's lattice (GRID_STAGGERED).
void writeVectorGridVdb(const std::filesystem::path& path, const std::function<Vec3d(const Vec3d&)>& field,
                        const Aabb& box, double voxelSize, const std::string& gridName = "v", bool staggered = false,
                        UpAxis up = UpAxis::Z);

/// Read VDB points: world positions and the vec3 attribute `velocityAttribute` (float or double)
/// of the first point grid (or the one named `gridName`), turned from the file's up axis `up`
/// into the scene frame. Throws InputError naming the file.
void readPointsVdb(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities,
                   const std::string& gridName = "", const std::string& velocityAttribute = "v", UpAxis up = UpAxis::Z);

/// Read a scalar point attribute (int32, int64, float or double) of the first point grid (or
/// `gridName`) as doubles, in the order readPointsVdb gives the points. Throws InputError naming
/// the file and the attributes it has when `attribute` is missing or not a scalar.
std::vector<double> readPointsAttribute(const std::filesystem::path& path, const std::string& attribute,
                                        const std::string& gridName = "");

/// What `vdb_print` shows of one grid of a file (tests, tools).
struct VdbGridInfo {
    std::string name, valueType, gridClass;
    std::string upAxis;      ///< the grid's "fabsim_up_axis" metadata ("" if none)
    bool axisAligned = true; ///< a uniform scale (and translate) map: cubic, unrotated voxels
    double voxelSize = 0.0;
    Vec3d translation{0, 0, 0}; ///< world position of index (0, 0, 0)
    uint64_t activeVoxels = 0;
    uint64_t points = 0;                      ///< point grids only
    std::vector<std::string> pointAttributes; ///< "name (type)", point grids only
};

/// Every grid of a .vdb file. Throws InputError naming the file when it is missing or unreadable.
std::vector<VdbGridInfo> describeVdb(const std::filesystem::path& path);

} // namespace fabsim::io
