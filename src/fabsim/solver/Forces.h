/// @brief Body forces on the grid (gravity, m/s^2). Applied to known faces after the transfer.
#pragma once

#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Timing.h"

namespace fabsim::forces {

void applyGravity(MacGrid& grid, const Vec3d& gravity, double dt, StageTimes* times = nullptr);

} // namespace fabsim::forces
