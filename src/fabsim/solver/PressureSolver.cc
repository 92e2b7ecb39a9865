/// @brief MIC(0)-preconditioned CG [Bridson 2008, Fig. 4.2 and 4.3], block-parallel.
#include "fabsim/solver/PressureSolver.h"

#include "fabsim/core/Parallel.h"

#include <cmath>

namespace fabsim::pressure {

namespace {
constexpr double kTau = 0.97;
constexpr double kSigma = 0.25;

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
}

void PoissonMatrix::multiply(const std::vector<double>& x, std::vector<double>& y) const
{
    y.resize(size());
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

void PcgSolver::factor(const PoissonMatrix& A)
{
    mPrecon.assign(A.size(), 0.0);
    const size_t blocks = A.blockStart.size() - 1;
    tbb::parallel_for(size_t(0), blocks, [&](size_t blk) {
        const int32_t b0 = A.blockStart[blk], b1 = A.blockStart[blk + 1];
        const auto inBlock = [&](int32_t r) { return r >= b0 && r < b1; };
        for (int32_t r = b0; r < b1; ++r) {
            double e = A.diag[r];
            for (int a = 0; a < 3; ++a) {
                const int32_t m = A.minusRow[r][a];
                if (!inBlock(m)) continue;
                const double coupling = A.plus[m][a] * mPrecon[m];
                e -= coupling * coupling;
                double others = 0;
                for (int b = 0; b < 3; ++b)
                    if (b != a && inBlock(A.plusRow[m][b])) others += A.plus[m][b];
                e -= kTau * A.plus[m][a] * others * mPrecon[m] * mPrecon[m];
            }
            if (e < kSigma * A.diag[r]) e = A.diag[r];
            mPrecon[r] = 1.0 / std::sqrt(e);
        }
    });
}

void PcgSolver::applyPreconditioner(const PoissonMatrix& A, const std::vector<double>& r, std::vector<double>& z)
{
    mForward.resize(A.size());
    z.resize(A.size());
    const size_t blocks = A.blockStart.size() - 1;
    tbb::parallel_for(size_t(0), blocks, [&](size_t blk) {
        const int32_t b0 = A.blockStart[blk], b1 = A.blockStart[blk + 1];
        const auto inBlock = [&](int32_t row) { return row >= b0 && row < b1; };
        for (int32_t i = b0; i < b1; ++i) { // solve L q = r
            double t = r[i];
            for (int a = 0; a < 3; ++a) {
                const int32_t m = A.minusRow[i][a];
                if (inBlock(m)) t -= A.plus[m][a] * mPrecon[m] * mForward[m];
            }
            mForward[i] = t * mPrecon[i];
        }
        for (int32_t i = b1 - 1; i >= b0; --i) { // solve L^T z = q
            double t = mForward[i];
            for (int a = 0; a < 3; ++a) {
                const int32_t p = A.plusRow[i][a];
                if (inBlock(p)) t -= A.plus[i][a] * mPrecon[i] * z[p];
            }
            z[i] = t * mPrecon[i];
        }
    });
}

SolveReport PcgSolver::solve(const PoissonMatrix& A, const std::vector<double>& b, std::vector<double>& x,
                             const SolverParams& params)
{
    SolveReport report;
    report.unknowns = A.size();
    x.assign(A.size(), 0.0);
    if (A.size() == 0) return report;
    const double bNorm = maxAbs(b);
    if (bNorm == 0.0) return report;
    const double target = params.tolerance * bNorm;

    factor(A);
    mR = b;
    applyPreconditioner(A, mR, mZ);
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
        applyPreconditioner(A, mR, mZ);
        const double sigmaNew = dotProduct(mR, mZ);
        const double beta = sigmaNew / sigma;
        sigma = sigmaNew;
        parallelFor(0, A.size(), [&](size_t n) { mS[n] = mZ[n] + beta * mS[n]; }, 8192);
    }
    return report;
}

} // namespace fabsim::pressure
