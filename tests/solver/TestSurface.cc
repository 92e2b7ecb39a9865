/// @brief Free-surface claims: the particle surface sits where the liquid is; a dam break keeps
/// its volume (small waves: TestSmallWaves.cc).
#include "TestScenes.h"

#include <gtest/gtest.h>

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
    // Without the controller and the correction the interior thins to 6.96 particles per cell
    // and the volume grows by 16.9% in 3 s (bench/RESULTS.md).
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
    EXPECT_LT(std::abs(final), 0.04);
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
