/// @brief PLY point clouds with velocities and particle attributes. Written as binary
/// little-endian (x y z vx vy vz as float32, then the optional id, age, fab, speed, vorticity),
/// readable by Blender, Houdini and MeshLab; read from ASCII or binary little-endian.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/io/Orientation.h"
#include "fabsim/io/ParticleAttributes.h"

#include <filesystem>
#include <vector>

namespace fabsim::io {

/// Write `particles` (scene frame) to a file whose up axis is `up` (positions and velocities
/// turned). `id` is `int` while every id fits 32 bits, else `double` (exact to 2^53).
void writeParticlesPly(const std::filesystem::path& path, const ParticleAttributes& particles, UpAxis up = UpAxis::Z);

/// Read the vertex element's x y z and velocity (vx vy vz, or velocity_x velocity_y velocity_z)
/// of any scalar type, turned from the file's up axis `up` into the scene frame. Throws
/// InputError naming the file (and the missing property) on bad input.
void readParticlesPly(const std::filesystem::path& path, std::vector<Vec3d>& positions, std::vector<Vec3d>& velocities,
                      UpAxis up = UpAxis::Z);

} // namespace fabsim::io
