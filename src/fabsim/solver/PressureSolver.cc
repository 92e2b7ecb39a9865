/// @brief Preconditioned CG [Bridson 2008, Fig. 4.2; Shewchuk 1994, B2], parallel kernels.
#include "fabsim/solver/PressureSolver.h"

#include "fabsim/core/Allocator.h"
#include "fabsim/core/Parallel.h"

#include <cmath>

namespace fabsim::pressure {

namespace {
double maxAbs(const std::vector<double>& v)
{
    return parallelMax<double>(0, v.size(), 0.0, [&](size_t n) { return std::abs(v[n]); });
}
double dotProduct(const std::vector<double>& a, const std::vector<double>& b)
{
    return parallelSum<double>(0, a.size(), [&](size_t n) { return a[n] * b[n]; });
}
} // namespace

void PoissonMatrix::resize(size_t n)
{
    diag.assign(n, 0.0);
    plus.assign(n, {0.0, 0.0, 0.0});
    plusRow.assign(n, {-1, -1, -1});
    minusRow.assign(n, {-1, -1, -1});
    cell.assign(n, 0);
}

void PoissonMatrix::multiply(const std::vector<double>& x, std::vector<double>& y) const
{
    resizeFitted(y, size());
    parallelFor(0, size(), [&](size_t r) {
        double s = diag[r] * x[r];
        for (int a = 0; a < 3; ++a) {
            if (plusRow[r][a] >= 0) s += plus[r][a] * x[size_t(plusRow[r][a])];
            const int32_t m = minusRow[r][a];
            if (m >= 0) s += plus[size_t(m)][a] * x[size_t(m)];
        }
        y[r] = s;
    }, 4096);
}

Preconditioner& PcgSolver::preconditioner(PreconditionerKind kind)
{
    if (kind == PreconditionerKind::Ic0) return mIc0;
    return mMultigrid;
}

SolveReport PcgSolver::solve(const PoissonMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                             const SolverParams& params)
{
    SolveReport report;
    report.unknowns = A.size();
    const bool guess = params.useInitialGuess && x.size() == A.size();
    if (!guess) x.assign(A.size(), 0.0);
    if (A.size() == 0) return report;
    const double bNorm = maxAbs(b);
    if (bNorm == 0.0) {
        x.assign(A.size(), 0.0);
        return report;
    }
    const double target = params.tolerance * bNorm;

    resizeFitted(mQ, A.size());
    mR = b;
    if (guess) { // r = b - A x
        A.multiply(x, mQ);
        const double r0 = parallelMax<double>(0, A.size(), 0.0, [&](size_t n) {
            mR[n] -= mQ[n];
            return std::abs(mR[n]);
        });
        report.residual = r0 / bNorm;
        if (r0 <= target) return report; // converged, no iteration
    }
    Preconditioner& M = preconditioner(params.preconditioner);
    M.setup(A);
    M.apply(mR, mZ);
    mS = mZ;
    double sigma = dotProduct(mR, mZ);
    report.residual = 1.0;
    report.converged = false;
    for (int it = 1; it <= params.maxIterations; ++it) {
        A.multiply(mS, mQ);
        const double alpha = sigma / dotProduct(mS, mQ);
        const double rMax = parallelMax<double>(0, A.size(), 0.0, [&](size_t n) {
            x[n] += alpha * mS[n];
            mR[n] -= alpha * mQ[n];
            return std::abs(mR[n]);
        });
        report.iterations = it;
        report.residual = rMax / bNorm;
        if (rMax <= target) {
            report.converged = true;
            break;
        }
        M.apply(mR, mZ);
        const double sigmaNew = dotProduct(mR, mZ);
        const double beta = sigmaNew / sigma;
        sigma = sigmaNew;
        parallelFor(0, A.size(), [&](size_t n) { mS[n] = mZ[n] + beta * mS[n]; }, 8192);
    }
    return report;
}

} // namespace fabsim::pressure
