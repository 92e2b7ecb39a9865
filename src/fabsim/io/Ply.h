/// @brief PLY point clouds with velocities. Written as binary little-endian (x y z vx vy vz as
/// float32), readable by Blender, Houdini and MeshLab; read from ASCII or binary little-endian.
#pragma once

#include "fabsim/core/Math.h"

#include <filesystem>
#include <vector>

namespace fabsim::io {

void writeParticlesPly(const std::filesystem::path& path, const std::vector<Vec3d>& positions,
                       const std::vector<Vec3d>& velocities);

/// Read the vertex element's x y z and velocity (vx vy vz, or velocity_x velocity_y velocity_z)
/// of any scalar type. Throws InputError naming the file (and the missing property) on bad input.
void readParticlesPly(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities);

} // namespace fabsim::io
