/// @brief Variational free-surface projection [Batty et al. 2007; Enright et al. 2003].
#include "fabsim/solver/Projection.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Extrapolation.h"

namespace fabsim::projection {

namespace {

/// A cell takes part in the solve if it is liquid and at least one of its faces is open.
bool isLiquid(const MacGrid& grid, int i, int j, int k) { return grid.liquidPhi()(i, j, k) < 0.0; }

double openFlux(const MacGrid& grid, int axis, const Vec3i& f)
{
    const double w = grid.openFraction()[axis](f[0], f[1], f[2]);
    return w * grid.velocity()[axis](f[0], f[1], f[2]) +
           (1.0 - w) * grid.boundaryVelocity()[axis](f[0], f[1], f[2]);
}

double ghostTheta(double phiLiquid, double phiAir, double minTheta)
{
    return std::max(minTheta, phiLiquid / (phiLiquid - phiAir));
}

} // namespace

double cellDivergence(const MacGrid& grid, int i, int j, int k)
{
    double div = 0;
    for (int axis = 0; axis < 3; ++axis) {
        Vec3i lo(i, j, k), hi(i, j, k);
        hi[axis] += 1;
        div += openFlux(grid, axis, hi) - openFlux(grid, axis, lo);
    }
    return div / grid.voxelSize();
}

double maxLiquidDivergence(const MacGrid& grid)
{
    const Vec3i res = grid.spec().resolution;
    return parallelMax<double>(0, grid.spec().cellCount(), 0.0, [&](size_t c) {
        const int i = int(c % res[0]), j = int((c / res[0]) % res[1]), k = int(c / (size_t(res[0]) * res[1]));
        double openSum = 0;
        for (int axis = 0; axis < 3; ++axis) {
            Vec3i hi(i, j, k);
            hi[axis] += 1;
            openSum += grid.openFraction()[axis](i, j, k) + grid.openFraction()[axis](hi[0], hi[1], hi[2]);
        }
        if (!isLiquid(grid, i, j, k) || openSum == 0.0) return 0.0;
        return std::abs(cellDivergence(grid, i, j, k));
    });
}

pressure::SolveReport makeIncompressible(MacGrid& grid, double dt, const Params& params,
                                         pressure::PcgSolver& solver, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Projection);
    const GridSpec& spec = grid.spec();
    const Vec3i res = spec.resolution;
    const Array3<double>& phi = grid.liquidPhi();

    // 1. Number the unknowns in natural order: liquid cells with at least one open face.
    static_assert(sizeof(int32_t) == 4);
    Array3<int32_t> row(res, -1);
    int32_t unknowns = 0;
    for (int k = 0; k < res[2]; ++k)
        for (int j = 0; j < res[1]; ++j)
            for (int i = 0; i < res[0]; ++i) {
                if (phi(i, j, k) >= 0.0) continue;
                double open = 0;
                for (int axis = 0; axis < 3; ++axis) {
                    Vec3i hi(i, j, k);
                    hi[axis] += 1;
                    open += grid.openFraction()[axis](i, j, k) + grid.openFraction()[axis](hi[0], hi[1], hi[2]);
                }
                if (open > 0.0) row(i, j, k) = unknowns++;
            }

    // 2. Assemble the matrix and the right-hand side b = -div(u*).
    pressure::PoissonMatrix A;
    A.resize(size_t(unknowns));
    std::vector<double> b(size_t(unknowns), 0.0);
    parallelForLayers(res[2], [&](int k) {
        for (int j = 0; j < res[1]; ++j)
            for (int i = 0; i < res[0]; ++i) {
                const int32_t r = row(i, j, k);
                if (r < 0) continue;
                double diag = 0, rhs = 0;
                for (int axis = 0; axis < 3; ++axis)
                    for (int side = 0; side < 2; ++side) {
                        Vec3i f(i, j, k), n(i, j, k);
                        if (side == 1) f[axis] += 1;
                        n[axis] += side == 1 ? 1 : -1;
                        const double w = grid.openFraction()[axis](f[0], f[1], f[2]);
                        rhs -= (side == 1 ? 1.0 : -1.0) * openFlux(grid, axis, f);
                        if (w == 0.0) continue;
                        // Open faces on the domain boundary do not exist (the walls are closed).
                        const int32_t nr = row(n[0], n[1], n[2]);
                        if (nr >= 0) {
                            diag += w;
                            if (side == 1) {
                                A.plus[r][axis] = -w;
                                A.plusRow[r][axis] = nr;
                            } else {
                                A.minusRow[r][axis] = nr;
                            }
                        } else if (phi(n[0], n[1], n[2]) >= 0.0) {
                            diag += w / ghostTheta(phi(i, j, k), phi(n[0], n[1], n[2]), params.minTheta);
                        }
                        // A liquid neighbour without unknowns is sealed by solids: no coupling.
                    }
                A.diag[r] = diag;
                b[r] = rhs;
            }
    });
    const int blocks = std::clamp(res[2] / 16, 1, 8);
    A.blockStart.resize(size_t(blocks) + 1);
    for (int blk = 0; blk <= blocks; ++blk) {
        const int k = res[2] * blk / blocks;
        // First unknown at or after layer k.
        int32_t first = unknowns;
        for (int kk = k; kk < res[2] && first == unknowns; ++kk)
            for (int j = 0; j < res[1] && first == unknowns; ++j)
                for (int i = 0; i < res[0]; ++i)
                    if (row(i, j, kk) >= 0) {
                        first = row(i, j, kk);
                        break;
                    }
        A.blockStart[size_t(blk)] = blk == blocks ? unknowns : first;
    }

    // 3. Solve for p_hat.
    std::vector<double> p;
    const pressure::SolveReport report =
        solver.solve(A, b, p, {params.tolerance, params.maxIterations});

    // 4. Subtract the pressure gradient on open faces next to liquid; store the pressure in Pa.
    const double toPascal = params.density * spec.dx / dt;
    Array3<double>& pressureField = grid.pressure();
    parallelFor(0, pressureField.count(), [&](size_t c) {
        const int32_t r = row[c];
        pressureField[c] = r >= 0 ? p[size_t(r)] * toPascal : 0.0;
    }, 8192);
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = grid.velocity()[axis];
        Array3<uint8_t>& valid = grid.valid()[axis];
        const Array3<double>& open = grid.openFraction()[axis];
        const Vec3i n = u.size();
        Array3<double> increment(n, 0.0);
        Array3<uint8_t> projected(n, 0), weighted(n, 0);
        parallelForLayers(n[2], [&](int k) {
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) {
                    const Vec3i f(i, j, k);
                    weighted(i, j, k) = grid.transferWeight()[axis](i, j, k) > 0.0;
                    if (f[axis] == 0 || f[axis] == res[axis] || open(i, j, k) == 0.0) continue;
                    Vec3i lo = f;
                    lo[axis] -= 1;
                    const int32_t rl = row(lo[0], lo[1], lo[2]), rh = row(i, j, k);
                    if (rl < 0 && rh < 0) continue;
                    const double phiL = phi(lo[0], lo[1], lo[2]), phiH = phi(i, j, k);
                    double pl = rl >= 0 ? p[size_t(rl)] : 0.0;
                    double ph = rh >= 0 ? p[size_t(rh)] : 0.0;
                    // Ghost pressure from the interface at theta (p = 0 there).
                    if (rl >= 0 && rh < 0 && phiH >= 0.0)
                        ph = pl * (1.0 - 1.0 / ghostTheta(phiL, phiH, params.minTheta));
                    if (rh >= 0 && rl < 0 && phiL >= 0.0)
                        pl = ph * (1.0 - 1.0 / ghostTheta(phiH, phiL, params.minTheta));
                    increment(i, j, k) = -(ph - pl);
                    projected(i, j, k) = 1;
                }
        });
        // Faces just outside the liquid that particles still reach keep their transferred
        // velocity plus the pressure increment of the nearest projected faces. Replacing them
        // by extrapolated velocities instead would smear the particles' momentum (and APIC's
        // angular momentum) at every free surface; keeping u* alone would keep gravity's
        // increment that the pressure cancels in the liquid (a tank at rest would not be).
        // The increment is a pressure gradient, smooth across the surface: extrapolate it
        // linearly one ring out (it grows like e^{kz} under a wave; a constant would lag).
        Array3<uint8_t> reached = projected;
        extrapolation::extrapolate(increment, reached, 2, &weighted, true);
        parallelFor(0, u.count(), [&](size_t c) {
            const Vec3i f(int(c % n[0]), int((c / n[0]) % n[1]), int(c / (size_t(n[0]) * n[1])));
            const bool wall = f[axis] == 0 || f[axis] == res[axis] || open[c] == 0.0;
            u[c] += reached[c] ? increment[c] : 0.0;
            // Weighted faces beyond the reach of the liquid (spray) keep u*: ballistic.
            valid[c] = !wall && (reached[c] || weighted[c]);
        }, 8192);
    }
    return report;
}

} // namespace fabsim::projection
