/// @brief Density projection on particle positions [Kugelstadt, Longva, Thuerey & Bender 2021,
/// "Implicit density projection for volume conserving liquids", IEEE TVCG 27(4)].
///
/// The pressure projection keeps the grid velocity divergence-free, which says nothing about
/// the particles' density: what sheets and a plunging wave enclose when they close up (gaps
/// finer than the particle surface resolves) becomes liquid to the solve and is kept for good,
/// and advection errors clump particles elsewhere. On the 32^3 dam break without the volume
/// controller the particles in interior liquid cells thinned from 8.0 to 6.96 per cell in 3 s
/// and the particle-surface volume grew by 17% (bench/RESULTS.md).
///
/// Each step, after the pressure solve and on its matrix (same liquid cells, ghost-fluid
/// surface, closed faces), solve A q = (rho / rho0 - 1) dx for the particle density rho of each liquid cell,
/// and move the particles by the face
/// field d = -grad q, whose discrete divergence is rho / rho0 - 1: over-full cells spread, thinned
/// cells close up, and the free surface moves with them. Positions only: velocities, hence
/// energy and the APIC angular momentum, are untouched.
///
/// The density is the trilinear (cloud-in-cell) particle density at cell centres, walls
/// mirrored: exactly uniform for any lattice of spacing dx / s however shifted (a per-cell count
/// flips whenever a seeded layer crosses a face: it broke the standing wave, +32%). Where the
/// kernel reaches air, a solid or a FAB the nominal density is not known, so there only
/// over-full cells act (deviation clamped at zero from below); a thin sheet is never pulled
/// together.
///
/// Threading: parallel over cells and particles; deterministic.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Timing.h"
#include "fabsim/solver/PressureSolver.h"
#include "fabsim/solver/Projection.h"

#include <cstdint>
#include <vector>

namespace fabsim::density {

struct Params {
    /// Off by default until the free-surface band is handled: on the 32^3 dam break without the
    /// controller it holds the interior at 8.00 particles per cell and cuts the 3 s volume drift
    /// from +16.9% to +2.9%, but the worst frame is still +7.2% (surface band, spray), with the
    /// controller on the worst frame is 3.9% (1.2% without), and the tank at rest moves at
    /// 5e-4 m/s (7e-8 without), from the seeding jitter it evens out. Figures with separation
    /// off, which its over-full spreading makes redundant (with separation: worst 9.9%).
    /// Known failure (not fixed yet): a moving kinematic solid collapses the liquid onto itself
    /// (the piston tank of bench/RESULTS.md ends at a 0.05 m level instead of 0.386 m).
    bool enabled = false;
    double strength = 1.0;       ///< fraction of the density deviation removed per step
    double maxDisplacement = 0.5; ///< cap of a particle's move per step, in voxels
    double tolerance = 1e-3;     ///< CG relative max-norm residual
    int maxIterations = 200;
    double deadBand = 0.0;       ///< deviations up to this are left alone (seeding jitter)
};

struct Report {
    pressure::SolveReport solve;
    double maxDeviation = 0.0;    ///< largest |n / n0 - 1| on the right-hand side
    double maxDisplacement = 0.0; ///< metres
};

/// Move `particles` so that the particle count per liquid cell approaches the nominal one.
/// `cellStart` must describe the particles' current positions (`Particles::sortByCell`), and
/// `system` the liquid of `grid` (`projection::buildSystem`, as left by the pressure solve).
Report correctPositions(Particles& particles, const std::vector<uint32_t>& cellStart, const MacGrid& grid,
                        const projection::PoissonSystem& system, pressure::PcgSolver& solver,
                        const BoundaryList& solids, int particlesPerCell, double minTheta, const Params& params,
                        StageTimes* times = nullptr);

} // namespace fabsim::density
