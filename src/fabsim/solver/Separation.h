/// @brief Particle separation: particles in over-full cells push their close neighbours apart.
///
/// The projection keeps the grid velocity divergence-free only in liquid cells. Spray, sheets
/// and the particles in partly filled surface cells move through air faces whose velocity is
/// extrapolated, and converge: left alone, one cell ends up holding a whole droplet's worth of
/// particles (66 in one cell, flying as one, in a 48^3 dam break), and the particle-built
/// surface loses that volume for good (-23% after 3 s; bench/RESULTS.md). As production FLIP
/// solvers do ("particle separation"), particles in cells holding more than `threshold` times
/// the nominal count are moved, each by half of its overlap with every neighbour closer than the
/// nominal spacing s = dx / ppc^(1/3). Positions only: velocities, hence energy, are untouched.
///
/// Deterministic: displacements are gathered from the positions before the pass (Jacobi), in a
/// fixed order. Threading: parallel over over-full cells.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Timing.h"

#include <cstdint>
#include <vector>

namespace fabsim::separation {

struct Params {
    bool enabled = true;
    double threshold = 1.5; ///< act in cells holding more than threshold * particles-per-cell
    double strength = 1.0;  ///< fraction of the overlap removed per step
};

/// Returns the number of particles moved.
size_t separateParticles(Particles& particles, const GridSpec& spec, const BoundaryList& solids, int particlesPerCell,
                         const Params& params, StageTimes* times = nullptr);

} // namespace fabsim::separation
