/// @brief The per-particle attributes the particle writers (VDB points, PLY) put in a frame.
#pragma once

#include "fabsim/core/Math.h"

#include <cstdint>
#include <span>

namespace fabsim::io {

/// Views of one frame's particle arrays, in scene (z-up) coordinates. `position` and `velocity`
/// are required and of equal size; every other span is either empty (not written) or of that
/// size. Written as (VDB point attribute / PLY property): P / x y z, v / vx vy vz (m/s), id / id
/// (int32 while every id fits, else int64 in VDB and double in PLY), age / age (s), fab / fab
/// (int32, -1: no FAB), speed / speed (m/s), vorticity / vorticity (|curl u|, 1/s).
struct ParticleAttributes {
    std::span<const Vec3d> position{}, velocity{};
    std::span<const int64_t> id{};
    std::span<const float> age{};
    std::span<const int32_t> fab{};
    std::span<const float> speed{}, vorticity{};

    /// Throws std::invalid_argument naming the attribute whose size differs from `position`'s.
    void checkSizes() const;
    /// Whether every id fits a 32-bit signed integer (the narrow form the writers prefer).
    bool idsFitInt32() const;
};

} // namespace fabsim::io
