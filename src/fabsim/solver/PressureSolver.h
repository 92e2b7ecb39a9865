/// @brief Preconditioned conjugate gradient for the 7-point pressure Poisson matrix.
///
/// The preconditioner is modified incomplete Cholesky MIC(0) with tau = 0.97 and safety
/// sigma = 0.25 [Bridson 2008, Sec. 4.3.3; Bridson & Fedkiw 2006]. To use both cores, the
/// unknowns are cut into contiguous z-blocks and MIC(0) is applied per block, ignoring the
/// couplings between blocks (block-Jacobi MIC). The block count depends on the grid, never
/// on the thread count, so results are identical at any --threads.
///
/// Convergence is measured as max|r| <= tolerance * max|b| (the max norm bounds the worst
/// cell's divergence, which is what a liquid simulation cares about).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fabsim::pressure {

/// Symmetric positive-definite 7-point matrix in natural (x fastest, z slowest) ordering.
struct PoissonMatrix {
    std::vector<double> diag;
    std::vector<std::array<double, 3>> plus;      ///< coefficient to the +axis neighbour (<= 0)
    std::vector<std::array<int32_t, 3>> plusRow;  ///< row of the +axis neighbour, -1 if none
    std::vector<std::array<int32_t, 3>> minusRow; ///< row of the -axis neighbour, -1 if none
    std::vector<int32_t> blockStart;              ///< preconditioner blocks, ends with size()

    std::size_t size() const { return diag.size(); }
    void resize(std::size_t n);
    void multiply(const std::vector<double>& x, std::vector<double>& y) const;
};

struct SolverParams {
    double tolerance = 1e-6; ///< relative max-norm residual
    int maxIterations = 1000;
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
    /// Solve A x = b; x is overwritten (initial guess zero).
    SolveReport solve(const PoissonMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                      const SolverParams& params);

private:
    void factor(const PoissonMatrix& A);
    void applyPreconditioner(const PoissonMatrix& A, const std::vector<double>& r, std::vector<double>& z);

    std::vector<double> mPrecon, mR, mZ, mS, mQ, mForward;
};

} // namespace fabsim::pressure
