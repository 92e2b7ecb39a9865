/// @brief Binary little-endian PLY point clouds (x y z vx vy vz as float32), readable by
/// Blender, Houdini and MeshLab.
#pragma once

#include "fabsim/core/Math.h"

#include <filesystem>
#include <vector>

namespace fabsim::io {

void writeParticlesPly(const std::filesystem::path& path, const std::vector<Vec3d>& positions,
                       const std::vector<Vec3d>& velocities);

} // namespace fabsim::io
