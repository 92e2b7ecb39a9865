/// @brief World frames of files: fabsim simulates z-up; files are written and read z-up or y-up.
///
/// A y-up file holds the z-up scene turned -90 degrees about x: scene (x, y, z) is file
/// (x, z, -y), the conversion Blender's OBJ exporter applies by default and its OBJ importer
/// undoes ("forward -Z, up Y"), and the frame Houdini and Maya work in. Heights (scene z) become
/// file y; scene +y (depth) points into the screen, file -z. The turn maps the voxel lattice onto
/// itself (index (i, j, k) -> (i, k, -j)), so grids are permuted, never resampled. Vectors
/// (velocities, normals) turn with positions.
///
/// Per format and target application (`outputFrames`): VDBs and PLY are in the target's world
/// frame (Blender reads them as world coordinates, z-up; Houdini's world is y-up); OBJ is y-up
/// for both, because Blender's OBJ importer assumes y-up and turns it upright itself.
#pragma once

#include "fabsim/core/Array3.h"
#include "fabsim/core/Math.h"

#include <optional>
#include <string>
#include <string_view>

namespace fabsim::io {

enum class UpAxis { Z, Y };

inline std::string_view upAxisName(UpAxis up) { return up == UpAxis::Y ? "y" : "z"; }

/// "z" or "y"; nullopt for anything else.
inline std::optional<UpAxis> parseUpAxis(std::string_view name)
{
    if (name == "z") return UpAxis::Z;
    if (name == "y") return UpAxis::Y;
    return std::nullopt;
}

/// A scene (z-up) point or vector in a file whose up axis is `up`.
inline Vec3d toFile(UpAxis up, const Vec3d& v) { return up == UpAxis::Y ? Vec3d(v[0], v[2], -v[1]) : v; }
/// A point or vector of a file whose up axis is `up`, in the scene's z-up frame.
inline Vec3d fromFile(UpAxis up, const Vec3d& v) { return up == UpAxis::Y ? Vec3d(v[0], -v[2], v[1]) : v; }
/// A voxel index (lattice through the origin) in the file's lattice.
inline Vec3i toFileIndex(UpAxis up, const Vec3i& ijk) { return up == UpAxis::Y ? Vec3i(ijk[0], ijk[2], -ijk[1]) : ijk; }

/// The frame each output format is written in for a target application (scene `output.up_axis`).
struct OutputFrames {
    UpAxis vdb = UpAxis::Z; ///< points, level sets, FAB shapes, velocity grids
    UpAxis ply = UpAxis::Z;
    UpAxis obj = UpAxis::Y; ///< OBJ is y-up by convention (Blender's importer turns it upright)
};

inline OutputFrames outputFrames(UpAxis target) { return {target, target, UpAxis::Y}; }

/// Node samples read from a file with up axis `up` (node (a, b, c) at `origin` + h (a, b, c) in
/// the file's frame), as z-up samples: `values` permuted in place of the file's (turned with
/// `turn`, e.g. `fromFile` for vectors), `origin` replaced by the z-up origin.
template <typename T, typename Turn>
void samplesFromFile(UpAxis up, Array3<T>& values, Vec3d& origin, double h, Turn&& turn)
{
    if (up == UpAxis::Z) return;
    const Vec3i n = values.size();
    // File node (a, b, c) is at scene fromFile(o) + h (a, -c, b): scene node (a, n_c - 1 - c, b).
    Array3<T> out(Vec3i(n[0], n[2], n[1]));
    for (int c = 0; c < n[2]; ++c)
        for (int b = 0; b < n[1]; ++b)
            for (int a = 0; a < n[0]; ++a) out(a, n[2] - 1 - c, b) = turn(values(a, b, c));
    values = std::move(out);
    origin = fromFile(up, origin) + Vec3d(0.0, -(n[2] - 1) * h, 0.0);
}

} // namespace fabsim::io
