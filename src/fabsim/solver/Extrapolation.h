/// @brief Velocity extrapolation into air and boundary velocity conditions.
///
/// Extrapolation sweeps outward from the known faces one layer at a time, each unknown face
/// taking the mean of its known axis-neighbours [Bridson 2008, Sec. 4.4]. Enough layers are
/// needed that a particle moving CFL cells per step still samples extrapolated data.
///
/// Boundary faces (open fraction 0) then take the boundary's normal velocity and keep the
/// extrapolated tangential part, a free-slip condition: u = u_b + (u - u_b)(1 - n_a^2) per
/// component, with n the boundary normal. Domain walls are static and closed (u = 0).
#pragma once

#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Timing.h"

namespace fabsim::extrapolation {

/// Extend `field` from faces with `known` set into up to `layers` rings of unknown faces,
/// restricted to faces where `allowed` is set (null: everywhere). Updates `known`.
/// With `linearFirstLayer`, the first ring uses 2 u_1 - u_2 along each axis where two known
/// faces line up (exact for linear fields), and the mean of the neighbours elsewhere.
void extrapolate(Array3<double>& field, Array3<uint8_t>& known, int layers, const Array3<uint8_t>* allowed = nullptr,
                 bool linearFirstLayer = false);

/// Extrapolate all velocity components from the valid faces.
void extrapolateVelocity(MacGrid& grid, int layers, StageTimes* times = nullptr);
void applyBoundaryVelocity(MacGrid& grid, StageTimes* times = nullptr);

} // namespace fabsim::extrapolation
