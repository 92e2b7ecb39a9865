/// @brief The inverse lattice (ocean/InverseLattice.h): labels, velocities and their gradients
/// interpolated to third order, against Newton's exact inverse, for waves off the grid axes, in
/// finite depth, for a spectrum, and the wave FABs that use it.
#include "fabsim/ocean/InverseLattice.h"
#include "fabsim/ocean/SpectralOcean.h"
#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

using namespace fabsim;
using namespace fabsim::ocean;

namespace {

StokesWave wave(double amplitude, double wavelength, double degrees, double phase = 0.0)
{
    const double r = degrees * kPi / 180.0;
    return {{std::cos(r), std::sin(r), 0.0}, amplitude, wavelength, phase};
}

/// The JONSWAP window's sea (docs/ocean.md), band-limited at 2 m.
std::shared_ptr<const SpectralOcean> jonswapWindowSea()
{
    SpectrumParams p;
    p.windSpeed = 5.0;
    p.fetch = 10000;
    p.windDirection = 20;
    p.tileSize = 32;
    p.resolution = 64;
    p.seed = 7;
    p.minWavelength = 2.0;
    return std::make_shared<const SpectralOcean>(p);
}

double maxAbs(const Vec3d& v) { return std::max({std::abs(v[0]), std::abs(v[1]), std::abs(v[2])}); }
double maxAbs(const Mat3d& m)
{
    double r = 0.0;
    for (int i = 0; i < 3; ++i) r = std::max(r, maxAbs(m.row(i)));
    return r;
}

/// The largest lattice errors of label, d label / d x, velocity and d v / d x over random points
/// of `region` (points the lattice does not answer are skipped and counted).
struct Errors {
    double label = 0, inverseJacobian = 0, velocity = 0, gradient = 0;
    int answered = 0, velocities = 0;
};

Errors measure(const OceanMapPtr& ocean, double t, const Aabb& region, double spacing, int points, uint64_t seed)
{
    const InverseLattice lattice(ocean, t, region.expanded(spacing), spacing);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Errors e;
    for (int n = 0; n < points; ++n) {
        Vec3d x;
        for (int a = 0; a < 3; ++a) x[a] = region.min[a] + u(rng) * (region.max[a] - region.min[a]);
        const OceanMap::Inversion r = ocean->label(x, t);
        if (!r.converged) continue;
        Vec3d l, v;
        Mat3d jinv, g;
        if (lattice.label(x, l, &jinv)) {
            ++e.answered;
            e.label = std::max(e.label, maxAbs(l - r.label));
            Mat3d product = r.jacobian * jinv; // identity where exact
            for (int i = 0; i < 3; ++i) product.m[i][i] -= 1.0;
            e.inverseJacobian = std::max(e.inverseJacobian, maxAbs(product));
        }
        if (lattice.velocity(x, v, &g)) {
            ++e.velocities;
            Vec3d lc = r.label;
            lc[2] = std::min(lc[2], 0.0);
            e.velocity = std::max(e.velocity, maxAbs(v - ocean->velocity(lc, t)));
            const Mat3d exact = makeWaveMaterial(ocean)->gradient(x, t, 1e-4);
            for (int i = 0; i < 3; ++i) e.gradient = std::max(e.gradient, maxAbs(g.row(i) - exact.row(i)));
        }
    }
    return e;
}

} // namespace

TEST(InverseLattice, LabelsAndVelocitiesConvergeAtThirdOrderOffTheAxes)
{
    // One Gerstner wave at 30 degrees, a = 0.05 m, lambda = 2 m (ka = 0.157), in 3 m of water,
    // sampled in the water and up to 0.25 m above it at H = lambda / 8 and lambda / 16 (the map
    // continues to first order above the surface, WaveTrain.h).
    const double a = 0.05, lambda = 2.0, k = 2 * kPi / lambda, omega = dispersionOmega(k, 3.0, 9.81);
    const auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(a, lambda, 30.0, 0.4)}, 3.0);
    // The order is measured under z = -0.5 m (near the surface a coarse cell's top nodes sit
    // higher than a fine one's, and the map is only C1 across the surface, so the two max-norms
    // compare different places); the errors near and above the surface are bounded separately.
    const Aabb region{{-1.3, -0.7, -1.5}, {1.9, 2.2, -0.5}};
    const Errors coarse = measure(train, 0.37, region, lambda / 8, 4000, 1);
    const Errors fine = measure(train, 0.37, region, lambda / 16, 4000, 1);
    const Errors air = measure(train, 0.37, {{-1.3, -0.7, -0.05}, {1.9, 2.2, 0.25}}, lambda / 8, 4000, 1);
    std::printf("near and above the surface: %d labels answered, error %.3g m\n", air.answered, air.label);
    EXPECT_LT(air.label, 0.02 * a); // 1.1% of a measured (1.8% when the map continued as e^{kh}, toward its fold)
    EXPECT_EQ(air.answered, 4000);  // up to 2.5 / k = 0.80 m (951 answered under ln 2 / k, e^{kh}'s cap)
    // Cells across the surface (velocities) are left to the exact velocity at the lattice's label.
    std::printf("answered %d labels, %d velocities of 4000 points\n", coarse.answered, coarse.velocities);
    ASSERT_GT(coarse.answered, 3300);
    ASSERT_GT(coarse.velocities, 2800);
    // The bound of InverseLattice.h: |s (1 - s) (2 s - 1)| / 12 (k H)^3 a <= 0.0039 a at H = lambda / 8.
    const double bound = 0.00802 * std::pow(k * lambda / 8, 3) * a;
    std::printf("label error %.3g m (bound %.3g) at lambda/8, %.3g at lambda/16: order %.2f; velocity %.3g, %.3g m/s "
                "(a omega %.3g); d l / d x %.3g, %.3g; d v / d x %.3g, %.3g 1/s\n",
                coarse.label, bound, fine.label, std::log2(coarse.label / fine.label), coarse.velocity, fine.velocity,
                a * omega, coarse.inverseJacobian, fine.inverseJacobian, coarse.gradient, fine.gradient);
    EXPECT_LT(coarse.label, bound);
    EXPECT_GT(coarse.label, 0.1 * bound); // the bound is the error's size, not a loose cap
    EXPECT_GT(std::log2(coarse.label / fine.label), 2.6);
    EXPECT_LT(coarse.velocity, 0.00802 * std::pow(k * lambda / 8, 3) * a * omega);
    EXPECT_GT(std::log2(coarse.velocity / fine.velocity), 2.6);
    // The gradients are trilinear means of exact corner values: second order.
    EXPECT_LT(coarse.inverseJacobian, 0.02);
    EXPECT_GT(std::log2(coarse.inverseJacobian / fine.inverseJacobian), 1.8);
    EXPECT_GT(std::log2(coarse.gradient / fine.gradient), 1.8);
}

TEST(InverseLattice, ASpectrumsLabelsStayWithinTheBoundOfItsShortestWave)
{
    // The JONSWAP window's sea (docs/ocean.md), band-limited at 2 m, at the spacing the scene picks.
    const auto sea = jonswapWindowSea();
    const double spacing = inverseLatticeSpacing(*sea, 0.125);
    EXPECT_NEAR(spacing, std::min(0.25, 2.0 * kPi / sea->maxWavenumber() / 8), 1e-12);
    const Errors e = measure(sea, 1.3, {{0.2, 0.4, -2.5}, {7.8, 7.6, 0.0}}, spacing, 3000, 2);
    const Errors above = measure(sea, 1.3, {{0.2, 0.4, 0.0}, {7.8, 7.6, 0.3}}, spacing, 3000, 2);
    ASSERT_GT(e.answered, 2900);
    // Each component errs by at most 0.39% of its amplitude (kH <= pi / 4): under 0.4% of their sum.
    std::printf("spectrum: spacing %.3f m, label error %.3g m under z = 0, %.3g m above (sum of amplitudes %.3g m), "
                "velocity %.3g m/s\n", spacing, e.label, above.label, sea->displacementBound(), e.velocity);
    EXPECT_LT(e.label, 0.004 * sea->displacementBound());
    EXPECT_LT(e.label, 0.005 * 0.125); // measured 0.0035 cells (0.43 mm) at dx = 0.125 m
    EXPECT_LT(above.label, 0.005 * 0.125);
    // A spectrum continues its map linearly above h = 0 (OceanMap::latticeHeight), so the
    // lattice answers labels up to 2.5 / k_max = 0.8 m above still water (an e^{kh}
    // continuation's cap, ln 2 / k_max, would be 0.22 m): every point up to 0.2 m above it (a
    // label over the deepest trough, 0.35 m, plus a lattice cell's height), and most up to 0.7 m.
    EXPECT_NEAR(sea->latticeHeight(), kLinearContinuationHeight / sea->maxWavenumber(), 1e-12);
    const Errors low = measure(sea, 1.3, {{0.2, 0.4, 0.0}, {7.8, 7.6, 0.2}}, spacing, 3000, 3);
    const Errors high = measure(sea, 1.3, {{0.2, 0.4, 0.2}, {7.8, 7.6, 0.7}}, spacing, 3000, 3);
    std::printf("spectrum above still water: %d of 3000 labels answered up to 0.2 m, error %.3g m; %d to 0.7 m, %.3g m\n",
                low.answered, low.label, high.answered, high.label);
    EXPECT_EQ(low.answered, 3000); // about 800 at ln 2 / k_max (measured)
    EXPECT_LT(low.label, 0.005 * 0.125);
    EXPECT_GT(high.answered, 1800); // 2318 measured
    EXPECT_LT(high.label, 0.01 * 0.125); // 0.0055 cells measured
    const Errors higher = measure(sea, 1.3, {{0.2, 0.4, 1.2}, {7.8, 7.6, 1.4}}, spacing, 1000, 4);
    EXPECT_LT(higher.answered, 200); // labels above 0.8 m are left to Newton
}

TEST(InverseLattice, AWaveMaterialsBatchAnswersAsItsPointQueriesAcrossTheSurface)
{
    // The stages ask the closed faces' and damped particles' velocities in batches and the
    // seeded particles' one by one: both take the lattice's velocity where it answers, else
    // (a cell across the surface) the exact velocity at the lattice's label, else Newton.
    const auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.06, 2.0, 35.0, 0.3), wave(0.03, 1.3, -50.0)});
    const auto cache = std::make_shared<const InverseCache>(train, Aabb{{0, 0, -2}, {4, 4, 0.5}}, 0.25);
    const fab::MaterialVelocityPtr cached = makeWaveMaterial(train, MaterialDepth::Orbital, cache),
                                   exact = makeWaveMaterial(train);
    const double t = 0.41;
    const auto lattice = cache->at(t);
    std::mt19937_64 rng(9);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<Vec3d> xs;
    for (int n = 0; n < 4000; ++n) xs.push_back({0.3 + 3.4 * u(rng), 0.3 + 3.4 * u(rng), -0.15 + 0.3 * u(rng)}); // across the surface
    std::vector<Vec3d> v(xs.size());
    std::vector<Mat3d> g(xs.size());
    cached->sample(xs, t, v, g, 1e-4);
    int acrossTheSurface = 0;
    double error = 0.0;
    std::vector<double> gradientErrors;
    for (size_t n = 0; n < xs.size(); ++n) {
        const Vec3d pv = cached->velocity(xs[n], t);
        const Mat3d pg = cached->gradient(xs[n], t, 1e-4);
        for (int i = 0; i < 3; ++i) {
            EXPECT_EQ(v[n][i], pv[i]) << n;
            for (int j = 0; j < 3; ++j) EXPECT_EQ(g[n].m[i][j], pg.m[i][j]) << n;
        }
        Vec3d lv, l;
        if (lattice->velocity(xs[n], lv) || !lattice->label(xs[n], l)) continue;
        ++acrossTheSurface;
        error = std::max(error, maxAbs(v[n] - exact->velocity(xs[n], t)));
        // Newton's gradient jumps where its label crosses h = 0 (the clamp): compare the points
        // whose interpolated label lies on the same side as the exact one.
        const OceanMap::Inversion r = train->label(xs[n], t);
        if (r.converged && (l[2] > 0.0) == (r.label[2] > 0.0)) {
            const Mat3d e = exact->gradient(xs[n], t, 1e-4);
            double worst = 0.0;
            for (int i = 0; i < 3; ++i) worst = std::max(worst, maxAbs(g[n].row(i) - e.row(i)));
            gradientErrors.push_back(worst);
        }
    }
    std::sort(gradientErrors.begin(), gradientErrors.end());
    const double gradient99 = gradientErrors.empty() ? 0.0 : gradientErrors[gradientErrors.size() * 99 / 100];
    std::printf("%d of %zu points across the surface from the lattice's label; velocity within %.3g m/s of Newton's, "
                "gradient within %.3g 1/s at 99%% of %zu\n",
                acrossTheSurface, xs.size(), error, gradient99, gradientErrors.size());
    EXPECT_GT(acrossTheSurface, 800);
    // The label's bound (InverseLattice.h) for each wave at H = 0.25 m, at a node up to a lattice
    // cell above the surface (e^{kH}), times omega, twice (the slope's share, as for the cached
    // material below): 0.025 m/s; 0.007-0.010 m/s measured over seeds.
    double bound = 0.0;
    for (const auto& [a, lambda] : {std::pair{0.06, 2.0}, std::pair{0.03, 1.3}}) {
        const double k = 2 * kPi / lambda, kh = k * 0.25;
        bound += 0.00802 * kh * kh * kh * a * std::exp(kh) * dispersionOmega(k, std::numeric_limits<double>::infinity(), 9.81);
    }
    EXPECT_LT(error, 2 * bound);
    // G = (d v / d l) J^{-1} with J^{-1} interpolated (second order), the h column dropped above
    // the surface: the waves' a omega k is about 1 / s each.
    EXPECT_LT(gradient99, 0.3);
}

TEST(InverseLattice, AnswersOnlyWhereItsInterpolationHolds)
{
    const auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.05, 2.0, 0.0)});
    // Nodes every 0.1 m from z = -1 to 1.2; the crest (+0.05 m) is at x = 0, the trough at x = 1.
    const InverseLattice lattice(train, 0.0, {{0, 0, -1}, {2, 2, 1.2}}, 0.1);
    Vec3d l, v;
    EXPECT_FALSE(lattice.label({-0.1, 1.0, -0.5}, l));    // outside its region
    EXPECT_FALSE(lattice.velocity({0.05, 1.0, 0.02}, v)); // a cell across the surface (the crest's nodes at z = 0 are under it)
    EXPECT_TRUE(lattice.label({0.05, 1.0, 0.02}, l));     // the label needs no clamp
    EXPECT_TRUE(lattice.velocity({1.0, 1.0, -0.6}, v));
    EXPECT_TRUE(lattice.velocity({1.05, 1.0, 0.05}, v));  // above the trough: the surface's velocity
    EXPECT_TRUE(lattice.label({1.05, 1.0, 0.45}, l));     // the map continues linearly above h = 0 ...
    EXPECT_FALSE(lattice.label({1.05, 1.0, 0.9}, l));     // ... up to labels 2.5 / k = 0.80 m above it
    // Lazy: a label query fills one tile's labels, no velocities.
    const InverseLattice lazy(train, 0.0, {{0, 0, -1}, {2, 2, 0.2}}, 0.25);
    EXPECT_TRUE(lazy.label({0.3, 0.3, -0.7}, l));
    EXPECT_EQ(lazy.labelNodes(), 64u);
    EXPECT_EQ(lazy.velocityNodes(), 0u);
}

TEST(InverseLattice, ValuesDoNotDependOnThreadsOrTheOrderOfQueries)
{
    const auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.04, 1.5, 63.0, 1.1)});
    const Aabb region{{0, 0, -1}, {3, 3, 0.3}};
    const InverseLattice serial(train, 0.2, region, 0.2), parallel(train, 0.2, region, 0.2);
    std::vector<Vec3d> xs;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int n = 0; n < 20000; ++n) xs.push_back({3 * u(rng), 3 * u(rng), -1 + 1.2 * u(rng)});
    std::vector<Vec3d> a(xs.size()), b(xs.size()), va(xs.size()), vb(xs.size());
    std::vector<uint8_t> answeredA(xs.size()), answeredB(xs.size());
    for (size_t n = xs.size(); n-- > 0;) { // backwards, one thread
        answeredA[n] = serial.label(xs[n], a[n]);
        serial.velocity(xs[n], va[n]);
    }
    tbb::parallel_for(size_t(0), xs.size(), [&](size_t n) { // forwards, racing to fill the tiles
        answeredB[n] = parallel.label(xs[n], b[n]);
        parallel.velocity(xs[n], vb[n]);
    });
    size_t answered = 0;
    for (size_t n = 0; n < xs.size(); ++n) {
        ASSERT_EQ(answeredA[n], answeredB[n]);
        if (!answeredA[n]) continue;
        ++answered;
        for (int c = 0; c < 3; ++c) {
            ASSERT_EQ(a[n][c], b[n][c]);
            ASSERT_EQ(va[n][c], vb[n][c]);
        }
    }
    EXPECT_EQ(answered, xs.size()); // all up to 0.3 m above still water (16,999 under ln 2 / k, e^{kh}'s cap)
    EXPECT_EQ(serial.labelNodes(), parallel.labelNodes());
}

TEST(InverseLattice, CacheKeepsTheLastTimesAndMaterialsUseThemOnlyWhereAShapeMadeOne)
{
    const auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.05, 2.0, 45.0)});
    const auto cache = std::make_shared<const InverseCache>(train, Aabb{{0, 0, -2}, {4, 4, 0.5}}, 0.25);
    const auto first = cache->at(0.1);
    EXPECT_EQ(cache->at(0.1), first);
    EXPECT_EQ(cache->find(0.1), first.get()); // this thread's hint now holds it
    for (size_t n = 1; n <= InverseCache::kTimes; ++n) cache->at(0.1 + 0.01 * double(n));
    EXPECT_EQ(cache->find(0.1), nullptr); // dropped: the hint sees the cache's generation change
    EXPECT_NE(cache->at(0.1), first);     // and it is made afresh
    // Least recently *used* is dropped: a lattice asked for between the makes stays.
    const auto kept = cache->at(2.0);
    for (size_t n = 1; n <= InverseCache::kTimes; ++n) {
        cache->at(3.0 + 0.01 * double(n));
        EXPECT_EQ(cache->held(2.0), kept) << n;
    }

    // A wave FAB with the cache against one without: the same shape and material within the bound.
    const MovingShape label{makeBox({0.5, 0.5, -1.5}, {3.5, 3.5, 0.0}), {}};
    const fab::FabShapePtr exactShape = makeWaveFabShape(train, label), cachedShape = makeWaveFabShape(train, label, cache);
    const fab::MaterialVelocityPtr exactMaterial = makeWaveMaterial(train),
                                   cachedMaterial = makeWaveMaterial(train, MaterialDepth::Orbital, cache);
    const double t = 0.77;
    const double k = kPi, bound = 0.00802 * std::pow(k * 0.25, 3) * 0.05;
    EXPECT_EQ(cache->find(t), nullptr);
    const Vec3d probe(1.3, 2.1, -0.4);
    EXPECT_EQ(cachedMaterial->velocity(probe, t)[0], exactMaterial->velocity(probe, t)[0]); // no lattice at t yet
    const fab::BoundaryPtr exact = exactShape->at(t), cached = cachedShape->at(t);
    (void)cached->bounds(); // bounds-only uses (the CFL's) make no lattice
    EXPECT_EQ(cache->find(t), nullptr);
    (void)cachedShape->sampleAt(t)->signedDistance(probe); // nor do the material set's sub-step samples
    EXPECT_EQ(cache->find(t), nullptr);
    (void)cachedShape->outputAt(t)->signedDistance(probe); // nor the output thread's shapes
    EXPECT_EQ(cache->find(t), nullptr);
    (void)cached->signedDistance(probe); // the stages' first query makes it
    ASSERT_NE(cache->find(t), nullptr);
    EXPECT_NE(cachedMaterial->velocity(probe, t)[0], exactMaterial->velocity(probe, t)[0]); // now interpolated
    EXPECT_EQ(cachedShape->sampleAt(t)->signedDistance(probe), cached->signedDistance(probe)); // and held
    std::mt19937_64 rng(4);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double distance = 0, relative = 0, velocity = 0;
    for (int n = 0; n < 2000; ++n) {
        const Vec3d x(0.2 + 3.6 * u(rng), 0.2 + 3.6 * u(rng), -1.9 + 2.2 * u(rng));
        const double d = exact->signedDistance(x), error = std::abs(cached->signedDistance(x) - d);
        if (std::abs(d) < 0.125) distance = std::max(distance, error); // within a grid cell (dx = H / 2) of the zero level
        relative = std::max(relative, error / std::max(std::abs(d), 0.125));
        velocity = std::max(velocity, maxAbs(cachedMaterial->velocity(x, t) - exactMaterial->velocity(x, t)));
        if (std::abs(exact->signedDistance(x)) > 2 * bound) {
            EXPECT_EQ(cached->signedDistance(x) < 0.0, exact->signedDistance(x) < 0.0);
        }
    }
    std::printf("wave FAB with the lattice: distance within %.3g m a grid cell from its zero level, %.3g of |d| beyond; "
                "velocity within %.3g m/s (label bound %.3g m)\n", distance, relative, velocity, bound);
    // The zero level moves by the label's error; away from it the first-order distance's
    // normalisation |J^{-T} grad d| takes J^{-1} interpolated (second order), a relative error.
    EXPECT_LT(distance, 0.01 * 0.125); // a hundredth of the grid cell the scene's spacing (2 dx) implies (0.005 measured)
    EXPECT_LT(relative, 0.05); // 2.2% measured, above the steep wave's surface
    // The velocity's bound is the label's times omega, and twice that where a cell across the
    // surface takes the exact velocity at the interpolated label (k a = 0.16 of slope on its error).
    EXPECT_LT(velocity, bound * dispersionOmega(k, std::numeric_limits<double>::infinity(), 9.81) * 2);
}

TEST(InverseLattice, AWaveShapesSideHasTheSignOfItsDistance)
{
    // The inside tests (deletion, ownership, ghosts) ask `sideOf`, which skips the distance's
    // normalisation and the exact Jacobian near the zero level: the same sign and zeros as
    // `signedDistance`, with the lattice and with Newton, at points crowded near the zero level.
    const auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.08, 2.0, 25.0, 0.2), wave(0.04, 1.4, -60.0)});
    const auto cache = std::make_shared<const InverseCache>(train, Aabb{{0, 0, -2}, {4, 4, 0.5}}, 0.25);
    const MovingShape label{makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({1.0, 1.2, -1.5}, {3.0, 2.8, 1.0})), {}};
    const double t = 0.63;
    const fab::BoundaryPtr withLattice = makeWaveFabShape(train, label, cache)->at(t), exact = makeWaveFabShape(train, label)->at(t);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int inside = 0, near = 0;
    for (int n = 0; n < 4000; ++n) {
        const Vec3d x(0.3 + 3.4 * u(rng), 0.3 + 3.4 * u(rng), -1.8 + 2.2 * u(rng));
        for (const fab::BoundaryPtr& shape : {withLattice, exact}) {
            const double d = shape->signedDistance(x), side = shape->sideOf(x);
            EXPECT_EQ(d < 0.0, side < 0.0) << n;
            EXPECT_EQ(d <= 0.0, side <= 0.0) << n;
            inside += d < 0.0;
            near += std::abs(d) < 0.25; // within a lattice cell: where the exact Jacobian is taken
        }
    }
    EXPECT_GT(inside, 2000);
    EXPECT_GT(near, 1000);
}

TEST(InverseLattice, AWaveShapesCheapBoundHasItsDistancesSignAndAtMostItsMagnitude)
{
    // DeformedShape::distanceBound answers deep in the water without inverting the map, for the
    // tiles of a FAB's band far from its surface. Wherever it answers it must have the sign of the
    // distance and at most its magnitude, with the lattice and with Newton: three waves off the
    // axes (sum k a = 0.44), a finite-depth swell, and a band-limited JONSWAP sea, under a label
    // window that is turned and moving.
    const std::vector<std::pair<const char*, OceanMapPtr>> oceans{
        {"three waves", std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.12, 4.0, 0.0), wave(0.06, 3.0, 60.0, 0.5),
                                                                                  wave(0.05, 2.5, -45.0, 1.3)})},
        {"swell over 2 m", std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.06, 2.0, 10.0)}, 2.0)},
        {"JONSWAP", jonswapWindowSea()}};
    const RigidMotion drift({Keyframe{0.0, {3.0, 3.0, 0.0}, Quat::fromAxisAngle({0, 0, 1}, 0.3)},
                             Keyframe{4.0, {5.0, 4.0, 0.0}, Quat::fromAxisAngle({0, 0, 1}, 0.9)}},
                            Vec3d(0.0));
    const MovingShape label{makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({-1.0, -0.8, -1.2}, {1.0, 0.8, 1.0})), drift};
    const Aabb region{{0, 0, -3}, {8, 8, 0.75}};
    for (const auto& [name, ocean] : oceans) {
        const auto cache = std::make_shared<const InverseCache>(ocean, region, inverseLatticeSpacing(*ocean, 0.125));
        const double t = 1.37;
        const fab::BoundaryPtr withLattice = makeWaveFabShape(ocean, label, cache)->at(t), exact = makeWaveFabShape(ocean, label)->at(t);
        std::mt19937_64 rng(5);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        int answered = 0, wrong = 0, points = 0;
        double tightest = 0.0;
        for (int n = 0; n < 3000; ++n) {
            const Vec3d x(0.5 + 7.0 * u(rng), 0.5 + 7.0 * u(rng), -1.95 + 2.65 * u(rng)); // above the swell's bed
            for (const fab::BoundaryPtr& shape : {withLattice, exact}) {
                ++points;
                const double b = shape->distanceBound(x);
                if (b == 0.0) continue;
                const double d = shape->signedDistance(x);
                ++answered;
                wrong += (b < 0.0) != (d < 0.0) || std::abs(b) > std::abs(d);
                tightest = std::max(tightest, std::abs(b) / std::abs(d));
            }
        }
        // The map's bounds per depth, which the cheap bound rests on: at labels with heights in
        // [low, high], at any time, |X - l| and |(J - I) v| for unit v stay within
        // boundsBetween(low, high) (the JONSWAP sea's are the bounds over the water, measured).
        int beyond = 0, bounded = 0, underBed = 0;
        for (int n = 0; n < 2000; ++n) {
            const double high = -2.0 * u(rng), low = high - 0.6 * u(rng);
            double displacement, slope;
            ocean->boundsBetween(low, high, displacement, slope);
            ASSERT_TRUE(std::isfinite(displacement)) << name; // no interval here reaches 2 m under the bed
            ++bounded;
            underBed += low < -2.0; // the swell's bed (the mirror's case)
            const Vec3d l(8.0 * u(rng), 8.0 * u(rng), low + (high - low) * u(rng));
            Vec3d at;
            Mat3d j;
            ocean->evaluate(l, 10.0 * u(rng), at, &j);
            beyond += length(at - l) > displacement;
            for (int m = 0; m < 8; ++m) {
                const Vec3d v = normalized(Vec3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
                beyond += length(j * v - v) > slope;
            }
        }
        EXPECT_EQ(beyond, 0) << name;
        EXPECT_EQ(bounded, 2000) << name;
        EXPECT_GT(underBed, 100) << name;
        std::printf("%s: a bound at %d of %d points, %d wrong, at most %.2f of the distance\n", name, answered, points, wrong,
                    tightest);
        EXPECT_EQ(wrong, 0) << name;
        EXPECT_GT(answered, points / 5) << name; // the deep water answers
        // A wave train's bounds decay with depth, so deep down the bound nears the distance; the
        // spectrum's slope bound is the one over the water (1 - s = 0.43 here).
        EXPECT_GT(tightest, std::string(name) == "JONSWAP" ? 0.4 : 0.9) << name;
    }
}
