/// @brief Block MIC(0) [Bridson 2008, Fig. 4.2 and 4.3], one task per z-block.
#include "fabsim/solver/Mic0.h"

#include "fabsim/core/Allocator.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace fabsim::pressure {

namespace {
constexpr double kTau = 0.97;
constexpr double kSigma = 0.25;
} // namespace

void Mic0Preconditioner::setup(const PoissonMatrix& A)
{
    mA = &A;
    mPrecon.assign(A.size(), 0.0);
    resizeFitted(mForward, A.size());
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

void Mic0Preconditioner::apply(const std::vector<double>& r, std::vector<double>& z)
{
    const PoissonMatrix& A = *mA;
    resizeFitted(z, A.size());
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

} // namespace fabsim::pressure
