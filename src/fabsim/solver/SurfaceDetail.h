/// @brief Detail added to the written liquid surface only (the ocean's removed band).
#pragma once

#include "fabsim/core/Math.h"

#include <span>

namespace fabsim {

/// Detail added to the output surface only, never simulated: waves the grid cannot carry
/// (the ocean's removed band, re-applied for rendering [SS17 Secs. 6.2, 7.3]). The surface written
/// at y is the simulated one at y - offset(y), and velocity(y) adds to the `vel` grid there.
/// Implementations are immutable and thread-safe.
class SurfaceDetail {
public:
    virtual ~SurfaceDetail() = default;
    /// Offsets (m) and velocities (m/s) of the detail at points `ys` at time t.
    virtual void sample(std::span<const Vec3d> ys, double t, std::span<Vec3d> offsets, std::span<Vec3d> velocities) const = 0;
    /// No offset is longer than this (m).
    virtual double bound() const = 0;
};

} // namespace fabsim
