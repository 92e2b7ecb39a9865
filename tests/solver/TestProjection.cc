/// @brief Projection claims: divergence-free after the solve, hydrostatic rest, CG reports.
#include "TestScenes.h"

#include "fabsim/solver/Boundary.h"
#include "fabsim/solver/Projection.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstdint>

using namespace fabsim;

TEST(Projection, LeavesLiquidCellsDivergenceFreeMidDamBreak)
{
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    params.pressure.tolerance = 1e-6;
    params.volumeControl = false; // its target divergence is deliberately non-zero
    Simulation sim(params, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
    for (int f = 0; f < 6; ++f) sim.advanceFrame(); // a quarter second: the front is running
    const StepReport step = sim.advance(0.005);
    ASSERT_TRUE(step.pressure.converged);
    double maxU = 0;
    const FaceField& u = sim.grid().velocity();
    for (int axis = 0; axis < 3; ++axis)
        for (size_t n = 0; n < u[axis].count(); ++n)
            if (sim.grid().valid()[axis][n]) maxU = std::max(maxU, std::abs(u[axis][n]));
    ASSERT_GT(maxU, 0.5);
    const double div = projection::maxLiquidDivergence(sim.grid());
    const double bound = 1e-5 * maxU / params.grid.dx;
    std::printf("max |div u| = %.3g 1/s, bound %.3g (max|u| %.3f m/s), CG %d iterations, residual %.2g\n", div, bound,
                maxU, step.pressure.iterations, step.pressure.residual);
    EXPECT_LT(div, bound);
}

TEST(Projection, TankAtRestStaysAtRestWithHydrostaticPressure)
{
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    Simulation sim(params, {});
    const double depth = 0.5;
    sim.addLiquid(*makeBox({-1, -1, -1}, {2, 2, depth}), Vec3d(0.0));
    const std::vector<FrameReport> frames = testscenes::runFor(sim, 2.0);
    const double speed = sim.maxParticleSpeed();
    // Pressure against rho g (depth - z) in every liquid cell at least two cells below the surface.
    const Array3<double>& p = sim.grid().pressure();
    const double rhoG = params.pressure.density * 9.81;
    double worst = 0;
    for (int k = 0; k < 14; ++k)
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i) {
                const double z = (k + 0.5) / 32;
                const double expected = rhoG * (depth - z);
                worst = std::max(worst, std::abs(p(i, j, k) - expected) / expected);
            }
    std::printf("after 2 s: max speed %.3g m/s, worst hydrostatic pressure error %.3g%%\n", speed, 100 * worst);
    EXPECT_LT(speed, 1e-3);
    EXPECT_LT(worst, 0.01);
    EXPECT_TRUE(frames.back().pressureConverged);
}

TEST(PressureSolver, Mic0PreconditionedCgSolvesAPoissonProblemAndReportsIt)
{
    // 1D-coupled chain inside a 3D ordering: a 20^3 block with Dirichlet-like diagonal boost.
    const int n = 20;
    pressure::PoissonMatrix A;
    A.resize(size_t(n * n * n));
    const auto row = [&](int i, int j, int k) { return int32_t(i + n * (j + n * k)); };
    for (int k = 0; k < n; ++k)
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const int32_t r = row(i, j, k);
                A.diag[size_t(r)] = 6.0;
                const int c[3] = {i, j, k};
                for (int a = 0; a < 3; ++a) {
                    int plus[3] = {i, j, k}, minus[3] = {i, j, k};
                    plus[a] += 1;
                    minus[a] -= 1;
                    if (c[a] + 1 < n) {
                        A.plus[size_t(r)][a] = -1.0;
                        A.plusRow[size_t(r)][a] = row(plus[0], plus[1], plus[2]);
                    }
                    if (c[a] > 0) A.minusRow[size_t(r)][a] = row(minus[0], minus[1], minus[2]);
                }
            }
    A.blockStart = {0, int32_t(n * n * n / 2), int32_t(n * n * n)};
    std::vector<double> xTrue(A.size()), b, x;
    for (size_t r = 0; r < A.size(); ++r) xTrue[r] = std::sin(0.1 * double(r));
    A.multiply(xTrue, b);
    pressure::PcgSolver solver;
    const pressure::SolveReport report = solver.solve(A, b, x, {1e-10, 500, pressure::PreconditionerKind::Ic0});
    EXPECT_TRUE(report.converged);
    EXPECT_LT(report.residual, 1e-10);
    EXPECT_GT(report.iterations, 1);
    EXPECT_LT(report.iterations, 60); // unpreconditioned CG needs far more on this operator
    double err = 0;
    for (size_t r = 0; r < A.size(); ++r) err = std::max(err, std::abs(x[r] - xTrue[r]));
    EXPECT_LT(err, 1e-8);
    const pressure::SolveReport capped = solver.solve(A, b, x, {1e-14, 3, pressure::PreconditionerKind::Ic0});
    EXPECT_FALSE(capped.converged);
    EXPECT_EQ(capped.iterations, 3);
}

TEST(Projection, LiquidPastTheBoundarysRegionHoldsZeroPressureAsAReleasedCellDoes)
{
    // A moving scene's unknowns lie in the inner cells of its boundary region
    // (MacGrid::boundaryRegion); liquid past them (a FAB's, with no particle near) holds p = 0 at
    // its centre. The system must be the one the whole grid gives with those cells released: the
    // same unknowns, numbering, diagonal and couplings, bit for bit. A slab of liquid with a
    // sloping free surface, cut by a region that leaves it on three sides.
    GridSpec spec;
    spec.resolution = {20, 14, 12};
    spec.dx = 0.1;
    MacGrid cut(spec), released(spec);
    boundary::rasterize({}, cut);
    boundary::rasterize({}, released);
    for (MacGrid* g : {&cut, &released})
        for (int k = 0; k < 12; ++k)
            for (int j = 0; j < 14; ++j)
                for (int i = 0; i < 20; ++i) {
                    const double surface = 0.75 + 0.013 * i - 0.007 * j; // not on a cell boundary
                    g->liquidPhi()(i, j, k) = (k + 0.5) * spec.dx - surface;
                }
    const CellBox region{{3, 2, 0}, {15, 11, 12}};
    cut.setBoundaryRegion(region);
    const CellBox inner = region.inner(spec.resolution);
    projection::PoissonSystem a, b;
    b.released.resize(spec.resolution, 0);
    size_t past = 0;
    for (int k = 0; k < 12; ++k)
        for (int j = 0; j < 14; ++j)
            for (int i = 0; i < 20; ++i)
                if (released.liquidPhi()(i, j, k) < 0.0 && !inner.contains(i, j, k)) {
                    b.released(i, j, k) = 1;
                    ++past;
                }
    const projection::Params params;
    projection::buildSystem(cut, params, a);
    projection::buildSystem(released, params, b);
    ASSERT_GT(a.matrix.size(), 500u);
    ASSERT_EQ(a.matrix.size(), b.matrix.size());
    size_t differing = 0, edge = 0;
    for (size_t c = 0; c < a.row.count(); ++c) differing += a.row[c] != b.row[c];
    for (size_t r = 0; r < a.matrix.size(); ++r) {
        differing += std::bit_cast<uint64_t>(a.matrix.diag[r]) != std::bit_cast<uint64_t>(b.matrix.diag[r]);
        differing += a.matrix.plus[r] != b.matrix.plus[r] || a.matrix.plusRow[r] != b.matrix.plusRow[r] ||
                     a.matrix.minusRow[r] != b.matrix.minusRow[r];
    }
    // Unknowns next to liquid past the inner cells: where the p = 0 branch acts.
    for (int k = 0; k < 12; ++k)
        for (int j = 0; j < 14; ++j)
            for (int i = 0; i < 20; ++i) {
                if (a.row(i, j, k) < 0) continue;
                for (int axis = 0; axis < 3; ++axis)
                    for (int side = -1; side <= 1; side += 2) {
                        Vec3i n(i, j, k);
                        n[axis] += side;
                        if (cut.liquidPhi().inBounds(n[0], n[1], n[2]) && cut.liquidPhi()(n[0], n[1], n[2]) < 0.0 &&
                            !inner.contains(n[0], n[1], n[2]))
                            ++edge;
                    }
            }
    std::printf("%zu unknowns, %zu liquid cells past the region's inner cells, %zu faces to them; %zu differ\n",
                a.matrix.size(), past, edge, differing);
    EXPECT_GT(past, 200u);
    EXPECT_GT(edge, 100u);
    EXPECT_EQ(differing, 0u);
}
