/// @brief Preconditioned conjugate gradient for the 7-point pressure Poisson matrix.
///
/// The preconditioner is a choice (`PreconditionerKind`): one geometric multigrid V-cycle
/// [McAdams, Sifakis & Teran 2010] (Multigrid.h), whose iteration count stays nearly flat in
/// resolution, or block MIC(0) [Bridson 2008] (Mic0.h). Both give the same result at any
/// thread count.
///
/// Convergence is measured as max|r| <= tolerance * max|b| (the max norm bounds the worst
/// cell's divergence, which is what a liquid simulation cares about).
#pragma once

#include "fabsim/solver/Mic0.h"
#include "fabsim/solver/Multigrid.h"

namespace fabsim::pressure {

enum class PreconditionerKind { Multigrid, Ic0 };

struct SolverParams {
    double tolerance = 1e-6; ///< relative max-norm residual
    int maxIterations = 1000;
    PreconditionerKind preconditioner = PreconditionerKind::Multigrid;
    /// Start from the x passed in (its size must be the system's) instead of zero; the stopping
    /// rule stays max|b - A x| <= tolerance max|b|, so the answer is as accurate either way.
    bool useInitialGuess = false;
};

/// How the solve went: returned as data, never thrown.
struct SolveReport {
    int iterations = 0;
    double residual = 0.0; ///< max|r| / max|b| at exit
    bool converged = true;
    std::size_t unknowns = 0;
};

class PcgSolver {
public:
    /// Solve A x = b; x is overwritten. The initial guess is zero, or x as passed in with
    /// `params.useInitialGuess` (when its size is the system's).
    SolveReport solve(const PoissonMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                      const SolverParams& params);

    /// The preconditioner of that kind; both keep their buffers between solves.
    Preconditioner& preconditioner(PreconditionerKind kind);
    MultigridPreconditioner& multigrid() { return mMultigrid; }

private:
    Mic0Preconditioner mIc0;
    MultigridPreconditioner mMultigrid;
    std::vector<double> mR, mZ, mS, mQ;
};

} // namespace fabsim::pressure
