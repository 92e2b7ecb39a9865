/// @brief The FAB method's claims [SS17 Sec. 4.2, Fig. 6, Fig. 3d, Fig. 7]: flux = |m - s| L^2,
/// emitted liquid moves with the material, sinks absorb without reflection, a moving window in
/// a calm lake leaves it calm while naive kinematic walls drag it, a static window keeps its
/// particle count.
#include "TestScenes.h"

#include <gtest/gtest.h>

using namespace fabsim;

namespace {

RigidMotion translation(const Vec3d& start, const Vec3d& velocity, double duration)
{
    return RigidMotion({Keyframe{0.0, start, Quat()}, Keyframe{duration, start + velocity * duration, Quat()}}, Vec3d(0.0));
}

struct EmissionResult {
    double volume = 0;   ///< emitted simulated volume (particle count x particle volume), m^3
    double meanVx = 0;   ///< mean x velocity of the emitted liquid, m/s
    size_t particles = 0;
};

/// [SS17 Fig. 6]: a cube FAB of side L moving at s along x, material velocity m along x, zero gravity.
EmissionResult runCube(double s, double m, double L, double T, transfer::Scheme scheme = transfer::Scheme::Apic)
{
    SimulationParams params = testscenes::boxParams({64, 32, 32}, 1.0 / 32);
    params.transfer.scheme = scheme;
    params.gravity = Vec3d(0.0);
    fab::Fab cube;
    cube.name = "cube";
    cube.shape = fab::makeRigidFabShape({makeBox(Vec3d(-0.5 * L), Vec3d(0.5 * L)), translation({0.75, 0.5, 0.5}, {s, 0, 0}, T + 1.0)});
    cube.material = fab::makeConstantVelocity({m, 0, 0});
    Simulation sim(params, {}, {cube});
    testscenes::runFor(sim, T);
    EmissionResult r;
    r.particles = sim.particles().size();
    r.volume = double(r.particles) * std::pow(params.grid.dx, 3) / params.seeding.particlesPerCell;
    for (const Vec3d& v : sim.particles().velocity()) r.meanVx += v[0];
    if (r.particles) r.meanVx /= double(r.particles);
    return r;
}

} // namespace

TEST(Fab, Figure6FluxIsMaterialMinusShapeVelocityTimesArea)
{
    const double L = 0.25, T = 0.5;
    const std::vector<std::pair<double, double>> cases = {{0, 0}, {0, 1}, {1, 1}, {1, 0}, {1, 0.5}, {0.5, 1}};
    for (const auto& [s, m] : cases) {
        const EmissionResult r = runCube(s, m, L, T);
        const double expected = std::abs(m - s) * L * L * T;
        std::printf("Fig. 6 (s=%.1f, m=%.1f): emitted %.5f m^3, expected %.5f (%+.2f%%), mean speed %.4f m/s (%zu particles)\n",
                    s, m, r.volume, expected, expected > 0 ? 100 * (r.volume / expected - 1) : 0.0, r.meanVx, r.particles);
        if (expected == 0.0) {
            EXPECT_EQ(r.particles, 0u) << "s=" << s << " m=" << m << " must emit nothing";
        } else {
            EXPECT_NEAR(r.volume / expected, 1.0, 0.03) << "s=" << s << " m=" << m;
            EXPECT_NEAR(r.meanVx, m, 0.02 * std::max(m, s)) << "s=" << s << " m=" << m;
        }
    }
}

TEST(Fab, FluxHoldsWithPicFlipAndApic)
{
    // Fig. 6 case (s, m) = (0.5, 1): shape and material both moving, under every transfer scheme.
    const double L = 0.25, T = 0.5, expected = 0.5 * L * L * T;
    for (const auto& [scheme, name] : {std::pair{transfer::Scheme::Pic, "PIC"}, std::pair{transfer::Scheme::Flip, "FLIP"},
                                       std::pair{transfer::Scheme::Apic, "APIC"}}) {
        const EmissionResult r = runCube(0.5, 1.0, L, T, scheme);
        std::printf("%s: emitted %+.2f%% of the flux, mean speed %.4f m/s\n", name, 100 * (r.volume / expected - 1), r.meanVx);
        EXPECT_NEAR(r.volume / expected, 1.0, 0.03) << name;
        EXPECT_NEAR(r.meanVx, 1.0, 0.02) << name;
    }
}

TEST(Fab, SinkAbsorbsAStreamAtItsFluxWithoutReflection)
{
    // A source FAB on the left feeds a square stream at U along x into a static sink FAB on the
    // right whose material also moves at U: in steady state the sink deletes U A per second and
    // the stream upstream of it keeps its speed.
    const double U = 1.0, side = 0.25;
    SimulationParams params = testscenes::boxParams({64, 16, 16}, 1.0 / 32);
    params.gravity = Vec3d(0.0);
    fab::Fab source, sink;
    source.name = "source";
    source.shape = fab::makeRigidFabShape({makeBox({0.1, 0.25 - side / 2, 0.25 - side / 2}, {0.4, 0.25 + side / 2, 0.25 + side / 2}), {}});
    source.material = fab::makeConstantVelocity({U, 0, 0});
    sink.name = "sink";
    // Reaches past the domain: no exit face inside.
    sink.shape = fab::makeRigidFabShape({makeBox({1.4, -0.5, -0.5}, {2.5, 1.0, 1.0}), {}});
    sink.material = fab::makeConstantVelocity({U, 0, 0});
    Simulation sim(params, {}, {source, sink});
    testscenes::runFor(sim, 1.5); // the front reaches the sink after 1 s
    size_t sunk = 0, sourced = 0;
    const double T = 0.5;
    for (const FrameReport& f : testscenes::runFor(sim, T)) {
        sourced += f.fabCounts[0].seeded;
        sunk += f.fabCounts[1].deleted;
    }
    const double particleVolume = std::pow(params.grid.dx, 3) / params.seeding.particlesPerCell;
    const double expected = U * side * side * T;
    const double absorbed = double(sunk) * particleVolume;
    // Upstream speed: particles between source and sink, away from the stream's faces.
    double vx = 0;
    size_t n = 0;
    for (size_t p = 0; p < sim.particles().size(); ++p) {
        const Vec3d& x = sim.particles().position()[p];
        if (x[0] < 0.8 || x[0] > 1.3 || std::abs(x[1] - 0.25) > 0.08 || std::abs(x[2] - 0.25) > 0.08) continue;
        vx += sim.particles().velocity()[p][0];
        ++n;
    }
    ASSERT_GT(n, 100u);
    vx /= double(n);
    std::printf("sink: absorbed %.5f m^3 in %.1f s, flux predicts %.5f (%+.2f%%); sourced %.5f; upstream speed %.4f m/s\n",
                absorbed, T, expected, 100 * (absorbed / expected - 1), double(sourced) * particleVolume, vx);
    EXPECT_NEAR(absorbed / expected, 1.0, 0.03);
    EXPECT_NEAR(vx, U, 0.02 * U);
}

namespace {

struct LakeResult {
    double maxSpeed = 0, meanSpeed = 0, surfaceDeviation = 0, countChange = 0;
    double seamDensity = 0, interiorDensity = 0; ///< particles per cell next to the window walls / inside
};

/// A calm lake (depth 0.5 m) seen through a 1 m window that moves at `speed` along x for T seconds
/// [SS17 Fig. 3d]. With `naive`, the FAB material moves with the window (kinematic walls).
LakeResult runLake(double speed, double T, bool naive, int steps = 0)
{
    const double dx = 1.0 / 16, depth = 0.5;
    SimulationParams params = testscenes::boxParams({96, 24, 16}, dx); // 6 x 1.5 x 1 m
    const ShapePtr water = makeIntersection({makeBox({-10, -10, -10}, {10, 10, 10}), makeHalfSpace({0, 0, depth}, {0, 0, 1})});
    // The window's cavity in its own frame: 1 m wide, open at the top; the FAB is the lake minus it.
    const ShapePtr cavity = makeBox({-0.5, -0.5, -1.0}, {0.5, 0.5, 5.0});
    fab::Fab lake;
    lake.name = "lake";
    lake.shape = fab::makeRigidFabShape({makeDifference(water, cavity), translation({1.0, 0.75, 0.0}, {speed, 0, 0}, 100.0)});
    lake.material = naive ? nullptr : fab::makeConstantVelocity(Vec3d(0.0));
    Simulation sim(params, {}, {lake});
    sim.addLiquid(*makeIntersection({water, makeBox({0.5, 0.25, -1.0}, {1.5, 1.25, 5.0})}), Vec3d(0.0));
    const size_t n0 = sim.particles().size();
    if (steps > 0) {
        for (int s = 0; s < steps; ++s) sim.advance(1.0 / 96);
    } else {
        testscenes::runFor(sim, T);
    }
    LakeResult r;
    const double t = sim.time();
    const double centre = 1.0 + speed * t;
    size_t interior = 0;
    for (size_t p = 0; p < sim.particles().size(); ++p) {
        const Vec3d& x = sim.particles().position()[p];
        const double v = length(sim.particles().velocity()[p]);
        r.meanSpeed += v;
        // "Interior": more than one cell from the window's walls.
        if (std::abs(x[0] - centre) < 0.5 - dx && std::abs(x[1] - 0.75) < 0.5 - dx) {
            r.maxSpeed = std::max(r.maxSpeed, v);
            ++interior;
        }
    }
    r.meanSpeed /= double(std::max<size_t>(1, sim.particles().size()));
    sim.updateSurface();
    for (int i = -6; i <= 6; ++i)
        for (int j = -6; j <= 6; ++j) {
            const Vec3d probe(centre + i * dx, 0.75 + j * dx, 0.1);
            r.surfaceDeviation = std::max(r.surfaceDeviation, std::abs(surface::surfaceHeightAbove(sim.grid(), probe) + 0.1 - depth));
        }
    r.surfaceDeviation /= dx;
    r.countChange = double(sim.particles().size()) / double(n0) - 1.0;
    // Particles per cell in the first cell layer along the walls vs the interior, below the
    // top two cell layers (the free surface).
    Array3<int> count(params.grid.resolution, 0);
    for (const Vec3d& x : sim.particles().position()) {
        const Vec3i c = params.grid.cellOf(x);
        ++count(c[0], c[1], c[2]);
    }
    double seam = 0, inner = 0;
    int seamCells = 0, innerCells = 0;
    for (int k = 0; k < int(depth / dx) - 2; ++k)
        for (int j = 0; j < params.grid.resolution[1]; ++j)
            for (int i = 0; i < params.grid.resolution[0]; ++i) {
                const Vec3d c = params.grid.cellCenter(i, j, k);
                const double ex = 0.5 - std::abs(c[0] - centre), ey = 0.5 - std::abs(c[1] - 0.75);
                if (ex < 0 || ey < 0) continue;
                if (std::min(ex, ey) < dx) {
                    seam += count(i, j, k);
                    ++seamCells;
                } else {
                    inner += count(i, j, k);
                    ++innerCells;
                }
            }
    r.seamDensity = seam / std::max(1, seamCells);
    r.interiorDensity = inner / std::max(1, innerCells);
    return r;
}

} // namespace

TEST(Fab, MovingWindowSourcesAndSinksTheLakeWhileNaiveWallsDragIt)
{
    const double speed = 1.0, T = 4.0;
    const LakeResult fab = runLake(speed, T, false);
    const LakeResult naive = runLake(speed, T, true);
    std::printf("moving window, FAB:   max interior speed %.4f m/s (%.2f%% of the window), mean %.4f m/s (%.2f%%), "
                "surface within %.3f dx, particle count %+.2f%%\n",
                fab.maxSpeed, 100 * fab.maxSpeed / speed, fab.meanSpeed, 100 * fab.meanSpeed / speed, fab.surfaceDeviation,
                100 * fab.countChange);
    std::printf("moving window, naive: max interior speed %.4f m/s, mean %.4f m/s (%.1f%% of the window)\n", naive.maxSpeed,
                naive.meanSpeed, 100 * naive.meanSpeed / speed);
    EXPECT_LT(fab.maxSpeed, 0.03 * speed); // more than a cell from the walls
    EXPECT_LT(std::abs(fab.countChange), 0.02);
    EXPECT_LT(fab.surfaceDeviation, 0.25);
    EXPECT_LT(fab.meanSpeed, 0.02 * speed); // the FAB window does not carry the lake along ...
    EXPECT_GT(naive.meanSpeed, 0.5 * speed); // ... the naive kinematic walls do
}

TEST(Fab, StaticWindowKeepsItsParticleCountAndDensity)
{
    const LakeResult r = runLake(0.0, 0.0, false, 1000);
    std::printf("static window, 1000 steps: particle count %+.3f%%, max speed %.2e m/s, surface within %.3f dx, "
                "particles per cell at the seam %.2f vs interior %.2f\n",
                100 * r.countChange, r.maxSpeed, r.surfaceDeviation, r.seamDensity, r.interiorDensity);
    EXPECT_LT(std::abs(r.countChange), 0.005);
    EXPECT_NEAR(r.seamDensity / r.interiorDensity, 1.0, 0.10);
}
