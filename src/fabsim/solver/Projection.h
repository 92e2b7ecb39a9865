/// @brief Pressure projection with a free surface and fractional solid boundaries.
///
/// Solves the variational pressure Poisson problem of [Batty, Bertails & Bridson 2007]: each
/// face is weighted by its open fraction w, and the boundary supplies (1 - w) of the flux at its
/// own velocity u_b. At the free surface the ghost-fluid condition [Enright et al. 2003;
/// Gibou et al. 2002] places p = 0 at the interpolated interface: for a liquid cell i next to an
/// air cell j, theta = phi_i / (phi_i - phi_j) and the diagonal gains w / theta.
///
/// Unknowns are p_hat = dt p / (rho dx); the face update is u -= p_hat_j - p_hat_i. The pressure
/// field (Pa) is stored on the grid. Boundary faces (inside kinematic solids or FABs) carry u_b;
/// this is where a FAB's material velocity enters the solve [SS17 Sec. 4.1].
#pragma once

#include "fabsim/core/CellBox.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Timing.h"
#include "fabsim/solver/PressureSolver.h"

namespace fabsim::projection {

struct Params {
    double density = 1000.0;     ///< rho, kg/m^3
    double tolerance = 1e-6;     ///< CG relative max-norm residual
    int maxIterations = 1000;
    /// CG preconditioner: one multigrid V-cycle [McAdams et al. 2010] or block MIC(0)
    /// [Bridson 2008]; bench/RESULTS.md (issue #9) compares them.
    pressure::PreconditionerKind preconditioner = pressure::PreconditionerKind::Multigrid;
    double minTheta = 0.01;      ///< clamp of the ghost-fluid interface fraction
    /// Walls push but never pull: a liquid cell against a closed face (domain wall or solid, not
    /// a FAB) whose pressure comes out negative is let go (p = 0 there, like air) and the system
    /// is solved again, up to `separationRounds` extra solves [Chentanez & Mueller 2011 solve the
    /// complementarity problem p >= 0 exactly]. Without it the one-phase solve's suction holds
    /// liquid against the lid and the walls: on the 32^3 dam break 850 of the 887 liquid cells
    /// above z = 0.7 m have p < 0 (down to -420 Pa) at 0.75 s, and 1413 particles are still above
    /// 0.7 m at 1.25 s (231 with this on; bench/RESULTS.md). The film it lets fall is a sub-cell
    /// lace: it needs the sparse-particle radius of LiquidSurface.h (without it the surface
    /// measured the lace at 2-5x its volume and the dam break's volume swung by 3.9%).
    bool separatingWalls = true;
    int separationRounds = 3;
};

/// The discrete Poisson operator of the current liquid and boundary configuration, built by the
/// projection each step; the simulation keeps it so its buffers are reused between steps.
struct PoissonSystem {
    pressure::PoissonMatrix matrix;
    Array3<int32_t> row; ///< unknown index per cell, -1 outside the liquid
    /// 1 on liquid cells let go from a wall (see Params::separatingWalls): p = 0 there, no
    /// unknown. Empty or all zero: none.
    Array3<uint8_t> released;
    /// The cells [lo, hi) that hold every unknown (empty without unknowns): the passes over
    /// cells and faces next to the liquid run in it (a window in a large domain pays for its
    /// water's box, bench/RESULTS.md issue #9).
    CellBox box;
};

/// Number the liquid cells and assemble the matrix (open fractions, ghost-fluid diagonal);
/// cells marked in `system.released` are no unknowns and hold p = 0 at their centre.
void buildSystem(const MacGrid& grid, const Params& params, PoissonSystem& system);

/// Face values -(q_j - q_i) of a cell field q on open faces next to the liquid, using ghost
/// values at the free surface; `projected` marks those faces.
void faceGradient(const MacGrid& grid, const PoissonSystem& system, const std::vector<double>& q,
                  double minTheta, FaceField& minusGradient, FaceMask& projected);
/// The same for the faces normal to one axis.
void faceGradient(const MacGrid& grid, const PoissonSystem& system, const std::vector<double>& q,
                  double minTheta, int axis, Array3<double>& minusGradient, Array3<uint8_t>& projected);

/// Project `grid.velocity()` so that every liquid cell has divergence `targetDivergence` (1/s;
/// zero for an incompressible step, non-zero only for volume control). Marks projected faces valid.
pressure::SolveReport makeIncompressible(MacGrid& grid, double dt, const Params& params,
                                         pressure::PcgSolver& solver, PoissonSystem& system,
                                         double targetDivergence = 0.0, StageTimes* times = nullptr);

/// Weighted divergence (1/s) of the liquid cell (i, j, k): sum over faces of
/// +/- (w u + (1 - w) u_b) / dx, the quantity the projection drives to zero.
double cellDivergence(const MacGrid& grid, int i, int j, int k);

/// Largest |cellDivergence| over liquid cells with an open face (except cells `system` released).
double maxLiquidDivergence(const MacGrid& grid, const PoissonSystem* system = nullptr);

} // namespace fabsim::projection
