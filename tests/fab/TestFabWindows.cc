/// @brief Windows in a calm lake [SS17 Fig. 3d, Sec. 3]: a FAB window that holds still, moves
/// along x, moves along a diagonal or turns about z leaves the lake calm and flat, while naive
/// kinematic walls drag it; a turning window does not pay for the FAB's extent outside the
/// domain in its time step.
#include "TestScenes.h"

#include <gtest/gtest.h>

using namespace fabsim;

namespace {

const double kDx = 1.0 / 16, kDepth = 0.5;

struct LakeResult {
    double maxSpeed = 0;         ///< m/s, particles more than a cell inside the window's walls
    double meanSpeed = 0;        ///< m/s, all particles
    double surfaceDeviation = 0; ///< cells, worst |height - depth| over probes inside the window
    double countChange = 0;      ///< relative change of the particle count
    double seamDensity = 0, interiorDensity = 0; ///< particles per cell next to the walls / inside
    int substeps = 0;
};

/// The lake window of testscenes::lakeWindow moved by `motion` for T seconds (or `steps` steps).
LakeResult runLake(const Vec3i& resolution, const RigidMotion& motion, double T, bool naive, int steps = 0)
{
    Simulation sim = testscenes::lakeWindow(resolution, kDx, motion, naive, kDepth);
    const SimulationParams& params = sim.params();
    const size_t n0 = sim.particles().size();
    LakeResult r;
    if (steps > 0) {
        for (int s = 0; s < steps; ++s) sim.advance(1.0 / 96);
        r.substeps = steps;
    } else {
        for (const FrameReport& f : testscenes::runFor(sim, T)) r.substeps += f.substeps;
    }
    const RigidState now = motion.at(sim.time());
    for (size_t p = 0; p < sim.particles().size(); ++p) {
        const Vec3d local = motion.toLocal(now, sim.particles().position(p));
        const double v = length(sim.particles().velocity(p));
        r.meanSpeed += v;
        if (std::abs(local[0]) < 0.5 - kDx && std::abs(local[1]) < 0.5 - kDx) r.maxSpeed = std::max(r.maxSpeed, v);
    }
    r.meanSpeed /= double(std::max<size_t>(1, sim.particles().size()));
    sim.updateSurface();
    for (int i = -6; i <= 6; ++i)
        for (int j = -6; j <= 6; ++j) {
            const Vec3d probe = motion.toWorld(now, {i * kDx, j * kDx, 0.1});
            const double h = surface::surfaceHeightAbove(sim.grid(), probe) + probe[2];
            r.surfaceDeviation = std::max(r.surfaceDeviation, std::abs(h - kDepth) / kDx);
        }
    r.countChange = double(sim.particles().size()) / double(n0) - 1.0;
    // Particles per cell in the first cell layer along the walls vs the interior, below the top
    // two cell layers (the free surface).
    Array3<int> count(params.grid.resolution, 0);
    for (const Vec3d& x : sim.particles().positions()) {
        const Vec3i c = params.grid.cellOf(x);
        ++count(c[0], c[1], c[2]);
    }
    double seam = 0, inner = 0;
    int seamCells = 0, innerCells = 0;
    for (int k = 0; k < int(kDepth / kDx) - 2; ++k)
        for (int j = 0; j < resolution[1]; ++j)
            for (int i = 0; i < resolution[0]; ++i) {
                const Vec3d local = motion.toLocal(now, params.grid.cellCenter(i, j, k));
                const double ex = 0.5 - std::abs(local[0]), ey = 0.5 - std::abs(local[1]);
                if (ex < 0.5 * kDx || ey < 0.5 * kDx) continue; // cut by a wall
                if (std::min(ex, ey) < 1.5 * kDx) {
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

using testscenes::translation;

RigidMotion turning(const Vec3d& centre, double degreesPerSecond, double duration)
{
    const Quat end = Quat::fromAxisAngle({0, 0, 1}, degreesPerSecond * duration * kPi / 180.0);
    return RigidMotion({Keyframe{0.0, centre, Quat()}, Keyframe{duration, centre, end}}, Vec3d(0.0));
}

void print(const char* what, const LakeResult& r, double windowSpeed)
{
    std::printf("%s: max interior speed %.2e m/s (%.3f%% of the window's %.3f m/s), mean %.2e m/s, surface within "
                "%.3f dx, particle count %+.3f%%, seam/interior density %.2f/%.2f, %d substeps\n",
                what, r.maxSpeed, windowSpeed > 0 ? 100 * r.maxSpeed / windowSpeed : 0.0, windowSpeed, r.meanSpeed,
                r.surfaceDeviation, 100 * r.countChange, r.seamDensity, r.interiorDensity, r.substeps);
}

} // namespace

TEST(FabWindow, StaticWindowKeepsTheLakeStillFlatAndEvenlySeeded)
{
    const LakeResult r = runLake({96, 24, 16}, translation({1.0, 0.75, 0.0}, Vec3d(0.0), 100.0), 0.0, false, 1000);
    print("static window, 1000 steps", r, 0.0);
    EXPECT_LT(r.maxSpeed, 1e-3);
    EXPECT_LT(r.surfaceDeviation, 0.25);
    EXPECT_LT(std::abs(r.countChange), 0.005);
    EXPECT_NEAR(r.seamDensity / r.interiorDensity, 1.0, 0.10);
}

TEST(FabWindow, MovingWindowSourcesAndSinksTheLakeWhileNaiveWallsDragIt)
{
    const double speed = 1.0, T = 4.0;
    const RigidMotion motion = translation({1.0, 0.75, 0.0}, {speed, 0, 0}, 100.0);
    const LakeResult fab = runLake({96, 24, 16}, motion, T, false);
    const LakeResult naive = runLake({96, 24, 16}, motion, T, true);
    print("window moving along x, FAB", fab, speed);
    print("window moving along x, naive walls", naive, speed);
    EXPECT_LT(fab.maxSpeed, 0.01 * speed);
    EXPECT_LT(fab.surfaceDeviation, 0.25);
    EXPECT_LT(std::abs(fab.countChange), 0.02);
    EXPECT_LT(fab.meanSpeed, 0.01 * speed); // the FAB window does not carry the lake along ...
    EXPECT_GT(naive.meanSpeed, 0.5 * speed); // ... the naive kinematic walls do
}

TEST(FabWindow, WindowMovingAlongADiagonalLeavesTheLakeCalm)
{
    const double speed = 1.0, T = 2.5;
    const Vec3d direction = normalized(Vec3d(1.0, 0.7, 0.0));
    const LakeResult r = runLake({64, 64, 16}, translation({0.9, 0.9, 0.0}, direction * speed, 100.0), T, false);
    print("window moving along (1, 0.7, 0)", r, speed);
    EXPECT_LT(r.maxSpeed, 0.01 * speed);
    EXPECT_LT(r.surfaceDeviation, 0.25);
    EXPECT_LT(std::abs(r.countChange), 0.02);
}

TEST(FabWindow, TurningWindowLeavesTheLakeCalmAndStepsLikeAStraightOne)
{
    // 20 deg/s about the window's centre for 4 s: the cavity's corners move at 0.25 m/s. The
    // lake FAB reaches 10 m out; the time step must only see the part inside the domain.
    const double omega = 20.0, T = 4.0, wallSpeed = omega * kPi / 180.0 * std::sqrt(0.5);
    const LakeResult turned = runLake({32, 32, 16}, turning({1.0, 1.0, 0.0}, omega, 100.0), T, false);
    const LakeResult straight = runLake({96, 24, 16}, translation({1.0, 0.75, 0.0}, {wallSpeed, 0, 0}, 100.0), T, false);
    print("window turning at 20 deg/s", turned, wallSpeed);
    print("window moving straight at the same wall speed", straight, wallSpeed);
    EXPECT_LT(turned.maxSpeed, 0.01 * wallSpeed);
    EXPECT_LT(turned.surfaceDeviation, 0.25);
    EXPECT_LT(std::abs(turned.countChange), 0.02);
    // The domain's corners are 1.41 m from the axis (0.49 m/s): at most the substeps of a window
    // moving straight at twice the wall speed, which at dx = 1/16 is one or two per frame.
    EXPECT_LE(turned.substeps, 2 * int(std::lround(T * 24)));
}

TEST(FabWindow, TheLakeAwayFromTheWindowSeedsNothingAndIsNotVisited)
{
    // The lake slides along its own surface (material at rest, the FAB translating along the
    // plane), so only the window's walls emit: the tiles elsewhere are skipped
    // (FabShape::keepsMaterialNear), and the particles are those of the long way, bit for bit.
    const RigidMotion motion = translation({0.9, 0.9, 0.0}, normalized(Vec3d(1.0, 0.7, 0.0)), 100.0);
    Simulation fast = testscenes::lakeWindow({64, 64, 16}, kDx, motion, false, kDepth, true);
    Simulation slow = testscenes::lakeWindow({64, 64, 16}, kDx, motion, false, kDepth, false);
    size_t fastTemporaries = 0, slowTemporaries = 0, seeded = 0;
    for (int f = 0; f < 6; ++f) {
        const FrameReport a = fast.advanceFrame(), b = slow.advanceFrame();
        fastTemporaries += a.temporaryParticles;
        slowTemporaries += b.temporaryParticles;
        seeded += a.seeded;
        ASSERT_EQ(a.substeps, b.substeps);
    }
    ASSERT_EQ(fast.particles().size(), slow.particles().size());
    for (size_t p = 0; p < fast.particles().size(); ++p) {
        ASSERT_EQ(fast.particles().position(p), slow.particles().position(p)) << "particle " << p;
        ASSERT_EQ(fast.particles().velocity(p), slow.particles().velocity(p)) << "particle " << p;
    }
    std::printf("lake window along (1, 0.7, 0), 6 frames: %zu seeded, temporaries %zu (long way %zu, %.2fx)\n", seeded,
                fastTemporaries, slowTemporaries, double(slowTemporaries) / double(std::max<size_t>(1, fastTemporaries)));
    EXPECT_GT(seeded, 100u);
    // The lake's surface here (15 m^2) is 7.5x the window walls' (2 m^2).
    EXPECT_LT(2 * fastTemporaries, slowTemporaries);
}

TEST(FabWindow, TheBoundaryIsRasterisedNearTheWaterOnlyAndMovesNothing)
{
    // A moving scene rasterises its boundaries on the faces near the particles only
    // (Simulation::boundaryReach): the lake window turning while it moves along a diagonal, and a
    // pool in a larger domain pushed by a moving solid paddle, must move every particle exactly
    // as with the faces rasterised over the whole grid, while the region stays a part of it.
    const auto compare = [](const char* what, const std::function<Simulation(bool)>& make, int frames) {
        Simulation near = make(false), far = make(true);
        double largest = 0.0;
        for (int f = 0; f < frames; ++f) {
            const FrameReport a = near.advanceFrame([&](const StepReport&, double) {
                const CellBox& r = near.grid().boundaryRegion();
                const Vec3i size = r.size(), res = near.params().grid.resolution;
                largest = std::max(largest, double(size[0]) * size[1] * size[2] / (double(res[0]) * res[1] * res[2]));
            });
            const FrameReport b = far.advanceFrame();
            ASSERT_EQ(a.substeps, b.substeps) << what;
            ASSERT_EQ(a.pressureIterations, b.pressureIterations) << what;
        }
        ASSERT_EQ(near.particles().size(), far.particles().size()) << what;
        size_t differing = 0;
        for (size_t p = 0; p < near.particles().size(); ++p)
            differing += near.particles().position(p) != far.particles().position(p) ||
                         near.particles().velocity(p) != far.particles().velocity(p);
        std::printf("%s: %zu particles, %zu differ; the region is at most %.0f%% of the grid\n", what,
                    near.particles().size(), differing, 100.0 * largest);
        EXPECT_GT(near.particles().size(), 1000u) << what;
        EXPECT_EQ(differing, 0u) << what;
        EXPECT_LT(largest, 0.7) << what;
        EXPECT_GT(largest, 0.0) << what;
    };
    const RigidMotion turnAndMove({Keyframe{0.0, {1.2, 1.0, 0.0}, Quat()},
                                   Keyframe{4.0, {3.2, 2.4, 0.0}, Quat::fromAxisAngle({0, 0, 1}, 80.0 * kPi / 180.0)}},
                                  Vec3d(0.0));
    compare("lake window turning along (1, 0.7, 0)", [&](bool far) {
        return testscenes::lakeWindow({64, 64, 16}, kDx, turnAndMove, false, kDepth, true,
                                      [&](SimulationParams& p) { p.boundaryFarField = far; });
    }, 8);
    // The same window in a lake whose material turns about the window's start (a material that
    // is not uniform: the boundary's faces ask it, and keep their velocities for the next step).
    compare("lake window in a turning lake", [&](bool far) {
        return testscenes::lakeWindow({64, 64, 16}, kDx, turnAndMove, false, kDepth, true,
                                      [&](SimulationParams& p) { p.boundaryFarField = far; },
                                      fab::makeRigidVelocity(Vec3d(0.0), {0.0, 0.0, 0.15}, {1.2, 1.0, 0.0}));
    }, 6);
    // A FAB moving through an empty domain as a kinematic solid does (material velocity = shape
    // velocity, Fig. 6: it neither sources nor sinks): the cells its sphere holds at t but no
    // longer at t + dt are liquid in the step's union (at t) and open (the boundary at t + dt),
    // so over the whole grid they entered the pressure solve as unknowns with no particle near
    // (and walls let them go in a second solve); the region holds none of them.
    for (const bool far : {false, true}) {
        SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
        params.boundaryFarField = far;
        const Vec3d velocity(0.5, 0.3, 0.2);
        fab::Fab solid;
        solid.name = "solid";
        solid.shape = fab::makeRigidFabShape({makeSphere(Vec3d(0.0), 0.2), translation({0.4, 0.45, 0.5}, velocity, 10.0)});
        solid.material = fab::makeConstantVelocity(velocity);
        Simulation sim(params, {}, {solid});
        const StepReport first = sim.advance(1.0 / 96);
        std::printf("a FAB moving as a solid through an empty domain, %s: %zu unknowns at the last solve, %d CG iterations\n",
                    far ? "faces everywhere" : "faces near the water", first.pressure.unknowns, first.pressure.iterations);
        if (far) EXPECT_GT(first.pressure.iterations, 0) << "the test no longer sees the far field's unknowns";
        else EXPECT_EQ(first.pressure.iterations, 0);
        EXPECT_EQ(first.pressure.unknowns, 0u);
        EXPECT_EQ(first.seeded, 0u);
    }
    compare("pool pushed by a paddle", [](bool far) {
        SimulationParams params = testscenes::boxParams({64, 24, 24}, 1.0 / 24);
        params.boundaryFarField = far;
        const RigidMotion push({Keyframe{0.0, {0.15, 0.5, 0.3}, Quat()}, Keyframe{1.0, {0.55, 0.5, 0.3}, Quat::fromAxisAngle({0, 1, 0}, 0.3)}},
                               Vec3d(0.0));
        KinematicSolid paddle{"paddle", {makeBox({-0.04, -0.3, -0.3}, {0.04, 0.3, 0.3}), push}};
        Simulation sim(params, {paddle}, {});
        sim.addLiquid(*makeBox({0.2, 0.1, 0.0}, {0.8, 0.9, 0.3}), Vec3d(0.0));
        return sim;
    }, 8);
}
