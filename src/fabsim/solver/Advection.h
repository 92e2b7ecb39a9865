/// @brief Particle advection through the grid velocity with push-out from boundaries.
///
/// Midpoint RK2 [Bridson 2008, Sec. 3.1] through the projected, extrapolated face velocity.
/// Afterwards, a particle inside a kinematic solid is moved to just outside along the solid
/// normal, and every particle is clamped into the domain. Threading: parallel over particles.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Timing.h"

namespace fabsim::advection {

void moveParticles(Particles& particles, const MacGrid& grid, const BoundaryList& solids, double dt,
                   StageTimes* times = nullptr);

/// Move `x` out of every solid (to `margin` metres outside) and into the domain box.
Vec3d pushOut(const Vec3d& x, const BoundaryList& solids, const GridSpec& spec, double margin);

} // namespace fabsim::advection
