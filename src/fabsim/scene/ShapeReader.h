/// @brief JSON shape descriptions -> signed-distance shapes (primitives, CSG, meshes, VDBs).
#pragma once

#include "fabsim/core/Shape.h"
#include "fabsim/fab/ShapeSequence.h"
#include "fabsim/scene/JsonReader.h"

#include <filesystem>

namespace fabsim::scene {

/// `voxelSize` is the default sampling step for meshes (the simulation dx / 2).
ShapePtr readShape(JsonObject& object, const std::filesystem::path& baseDir, double voxelSize);

/// True when `object` is {"type": "level_set_sequence" | "mesh_sequence", ...} (a FAB shape
/// animated by its frames).
bool isShapeSequence(const JsonObject& object);

/// {"type": "level_set_sequence", "files": "anim/boat.####.vdb", "first_frame": 1, "last_frame": 48,
///  "fps": 24, "start_time": 0, "grid": "", "subframe": "hybrid" | "advect", "downsample": 2}, or
/// {"type": "mesh_sequence", "files": "anim/boat.####.obj", ..., "voxel_size": dx / 2} (closed
/// OBJ meshes, each converted to a level set when the simulation reaches it).
/// Every file must exist (checked here); the first is loaded and checked now, the others when
/// the simulation reaches them. `dx` is the simulation cell size: the frames' narrow bands are
/// widened to cover the FAB seeding band (4 dx).
fab::FabShapePtr readShapeSequence(JsonObject& object, const std::filesystem::path& baseDir, double dx);

} // namespace fabsim::scene
