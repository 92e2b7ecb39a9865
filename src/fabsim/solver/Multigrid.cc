/// @brief Geometric multigrid V-cycle preconditioner [McAdams, Sifakis & Teran 2010].
#include "fabsim/solver/Multigrid.h"

#include "fabsim/core/Allocator.h"
#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"

#include <algorithm>
#include <cmath>

namespace fabsim::pressure {

namespace {

/// Coarse matrix = (1/2) x the fine matrix summed over 2x2x2 children: the 7-point
/// rediscretisation at 2 dx in the interior (see Multigrid.h).
constexpr double kCoarseScale = 0.5;
/// Trilinear weight of a cell centre to the nearer / farther coarse centre along one axis.
constexpr double kNear = 0.75, kFar = 0.25;
/// The product of those weights for corner d of Corners (far along axis a when bit a is set).
constexpr double kCornerWeight[8] = {kNear * kNear * kNear, kFar * kNear * kNear, kNear * kFar * kNear,
                                     kFar * kFar * kNear,   kNear * kNear * kFar, kFar * kNear * kFar,
                                     kNear * kFar * kFar,   kFar * kFar * kFar};

using Coord = std::array<uint16_t, 3>;

Coord decode(int32_t cell, const std::array<int32_t, 3>& n)
{
    const int32_t i = cell % n[0], j = (cell / n[0]) % n[1], k = cell / (n[0] * n[1]);
    return {uint16_t(i), uint16_t(j), uint16_t(k)};
}

size_t linear(int i, int j, int k, const std::array<int32_t, 3>& n)
{
    return size_t(i) + size_t(n[0]) * (size_t(j) + size_t(n[1]) * size_t(k));
}

/// One Gauss-Seidel update of each row in `rows`; the rows of one colour never couple, so the
/// order inside the list (and the thread count) does not matter.
void relax(const PoissonMatrix& A, const std::vector<double>& invDiag, const std::vector<int32_t>& rows,
           const std::vector<double>& b, std::vector<double>& x)
{
    parallelFor(0, rows.size(), [&](size_t n) {
        const size_t r = size_t(rows[n]);
        double s = b[r];
        for (int a = 0; a < 3; ++a) {
            const int32_t p = A.plusRow[r][a], m = A.minusRow[r][a];
            if (p >= 0) s -= A.plus[r][a] * x[size_t(p)];
            if (m >= 0) s -= A.plus[size_t(m)][a] * x[size_t(m)];
        }
        x[r] = s * invDiag[r];
    }, 2048);
}

/// The 8 coarse cells whose centres surround a fine cell centre, with their trilinear weights:
/// corner d takes the far neighbour along axis a when bit a of d is set.
struct Corners {
    Corners(const Coord& ijk, const std::array<int32_t, 3>& nc)
    {
        const std::array<size_t, 3> stride = {1, size_t(nc[0]), size_t(nc[0]) * size_t(nc[1])};
        base = 0;
        for (int a = 0; a < 3; ++a) {
            const int parent = ijk[a] / 2, far = parent + ((ijk[a] & 1) ? 1 : -1);
            base += size_t(parent) * stride[a];
            farOffset[a] = (far - parent) * std::ptrdiff_t(stride[a]);
            farInside[a] = far >= 0 && far < nc[a];
        }
    }
    bool inside(int d) const
    {
        return (!(d & 1) || farInside[0]) && (!(d & 2) || farInside[1]) && (!(d & 4) || farInside[2]);
    }
    size_t cell(int d) const
    {
        std::ptrdiff_t c = std::ptrdiff_t(base);
        for (int a = 0; a < 3; ++a)
            if ((d >> a) & 1) c += farOffset[a];
        return size_t(c);
    }
    static double weight(int d) { return kCornerWeight[d]; }
    size_t base;
    std::array<std::ptrdiff_t, 3> farOffset;
    std::array<bool, 3> farInside;
};

} // namespace

void MultigridPreconditioner::PaddedLattice::reset(const std::array<int32_t, 3>& res, int above)
{
    const int pad = 1 + above;
    stride = {1, size_t(res[0] + pad), size_t(res[0] + pad) * size_t(res[1] + pad)};
    resizeFitted(values, stride[2] * size_t(res[2] + pad));
    parallelFor(0, values.size(), [&](size_t c) { values[c] = 0.0; }, 1 << 14);
}

void MultigridPreconditioner::setup(const PoissonMatrix& A)
{
    const size_t n = A.size();
    if (A.cell.size() != n || size_t(A.resolution[0]) * size_t(A.resolution[1]) * size_t(A.resolution[2]) == 0)
        throw InternalError("MultigridPreconditioner: the matrix has no grid geometry (resolution, cell)");
    if (std::max({A.resolution[0], A.resolution[1], A.resolution[2]}) > 65535)
        throw InternalError("MultigridPreconditioner: more than 65535 cells along an axis");
    if (mLevels.size() < size_t(mParams.maxLevels)) mLevels.resize(size_t(std::max(mParams.maxLevels, 1)));

    Level& fine = mLevels[0];
    fine.A = &A;
    const std::array<int32_t, 3> res = A.resolution;
    fine.rowOfCell.resize(size_t(res[0]) * size_t(res[1]) * size_t(res[2]));
    parallelFor(0, fine.rowOfCell.size(), [&](size_t c) { fine.rowOfCell[c] = -1; }, 1 << 14);
    parallelFor(0, n, [&](size_t r) { fine.rowOfCell[size_t(A.cell[r])] = int32_t(r); }, 1 << 14);

    mLevelCount = 1;
    while (mLevels[size_t(mLevelCount - 1)].A->size() > size_t(mParams.coarsestRows) &&
           mLevelCount < mParams.maxLevels) {
        Level& f = mLevels[size_t(mLevelCount - 1)];
        const std::array<int32_t, 3>& nf = f.A->resolution;
        if (nf[0] == 1 && nf[1] == 1 && nf[2] == 1) break;
        buildCoarse(f, mLevels[size_t(mLevelCount)]);
        ++mLevelCount;
    }
    for (int l = 0; l < mLevelCount; ++l) finishLevel(mLevels[size_t(l)], l + 1 < mLevelCount);
    factorCoarsest(mLevels[size_t(mLevelCount - 1)]);
}

void MultigridPreconditioner::buildCoarse(const Level& fine, Level& coarse)
{
    const PoissonMatrix& F = *fine.A;
    const std::array<int32_t, 3> nf = F.resolution;
    const std::array<int32_t, 3> nc = {(nf[0] + 1) / 2, (nf[1] + 1) / 2, (nf[2] + 1) / 2};
    PoissonMatrix& C = coarse.own;
    coarse.A = &C;
    coarse.rowOfCell.resize(size_t(nc[0]) * size_t(nc[1]) * size_t(nc[2]));

    // A coarse cell is an unknown if any child is; numbered in natural order, layer by layer.
    std::vector<int32_t> layerStart(size_t(nc[2]) + 1, 0);
    const auto anyChild = [&](int I, int J, int K) {
        for (int k = 2 * K; k < std::min(2 * K + 2, nf[2]); ++k)
            for (int j = 2 * J; j < std::min(2 * J + 2, nf[1]); ++j)
                for (int i = 2 * I; i < std::min(2 * I + 2, nf[0]); ++i)
                    if (fine.rowOfCell[linear(i, j, k, nf)] >= 0) return true;
        return false;
    };
    parallelForLayers(nc[2], [&](int K) {
        int32_t count = 0;
        for (int J = 0; J < nc[1]; ++J)
            for (int I = 0; I < nc[0]; ++I) {
                const bool liquid = anyChild(I, J, K);
                coarse.rowOfCell[linear(I, J, K, nc)] = liquid ? 0 : -1;
                count += liquid;
            }
        layerStart[size_t(K) + 1] = count;
    });
    for (int K = 0; K < nc[2]; ++K) layerStart[size_t(K) + 1] += layerStart[size_t(K)];
    C.resize(size_t(layerStart.back()));
    C.resolution = nc;
    C.blockStart = {0, int32_t(C.size())};
    parallelForLayers(nc[2], [&](int K) {
        int32_t r = layerStart[size_t(K)];
        for (int J = 0; J < nc[1]; ++J)
            for (int I = 0; I < nc[0]; ++I) {
                const size_t c = linear(I, J, K, nc);
                if (coarse.rowOfCell[c] < 0) continue;
                coarse.rowOfCell[c] = r;
                C.cell[size_t(r)] = int32_t(c);
                ++r;
            }
    });

    // Galerkin sum over the children, then the 1/2 of the rediscretisation at 2 dx.
    parallelFor(0, C.size(), [&](size_t R) {
        const Coord IJK = decode(C.cell[R], nc);
        double diag = 0, childDiag = 0;
        std::array<double, 3> off{0.0, 0.0, 0.0};
        for (int d = 0; d < 8; ++d) {
            const int child[3] = {2 * IJK[0] + (d & 1), 2 * IJK[1] + ((d >> 1) & 1), 2 * IJK[2] + ((d >> 2) & 1)};
            if (child[0] >= nf[0] || child[1] >= nf[1] || child[2] >= nf[2]) continue;
            const int32_t fr = fine.rowOfCell[linear(child[0], child[1], child[2], nf)];
            if (fr < 0) continue;
            diag += F.diag[size_t(fr)];
            childDiag += F.diag[size_t(fr)];
            for (int a = 0; a < 3; ++a) {
                if (F.plusRow[size_t(fr)][a] < 0) continue;
                if (((d >> a) & 1) == 0)
                    diag += 2.0 * F.plus[size_t(fr)][a]; // a coupling inside the aggregate: a_ij + a_ji
                else
                    off[a] += F.plus[size_t(fr)][a];
            }
        }
        // A closed aggregate sums to zero up to round-off: keep it exactly singular.
        C.diag[R] = diag > 1e-12 * childDiag ? kCoarseScale * diag : 0.0;
        for (int a = 0; a < 3; ++a) {
            if (off[a] == 0.0) continue;
            int nb[3] = {IJK[0], IJK[1], IJK[2]};
            nb[a] += 1;
            C.plus[R][a] = kCoarseScale * off[a];
            C.plusRow[R][a] = coarse.rowOfCell[linear(nb[0], nb[1], nb[2], nc)];
        }
    });
    parallelFor(0, C.size(), [&](size_t R) {
        const Coord IJK = decode(C.cell[R], nc);
        for (int a = 0; a < 3; ++a) {
            if (IJK[a] == 0) continue;
            int nb[3] = {IJK[0], IJK[1], IJK[2]};
            nb[a] -= 1;
            const int32_t m = coarse.rowOfCell[linear(nb[0], nb[1], nb[2], nc)];
            if (m >= 0 && C.plusRow[size_t(m)][a] == int32_t(R)) C.minusRow[R][a] = m;
        }
    });
}

void MultigridPreconditioner::finishLevel(Level& level, bool hasCoarser)
{
    const PoissonMatrix& A = *level.A;
    const size_t n = A.size();
    resizeFitted(level.invDiag, n);
    resizeFitted(level.coord, n);
    parallelFor(0, n, [&](size_t r) { level.coord[r] = decode(A.cell[r], A.resolution); }, 1 << 14);
    if (&level == &mLevels[0]) {
        // The finest level's right-hand side and solution are `apply`'s r and z.
        level.x = std::vector<double>();
        level.b = std::vector<double>();
    } else {
        resizeFitted(level.x, n);
        resizeFitted(level.b, n);
        level.paddedX.reset(A.resolution, 1);
    }
    parallelFor(0, n, [&](size_t r) { level.invDiag[r] = A.diag[r] > 0.0 ? 1.0 / A.diag[r] : 0.0; }, 1 << 14);

    // Colours, and the interface band: rows with fewer than six couplings (a wall, a solid or
    // air next to them) or a Dirichlet part in their diagonal (ghost fluid, released cells).
    level.red.clear();
    level.black.clear();
    level.bandRed.clear();
    level.bandBlack.clear();
    for (size_t r = 0; r < n; ++r) {
        const Coord& ijk = level.coord[r];
        const bool isRed = ((ijk[0] + ijk[1] + ijk[2]) & 1) == 0;
        (isRed ? level.red : level.black).push_back(int32_t(r));
        int couplings = 0;
        double excess = A.diag[r];
        for (int a = 0; a < 3; ++a) {
            const int32_t p = A.plusRow[r][a], m = A.minusRow[r][a];
            if (p >= 0) {
                ++couplings;
                excess += A.plus[r][a];
            }
            if (m >= 0) {
                ++couplings;
                excess += A.plus[size_t(m)][a];
            }
        }
        if (couplings < 6 || excess > 1e-9 * A.diag[r]) (isRed ? level.bandRed : level.bandBlack).push_back(int32_t(r));
    }

    if (!hasCoarser) return;
    level.paddedR.reset(A.resolution, 2);
    // Sum of the trilinear weights of the coarse unknowns around each row (renormalisation).
    const Level& coarse = *(&level + 1);
    const std::array<int32_t, 3> nc = coarse.A->resolution;
    resizeFitted(level.invWeight, n);
    parallelFor(0, n, [&](size_t r) {
        const Corners corners(level.coord[r], nc);
        double w = 0;
        for (int d = 0; d < 8; ++d)
            if (corners.inside(d) && coarse.rowOfCell[corners.cell(d)] >= 0) w += corners.weight(d);
        level.invWeight[r] = 1.0 / w; // w >= 27/64: the parent always holds this row
    }, 4096);
}

void MultigridPreconditioner::factorCoarsest(const Level& level)
{
    // Dense Cholesky A = L L^T; a pivot that vanishes (a singular block) gets a zero inverse,
    // which keeps M symmetric positive semi-definite on that block.
    const PoissonMatrix& A = *level.A;
    const size_t n = A.size();
    mCholesky.assign(n * n, 0.0);
    mCholeskyInvDiag.assign(n, 0.0);
    resizeFitted(mCoarseWork, n);
    std::vector<double>& L = mCholesky;
    for (size_t r = 0; r < n; ++r) {
        L[r * n + r] = A.diag[r];
        for (int a = 0; a < 3; ++a) {
            const int32_t p = A.plusRow[r][a];
            if (p < 0) continue;
            L[size_t(p) * n + r] = A.plus[r][a]; // lower triangle: row p > r
        }
    }
    for (size_t j = 0; j < n; ++j) {
        const double original = L[j * n + j];
        double d = original;
        for (size_t k = 0; k < j; ++k) d -= L[j * n + k] * L[j * n + k];
        if (!(d > 1e-10 * original) || original <= 0.0) {
            for (size_t i = j; i < n; ++i) L[i * n + j] = 0.0;
            continue;
        }
        const double ljj = std::sqrt(d);
        L[j * n + j] = ljj;
        mCholeskyInvDiag[j] = 1.0 / ljj;
        for (size_t i = j + 1; i < n; ++i) {
            double s = L[i * n + j];
            for (size_t k = 0; k < j; ++k) s -= L[i * n + k] * L[j * n + k];
            L[i * n + j] = s / ljj;
        }
    }
}

void MultigridPreconditioner::solveCoarsest(const std::vector<double>& b, std::vector<double>& x) const
{
    const size_t n = mCholeskyInvDiag.size();
    const std::vector<double>& L = mCholesky;
    std::vector<double>& y = mCoarseWork;
    for (size_t j = 0; j < n; ++j) {
        double s = b[j];
        for (size_t k = 0; k < j; ++k) s -= L[j * n + k] * y[k];
        y[j] = s * mCholeskyInvDiag[j];
    }
    for (size_t j = n; j-- > 0;) {
        double s = y[j];
        for (size_t k = j + 1; k < n; ++k) s -= L[k * n + j] * x[k];
        x[j] = s * mCholeskyInvDiag[j];
    }
}

void MultigridPreconditioner::smooth(const Level& level, const std::vector<double>& b, std::vector<double>& x,
                                     bool pre) const
{
    const PoissonMatrix& A = *level.A;
    // Pre: band sweeps then full sweeps, red before black; post: the adjoint (reversed) order.
    if (pre) {
        const bool bandFirst = mParams.boundarySweeps > 0;
        if (bandFirst) {
            parallelFor(0, x.size(), [&](size_t r) { x[r] = 0.0; }, 1 << 14);
        } else {
            // The first red sweep from x = 0 reads only zeros: x = b / diag on the red rows
            // (then black: every row is written before it is read).
            parallelFor(0, level.red.size(), [&](size_t n) {
                const size_t r = size_t(level.red[n]);
                x[r] = b[r] * level.invDiag[r];
            }, 4096);
            relax(A, level.invDiag, level.black, b, x);
        }
        for (int s = 0; s < mParams.boundarySweeps; ++s) {
            relax(A, level.invDiag, level.bandRed, b, x);
            relax(A, level.invDiag, level.bandBlack, b, x);
        }
        for (int s = bandFirst ? 0 : 1; s < mParams.sweeps; ++s) {
            relax(A, level.invDiag, level.red, b, x);
            relax(A, level.invDiag, level.black, b, x);
        }
    } else {
        for (int s = 0; s < mParams.sweeps; ++s) {
            relax(A, level.invDiag, level.black, b, x);
            relax(A, level.invDiag, level.red, b, x);
        }
        for (int s = 0; s < mParams.boundarySweeps; ++s) {
            relax(A, level.invDiag, level.bandBlack, b, x);
            relax(A, level.invDiag, level.bandRed, b, x);
        }
    }
}

void MultigridPreconditioner::residual(Level& level, const std::vector<double>& b, const std::vector<double>& x) const
{
    const PoissonMatrix& A = *level.A;
    PaddedLattice& r = level.paddedR;
    parallelFor(0, A.size(), [&](size_t n) {
        double s = b[n] - A.diag[n] * x[n];
        for (int a = 0; a < 3; ++a) {
            const int32_t p = A.plusRow[n][a], m = A.minusRow[n][a];
            if (p >= 0) s -= A.plus[n][a] * x[size_t(p)];
            if (m >= 0) s -= A.plus[size_t(m)][a] * x[size_t(m)];
        }
        r.values[r.index(level.coord[n])] = s * level.invWeight[n]; // the 1 / W of the prolongation, for its transpose
    }, 4096);
}

void MultigridPreconditioner::restrictResidual(const Level& fine, Level& coarse) const
{
    // b_c = P^T r_f, gathered per coarse row over the fine cells 2I-1 .. 2I+2 of each axis (the
    // padded lattice holds 0 beyond the grid and off the system); the renormalisation 1 / W of
    // P is already in the residual (see `residual`).
    const std::array<size_t, 3> stride = fine.paddedR.stride;
    static constexpr double kTap[4] = {kFar, kNear, kNear, kFar};
    parallelFor(0, coarse.A->size(), [&](size_t R) {
        const Coord& IJK = coarse.coord[R];
        // Padded index of fine cell 2I - 1 along each axis: 2I.
        const double* first = fine.paddedR.values.data() + size_t(2 * IJK[0]) + size_t(2 * IJK[1]) * stride[1] +
                              size_t(2 * IJK[2]) * stride[2];
        double s = 0;
        for (int k = 0; k < 4; ++k) {
            const double wk = kTap[k];
            for (int j = 0; j < 4; ++j) {
                const double wjk = wk * kTap[j];
                const double* line = first + size_t(j) * stride[1] + size_t(k) * stride[2];
                s += wjk * (((kTap[0] * line[0] + kTap[1] * line[1]) + kTap[2] * line[2]) + kTap[3] * line[3]);
            }
        }
        coarse.b[R] = s;
    }, 1024);
}

void MultigridPreconditioner::prolongAdd(Level& coarse, const Level& fine, std::vector<double>& xFine)
{
    // The coarse solution on its padded lattice (cells off the system stay 0 from setup), then
    // per fine row the 8 surrounding coarse centres, far neighbour along axis a for bit a of d,
    // in the order and with the weights of Corners: a missing neighbour adds an exact 0.
    PaddedLattice& padded = coarse.paddedX;
    const std::array<size_t, 3> stride = padded.stride;
    parallelFor(0, coarse.A->size(), [&](size_t R) { padded.values[padded.index(coarse.coord[R])] = coarse.x[R]; }, 4096);
    parallelFor(0, fine.A->size(), [&](size_t r) {
        const Coord& f = fine.coord[r];
        size_t base = 0;
        std::ptrdiff_t far[3];
        for (int a = 0; a < 3; ++a) {
            base += size_t(f[a] / 2 + 1) * stride[a];
            far[a] = (f[a] & 1) ? std::ptrdiff_t(stride[a]) : -std::ptrdiff_t(stride[a]);
        }
        const double* x = padded.values.data() + base;
        double s = 0;
        s += kCornerWeight[0] * x[0];
        s += kCornerWeight[1] * x[far[0]];
        s += kCornerWeight[2] * x[far[1]];
        s += kCornerWeight[3] * x[far[0] + far[1]];
        s += kCornerWeight[4] * x[far[2]];
        s += kCornerWeight[5] * x[far[0] + far[2]];
        s += kCornerWeight[6] * x[far[1] + far[2]];
        s += kCornerWeight[7] * x[far[0] + far[1] + far[2]];
        xFine[r] += s * fine.invWeight[r];
    }, 4096);
}

void MultigridPreconditioner::apply(const std::vector<double>& r, std::vector<double>& z)
{
    const size_t last = size_t(mLevelCount - 1);
    resizeFitted(z, mLevels[0].A->size());
    const auto rhs = [&](size_t l) -> const std::vector<double>& { return l == 0 ? r : mLevels[l].b; };
    const auto sol = [&](size_t l) -> std::vector<double>& { return l == 0 ? z : mLevels[l].x; };
    for (size_t l = 0; l < last; ++l) {
        Level& level = mLevels[l];
        smooth(level, rhs(l), sol(l), true);
        residual(level, rhs(l), sol(l));
        restrictResidual(level, mLevels[l + 1]);
    }
    solveCoarsest(rhs(last), sol(last));
    for (size_t l = last; l-- > 0;) {
        prolongAdd(mLevels[l + 1], mLevels[l], sol(l));
        smooth(mLevels[l], rhs(l), sol(l), false);
    }
}

} // namespace fabsim::pressure
