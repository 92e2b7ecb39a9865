/// @brief JSON shape descriptions -> signed-distance shapes (primitives, CSG, meshes, VDBs).
#pragma once

#include "fabsim/core/Shape.h"
#include "fabsim/scene/JsonReader.h"

#include <filesystem>

namespace fabsim::scene {

/// `voxelSize` is the default sampling step for meshes (the simulation dx / 2).
ShapePtr readShape(JsonObject& object, const std::filesystem::path& baseDir, double voxelSize);

} // namespace fabsim::scene
