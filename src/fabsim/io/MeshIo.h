/// @brief Triangle meshes: a strict Wavefront OBJ reader and an OBJ writer.
#pragma once

#include "fabsim/core/Math.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace fabsim::io {

struct TriangleMesh {
    std::vector<Vec3d> vertices;
    std::vector<std::array<uint32_t, 3>> triangles; ///< polygons are fanned into triangles
};

/// Read vertices (`v`) and faces (`f`, any polygon, `v/vt/vn` and negative indices allowed).
/// Throws InputError naming the file and line for malformed input, and for empty meshes.
TriangleMesh readObj(const std::filesystem::path& path);

/// Write an OBJ atomically (vertices and 1-based faces; quads kept as quads).
void writeObj(const std::filesystem::path& path, const std::vector<Vec3d>& vertices,
              const std::vector<std::array<uint32_t, 3>>& triangles,
              const std::vector<std::array<uint32_t, 4>>& quads = {});

} // namespace fabsim::io
