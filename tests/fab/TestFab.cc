/// @brief The FAB method's claims on grid-aligned cubes [SS17 Sec. 4.2, Fig. 6, Fig. 7]: flux =
/// |m - s| L^2, emitted liquid moves with the material, sinks absorb without reflection.
/// Off the axes: TestFabFlux.cc; windows in a lake: TestFabWindows.cc.
#include "TestScenes.h"

#include <gtest/gtest.h>

using namespace fabsim;

namespace {

using testscenes::translation;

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
    for (size_t p = 0; p < r.particles; ++p) r.meanVx += sim.particles().velocity(p)[0];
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
        const Vec3d& x = sim.particles().position(p);
        if (x[0] < 0.8 || x[0] > 1.3 || std::abs(x[1] - 0.25) > 0.08 || std::abs(x[2] - 0.25) > 0.08) continue;
        vx += sim.particles().velocity(p)[0];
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

/// v = (u0 + shear (y - y0), 0, 0): a sheared stream, not constant in space.
class ShearVelocity final : public fab::MaterialVelocity {
public:
    ShearVelocity(double u0, double shear, double y0) : mU0(u0), mShear(shear), mY0(y0) {}
    Vec3d velocity(const Vec3d& x, double) const override { return {mU0 + mShear * (x[1] - mY0), 0.0, 0.0}; }
    double maxSpeed(const Aabb& region, double) const override
    {
        return std::max(std::abs(mU0 + mShear * (region.min[1] - mY0)), std::abs(mU0 + mShear * (region.max[1] - mY0)));
    }

private:
    double mU0, mShear, mY0;
};

fab::Fab staticFab(const std::string& name, const ShapePtr& shape, fab::MaterialVelocityPtr material)
{
    fab::Fab f;
    f.name = name;
    f.shape = fab::makeRigidFabShape({shape, {}});
    f.material = std::move(material);
    return f;
}

} // namespace

TEST(Fab, ShearedMaterialEmitsItsMeanFluxWithItsOwnVelocities)
{
    // A static cube source whose material shears across the outflow face: u = 1 + 3.2 (y - yc)
    // m/s, from 0.6 to 1.4 m/s. The flux is the face mean (1 m/s x L^2); the emitted liquid keeps
    // the shear: its mean speed is the flux-weighted mean, mean(u^2) / mean(u) = 1 + 0.4^2 / 3.
    const double L = 0.25, T = 0.5, yc = 0.5;
    SimulationParams params = testscenes::boxParams({64, 32, 32}, 1.0 / 32);
    params.gravity = Vec3d(0.0);
    const auto material = std::make_shared<ShearVelocity>(1.0, 0.4 / (0.5 * L), yc);
    Simulation sim(params, {}, {staticFab("shear", makeBox({0.3 - 0.5 * L, yc - 0.5 * L, 0.5 - 0.5 * L}, {0.3 + 0.5 * L, yc + 0.5 * L, 0.5 + 0.5 * L}), material)});
    testscenes::runFor(sim, T);
    const double particleVolume = std::pow(params.grid.dx, 3) / params.seeding.particlesPerCell;
    const double volume = double(sim.particles().size()) * particleVolume, expected = L * L * T;
    double meanU = 0, worst = 0;
    for (size_t p = 0; p < sim.particles().size(); ++p) {
        const Vec3d& v = sim.particles().velocity(p);
        meanU += v[0];
        const double y = sim.particles().position(p)[1];
        if (std::abs(y - yc) < 0.5 * L - 2.0 / 32) // away from the stream's sides
            worst = std::max(worst, std::abs(v[0] - material->velocity({0, y, 0}, 0)[0]));
    }
    meanU /= double(sim.particles().size());
    const double expectedMean = 1.0 + 0.4 * 0.4 / 3.0;
    std::printf("sheared source: emitted %.5f m^3, expected %.5f (%+.2f%%), mean speed %.4f (expected %.4f), worst "
                "deviation from the shear inside the stream %.4f m/s\n",
                volume, expected, 100 * (volume / expected - 1), meanU, expectedMean, worst);
    EXPECT_NEAR(volume / expected, 1.0, 0.02);
    EXPECT_NEAR(meanU, expectedMean, 0.01 * expectedMean);
    EXPECT_LT(worst, 0.05);
}

TEST(Fab, RotatingMaterialFluxIsItsTranslationTimesTheSphereShadow)
{
    // v = V + omega x (x - c) on a static sphere about c: the rotation is tangent to the sphere,
    // so the flux is |V| pi R^2 whatever omega; the emitted liquid carries the rotation.
    const double R = 0.15, T = 0.5;
    const Vec3d c(0.45, 0.5, 0.5), V(1.0, 0.0, 0.0), omega(0.0, 2.0, 3.0);
    SimulationParams params = testscenes::boxParams({64, 32, 32}, 1.0 / 32);
    params.gravity = Vec3d(0.0);
    Simulation sim(params, {}, {staticFab("spinning", makeSphere(c, R), fab::makeRigidVelocity(V, omega, c))});
    size_t seeded = 0, deleted = 0;
    for (const FrameReport& f : testscenes::runFor(sim, T)) {
        seeded += f.fabCounts[0].seeded;
        deleted += f.fabCounts[0].deleted;
    }
    const double particleVolume = std::pow(params.grid.dx, 3) / params.seeding.particlesPerCell;
    const double expected = length(V) * kPi * R * R * T;
    const double emitted = double(seeded) * particleVolume, net = double(seeded - deleted) * particleVolume;
    std::printf("spinning source sphere: emitted %.5f m^3 (net of re-entries %.5f), expected %.5f (%+.2f%%)\n", emitted, net,
                expected, 100 * (net / expected - 1));
    EXPECT_NEAR(net / expected, 1.0, 0.02);
}

TEST(Fab, DampingRelaxesTowardTheMaterialAtItsStrength)
{
    // A blob at rest next to a FAB slab whose material slides at 0.5 m/s along x, all within a
    // damping zone much wider than the blob (profile within 1.3% of 1): with no gravity and no
    // pressure, dv/dt = -k p (v - m) gives v = m (1 - e^{-k p t}) for each particle.
    const double k = 2.0, width = 20.0, T = 1.0;
    const Vec3d m(0.5, 0.0, 0.0);
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    params.gravity = Vec3d(0.0);
    fab::Fab slab = staticFab("slab", makeBox({-1, -1, -1}, {2, 2, 0.2}), fab::makeConstantVelocity(m));
    slab.damping = {width, k, fab::DampingProfile::Linear};
    Simulation sim(params, {}, {slab});
    sim.addLiquid(*makeSphere({0.3, 0.5, 0.45}, 0.1), Vec3d(0.0));
    testscenes::runFor(sim, T);
    double worst = 0, mean = 0;
    for (size_t p = 0; p < sim.particles().size(); ++p) {
        const double phi = sim.particles().position(p)[2] - 0.2;
        const double expected = m[0] * (1.0 - std::exp(-k * (1.0 - phi / width) * T));
        worst = std::max(worst, std::abs(sim.particles().velocity(p)[0] - expected));
        mean += sim.particles().velocity(p)[0];
    }
    mean /= double(sim.particles().size());
    std::printf("damping: mean u %.5f m/s after %.1f s, closed form %.5f; worst particle off by %.2e m/s\n", mean, T,
                m[0] * (1.0 - std::exp(-k * T)), worst);
    EXPECT_LT(worst, 0.01 * m[0]);
}

TEST(Fab, DampingBlendsApicAffineMatrixTowardTheMaterialGradient)
{
    // One damping step on particles with a known C, next to a FAB whose material spins (gradient
    // [omega]x): C' = C + (G - C)(1 - e^{-k p dt}) with p the profile at the particle.
    const double k = 3.0, width = 0.4, dt = 0.05;
    const Vec3d omega(0.5, -1.0, 2.0);
    fab::Fab slab = staticFab("slab", makeBox({-1, -1, -1}, {2, 2, 0.2}), fab::makeRigidVelocity(Vec3d(0.0), omega, {0.5, 0.5, 0.0}));
    slab.damping = {width, k, fab::DampingProfile::Smooth};
    Particles particles;
    particles.setHasAffine(true);
    Mat3d c0;
    for (int r = 0; r < 3; ++r)
        for (int col = 0; col < 3; ++col) c0.m[r][col] = 0.3 * r - 0.7 * col + 0.1;
    for (const double z : {0.25, 0.4, 0.55, 0.7}) particles.append({0.5, 0.5, z}, Vec3d(0.0), c0);
    GridSpec spec;
    spec.resolution = Vec3i(32);
    spec.dx = 1.0 / 32;
    fab::applyDamping(particles, {slab}, spec, 0.0, dt);
    const Mat3d g = crossMatrix(omega);
    double worst = 0;
    for (size_t p = 0; p < particles.size(); ++p) {
        const double phi = particles.position(p)[2] - 0.2, s = std::max(0.0, 1.0 - phi / width);
        const double blend = phi < width ? 1.0 - std::exp(-k * s * s * (3 - 2 * s) * dt) : 0.0;
        for (int r = 0; r < 3; ++r)
            for (int col = 0; col < 3; ++col)
                worst = std::max(worst, std::abs(particles.affine(p).m[r][col] - (c0.m[r][col] + (g.m[r][col] - c0.m[r][col]) * blend)));
    }
    EXPECT_LT(worst, std::ldexp(1.0, -22)); // C is stored in float: 4 ulps of |C| <= 1 /s
    EXPECT_EQ(particles.affine(3).m[0][1], double(float(c0.m[0][1]))); // beyond the zone: untouched
}

TEST(Fab, DampingDistanceFromTheCellCornersFollowsATurnedBox)
{
    // A cube turned 33 degrees about (2, -1, 3), material at rest, linear profile: one step's
    // blend b = 1 - e^{-k s dt}, s = 1 - phi / width, gives back the phi each particle was damped
    // with; it must match the exact distance of the turned cube (trilinear interpolation from
    // the corners of the particle's cell, fab::applyDamping) at two resolutions. Next to an
    // edge, where the distance curves with radius r, trilinear interpolation errs by about
    // dx^2 / (8 r): 0.19 cells at r = 0.02 m and 32^3, falling (in metres) as dx^2.
    const double k = 4.0, width = 0.25, dt = 0.01;
    const RigidMotion turn({Keyframe{0.0, {0.5, 0.5, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(2, -1, 3)), 33 * kPi / 180)}},
                           Vec3d(0.0));
    const MovingShape cube{makeBox(Vec3d(-0.2), Vec3d(0.2)), turn};
    const RigidBoundary exact(cube, 0.0);
    fab::Fab fab;
    fab.shape = fab::makeRigidFabShape(cube);
    fab.material = fab::makeConstantVelocity(Vec3d(0.0));
    fab.damping = {width, k, fab::DampingProfile::Linear};
    const auto worstError = [&](int n) {
        GridSpec spec;
        spec.resolution = Vec3i(n);
        spec.dx = 1.0 / n;
        Particles particles;
        uint32_t state = 12345;
        const auto next = [&] { return (state = state * 1664525u + 1013904223u) / 4294967296.0; };
        std::vector<double> phis;
        while (particles.size() < 4000) {
            const Vec3d x(next(), next(), next());
            const double phi = exact.signedDistance(x);
            if (phi < 0.02 || phi > 0.9 * width) continue; // within the zone, off the surface
            particles.append(x, Vec3d(1.0, 0.0, 0.0));
            phis.push_back(phi);
        }
        fab::applyDamping(particles, {fab}, spec, 0.0, dt);
        double worst = 0.0;
        for (size_t p = 0; p < particles.size(); ++p) {
            const double blend = 1.0 - particles.velocity(p)[0];
            const double s = -std::log(1.0 - blend) / (k * dt);
            worst = std::max(worst, std::abs(width * (1.0 - s) - phis[p]) / spec.dx);
        }
        return worst;
    };
    const double coarse = worstError(32), fine = worstError(64);
    std::printf("damping distance: worst error %.4f cells at 32^3, %.4f cells at 64^3\n", coarse, fine);
    EXPECT_LT(coarse, 0.25);
    EXPECT_LT(fine, 0.25);
    EXPECT_LT(fine / 64, 0.5 * coarse / 32); // in metres, falling faster than dx (0.34 measured)
}

TEST(Fab, NothingSurvivesOutsideTheKillBox)
{
    // A source stream runs out of the kill box: every particle that leaves it is deleted.
    SimulationParams params = testscenes::boxParams({64, 16, 16}, 1.0 / 32);
    params.gravity = Vec3d(0.0, 0.0, -2.0);
    const Aabb killBox{{0.0, 0.0, 0.1}, {1.2, 0.5, 0.5}};
    Simulation sim(params, {}, {staticFab("source", makeBox({0.1, 0.15, 0.25}, {0.3, 0.35, 0.45}), fab::makeConstantVelocity({1.5, 0, 0}))},
                   killBox);
    size_t killed = 0;
    for (int f = 0; f < 36; ++f) {
        const FrameReport r = sim.advanceFrame();
        size_t fabDeleted = 0;
        for (const fab::FabCounts& c : r.fabCounts) fabDeleted += c.deleted;
        killed += r.deleted - fabDeleted;
    }
    size_t outside = 0;
    for (const Vec3d& x : sim.particles().positions()) outside += !killBox.contains(x);
    std::printf("kill box: %zu particles killed, %zu outside after 1.5 s (%zu live)\n", killed, outside, sim.particles().size());
    EXPECT_GT(killed, 1000u);
    EXPECT_EQ(outside, 0u);
}

TEST(Fab, MaterialKeptByAShapeWhereItSlidesAlongAPlaneOnly)
{
    // FabShape::keepsMaterialNear, the seeding's skip: a cube at (0.75, 0.5, 0.5) moving along x
    // at s with material m. Near the middle of a face whose normal is across the motion
    // (dot(m - s, n) = 0) or against it (the leading face sweeps material in) nothing can
    // leave, nor at an edge or corner of such faces (Shape::localHalfSpaces); at the trailing
    // face, at its edges, or for a turning shape, the shape cannot say.
    const auto cube = [](double s, const Vec3d& m, bool turn) {
        fab::Fab f;
        const Quat end = turn ? Quat::fromAxisAngle({0, 0, 1}, 0.5) : Quat();
        f.shape = fab::makeRigidFabShape(
            {makeBox(Vec3d(-0.25), Vec3d(0.25)),
             RigidMotion({Keyframe{0.0, {0.75, 0.5, 0.5}, Quat()}, Keyframe{1.0, {0.75 + s, 0.5, 0.5}, end}}, Vec3d(0.0))});
        f.material = fab::makeConstantVelocity(m);
        return f;
    };
    const double t0 = 0.2, t1 = 0.2 + 1.0 / 96, r = 0.05;
    const auto keeps = [&](const fab::Fab& f, const Vec3d& x) {
        const fab::FabShape::Ball ball{x, r};
        uint8_t kept = 0;
        f.shape->keepsMaterialNear(*f.material, {&ball, 1}, t0, t1, {&kept, 1});
        return kept == 1;
    };
    const fab::Fab still = cube(1.0, {0, 0, 0}, false);
    const Vec3d centre(0.95, 0.5, 0.5); // the cube's centre at t0
    EXPECT_TRUE(keeps(still, centre + Vec3d(0, 0, 0.25)));   // top: slides along it
    EXPECT_TRUE(keeps(still, centre + Vec3d(0, -0.25, 0)));  // side
    EXPECT_TRUE(keeps(still, centre));                        // deep inside
    EXPECT_TRUE(keeps(still, centre + Vec3d(0, 0, 0.6)));    // far outside
    EXPECT_FALSE(keeps(still, centre + Vec3d(-0.25, 0, 0))); // trailing face: the material is left behind
    EXPECT_TRUE(keeps(still, centre + Vec3d(0.25, 0, 0)));   // leading face: it sweeps material in
    EXPECT_TRUE(keeps(still, centre + Vec3d(0, 0.25, 0.25)));     // an edge along the motion
    EXPECT_TRUE(keeps(still, centre + Vec3d(0.25, 0.25, 0.25)));  // a leading corner
    EXPECT_FALSE(keeps(still, centre + Vec3d(-0.25, 0, 0.25)));   // the trailing face's edge
    EXPECT_FALSE(keeps(still, centre + Vec3d(-0.25, 0.25, 0.25))); // a trailing corner
    // A source: material along +y leaves through the +y face only.
    const fab::Fab source = cube(0.0, {0, 1, 0}, false);
    const Vec3d home(0.75, 0.5, 0.5);
    EXPECT_FALSE(keeps(source, home + Vec3d(0, 0.25, 0)));
    EXPECT_TRUE(keeps(source, home + Vec3d(0, -0.25, 0)));
    EXPECT_TRUE(keeps(source, home + Vec3d(0, 0, 0.25)));
    EXPECT_TRUE(keeps(source, home + Vec3d(0, -0.25, 0.25)));  // the edge of two faces it does not leave
    EXPECT_FALSE(keeps(source, home + Vec3d(0, 0.25, 0.25)));  // an edge of the face it leaves
    // Turning: a point's frame velocity depends on where it is, so the shape claims nothing.
    const fab::Fab turning = cube(1.0, {0, 0, 0}, true);
    EXPECT_FALSE(keeps(turning, centre + Vec3d(0, 0, 0.25)));
    EXPECT_FALSE(keeps(turning, centre));
    // A material too fast for the ball: no claim.
    EXPECT_FALSE(keeps(cube(0.0, {0, 0, 20}, false), home));
}

TEST(Fab, SeedingSkipLeavesTheEmittedParticlesAsTheyWere)
{
    // A box turned about a general axis (held turned) moving along a diagonal, its material fast
    // along another, seeded at 2 and 8 particles per cell (a non-cube count shifts candidates up
    // to a stratum past their cell): with and without FabShape::keepsMaterialNear, the same
    // particles after 12 steps.
    const Quat turn = Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 0.6);
    for (const int perCell : {2, 8}) {
        const auto run = [&](bool shortcuts) {
            SimulationParams params = testscenes::boxParams({48, 48, 48}, 1.0 / 48);
            params.gravity = Vec3d(0.0);
            params.seeding.particlesPerCell = perCell;
            fab::Fab box;
            box.shape = fab::makeRigidFabShape({makeBox(Vec3d(-0.3), Vec3d(0.3)),
                                                RigidMotion({Keyframe{0.0, {0.5, 0.5, 0.5}, turn},
                                                             Keyframe{1.0, {0.9, 0.7, 0.5}, turn}},
                                                            Vec3d(0.0))});
            if (!shortcuts) box.shape = std::make_shared<testscenes::WithoutSeedingShortcuts>(box.shape);
            box.material = fab::makeConstantVelocity({1.5, -0.8, 1.1});
            Simulation sim(params, {}, {box});
            size_t temporaries = 0;
            for (int s = 0; s < 12; ++s) temporaries += sim.advance(1.0 / 120).fabs.temporary;
            return std::make_pair(std::move(sim), temporaries);
        };
        const auto [fast, fastTemporaries] = run(true);
        const auto [slow, slowTemporaries] = run(false);
        std::printf("%d per cell: %zu particles, candidates %zu (without the skip %zu)\n", perCell, fast.particles().size(),
                    fastTemporaries, slowTemporaries);
        EXPECT_LT(fastTemporaries, slowTemporaries); // the skip took tiles (the faces the material leaves behind)
        ASSERT_GT(fast.particles().size(), 1000u);
        ASSERT_EQ(fast.particles().size(), slow.particles().size()) << perCell << " per cell";
        for (size_t p = 0; p < fast.particles().size(); ++p)
            ASSERT_EQ(fast.particles().position(p), slow.particles().position(p)) << perCell << " per cell, particle " << p;
    }
}

TEST(Fab, DampingWithTheBandsSkipsOnlyCellsOutsideTheZone)
{
    // applyDamping given the FAB's band on the cell centres at t asks the distance only at the
    // corners of cells its bound leaves in the zone, and must give the same velocities and C
    // bit for bit as without it. A cube turned about a general axis, material spinning,
    // particles everywhere (inside, in the zone, beyond), a zone narrower than the band's exact
    // width (2 cells: there the cells' own distances decide) and one wider (8 cells: there the
    // band's tile bounds do).
    const RigidMotion turn({Keyframe{0.0, {0.5, 0.5, 0.5}, Quat::fromAxisAngle(normalized(Vec3d(2, -1, 3)), 33 * kPi / 180)}},
                           Vec3d(0.0));
    const MovingShape cube{makeBox(Vec3d(-0.2), Vec3d(0.2)), turn};
    GridSpec spec;
    spec.resolution = Vec3i(32);
    spec.dx = 1.0 / 32;
    fab::FabBand band;
    fab::Fab fab;
    fab.shape = fab::makeRigidFabShape(cube);
    fab.material = fab::makeRigidVelocity(Vec3d(0.1, -0.2, 0.05), Vec3d(0.5, -1.0, 2.0), {0.5, 0.5, 0.5});
    band.build(*fab.shape->at(0.0), spec, fab::FabBand::Lattice::CellCentres, {3 * spec.dx, 3 * spec.dx}, 0.0);
    const fab::FabBands bands{&band};
    Particles seeded;
    seeded.setHasAffine(true);
    uint32_t state = 777;
    const auto next = [&] { return (state = state * 1664525u + 1013904223u) / 4294967296.0; };
    for (int n = 0; n < 20000; ++n) {
        Mat3d c;
        for (int r = 0; r < 3; ++r)
            for (int q = 0; q < 3; ++q) c.m[r][q] = next() - 0.5;
        seeded.append({next(), next(), next()}, {next() - 0.5, next() - 0.5, next() - 0.5}, c);
    }
    for (const double cells : {2.0, 8.0}) {
        fab.damping = {cells * spec.dx, 6.0, fab::DampingProfile::Quadratic};
        Particles plain = seeded, banded = seeded;
        fab::DampingScratch plainScratch, bandedScratch;
        fab::applyDamping(plain, {fab}, spec, 0.0, 0.02, plainScratch);
        fab::applyDamping(banded, {fab}, spec, 0.0, 0.02, bandedScratch, &bands);
        size_t differ = 0, damped = 0;
        for (size_t p = 0; p < plain.size(); ++p) {
            const Vec3d v = plain.velocity(p);
            damped += v != seeded.velocity(p);
            bool same = v == banded.velocity(p);
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 3; ++q) same = same && plain.affine(p).m[r][q] == banded.affine(p).m[r][q];
            differ += !same;
        }
        size_t plainNodes = 0, bandedNodes = 0;
        for (size_t n = 0; n < plainScratch.needed.count(); ++n) {
            plainNodes += plainScratch.needed[n];
            bandedNodes += bandedScratch.needed[n];
        }
        std::printf("  zone %.0f cells: %zu of %zu particles damped, %zu differ; distances asked at %zu nodes with the "
                    "band, %zu without\n",
                    cells, damped, plain.size(), differ, bandedNodes, plainNodes);
        EXPECT_GT(damped, 1000u) << cells;
        EXPECT_EQ(differ, 0u) << cells;
        // The saving: most cells of a narrow zone's grid; a wide zone reaches past the band,
        // where the tiles' bounds are looser and fewer cells are left out.
        EXPECT_LT(double(bandedNodes), (cells < 3 ? 0.5 : 1.0) * double(plainNodes)) << cells;
    }
}
