/// @brief Triangle meshes: a strict Wavefront OBJ reader and an OBJ writer.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/io/Orientation.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace fabsim::io {

struct TriangleMesh {
    std::vector<Vec3d> vertices;
    std::vector<std::array<uint32_t, 3>> triangles; ///< polygons are fanned into triangles
};

/// Read vertices (`v`) and faces (`f`, any polygon, `v/vt/vn` and negative indices allowed),
/// turned from the file's up axis `up` into the scene's z-up frame.
/// Throws InputError naming the file and line for malformed input, and for empty meshes.
TriangleMesh readObj(const std::filesystem::path& path, UpAxis up = UpAxis::Z);

/// How closed a mesh is: its edges (vertices welded where their positions are equal, as
/// exporters split them at UV seams) that border one triangle only (holes, an open deck) and
/// more than two (fins, touching shells). A level set's inside is well defined when both are 0.
struct MeshEdges {
    size_t open = 0, nonManifold = 0;
    std::array<uint32_t, 2> firstOpen{0, 0}; ///< an open edge's vertices (0-based, as read), when open > 0
};
MeshEdges meshEdges(const TriangleMesh& mesh);

/// Write an OBJ atomically: scene-frame vertices (and unit vertex normals, `vn`, when `normals`
/// is not empty: one per vertex) turned into a file whose up axis is `up`, and 1-based faces
/// (quads kept as quads; `f a//a ...` with normals).
void writeObj(const std::filesystem::path& path, const std::vector<Vec3d>& vertices,
              const std::vector<std::array<uint32_t, 3>>& triangles,
              const std::vector<std::array<uint32_t, 4>>& quads = {}, const std::vector<Vec3d>& normals = {},
              UpAxis up = UpAxis::Z);

} // namespace fabsim::io
