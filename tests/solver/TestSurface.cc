/// @brief Free-surface claims: the particle surface sits where the liquid is; a standing wave
/// has the right frequency; a dam break keeps its volume.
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

namespace {

/// Liquid below z = d + a cos(k x): signed distance to first order in a k.
class CosineSurface final : public Shape {
public:
    CosineSurface(double d, double a, double k) : mD(d), mA(a), mK(k) {}
    double signedDistance(const Vec3d& p) const override
    {
        const double slope = -mA * mK * std::sin(mK * p[0]);
        return (p[2] - (mD + mA * std::cos(mK * p[0]))) / std::sqrt(1 + slope * slope);
    }
    Aabb bounds() const override { return {Vec3d(-1e3), Vec3d(1e3, 1e3, mD + mA)}; }

private:
    double mD, mA, mK;
};

} // namespace

TEST(LiquidSurface, StandingWaveFollowsTheDispersionRelationAt32CellsPerWavelength)
{
    // Mode cos(k x) in a tank of length L = lambda, depth d = lambda / 2 (k d = pi), a thin slab in y.
    const int n = 32;
    const double L = 1.0, d = 0.5, a = 0.01, k = 2 * kPi / L, dx = L / n;
    SimulationParams params = testscenes::boxParams({n, 2, 3 * n / 4}, dx);
    Simulation sim(params, {});
    sim.addLiquid(CosineSurface(d, a, k), Vec3d(0.0));
    const double omega = std::sqrt(9.81 * k * std::tanh(k * d)); // [Lamb 1932, Sec. 228]
    const double period = 2 * kPi / omega, dt = period / 100;
    const auto modeAmplitude = [&] {
        sim.updateSurface();
        double sum = 0;
        for (int i = 0; i < n; ++i) {
            const double x = (i + 0.5) * dx;
            sum += surface::surfaceHeightAbove(sim.grid(), {x, dx, d}) * std::cos(k * x);
        }
        return 2.0 * sum / n;
    };
    std::vector<double> t{0.0}, A{modeAmplitude()};
    for (int s = 0; s < 320; ++s) {
        sim.advance(dt);
        t.push_back(sim.time());
        A.push_back(modeAmplitude());
    }
    EXPECT_NEAR(A.front(), a, 0.1 * a);
    std::vector<double> crossings;
    for (size_t s = 1; s < A.size(); ++s)
        if ((A[s - 1] > 0) != (A[s] > 0)) crossings.push_back(t[s - 1] + (t[s] - t[s - 1]) * A[s - 1] / (A[s - 1] - A[s]));
    ASSERT_GE(crossings.size(), 5u);
    const double measuredPeriod = 2 * (crossings.back() - crossings.front()) / double(crossings.size() - 1);
    const double measuredOmega = 2 * kPi / measuredPeriod;
    std::printf("standing wave: omega %.4f rad/s, theory %.4f, error %+.2f%%, amplitude after 3.2 periods %.2f a\n",
                measuredOmega, omega, 100 * (measuredOmega / omega - 1), A.back() / a);
    EXPECT_NEAR(measuredOmega / omega, 1.0, 0.02);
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
    for (const Vec3d& x : sim.particles().position()) {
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
        size_t n = 0;
        for (const Vec3d& x : sim.particles().position()) n += x[2] > 0.7;
        return n;
    };
    const size_t held = above(false), free = above(true);
    std::printf("particles above z = 0.7 m at 1.25 s: bilateral walls %zu, separating walls %zu\n", held, free);
    EXPECT_LT(double(free), 0.2 * double(held));
}
