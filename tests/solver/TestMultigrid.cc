/// @brief Multigrid-preconditioned CG claims: the MIC(0) solution, resolution-flat iteration
/// counts, thread independence, and disconnected (possibly singular) liquid regions.
#include "fabsim/solver/Boundary.h"
#include "fabsim/solver/Projection.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

using namespace fabsim;

namespace {

using pressure::PreconditionerKind;

/// A free-surface problem on the unit box at n^3: a dam-break block (0.4 x 1 x 0.6) with a
/// sloped top and a ball of water above the floor, a solid sphere standing in the block (face
/// fractions), at rest with one step of gravity and a swirl, so b = -div u* is non-trivial.
struct FreeSurface {
    MacGrid grid;
    projection::PoissonSystem system;
    std::vector<double> b;
};

FreeSurface makeFreeSurface(int n)
{
    GridSpec spec;
    spec.resolution = {n, n, n};
    spec.dx = 1.0 / n;
    spec.origin = Vec3d(0.0);
    FreeSurface s;
    s.grid.reset(spec);
    const ShapePtr liquid = makeUnion({makeIntersection({makeBox({0, 0, 0}, {0.4, 1, 0.7}),
                                                         makeHalfSpace({0, 0, 0.55}, normalized(Vec3d(0.3, 0.2, 1.0)))}),
                                       makeSphere({0.7, 0.5, 0.3}, 0.13)});
    Array3<double>& phi = s.grid.liquidPhi();
    for (size_t c = 0; c < phi.count(); ++c) {
        const Vec3i ijk = phi.coordinates(c);
        phi[c] = liquid->signedDistance(spec.cellCenter(ijk[0], ijk[1], ijk[2]));
    }
    static const MovingShape solid{makeSphere({0.2, 0.45, 0.2}, 0.11), RigidMotion()};
    boundary::rasterize({std::make_shared<RigidBoundary>(solid, 0.0)}, s.grid);
    const double dt = 1.0 / 240;
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = s.grid.velocity()[axis];
        for (size_t c = 0; c < u.count(); ++c) {
            const Vec3i f = u.coordinates(c);
            const double x = f[0] * spec.dx, y = f[1] * spec.dx, z = f[2] * spec.dx;
            u[c] = axis == 2 ? -9.81 * dt + 0.2 * std::sin(6.0 * x) : 0.3 * std::cos(5.0 * y + 3.0 * z);
        }
    }
    projection::buildSystem(s.grid, projection::Params{}, s.system);
    s.b.assign(s.system.matrix.size(), 0.0);
    for (size_t c = 0; c < s.system.row.count(); ++c) {
        const int32_t r = s.system.row[c];
        if (r < 0) continue;
        const Vec3i ijk = s.system.row.coordinates(c);
        s.b[size_t(r)] = -projection::cellDivergence(s.grid, ijk[0], ijk[1], ijk[2]) * spec.dx;
    }
    return s;
}

double maxAbs(const std::vector<double>& v)
{
    double m = 0;
    for (double x : v) m = std::max(m, std::abs(x));
    return m;
}

/// max|A x - b| / max|b|, computed apart from the solver.
double checkedResidual(const pressure::PoissonMatrix& A, const std::vector<double>& x, const std::vector<double>& b)
{
    std::vector<double> ax;
    A.multiply(x, ax);
    double r = 0;
    for (size_t n = 0; n < b.size(); ++n) r = std::max(r, std::abs(ax[n] - b[n]));
    return r / maxAbs(b);
}

pressure::SolveReport solveWith(PreconditionerKind kind, const pressure::PoissonMatrix& A, const std::vector<double>& b,
                                std::vector<double>& x, double tolerance = 1e-6, int maxIterations = 1000)
{
    pressure::PcgSolver solver;
    return solver.solve(A, b, x, {tolerance, maxIterations, kind});
}

} // namespace

TEST(Multigrid, PressureEqualsTheMic0PressureWithGhostFluidAndSolidFractions)
{
    const FreeSurface s = makeFreeSurface(32);
    const pressure::PoissonMatrix& A = s.system.matrix;
    // The problem has what the claim is about: fractional solid faces and ghost-fluid rows.
    size_t fractional = 0, ghost = 0;
    for (size_t r = 0; r < A.size(); ++r) {
        double offSum = 0;
        for (int a = 0; a < 3; ++a) {
            if (A.plusRow[r][a] >= 0) {
                offSum -= A.plus[r][a];
                fractional += -A.plus[r][a] < 0.999;
            }
            if (A.minusRow[r][a] >= 0) offSum -= A.plus[size_t(A.minusRow[r][a])][a];
        }
        const double dirichlet = A.diag[r] - offSum;
        ghost += dirichlet > 1e-9 && std::abs(dirichlet - std::round(dirichlet)) > 1e-3;
    }
    EXPECT_GT(fractional, 50u);
    EXPECT_GT(ghost, 200u);

    std::vector<double> xMg, xIc;
    const pressure::SolveReport mg = solveWith(PreconditionerKind::Multigrid, A, s.b, xMg);
    const pressure::SolveReport ic = solveWith(PreconditionerKind::Ic0, A, s.b, xIc);
    ASSERT_TRUE(mg.converged);
    ASSERT_TRUE(ic.converged);
    EXPECT_LE(checkedResidual(A, xMg, s.b), 1e-6);
    double diff = 0;
    for (size_t r = 0; r < A.size(); ++r) diff = std::max(diff, std::abs(xMg[r] - xIc[r]));
    std::printf("%zu unknowns: multigrid %d iterations, MIC(0) %d; max |p_mg - p_ic0| / max |p| = %.2g\n", A.size(),
                mg.iterations, ic.iterations, diff / maxAbs(xIc));
    EXPECT_GT(maxAbs(xIc), 0.0);
    EXPECT_LT(diff, 1e-5 * maxAbs(xIc)); // ten times the tolerance
    EXPECT_LT(mg.iterations * 2, ic.iterations);
}

TEST(Multigrid, TheUnknownsBoxGivesTheWholeGridsLevelsRowForRow)
{
    // buildSystem hands the preconditioner the cells from the grid's first to the unknowns' last
    // on each axis instead of the grid. A lump of water in cells 66-99 of a 160-cell tank, lower
    // than its top: the same matrix on the whole grid's geometry must give the same iterations
    // and the same pressure, bit for bit. (A box whose low side started at cell 66 shifted the
    // second level's aggregates and colours, and the residual read 3.84e-7 against 3.89e-7.)
    GridSpec spec;
    spec.resolution = {160, 24, 20};
    spec.dx = 0.05;
    spec.origin = Vec3d(0.0);
    MacGrid grid(spec);
    const ShapePtr lump = makeIntersection({makeBox({3.3, -1, -1}, {5.0, 2, 2}), // cells 66 to 99
                                            makeHalfSpace({4.4, 0.6, 0.6}, normalized(Vec3d(0.2, 0.1, 1.0)))});
    Array3<double>& phi = grid.liquidPhi();
    for (size_t c = 0; c < phi.count(); ++c) {
        const Vec3i ijk = phi.coordinates(c);
        phi[c] = lump->signedDistance(spec.cellCenter(ijk[0], ijk[1], ijk[2]));
    }
    boundary::rasterize({}, grid);
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = grid.velocity()[axis];
        for (size_t c = 0; c < u.count(); ++c) {
            const Vec3i f = u.coordinates(c);
            u[c] = axis == 2 ? -0.04 + 0.1 * std::sin(3.0 * f[0] * spec.dx) : 0.05 * std::cos(2.0 * f[1] * spec.dx + f[2] * spec.dx);
        }
    }
    projection::PoissonSystem system;
    projection::buildSystem(grid, projection::Params{}, system);
    const pressure::PoissonMatrix& boxed = system.matrix;
    ASSERT_GT(boxed.size(), 5000u); // 9,630 unknowns: several levels below the 256-row coarsest
    EXPECT_EQ(boxed.resolution[0], 100);
    EXPECT_EQ(boxed.resolution[1], spec.resolution[1]);
    EXPECT_LT(boxed.resolution[2], spec.resolution[2]);
    std::vector<double> b(boxed.size(), 0.0);
    for (size_t c = 0; c < system.row.count(); ++c) {
        const int32_t r = system.row[c];
        if (r < 0) continue;
        const Vec3i ijk = system.row.coordinates(c);
        b[size_t(r)] = -projection::cellDivergence(grid, ijk[0], ijk[1], ijk[2]) * spec.dx;
    }
    pressure::PoissonMatrix whole = boxed;
    whole.resolution = {spec.resolution[0], spec.resolution[1], spec.resolution[2]};
    for (size_t r = 0; r < whole.size(); ++r) {
        const int32_t c = boxed.cell[r], nx = boxed.resolution[0], ny = boxed.resolution[1];
        whole.cell[r] = int32_t(phi.index(c % nx, (c / nx) % ny, c / (nx * ny)));
    }
    std::vector<double> xBoxed, xWhole;
    const pressure::SolveReport rb = solveWith(PreconditionerKind::Multigrid, boxed, b, xBoxed);
    const pressure::SolveReport rw = solveWith(PreconditionerKind::Multigrid, whole, b, xWhole);
    EXPECT_TRUE(rb.converged);
    EXPECT_EQ(rb.iterations, rw.iterations);
    EXPECT_EQ(rb.residual, rw.residual);
    EXPECT_TRUE(xBoxed == xWhole) << "the boxed geometry's pressure differs from the whole grid's";
}

TEST(Multigrid, IterationsGrowLessThanOneAndAHalfTimesFrom32To64)
{
    const FreeSurface coarse = makeFreeSurface(32), fine = makeFreeSurface(64);
    std::vector<double> x;
    const int mg32 = solveWith(PreconditionerKind::Multigrid, coarse.system.matrix, coarse.b, x).iterations;
    const int mg64 = solveWith(PreconditionerKind::Multigrid, fine.system.matrix, fine.b, x).iterations;
    const int ic32 = solveWith(PreconditionerKind::Ic0, coarse.system.matrix, coarse.b, x).iterations;
    const int ic64 = solveWith(PreconditionerKind::Ic0, fine.system.matrix, fine.b, x).iterations;
    std::printf("iterations at 1e-6: multigrid %d (32^3) -> %d (64^3), MIC(0) %d -> %d\n", mg32, mg64, ic32, ic64);
    EXPECT_LE(double(mg64), 1.5 * double(mg32));
    EXPECT_GT(double(ic64), 1.5 * double(ic32)); // MIC(0) does grow: the bound above says something
}

TEST(Multigrid, SameIterationsAndPressureAtOneAndTwoThreads)
{
    const FreeSurface s = makeFreeSurface(32);
    std::vector<double> x1, x2;
    pressure::SolveReport r1, r2;
    {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        r1 = solveWith(PreconditionerKind::Multigrid, s.system.matrix, s.b, x1);
    }
    {
        tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
        r2 = solveWith(PreconditionerKind::Multigrid, s.system.matrix, s.b, x2);
    }
    EXPECT_EQ(r1.iterations, r2.iterations);
    EXPECT_EQ(r1.residual, r2.residual);
    EXPECT_TRUE(x1 == x2) << "pressure differs between 1 and 2 threads";
}

namespace {

/// A hand-made 7-point system on a 16 x 8 x 8 grid with three liquid regions: region A
/// (i < 6) has p = 0 above its top (a ghost-fluid diagonal), region B (8 <= i < 14, j < 5) is
/// closed (singular: the constants on it), and region C is a lone 2 x 2 x 2 drop with air on
/// its -x side. 632 unknowns.
struct Regions {
    pressure::PoissonMatrix A;
    std::vector<int> region; ///< 0, 1, 2 per row
};

Regions makeRegions()
{
    const int nx = 16, ny = 8, nz = 8;
    const auto regionOf = [&](int i, int j, int k) {
        if (i < 6) return 0;
        if (i >= 8 && i < 14 && j < 5) return 1;
        if (i >= 8 && i < 10 && j >= 6 && k >= 2 && k < 4) return 2;
        return -1;
    };
    Regions g;
    std::vector<int32_t> row(size_t(nx * ny * nz), -1);
    int32_t count = 0;
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i)
                if (regionOf(i, j, k) >= 0) row[size_t(i + nx * (j + ny * k))] = count++;
    g.A.resize(size_t(count));
    g.A.resolution = {nx, ny, nz};
    g.A.blockStart = {0, count / 2, count};
    g.region.resize(size_t(count));
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const int reg = regionOf(i, j, k);
                if (reg < 0) continue;
                const size_t c = size_t(i + nx * (j + ny * k));
                const size_t r = size_t(row[c]);
                g.A.cell[r] = int32_t(c);
                g.region[r] = reg;
                const int n[3] = {nx, ny, nz};
                for (int a = 0; a < 3; ++a) {
                    for (int side = -1; side <= 1; side += 2) {
                        int q[3] = {i, j, k};
                        q[a] += side;
                        const bool inside = q[a] >= 0 && q[a] < n[a];
                        const int other = inside ? regionOf(q[0], q[1], q[2]) : -1;
                        if (other == reg) {
                            g.A.diag[r] += 1.0;
                            const int32_t nr = row[size_t(q[0] + nx * (q[1] + ny * q[2]))];
                            if (side == 1) {
                                g.A.plus[r][a] = -1.0;
                                g.A.plusRow[r][a] = nr;
                            } else {
                                g.A.minusRow[r][a] = nr;
                            }
                        } else if (reg == 0 && a == 2 && side == 1 && k == nz - 1) {
                            g.A.diag[r] += 1.0 / 0.3; // ghost fluid: the surface 0.3 cells above
                        } else if (reg == 2 && a == 0 && side == -1) {
                            g.A.diag[r] += 1.0 / 0.7;
                        }
                    }
                }
            }
    return g;
}

} // namespace

TEST(Multigrid, DisconnectedRegionsAndAClosedOneSolveLikeMic0)
{
    const Regions g = makeRegions();
    // A compatible right-hand side: zero sum over the closed region B.
    std::vector<double> b(g.A.size());
    double sumB = 0;
    size_t countB = 0;
    for (size_t r = 0; r < b.size(); ++r) {
        b[r] = std::sin(0.7 * double(r)) + 0.5 * std::cos(0.13 * double(r));
        if (g.region[r] == 1) {
            sumB += b[r];
            ++countB;
        }
    }
    for (size_t r = 0; r < b.size(); ++r)
        if (g.region[r] == 1) b[r] -= sumB / double(countB);

    std::vector<double> xMg, xIc;
    const pressure::SolveReport mg = solveWith(PreconditionerKind::Multigrid, g.A, b, xMg, 1e-8);
    const pressure::SolveReport ic = solveWith(PreconditionerKind::Ic0, g.A, b, xIc, 1e-8);
    std::printf("compatible: multigrid %d iterations (converged %d), MIC(0) %d (converged %d)\n", mg.iterations,
                mg.converged, ic.iterations, ic.converged);
    ASSERT_TRUE(mg.converged);
    ASSERT_TRUE(ic.converged);
    EXPECT_LE(checkedResidual(g.A, xMg, b), 1e-8);
    // Regions A and C: the same pressure. Region B: the same up to a constant.
    double meanMg = 0, meanIc = 0;
    for (size_t r = 0; r < b.size(); ++r)
        if (g.region[r] == 1) {
            meanMg += xMg[r] / double(countB);
            meanIc += xIc[r] / double(countB);
        }
    double worst[3] = {0, 0, 0};
    for (size_t r = 0; r < b.size(); ++r) {
        const int reg = g.region[r];
        const double d = reg == 1 ? (xMg[r] - meanMg) - (xIc[r] - meanIc) : xMg[r] - xIc[r];
        worst[reg] = std::max(worst[reg], std::abs(d));
    }
    const double scale = maxAbs(xIc);
    EXPECT_LT(worst[0], 1e-6 * scale);
    EXPECT_LT(worst[1], 1e-6 * scale);
    EXPECT_LT(worst[2], 1e-6 * scale);

    // An incompatible right-hand side on the closed region has no solution: neither converges.
    std::vector<double> bad = b;
    for (size_t r = 0; r < bad.size(); ++r)
        if (g.region[r] == 1) bad[r] += 0.1;
    const pressure::SolveReport mgBad = solveWith(PreconditionerKind::Multigrid, g.A, bad, xMg, 1e-6, 200);
    const pressure::SolveReport icBad = solveWith(PreconditionerKind::Ic0, g.A, bad, xIc, 1e-6, 200);
    EXPECT_FALSE(mgBad.converged);
    EXPECT_FALSE(icBad.converged);
    EXPECT_GT(mgBad.residual, 1e-3);
    for (double v : xMg) ASSERT_TRUE(std::isfinite(v));
}

TEST(Multigrid, ASmallSystemIsSolvedDirectlyInOneIteration)
{
    // 6^3 = 216 unknowns: at most `coarsestRows`, so M = A^-1 and CG stops after one step.
    Regions g = makeRegions();
    pressure::MultigridPreconditioner mg;
    mg.setup(g.A);
    EXPECT_GE(mg.levels(), 2); // 632 unknowns are coarsened
    pressure::PoissonMatrix small;
    const int n = 6;
    small.resize(size_t(n * n * n));
    small.resolution = {n, n, n};
    small.blockStart = {0, n * n * n};
    for (int c = 0; c < n * n * n; ++c) {
        small.cell[size_t(c)] = c;
        small.diag[size_t(c)] = 6.0;
        const int ijk[3] = {c % n, (c / n) % n, c / (n * n)};
        const int stride[3] = {1, n, n * n};
        for (int a = 0; a < 3; ++a)
            if (ijk[a] + 1 < n) {
                small.plus[size_t(c)][a] = -1.0;
                small.plusRow[size_t(c)][a] = c + stride[a];
                small.minusRow[size_t(c + stride[a])][a] = c;
            }
    }
    std::vector<double> b(small.size(), 1.0), x;
    const pressure::SolveReport r = solveWith(PreconditionerKind::Multigrid, small, b, x, 1e-10);
    EXPECT_TRUE(r.converged);
    EXPECT_EQ(r.iterations, 1);
}
