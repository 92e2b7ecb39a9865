/// @brief Small simulation set-ups shared by the solver tests (analytic initial states).
#pragma once

#include "fabsim/solver/Simulation.h"

#include <cmath>

namespace fabsim::testscenes {

/// Box domain [0, n * dx]^3 with the given resolution.
inline SimulationParams boxParams(const Vec3i& resolution, double dx)
{
    SimulationParams p;
    p.grid.resolution = resolution;
    p.grid.dx = dx;
    p.grid.origin = Vec3d(0.0);
    return p;
}

/// Advance `sim` by `duration` seconds in CFL substeps (frame loop), returning the frame reports.
inline std::vector<FrameReport> runFor(Simulation& sim, double duration)
{
    std::vector<FrameReport> frames;
    const int count = int(std::lround(duration * sim.params().frameRate));
    for (int f = 0; f < count; ++f) frames.push_back(sim.advanceFrame());
    return frames;
}

} // namespace fabsim::testscenes
