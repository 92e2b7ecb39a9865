/// @brief Density projection on particle positions [Kugelstadt, Longva, Thuerey & Bender 2021,
/// "Implicit density projection for volume conserving liquids", IEEE TVCG 27(4)].
///
/// The pressure projection keeps the grid velocity divergence-free, which says nothing about
/// the particles' density: what sheets and a plunging wave enclose when they close up (gaps
/// finer than the particle surface resolves) becomes liquid to the solve and is kept for good,
/// and advection errors clump particles elsewhere. On the 32^3 dam break without the volume
/// controller the particles in interior liquid cells thinned from 8.0 to 7.38 per cell in 3 s
/// and the particle-surface volume grew by 9.8% (bench/RESULTS.md, issue #7).
///
/// Each step, after the pressure solve and on its matrix (same liquid cells, ghost-fluid
/// surface, closed faces), solve A q = s e dx for the excess e of each liquid cell's particle
/// density over its target (in cell volumes; the paper's density constraint, position form) and
/// a strength s, and move the particles by the face field d = -grad q, whose discrete
/// divergence is s e: over-full cells spread, thinned cells close up, and the free surface
/// moves with them. Positions only: velocities, hence
/// energy and the APIC angular momentum, are untouched.
///
/// The density is the trilinear (cloud-in-cell) particle density at cell centres, walls
/// mirrored: exactly uniform for any lattice of spacing dx / s however shifted (a per-cell count
/// flips whenever a seeded layer crosses a face: it broke the standing wave, +32%). Where the
/// kernel reaches air the nominal density is that of a uniform liquid filling the particle
/// surface (the kernel's cell weights times the cells' liquid fractions): cells thinner than
/// that close up, which is where a dam break gains its volume (its surface band thins to 5-6
/// particles per cell while the bulk holds 8); cells denser than the seeding spread. Where the
/// kernel reaches a solid (particles are not mirrored there) the nominal density is the kernel
/// integrated over the open space (`filledDensity` in the .cc), so cells a moving solid leaves
/// thinned close up and its pile-up spreads. Where it reaches a FAB (a prescribed face in the
/// 3^3 block: the material set update deletes and seeds particles there) only cells denser
/// than the seeding act.
///
/// Threading: the density is scattered in three passes over z-layers three apart (a particle
/// writes its own layer and the two beside it), the rest is parallel over cells and particles;
/// deterministic at any thread count.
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
    /// Off by default (the volume controller is the default; bench/RESULTS.md, issue #7). Without
    /// the controller, on the 32^3 dam break it cuts the 3 s drift from +9.8% to +2.0% (worst
    /// frame +5.3%: the film the run-up spreads under the lid), on the 64^3 one to +0.9%
    /// (worst +3.7%), and the piston tank rises by its swept volume within -1.8% and +1.5% at
    /// dx = 1/32 and 1/64 (the controller: -5.4%; neither: -48%; the test asserts 2%). A deep
    /// standing wave keeps its frequency (-1.43% against -1.45% without it; the test asserts
    /// 2%). Scenes with FABs have no controller: this is their only volume correction.
    bool enabled = false;
    /// Fraction of the density deviation removed per step. 1 shifts a one-cell standing wave's
    /// frequency (k d = pi, 32 cells per wavelength: -2.26% against -1.45% without the
    /// projection; 0.2: -1.43%): a full correction every step follows the wave's own density
    /// oscillation. The drift it removes builds over seconds, so 0.2 holds it as well.
    double strength = 0.2;
    /// The same where the kernel reaches a solid or a FAB. It was 1 while only over-full cells
    /// acted next to solids (the piston tank at 0.2: -6.8% of its rise); with the density of the
    /// open space as the target there, the strength of the bulk holds the piston tank (-1.8% and
    /// +1.5% of its rise at dx = 1/32 and 1/64 with the landed seeding; at 1, with the seeding of
    /// 46e5564: -4.5% and +1.2%, at 0.2 then -1.0% and +0.9%).
    double solidStrength = 0.2;
    double maxDisplacement = 0.5; ///< cap of a particle's move per step, in voxels
    double tolerance = 1e-3;     ///< CG relative max-norm residual
    int maxIterations = 200;
    double deadBand = 0.0;       ///< deviations up to this are left alone (seeding jitter)
    double surfaceDeadBand = 0.1; ///< thinning below the surface's density left alone where the kernel sees air
};

struct Report {
    pressure::SolveReport solve;
    double maxDeviation = 0.0;    ///< largest |excess| over the target (cell volumes, after the dead bands)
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
