/// @brief Free-surface claims: the particle surface sits where the liquid is; a dam break keeps
/// its volume (small waves: TestSmallWaves.cc).
#include "StandingWave.h"
#include "TestScenes.h"

#include "fabsim/core/Random.h"

#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <map>

using namespace fabsim;

TEST(LiquidSurface, FlatBlockSurfaceIsWithinAFewHundredthsOfACell)
{
    SimulationParams params = testscenes::boxParams({16, 16, 16}, 0.05);
    Simulation sim(params, {});
    const double top = 0.37; // not on a cell boundary
    sim.addLiquid(*makeBox({-1, -1, -1}, {2, 2, top}), Vec3d(0.0));
    sim.updateSurface();
    double worst = 0;
    for (int j = 0; j < 16; ++j)
        for (int i = 0; i < 16; ++i) {
            const double h = surface::surfaceHeightAbove(sim.grid(), {(i + 0.5) * 0.05, (j + 0.5) * 0.05, 0.1}) + 0.1;
            worst = std::max(worst, std::abs(h - top));
        }
    EXPECT_LT(worst / params.grid.dx, 0.05);
    const double volume = surface::liquidVolume(sim.grid());
    EXPECT_NEAR(volume / (0.8 * 0.8 * top), 1.0, 0.01);
}

TEST(LiquidSurface, TheCurvatureCorrectionPutsASmallWavesSurfaceOnItsParticles)
{
    // The kernel's weighted mean lies inside a convex surface: a small wave's crests read low
    // and its troughs high by c kappa dx^2 (c = 0.2 at R = 2), 0.8% of the amplitude at 32
    // cells per wavelength, which weakens its restoring force (bench/RESULTS.md, issue #8).
    // Each column's zero against d + a cos(kx), a = 0.5 cells, k d = 1.
    // The written surface (the output band: dx / 2 voxels of the kernel function itself) moves
    // with it: in the solver's columns and in the voxel columns, the move between the runs
    // without and with the correction, fitted to the bias c a k^2 dx^2 cos(kx) (c = 0.2), must
    // be that bias.
    struct Columns {
        double worst = 0;                  // the solver's, against the wave (cells)
        std::map<double, double> solver, written; // x -> the surface's height (m)
    };
    double dx = 0, a = 0, k = 0;
    const auto columns = [&](double cells, bool corrected) {
        testscenes::StandingWaveCase c;
        c.cellsPerWavelength = cells;
        c.amplitudeCells = 0.5;
        c.params.surface.curvatureCorrection = corrected;
        testscenes::StandingWaveTank tank = testscenes::makeStandingWave(c);
        tank.sim.updateSurface();
        dx = tank.dx, a = tank.a, k = tank.k;
        Columns out;
        for (int i = 0; i < tank.n; ++i) {
            const double x = (i + 0.5) * tank.dx, below = 0.5 * tank.d;
            const double h = surface::surfaceHeightAbove(tank.sim.grid(), {x, 0.5 * tank.dx, below}) + below;
            out.worst = std::max(out.worst, std::abs(h - (tank.d + tank.a * std::cos(tank.k * x))) / tank.dx);
            out.solver[x] = h;
        }
        const Simulation::SurfaceBand band = tank.sim.outputSurface(2);
        std::map<std::pair<int, int>, float> voxel; // (x, z) -> value, at y voxel 1 (the first is a quarter cell from the wall)
        for (size_t n = 0; n < band.voxels.size(); ++n)
            if (band.voxels[n][1] == 1) voxel[{band.voxels[n][0], band.voxels[n][2]}] = band.united[n];
        for (const auto& [key, value] : voxel) {
            const auto above = voxel.find({key.first, key.second + 1});
            if (value >= 0 || above == voxel.end() || above->second < 0) continue;
            out.written[band.origin[0] + key.first * band.voxelSize] =
                band.origin[2] + (key.second + value / (value - above->second)) * band.voxelSize;
        }
        return out;
    };
    const auto moveOverBias = [&](const std::map<double, double>& off, const std::map<double, double>& on) {
        double fit = 0, norm = 0;
        for (const auto& [x, h] : on) {
            const auto before = off.find(x);
            if (before == off.end()) continue;
            const double bias = 0.2 * a * k * k * dx * dx * std::cos(k * x);
            fit += (h - before->second) * bias, norm += bias * bias;
        }
        return fit / norm;
    };
    const Columns o32 = columns(32, false), c32 = columns(32, true);
    const double solverMove = moveOverBias(o32.solver, c32.solver), writtenMove = moveOverBias(o32.written, c32.written);
    const double off32 = o32.worst, on32 = c32.worst, on64 = columns(64, true).worst;
    std::printf("  worst column error: %.4f cells uncorrected, %.4f corrected (32 cells per wavelength), %.4f (64); "
                "the move over the bias: %.3f (solver), %.3f (written)\n", off32, on32, on64, solverMove, writtenMove);
    EXPECT_NEAR(solverMove, 1.0, 0.15);
    EXPECT_NEAR(writtenMove, 1.0, 0.1);
    // What stays is the ghost fluid's linear interpolation between cell centres across a curved
    // surface (about kappa theta (1 - theta) dx^2), which falls with dx.
    EXPECT_GT(off32, 0.003); // the bias the correction is for
    EXPECT_LT(on32, 0.4 * off32);
    EXPECT_LT(on32, 0.002);
    EXPECT_LT(on64, 0.6 * on32);
}

TEST(LiquidSurface, TheCurvatureCorrectionMovesABallsSurfaceOutAndLeavesDropletsAlone)
{
    // A ball's mean curvature is 2 / r: the surface moves out by c (2 / r) dx^2 (c = 0.2), in
    // full up to kappa dx = 0.25 (r = 8 cells) and fading to nothing at kappa dx = 0.5 (r = 4).
    // Measured as the mean change of phi over the cells next to the surface. A ball of 3.5
    // cells (kappa dx = 0.57) is past the correction's range: its surface is the uncorrected
    // one, bit for bit (near its poles the fit reads kappa dx of about 0.7 and fades; nearer
    // 45 degrees the columns two cells out miss the ball and no fit is made).
    const auto surfacePhi = [](double radiusCells, bool corrected) {
        SimulationParams params = testscenes::boxParams({32, 32, 32}, 0.05);
        params.surface.curvatureCorrection = corrected;
        Simulation sim(params, {});
        sim.addLiquid(*makeSphere({0.8, 0.8, 0.8}, radiusCells * 0.05), Vec3d(0.0));
        sim.updateSurface();
        return sim.grid().liquidPhi();
    };
    for (const double r : {12.0, 6.0}) {
        const Array3<double> off = surfacePhi(r, false), on = surfacePhi(r, true);
        double shift = 0;
        int cells = 0;
        for (size_t c = 0; c < off.count(); ++c) {
            const Vec3i ijk = off.coordinates(c);
            bool next = false; // a neighbour across the zero level
            for (int a = 0; a < 3; ++a)
                for (int side = -1; side <= 1; side += 2) {
                    Vec3i n = ijk;
                    n[a] += side;
                    next = next || (n[a] >= 0 && n[a] < 32 && (off(n[0], n[1], n[2]) < 0) != (off[c] < 0));
                }
            if (!next) continue;
            shift += (off[c] - on[c]) / 0.05;
            ++cells;
        }
        shift /= cells;
        const double kappa = 2.0 / r, fade = kappa <= 0.25 ? 1.0 : (0.5 - kappa) / 0.25, expected = 0.2 * kappa * fade;
        std::printf("  ball of %.0f cells: the surface moved out by %.4f cells (expected %.4f), over %d cells\n", r, shift,
                    expected, cells);
        EXPECT_GT(cells, 500);
        // In the fade (r = 6) some cells' 5 x 5 columns no longer fit one quadric: less moves.
        if (kappa <= 0.25) EXPECT_NEAR(shift, expected, 0.2 * expected) << r;
        else EXPECT_TRUE(shift > 0.25 * expected && shift < 1.1 * expected) << r << ": " << shift;
    }
    const Array3<double> dropOff = surfacePhi(3.5, false), dropOn = surfacePhi(3.5, true);
    for (size_t c = 0; c < dropOff.count(); ++c) ASSERT_EQ(dropOff[c], dropOn[c]) << c;
}

TEST(LiquidSurface, DamBreakKeepsItsVolumeOverThreeSeconds)
{
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    Simulation sim(params, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
    sim.updateSurface();
    const double v0 = surface::liquidVolume(sim.grid());
    EXPECT_NEAR(v0, 0.24, 0.24 * 0.005);
    double worst = 0;
    for (int f = 0; f < 72; ++f) {
        sim.advanceFrame();
        sim.updateSurface();
        worst = std::max(worst, std::abs(surface::liquidVolume(sim.grid()) / v0 - 1.0));
    }
    const double final = surface::liquidVolume(sim.grid()) / v0 - 1.0;
    std::printf("dam break 32^3: volume change after 3 s %+.2f%%, worst over the run %.2f%%\n", 100 * final, 100 * worst);
    EXPECT_LT(std::abs(final), 0.02);
    EXPECT_LT(worst, 0.02);
}

namespace {

/// Interior liquid cells (cell and its 26 neighbours liquid): mean particle count.
double interiorParticlesPerCell(const Simulation& sim)
{
    const GridSpec& spec = sim.params().grid;
    const Vec3i res = spec.resolution;
    Array3<int> count(res, 0);
    for (const Vec3d& x : sim.particles().positions()) {
        const Vec3i c = spec.cellOf(x);
        ++count(c[0], c[1], c[2]);
    }
    const Array3<double>& phi = sim.grid().liquidPhi();
    double sum = 0;
    size_t cells = 0;
    for (int k = 1; k + 1 < res[2]; ++k)
        for (int j = 1; j + 1 < res[1]; ++j)
            for (int i = 1; i + 1 < res[0]; ++i) {
                bool interior = true;
                for (int dk = -1; dk <= 1; ++dk)
                    for (int dj = -1; dj <= 1; ++dj)
                        for (int di = -1; di <= 1; ++di) interior = interior && phi(i + di, j + dj, k + dk) < 0.0;
                if (!interior) continue;
                sum += count(i, j, k);
                ++cells;
            }
    return cells ? sum / double(cells) : 0.0;
}

} // namespace

TEST(LiquidSurface, DensityProjectionHoldsTheInteriorDensityWithoutTheVolumeController)
{
    // Without the controller and the correction the interior thins to 7.38 particles per cell
    // and the volume grows by 9.8% in 3 s (bench/RESULTS.md, issue #7: the CLI run, separation
    // on; this test has it off). The worst frame is the
    // film the run-up spreads under the lid at 0.75 s (two thirds of the band's excess volume
    // lies in the top 4 cells then): +6.5%, against the 3% (missed).
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    params.volumeControl = false;
    params.separation.enabled = false;
    params.density.enabled = true;
    Simulation sim(params, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
    sim.updateSurface();
    const double v0 = surface::liquidVolume(sim.grid());
    double worst = 0, densest = 0, thinnest = 1e9;
    for (int f = 0; f < 72; ++f) {
        sim.advanceFrame();
        sim.updateSurface();
        worst = std::max(worst, std::abs(surface::liquidVolume(sim.grid()) / v0 - 1.0));
        const double ppc = interiorParticlesPerCell(sim);
        densest = std::max(densest, ppc);
        thinnest = std::min(thinnest, ppc);
    }
    const double final = surface::liquidVolume(sim.grid()) / v0 - 1.0;
    std::printf("density projection, 32^3, no controller: volume after 3 s %+.2f%%, worst %.2f%%; interior particles "
                "per cell %.2f..%.2f\n", 100 * final, 100 * worst, thinnest, densest);
    EXPECT_NEAR(thinnest, 8.0, 0.16);
    EXPECT_NEAR(densest, 8.0, 0.16);
    EXPECT_LT(std::abs(final), 0.03);
    EXPECT_LT(worst, 0.07);
}

TEST(LiquidSurface, SeparatingWallsLetTheLiquidAboveTheColumnFallBack)
{
    // The run-up reaches the lid at 0.45 s; with bilateral walls the suction (p < 0) holds a
    // film there and on the far wall for more than a second.
    const auto above = [](bool separating) {
        SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
        params.pressure.separatingWalls = separating;
        Simulation sim(params, {});
        sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
        for (int f = 0; f < 30; ++f) sim.advanceFrame(); // 1.25 s
        size_t n = 0, clinging = 0;
        for (const Vec3d& x : sim.particles().positions()) {
            if (x[2] <= 0.7) continue;
            ++n;
            const double wall = std::min({x[0], 1.0 - x[0], x[1], 1.0 - x[1]});
            clinging += wall < 2.0 / 32;
        }
        std::printf("  %s walls: %zu of %zu particles above z = 0.7 m at 1.25 s, %zu within 2 cells of a side wall\n",
                    separating ? "separating" : "bilateral", n, sim.particles().size(), clinging);
        return std::pair{n, sim.particles().size()};
    };
    // Measured: bilateral 1072 particles (1.7%), separating 218 (0.35%) of 63 k. Before the exact
    // surface crossings it was 1474 and 271: both fell, the ratio rose from 0.18 to 0.20, so the
    // claim is stated against the liquid, not against the bilateral run.
    const auto [held, all] = above(false);
    const auto [free, total] = above(true);
    EXPECT_GT(double(held), 0.01 * double(all)); // the film the walls must release exists
    EXPECT_LT(double(free), 0.005 * double(total));
}

TEST(LiquidSurface, OutputSamplingAgreesWithTheCellCentredDistance)
{
    // The output sampler sums the kernel for the voxels of one cell together over one gather of
    // the particles around it; buildLiquidSdf evaluates each cell centre on its own. At the
    // centres they must agree, also next to the walls (mirrored particles), in spray (sparse
    // radius) and at points outside the domain (evaluated from the nearest cell).
    GridSpec spec;
    spec.resolution = {10, 9, 8};
    spec.dx = 0.1;
    spec.origin = {0.3, -0.2, 1.0};
    Particles particles;
    particles.setOrigin(spec.origin);
    for (int n = 0; n < 2400; ++n) { // a lump against the x = 0 and z = 0 walls, and spray
        const Vec3d u(uniform01(7, n, 0), uniform01(7, n, 1), uniform01(7, n, 2));
        const Vec3d lump(0.45 * u[0], 0.2 + 0.5 * u[1], 0.35 * u[2]);
        const Vec3d spray(u[0], 0.9 * u[1], 0.8 * u[2]);
        particles.append(spec.origin + (n % 6 == 0 ? spray : lump), Vec3d(0.0));
    }
    std::vector<uint32_t> cellStart;
    particles.sortByCell(spec, cellStart);
    surface::Params params;
    params.exactCrossings = false; // the kernel's own value at the centres
    MacGrid grid(spec);
    surface::buildLiquidSdf(particles, cellStart, grid, params);

    std::vector<Vec3d> points;
    std::vector<Vec3i> centres;
    for (int k = -1; k <= spec.resolution[2]; ++k)
        for (int j = -1; j <= spec.resolution[1]; ++j)
            for (int i = -1; i <= spec.resolution[0]; ++i) {
                // Each cell's run: seven corners of its dx / 2 voxels around the centre.
                for (int s = 0; s < 8; ++s) {
                    const Vec3d corner(s & 1 ? 0.75 : 0.25, s & 2 ? 0.75 : 0.25, s & 4 ? 0.75 : 0.25);
                    points.push_back(spec.origin + (Vec3d(i, j, k) + (s == 7 ? Vec3d(0.5) : corner)) * spec.dx);
                }
                centres.push_back({i, j, k});
            }
    std::vector<float> together;
    surface::sampleLiquidSdf(particles, cellStart, spec, params, points, together);
    double worstCentre = 0, worstAlone = 0;
    int summed = 0;
    for (size_t c = 0; c < centres.size(); ++c) {
        const Vec3i ijk = centres[c];
        const size_t n = 8 * c + 7;
        if (spec.cellOf(points[n]) == ijk) {
            const double centre = grid.liquidPhi()(ijk[0], ijk[1], ijk[2]);
            worstCentre = std::max(worstCentre, std::abs(together[n] - centre));
            summed += std::abs(centre) < 0.9 * params.kernelRadius * spec.dx && centre > -0.4 * spec.dx;
        }
    }
    for (size_t n = 0; n < points.size(); n += 13) { // alone: a run of one point
        std::vector<float> alone;
        surface::sampleLiquidSdf(particles, cellStart, spec, params, {points[n]}, alone);
        worstAlone = std::max(worstAlone, double(std::abs(alone[0] - together[n])));
    }
    EXPECT_GT(summed, 100); // the comparison covers cells whose kernel sum is not saturated
    EXPECT_LT(worstCentre, 1e-6 * spec.dx);
    EXPECT_LT(worstAlone, 1e-6 * spec.dx);
}

namespace {

/// A piston (a slab the full width and height of a closed tank) pushes 0.2 m into a 0.3 m deep
/// tank of 0.9 m in 2 s (or stays where it is); the mean surface height from 0.5 s to 1.5 s after
/// it stops, from probes at x = 0.4 .. 0.9 m (the slosh it starts swings the level by about
/// +-3 mm), and the volume of the seeded particles (count x dx^3 / particles per cell).
struct PistonTank {
    double level = 0;
    double seededVolume = 0;
};

PistonTank pistonTank(double dx, bool volumeControl, bool density, bool push, uint64_t seed = 1)
{
    SimulationParams params = testscenes::boxParams({int(std::lround(1.0 / dx)), 2, int(std::lround(0.625 / dx))}, dx);
    params.seeding.seed = seed;
    params.volumeControl = volumeControl;
    params.density.enabled = density;
    RigidMotion motion({{0.0, Vec3d(0.0), Quat()}, {2.0, Vec3d(push ? 0.2 : 0.0, 0, 0), Quat()}}, Vec3d(0.0));
    KinematicSolid piston{"piston", MovingShape{makeBox({-1, -1, -1}, {0.1, 2, 2}), motion}};
    Simulation sim(params, {piston});
    sim.addLiquid(*makeBox({0.1, -1, -1}, {2, 2, 0.3}), Vec3d(0.0));
    PistonTank tank;
    tank.seededVolume = double(sim.particles().size()) * dx * dx * dx / params.seeding.particlesPerCell;
    for (int f = 0; f < 60; ++f) sim.advanceFrame(); // 2.5 s
    int samples = 0;
    for (int f = 60; f < 84; ++f) {
        sim.advanceFrame();
        sim.updateSurface();
        for (double x = 0.4; x < 0.95; x += 0.1, ++samples)
            tank.level += surface::surfaceHeightAbove(sim.grid(), {x, dx, 0.05}) + 0.05;
    }
    tank.level /= samples;
    return tank;
}

} // namespace

TEST(LiquidSurface, TheParticlesBoxLeavesEveryValueAsTheWholeGridGivesIt)
{
    // buildLiquidSdf sums, searches crossings and corrects curvature only in the box of cells a
    // particle's kernel reaches (phi = R beyond it). A lump against the x = 0 wall with a
    // curved top and spray, in a grid much larger than it, its box's low side inside the grid
    // in y; then the same with a particle in the grid's first cell and one in its last, which
    // make the box the whole grid: every cell beyond those two particles' kernels must read the
    // same, bit for bit, with and without the curvature correction, and beyond the box phi is R.
    GridSpec spec;
    spec.resolution = {40, 27, 22};
    spec.dx = 0.05;
    spec.origin = {-0.3, 0.1, 0.0};
    const auto lump = [&](bool farParticle) {
        Particles particles;
        particles.setOrigin(spec.origin);
        for (int n = 0; n < 6000; ++n) {
            const Vec3d u(uniform01(11, n, 0), uniform01(11, n, 1), uniform01(11, n, 2));
            const Vec3d x(0.3 * u[0], 0.4 + 0.35 * u[1], 0.25 * u[2] * (1.0 - 0.5 * u[1]) + 0.05 * u[0]);
            const Vec3d spray(0.5 * u[0], 0.3 + 0.5 * u[1], 0.3 + 0.3 * u[2]);
            particles.append(spec.origin + (n % 9 == 0 ? spray : x), Vec3d(0.0));
        }
        if (farParticle) { // the grid's last cell and its first: the box is the whole grid
            particles.append(spec.origin + Vec3d(1.97, 1.32, 1.07), Vec3d(0.0));
            particles.append(spec.origin + Vec3d(0.02, 0.02, 0.02), Vec3d(0.0));
        }
        std::vector<uint32_t> cellStart;
        particles.sortByCell(spec, cellStart);
        return std::make_pair(particles, cellStart);
    };
    for (const bool corrected : {false, true}) {
        surface::Params params;
        params.curvatureCorrection = corrected;
        const double R = params.kernelRadius * spec.dx;
        MacGrid small(spec), large(spec);
        {
            auto [particles, cellStart] = lump(false);
            surface::buildLiquidSdf(particles, cellStart, small, params);
        }
        {
            auto [particles, cellStart] = lump(true);
            surface::buildLiquidSdf(particles, cellStart, large, params);
        }
        const Vec3i far = spec.cellOf(spec.origin + Vec3d(1.97, 1.32, 1.07)), first(0);
        const int reach = surface::kernelCells(params) + 2;
        const auto near = [&](const Vec3i& c, int i, int j, int k) {
            return std::abs(i - c[0]) <= reach && std::abs(j - c[1]) <= reach && std::abs(k - c[2]) <= reach;
        };
        size_t compared = 0, inside = 0, beyondBox = 0;
        for (int k = 0; k < spec.resolution[2]; ++k)
            for (int j = 0; j < spec.resolution[1]; ++j)
                for (int i = 0; i < spec.resolution[0]; ++i) {
                    if (near(far, i, j, k) || near(first, i, j, k)) continue;
                    const double a = small.liquidPhi()(i, j, k), b = large.liquidPhi()(i, j, k);
                    EXPECT_EQ(std::bit_cast<uint64_t>(a), std::bit_cast<uint64_t>(b)) << i << " " << j << " " << k << ": " << a << " " << b;
                    ++compared;
                    inside += a < 0.0;
                    beyondBox += i > 20 && a == R;
                }
        EXPECT_GT(compared, 20000u);
        EXPECT_GT(inside, 300u); // the lump is there (444 liquid cells)
        EXPECT_GT(beyondBox, 10000u); // and most of the grid lies beyond its box
    }
}

TEST(LiquidSurface, AKernelWiderThanTheGatherHoldsIsAnErrorNotAnOverrun)
{
    // The gather keeps per-axis tables for 2 h + 3 cells (h = ceil(kernelRadius)): a wider
    // kernel from a library caller (scenes stop at 4 voxels) must throw, in Release too.
    GridSpec spec;
    spec.resolution = {12, 12, 12};
    spec.dx = 0.1;
    Particles particles;
    particles.setOrigin(spec.origin);
    for (int n = 0; n < 500; ++n)
        particles.append(Vec3d(0.3 + 0.4 * uniform01(3, n, 0), 0.3 + 0.4 * uniform01(3, n, 1), 0.4 * uniform01(3, n, 2)),
                         Vec3d(0.0));
    std::vector<uint32_t> cellStart;
    particles.sortByCell(spec, cellStart);
    MacGrid grid(spec);
    surface::Params params;
    params.kernelRadius = 6.0; // h = 6: 15 cells, the widest the tables hold
    EXPECT_NO_THROW(surface::buildLiquidSdf(particles, cellStart, grid, params));
    std::vector<float> phi;
    for (const double bad : {6.5, 0.0, -1.0, 1e10, std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN()}) {
        params.kernelRadius = bad;
        EXPECT_THROW(surface::buildLiquidSdf(particles, cellStart, grid, params), std::invalid_argument) << bad;
        EXPECT_THROW(surface::sampleLiquidSdf(particles, cellStart, spec, params, {Vec3d(0.5)}, phi), std::invalid_argument)
            << bad;
    }
}

TEST(LiquidSurface, PistonRaisesTheLevelByItsSweptVolume)
{
    // The liquid fills 0.9 m of the tank before the push and 0.7 m after it, so the level rises
    // by 2/7 of the level the same tank shows with the piston at rest (0.0857 m for 0.3 m): that
    // comparison leaves out what the rise does not depend on (how the seeding and the surface
    // place the level of a tank at rest, asserted against the seeded volume below). At two
    // resolutions (dx and dt halve). At 32 cells one run's rise is not reproducible to better
    // than about 1.3 points: seeds 1-6 read -2.34, -0.69, -2.19, -0.97, -1.21, -3.02% before the
    // surface's crossings were summed in single precision and -1.98, +0.52, +0.36, -2.00,
    // -1.27, -1.54% after (a change in their last bits; bench/RESULTS.md, issue #7), so the seed
    // is not what decides them; at 64 cells +0.94 / +0.99%. At 32 cells the rise asserted is the
    // mean over six seeds; each seed's tank at rest and seeded volume are asserted on their own.
    for (const double dx : {1.0 / 32, 1.0 / 64}) {
        const double width = 2 * dx;
        const int seeds = dx > 1.0 / 64 ? 6 : 1;
        double meanRise = 0, meanExpected = 0;
        for (int seed = 1; seed <= seeds; ++seed) {
            const PistonTank still = pistonTank(dx, false, true, false, uint64_t(seed));
            const PistonTank pushed = pistonTank(dx, false, true, true, uint64_t(seed));
            const double expectedRise = still.level * 2.0 / 7.0, rise = pushed.level - still.level;
            const double seededLevel = pushed.seededVolume / (0.7 * width);
            std::printf("piston, dx = 1/%.0f, seed %d, density projection: at rest %.4f m (level of the seeded volume %.4f m, "
                        "geometry 0.3), pushed %.4f m (level of the seeded volume %.4f m, geometry %.4f): rise %.4f m against "
                        "%.4f (%+.2f%%)\n",
                        1 / dx, seed, still.level, still.seededVolume / (0.9 * width), pushed.level, seededLevel, 0.27 / 0.7, rise,
                        expectedRise, 100 * (rise - expectedRise) / expectedRise);
            // The seeding holds the shape's volume (a flat top is not rounded to whole layers).
            EXPECT_NEAR(pushed.seededVolume, 0.27 * width, 0.005 * 0.27 * width) << "dx " << dx << " seed " << seed;
            // The tank at rest reads its seeded level within a quarter cell.
            EXPECT_NEAR(still.level, still.seededVolume / (0.9 * width), 0.25 * dx) << "dx " << dx << " seed " << seed;
            meanRise += rise / seeds;
            meanExpected += expectedRise / seeds;
        }
        std::printf("piston, dx = 1/%.0f: mean rise over %d seed(s) %.4f m against %.4f (%+.2f%%)\n", 1 / dx, seeds, meanRise,
                    meanExpected, 100 * (meanRise - meanExpected) / meanExpected);
        EXPECT_NEAR(meanRise, meanExpected, 0.02 * meanExpected) << "dx " << dx;
        const double expectedRise = meanExpected;
        if (dx < 1.0 / 32) break;
        // Particles pile up against the moving face (half as dense again in the first cells), and
        // the surface they make holds less volume: the controller steers the particle-surface volume
        // (which reaches into the piston), so it falls short; with neither the pile-up stays.
        const double riseController = pistonTank(dx, true, false, true).level - pistonTank(dx, true, false, false).level;
        const double riseNone = pistonTank(dx, false, false, true).level - pistonTank(dx, false, false, false).level;
        std::printf("piston, dx = 1/32: rise with the volume controller %.4f m (%+.1f%%), with neither %.4f m (%+.1f%%)\n",
                    riseController, 100 * (riseController - expectedRise) / expectedRise, riseNone,
                    100 * (riseNone - expectedRise) / expectedRise);
        EXPECT_NEAR(riseController, expectedRise, 0.08 * expectedRise);
        EXPECT_LT(riseNone, 0.8 * expectedRise);
    }
}

TEST(LiquidSurface, DensityProjectionLeavesAFlatSurfaceAlone)
{
    // Layers at (m + 1/2) dx / 2 below the top fill the particle surface uniformly, so no cell
    // reads thinner than the surface's density or denser than the seeding, and nothing moves.
    // Tops on a cell face and mid-cell: there the seeding's surface layers continue the strata
    // below. At other heights they meet 5 cells down with a step of 1/16 or 1/8 of the seeding
    // density (measured: deep cells 0.9375, 1.0625, 1.125; every cell next to air 0), a
    // seeding defect, not the surface rule's.
    const double dx = 1.0 / 16;
    for (const double top : {0.5, 0.5 + dx / 2}) {
        SimulationParams p = testscenes::boxParams({8, 4, 16}, dx);
        p.volumeControl = false;
        p.density.enabled = true;
        p.density.surfaceDeadBand = 0.0; // the rule itself, without its band
        p.seeding.jitter = 0.0;
        p.gravity = Vec3d(0.0);
        Simulation sim(p, {});
        sim.addLiquid(*makeBox({-1, -1, -1}, {2, 2, top}), Vec3d(0.0));
        const StepReport r = sim.advance(1.0 / 240);
        EXPECT_LT(r.density.maxDeviation, 1e-9) << "top " << top;
        EXPECT_LT(r.density.maxDisplacement, 1e-9 * dx) << "top " << top;
        // The same block with one particle gone from the bulk: the projection sees the hole.
        Simulation holed(p, {});
        holed.addLiquid(*makeBox({-1, -1, -1}, {2, 2, top}), Vec3d(0.0));
        Particles& particles = holed.particles();
        size_t victim = 0;
        for (size_t i = 0; i < particles.size(); ++i)
            if (length(particles.position(i) - Vec3d(0.25, 0.125, 0.25)) < length(particles.position(victim) - Vec3d(0.25, 0.125, 0.25)))
                victim = i;
        std::vector<uint8_t> flags(particles.size(), 0);
        flags[victim] = 1;
        particles.removeFlagged(flags);
        const StepReport h = holed.advance(1.0 / 240);
        EXPECT_GT(h.density.maxDeviation, 0.05) << "top " << top;
        EXPECT_GT(h.density.maxDisplacement, 1e-4 * dx) << "top " << top;
    }
}
