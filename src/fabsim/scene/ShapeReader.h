/// @brief JSON shape descriptions -> signed-distance shapes (primitives, CSG, meshes, VDBs).
#pragma once

#include "fabsim/core/Shape.h"
#include "fabsim/fab/ShapeSequence.h"
#include "fabsim/io/Orientation.h"
#include "fabsim/scene/JsonReader.h"

#include <filesystem>
#include <string>
#include <vector>

namespace fabsim::scene {

/// The optional key "up_axis" of `object`: "z" or "y" (`fallback` when absent). Throws
/// InputError naming the key and the two choices for anything else.
io::UpAxis readUpAxis(JsonObject& object, io::UpAxis fallback);

/// `voxelSize` is the default sampling step for meshes (the simulation dx / 2). `up` is the
/// default up axis of the files shapes read ("mesh", "level_set"; each may set "up_axis").
/// Non-fatal findings (a mesh that is not closed) are appended to `warnings`.
ShapePtr readShape(JsonObject& object, const std::filesystem::path& baseDir, double voxelSize, io::UpAxis up,
                   std::vector<std::string>& warnings);

/// True when `object` is {"type": "level_set_sequence" | "mesh_sequence", ...} (a FAB shape
/// animated by its frames).
bool isShapeSequence(const JsonObject& object);

/// {"type": "level_set_sequence", "files": "anim/boat.####.vdb", "first_frame": 1, "last_frame": 48,
///  "fps": 24, "start_time": 0, "grid": "", "subframe": "hybrid" | "advect", "downsample": 2}, or
/// {"type": "mesh_sequence", "files": "anim/boat.####.obj", ..., "voxel_size": dx / 2} (closed
/// OBJ meshes, each converted to a level set when the simulation reaches it).
/// Every file is checked here, so that a broken frame is found before the run writes anything:
/// each VDB's header (a float level set of that name, cubic voxels), each OBJ parsed. The first
/// is loaded now, the others converted when the simulation reaches them. `dx` is the simulation
/// cell size: the frames' narrow bands are widened to cover the FAB seeding band (4 dx). Frames
/// of a mesh sequence that are not closed are named in `warnings`.
fab::FabShapePtr readShapeSequence(JsonObject& object, const std::filesystem::path& baseDir, double dx, io::UpAxis up,
                                   std::vector<std::string>& warnings);

} // namespace fabsim::scene
