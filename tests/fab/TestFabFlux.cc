/// @brief The FAB flux off the grid axes [SS17 Sec. 4.2, Fig. 6, Fig. 7]: a cube turned about a
/// general axis and a sphere, moving and emitting along a direction off the axes, emit
/// |m - s| x projected area per second in all six cases of Fig. 6, and the error falls with dt;
/// overlapping FABs emit their union's flux (each point belongs to the first FAB that contains
/// it); a motion keyed from t = 0 emits its full flux from the first step.
#include "FabOracles.h"
#include "TestScenes.h"

#include <gtest/gtest.h>

using namespace fabsim;

namespace {

const double kDx = 1.0 / 32;

/// A FAB shape in its local frame (centred on the origin), the rotation that places it, and its
/// projected area along the test direction.
struct FabCase {
    const char* name;
    ShapePtr local;
    Quat rotation;
    double projectedArea;
};

const Vec3d kDirection = normalized(Vec3d(1.0, 0.45, 0.3)); // off every grid axis and diagonal

FabCase turnedCube()
{
    const double L = 0.25;
    const Quat q = Quat::fromAxisAngle({1.0, 2.0, 3.0}, 37.0 * kPi / 180.0);
    const Mat3d R = q.toMatrix();
    const Vec3d n0(R.m[0][0], R.m[1][0], R.m[2][0]), n1(R.m[0][1], R.m[1][1], R.m[2][1]), n2(R.m[0][2], R.m[1][2], R.m[2][2]);
    return {"cube turned 37 deg about (1,2,3)", makeBox(Vec3d(-0.5 * L), Vec3d(0.5 * L)), q,
            oracles::cubeProjectedArea(L, n0, n1, n2, kDirection)};
}

FabCase sphere()
{
    const double r = 0.14;
    return {"sphere r = 0.14 m", makeSphere(Vec3d(0.0), r), Quat(), kPi * r * r};
}

SimulationParams zeroGravityBox(int substeps, int fluxSubsteps)
{
    SimulationParams params = testscenes::boxParams({64, 32, 32}, kDx);
    params.gravity = Vec3d(0.0);
    params.fabFluxSubsteps = fluxSubsteps;
    if (substeps > 0) params.minSubsteps = params.maxSubsteps = substeps;
    return params;
}

/// A FAB moving at s along `d` from `start` (keyed from t = 0), material velocity m along `d`.
fab::Fab movingFab(const std::string& name, const ShapePtr& local, const Quat& rotation, const Vec3d& start, const Vec3d& d,
                   double s, const Vec3d& material, double duration)
{
    fab::Fab f;
    f.name = name;
    f.shape = fab::makeRigidFabShape(
        {local, RigidMotion({Keyframe{0.0, start, rotation}, Keyframe{duration, start + d * (s * duration), rotation}}, Vec3d(0.0))});
    f.material = fab::makeConstantVelocity(material);
    return f;
}

struct Emission {
    double volume = 0;  ///< seeded particles x particle volume, m^3
    double deleted = 0; ///< deleted particles x particle volume, m^3
    double meanAlong = 0; ///< mean velocity of the live particles along the test direction
    size_t live = 0;
};

Emission run(const SimulationParams& params, std::vector<fab::Fab> fabs, double T)
{
    Simulation sim(params, {}, std::move(fabs));
    const double particleVolume = std::pow(params.grid.dx, 3) / params.seeding.particlesPerCell;
    Emission e;
    for (const FrameReport& f : testscenes::runFor(sim, T))
        for (const fab::FabCounts& c : f.fabCounts) {
            e.volume += double(c.seeded) * particleVolume;
            e.deleted += double(c.deleted) * particleVolume;
        }
    e.live = sim.particles().size();
    for (size_t p = 0; p < sim.particles().size(); ++p) e.meanAlong += dot(sim.particles().velocity(p), kDirection);
    if (e.live) e.meanAlong /= double(e.live);
    return e;
}

Emission runCase(const FabCase& c, double s, double m, double T, int substeps = 0, int fluxSubsteps = 4)
{
    const Vec3d start(0.55, 0.36, 0.4);
    return run(zeroGravityBox(substeps, fluxSubsteps), {movingFab("fab", c.local, c.rotation, start, kDirection, s, kDirection * m, T + 1.0)},
               T);
}

} // namespace

TEST(FabFlux, OracleAgreesWithTheProjectedAreaOfATurnedCube)
{
    const FabCase c = turnedCube();
    const Mat3d R = c.rotation.toMatrix();
    const Vec3d centre(0.55, 0.36, 0.4);
    const auto distance = [&](const Vec3d& x) { return c.local->signedDistance(R.transposed() * (x - centre)); };
    const double T = 0.5;
    const double numeric = oracles::emittedVolume(distance, kDirection, T, {Vec3d(0.0), Vec3d(2.0, 1.0, 1.0)}, kDx / 4);
    EXPECT_NEAR(numeric / (c.projectedArea * T), 1.0, 0.003);
}

TEST(FabFlux, TurnedCubeAndSphereEmitMaterialMinusShapeVelocityTimesProjectedArea)
{
    const double T = 0.5;
    const std::vector<std::pair<double, double>> cases = {{0, 0}, {0, 1}, {1, 1}, {1, 0}, {1, 0.5}, {0.5, 1}};
    for (const FabCase& c : {turnedCube(), sphere()})
        for (const auto& [s, m] : cases) {
            const Emission e = runCase(c, s, m, T);
            const double expected = std::abs(m - s) * c.projectedArea * T;
            std::printf("%s, (s=%.1f, m=%.1f) along (%.3f %.3f %.3f): emitted %.5f m^3, expected %.5f (%+.2f%%), "
                        "deleted %.5f, mean speed along d %.4f m/s\n",
                        c.name, s, m, kDirection[0], kDirection[1], kDirection[2], e.volume, expected,
                        expected > 0 ? 100 * (e.volume / expected - 1) : 0.0, e.deleted, e.meanAlong);
            if (expected == 0.0) {
                EXPECT_EQ(e.live, 0u) << c.name << " s=" << s << " m=" << m << " must emit nothing";
                continue;
            }
            EXPECT_NEAR(e.volume / expected, 1.0, 0.02) << c.name << " s=" << s << " m=" << m;
            EXPECT_LT(e.deleted, 0.002 * expected) << c.name << " s=" << s << " m=" << m;
            EXPECT_NEAR(e.meanAlong, m, 0.02 * std::max(m, s)) << c.name << " s=" << s << " m=" << m;
        }
}

TEST(FabFlux, CornerFluxErrorFallsWithTheTimeStep)
{
    // The flux missed at corners and silhouettes is O(|m - s| dt / L): halving dt must at least
    // halve it (first order), with and without sub-stepped air candidates.
    const double T = 0.5;
    for (const FabCase& c : {turnedCube(), sphere()})
        for (const int flux : {1, 4}) {
            double error[2];
            for (int r = 0; r < 2; ++r) {
                const int substeps = 2 << r; // dt = 1/48 s and 1/96 s: 0.67 and 0.33 cells per step
                const Emission e = runCase(c, 0.0, 1.0, T, substeps, flux);
                error[r] = e.volume / (c.projectedArea * T) - 1.0;
            }
            std::printf("%s, flux sub-steps %d: error %+.2f%% at dt = 1/48 s, %+.2f%% at 1/96 s (ratio %.2f)\n", c.name,
                        flux, 100 * error[0], 100 * error[1], error[1] / error[0]);
            EXPECT_LT(std::abs(error[1]), 0.6 * std::abs(error[0]) + 0.002) << c.name << " flux sub-steps " << flux;
        }
}

TEST(FabFlux, OverlappingSourcesEmitTheirUnionsFlux)
{
    // Two turned cubes, half overlapping, the same material velocity off the axes: the overlap is
    // seeded once, by the first FAB.
    const FabCase c = turnedCube();
    const Mat3d R = c.rotation.toMatrix();
    const Vec3d a(0.55, 0.36, 0.4), b = a + R * Vec3d(0.125, 0.125, 0.0);
    const double T = 0.5;
    const Emission e = run(zeroGravityBox(0, 4),
                           {movingFab("a", c.local, c.rotation, a, kDirection, 0.0, kDirection, 10.0),
                            movingFab("b", c.local, c.rotation, b, kDirection, 0.0, kDirection, 10.0)},
                           T);
    const auto distance = [&](const Vec3d& x) {
        return std::min(c.local->signedDistance(R.transposed() * (x - a)), c.local->signedDistance(R.transposed() * (x - b)));
    };
    const double expected = oracles::emittedVolume(distance, kDirection, T, {Vec3d(0.0), Vec3d(2.0, 1.0, 1.0)}, kDx / 4);
    std::printf("two half-overlapping turned cubes: emitted %.5f m^3, union flux %.5f (%+.2f%%), one cube %.5f\n", e.volume,
                expected, 100 * (e.volume / expected - 1), c.projectedArea * T);
    EXPECT_NEAR(e.volume / expected, 1.0, 0.02);
}

TEST(FabFlux, OverlapBelongsToTheFirstFabInSceneOrder)
{
    // Cubes A and B side by side in y, half overlapping, both static, A's material at 1 m/s and
    // B's at 0.5 m/s along x. The union's outflow face (x = max) has an A-only half, the overlap
    // and a B-only half. With A first the overlap emits at 1 m/s: (1 + 1 + 0.5) L^2 T / 2; with B
    // first at 0.5 m/s: (1 + 0.5 + 0.5) L^2 T / 2. Seeding each FAB on its own would give 1.5 L^2 T.
    const double L = 0.25, T = 0.5;
    const ShapePtr cube = makeBox(Vec3d(-0.5 * L), Vec3d(0.5 * L));
    const Vec3d x(1, 0, 0);
    const fab::Fab A = movingFab("A", cube, Quat(), {0.4, 0.4, 0.5}, x, 0.0, x * 1.0, 10.0);
    const fab::Fab B = movingFab("B", cube, Quat(), {0.4, 0.4 + 0.5 * L, 0.5}, x, 0.0, x * 0.5, 10.0);
    const Emission aFirst = run(zeroGravityBox(0, 4), {A, B}, T), bFirst = run(zeroGravityBox(0, 4), {B, A}, T);
    const double expectA = 1.25 * L * L * T, expectB = 1.0 * L * L * T;
    std::printf("overlap rule: A first %.5f m^3 (expected %.5f, %+.2f%%), B first %.5f (expected %.5f, %+.2f%%)\n",
                aFirst.volume, expectA, 100 * (aFirst.volume / expectA - 1), bFirst.volume, expectB,
                100 * (bFirst.volume / expectB - 1));
    EXPECT_NEAR(aFirst.volume / expectA, 1.0, 0.02);
    EXPECT_NEAR(bFirst.volume / expectB, 1.0, 0.02);
}

TEST(FabFlux, SourceOverlappingASinkEmitsOnlyWhereItsOutflowIsUncovered)
{
    // Source A (first): a cube with material 1 m/s along x. Sink B: a slab that covers the upper
    // half of A and runs out of the domain along x, with the same material velocity, so what
    // enters it never comes back into the domain. A's outflow face is half inside B: only the
    // lower half emits (0.5 L^2 T), and B sinks what A emits into it without a particle.
    const double L = 0.25, T = 0.5;
    const Vec3d x(1, 0, 0);
    const fab::Fab A = movingFab("source", makeBox(Vec3d(-0.5 * L), Vec3d(0.5 * L)), Quat(), {0.4, 0.5, 0.5}, x, 0.0, x, 10.0);
    const fab::Fab B = movingFab("sink", makeBox({0.0, -0.3, 0.0}, {3.0, 0.3, 0.3}), Quat(), {0.35, 0.5, 0.5}, x, 0.0, x, 10.0);
    const Emission e = run(zeroGravityBox(0, 4), {A, B}, T);
    const double expected = 0.5 * L * L * T;
    std::printf("source half covered by a sink: emitted %.5f m^3, expected %.5f (%+.2f%%), deleted %.5f\n", e.volume,
                expected, 100 * (e.volume / expected - 1), e.deleted);
    EXPECT_NEAR(e.volume / expected, 1.0, 0.02);
}

TEST(FabFlux, MotionKeyedFromTimeZeroEmitsItsFullFluxFromTheFirstStep)
{
    // The wake of Fig. 6 (s = 1, m = 0) over the first frame alone: the step at t = 0 must see the
    // motion it enters, not the hold before the first key (which emitted about half the flux).
    const FabCase c = turnedCube();
    const double frame = 1.0 / 24;
    const Emission e = runCase(c, 1.0, 0.0, frame);
    const double expected = c.projectedArea * frame;
    std::printf("first frame of a motion keyed from t = 0: emitted %.6f m^3, expected %.6f (%+.2f%%)\n", e.volume, expected,
                100 * (e.volume / expected - 1));
    EXPECT_NEAR(e.volume / expected, 1.0, 0.03);
}

TEST(FabFlux, TheCoarseBandFarFromTheWaterChangesNoFlux)
{
    // Far from the simulated water a moving FAB's band tiles are interpolated (fab::NearWater),
    // and the seeding asks the shape itself there: a source that starts in an empty domain (its
    // first step's bands all coarse) and a sink downstream moving against it (a sphere emitting
    // along a direction off the axes, s = 0.5, m = 1.5, and the turned cube, which the jet
    // reaches, its band coarse until it does) must emit and delete exactly what they do with
    // every band exact, and the water must move alike.
    const FabCase c = turnedCube(), s = sphere();
    const double T = 12.0 / 24;
    const std::vector<fab::Fab> fabs{
        movingFab("source", s.local, s.rotation, {0.55, 0.36, 0.4}, kDirection, 0.5, kDirection * 1.5, T + 1.0),
        movingFab("sink", c.local, c.rotation, Vec3d(0.55, 0.36, 0.4) + kDirection * 1.2, -kDirection, 0.6, Vec3d(0.0), T + 1.0)};
    struct Run {
        size_t seeded = 0, deleted = 0, live = 0, mostCoarse = 0;
        double meanAlong = 0.0;
    };
    const auto run = [&](bool exactFarField) {
        SimulationParams params = testscenes::boxParams({128, 32, 32}, kDx);
        params.gravity = Vec3d(0.0);
        params.fabExactFarField = exactFarField;
        Simulation sim(params, {}, fabs);
        Run r;
        for (int f = 0; f < int(std::lround(T * params.frameRate)); ++f) {
            const FrameReport report = sim.advanceFrame([&](const StepReport&, double) {
                r.mostCoarse = std::max(r.mostCoarse, sim.coarseBandTiles());
            });
            for (const fab::FabCounts& counts : report.fabCounts) {
                r.seeded += counts.seeded;
                r.deleted += counts.deleted;
            }
        }
        r.live = sim.particles().size();
        for (size_t p = 0; p < r.live; ++p) r.meanAlong += dot(sim.particles().velocity(p), kDirection) / double(r.live);
        return r;
    };
    const Run near = run(false), exact = run(true);
    std::printf("coarse far field: %zu seeded, %zu deleted, %zu live, up to %zu coarse tiles; exact: %zu, %zu, %zu\n",
                near.seeded, near.deleted, near.live, near.mostCoarse, exact.seeded, exact.deleted, exact.live);
    EXPECT_GT(near.mostCoarse, 100u);
    EXPECT_EQ(exact.mostCoarse, 0u);
    EXPECT_GT(near.seeded, 1000u);
    EXPECT_GT(near.deleted, 100u);
    EXPECT_EQ(near.seeded, exact.seeded);
    EXPECT_EQ(near.deleted, exact.deleted);
    EXPECT_EQ(near.live, exact.live);
    EXPECT_NEAR(near.meanAlong, exact.meanAlong, 1e-9);
}
