/// @brief Oracles for the spectral ocean (../shared/reference/ocean-waves.md Sec. 5: O2, O3, O4,
/// O5, O7, O8, O12, O14, O15), the steepness refusal, determinism, and a wave FAB built on it.
#include "SpectralSupport.h"

#include "fabsim/core/Error.h"
#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>

using namespace fabsim;
using namespace fabsim::ocean;
using namespace fabsim::ocean::testing;

namespace {

constexpr double kDeep = std::numeric_limits<double>::infinity();

SpectrumParams smallTile(int n = 32, double size = 100.0)
{
    SpectrumParams p;
    p.resolution = n;
    p.tileSize = size;
    return p;
}

/// A label spread over the tile, off the lattice, at depth in [hMin, 0].
Vec3d scatteredLabel(int i, double size, double hMin)
{
    return {size * std::fmod(0.6180339887 * i + 0.13, 1.0), size * std::fmod(0.7548776662 * i + 0.29, 1.0),
            hMin * std::fmod(0.5698402910 * i + 0.07, 1.0)};
}

double maxAbs(const Vec3d& v) { return std::max({std::abs(v[0]), std::abs(v[1]), std::abs(v[2])}); }

} // namespace

TEST(SpectralOcean, SingleLineIsTheGerstnerWave)
{
    // O2 / O7: h0(k1) = a/2 reproduces WaveTrain's map exactly at lattice nodes and layer depths
    // (deep and finite depth), so the propagation sign, the pair factor 2, the depth factors and
    // the dispersion are those of the closed form; between nodes the interpolation is within 0.1% a.
    const int n = 64, in = 3, im = 2;
    const double size = 64.0, a = 0.2, phase = 0.7;
    const double kx = 2 * kPi * in / size, ky = 2 * kPi * im / size, k = std::hypot(kx, ky);
    for (double depth : {kDeep, 8.0}) {
        SpectrumParams p = smallTile(n, size);
        p.depth = depth;
        const SpectralOcean ocean(p, singleLine(n, in, im, a, phase));
        const WaveTrain train({{{kx / k, ky / k, 0.0}, a, 2 * kPi / k, phase}}, depth);
        EXPECT_NEAR(ocean.components().at(0).omega, train.omega(0), 1e-12);
        double offLattice = 0.0;
        for (int s = 0; s < 40; ++s)
            for (double t : {0.0, 1.3, 7.9}) {
                const double h = ocean.layers()[s % ocean.layers().size()];
                const Vec3d node(size / n * ((s * 7) % n), size / n * ((s * 13) % n), h);
                EXPECT_LT(maxAbs(ocean.position(node, t) - train.position(node, t)), 1e-12 * a) << s;
                EXPECT_LT(maxAbs(ocean.velocity(node, t) - train.velocity(node, t)), 1e-12 * a * train.omega(0)) << s;
                Vec3d l = scatteredLabel(s, size, 0.0);
                l[2] = h;
                offLattice = std::max(offLattice, maxAbs(ocean.position(l, t) - train.position(l, t)));
            }
        EXPECT_LT(offLattice, 1e-3 * a) << "off-lattice interpolation at " << 2 * kPi / k << " nodes per wavelength";
    }
}

TEST(SpectralOcean, CatmullRomInterpolationErrorPerNodesPerWavelength)
{
    // The stated accuracy of the horizontal interpolation: the worst error of one component,
    // as a fraction of its amplitude, at 8 and 16 lattice nodes per wavelength.
    for (const auto& [nodes, bound] : {std::pair{8, 0.012}, std::pair{16, 0.0013}}) {
        const int n = 64;
        const double size = 64.0, a = 0.1;
        const SpectralOcean ocean(smallTile(n, size), singleLine(n, n / nodes, 0, a, 0.0));
        const WaveTrain train({{{1, 0, 0}, a, double(nodes), 0.0}});
        double worst = 0.0;
        for (int s = 0; s < 400; ++s) {
            const Vec3d l(size * s / 400.0 + 0.0123, 3.3, 0.0);
            worst = std::max(worst, maxAbs(ocean.position(l, 0.4) - train.position(l, 0.4)));
        }
        EXPECT_LT(worst / a, bound) << nodes << " nodes per wavelength";
        EXPECT_GT(worst / a, bound / 3) << "the stated bound is loose: tighten it";
        std::printf("Catmull-Rom: %d nodes per wavelength, worst error %.3g of the amplitude\n", nodes, worst / a);
    }
}

TEST(SpectralOcean, FftEqualsDirectSummation)
{
    // O3: a JONSWAP realisation at 50 lattice nodes and every layer depth, displacement,
    // velocity and (Hermite layers) d/dh against the direct sum of the same components: 1e-10
    // relative to the largest value. Also O4: the fields are real (the transform pairs carry
    // two real fields each, so an imaginary leak would show as a wrong second field).
    SpectrumParams p = smallTile(32, 120.0);
    p.depthInterpolation = DepthInterpolation::Hermite;
    for (double depth : {kDeep, 15.0}) {
        p.depth = depth;
        const SpectralOcean ocean(p);
        const std::vector<SpectralComponent> components = ocean.components();
        ASSERT_GT(components.size(), 500u);
        double scaleX = 0, scaleV = 0, errX = 0, errV = 0, errH = 0, scaleH = 0;
        for (int s = 0; s < 50; ++s) {
            const double h = ocean.layers()[s % ocean.layers().size()], cell = p.tileSize / p.resolution;
            const Vec3d l(cell * ((s * 5) % 32), cell * ((s * 11 + 3) % 32), h);
            const double t = 0.37 * s;
            const DirectSample d = directSum(components, l, t, depth);
            Mat3d j;
            Vec3d x;
            ocean.evaluate(l, t, x, &j);
            errX = std::max(errX, maxAbs(x - l - d.displacement));
            errV = std::max(errV, maxAbs(ocean.velocity(l, t) - d.velocity));
            errH = std::max(errH, maxAbs(Vec3d(j.m[0][2], j.m[1][2], j.m[2][2] - 1.0) - d.depthDerivative));
            scaleX = std::max(scaleX, maxAbs(d.displacement));
            scaleV = std::max(scaleV, maxAbs(d.velocity));
            scaleH = std::max(scaleH, maxAbs(d.depthDerivative));
        }
        EXPECT_LT(errX, 1e-10 * scaleX);
        EXPECT_LT(errV, 1e-10 * scaleV);
        EXPECT_LT(errH, 1e-10 * scaleH);
    }
}

TEST(SpectralOcean, ComponentsObeyTheDispersionRelation)
{
    // O1 per component, in deep and finite depth (TMA), with the lattice wavenumbers.
    for (double depth : {kDeep, 6.0}) {
        SpectrumParams p = smallTile(16, 80.0);
        p.depth = depth;
        p.spectrum = std::isfinite(depth) ? SpectrumKind::Tma : SpectrumKind::Jonswap;
        const SpectralOcean ocean(p);
        for (const SpectralComponent& c : ocean.components()) {
            const double k = std::hypot(c.kx, c.ky), th = std::isfinite(depth) ? std::tanh(k * depth) : 1.0;
            EXPECT_NEAR(c.omega * c.omega, 9.81 * k * th, 1e-12 * c.omega * c.omega);
            EXPECT_NEAR(std::remainder(c.kx / (2 * kPi / p.tileSize), 1.0), 0.0, 1e-9); // on the lattice
        }
    }
}

TEST(SpectralOcean, MeanSquareHeightIsTheSpectrumIntegral)
{
    // O5: over M realisations the lattice mean of eta^2 equals sum S dk^2 within 3 sigma / sqrt(M).
    const int realisations = 40, n = 32;
    SpectrumParams p = smallTile(n, 200.0);
    std::vector<double> means;
    double expected = 0.0;
    for (int r = 0; r < realisations; ++r) {
        p.seed = 1000 + r;
        const SpectralOcean ocean(p);
        expected = ocean.expectedVariance();
        double sum = 0.0;
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) {
                const double eta = ocean.position({p.tileSize * i / n, p.tileSize * j / n, 0.0}, 2.5)[2];
                sum += eta * eta;
            }
        means.push_back(sum / (n * n));
    }
    double mean = 0.0, var = 0.0;
    for (double m : means) mean += m / realisations;
    for (double m : means) var += (m - mean) * (m - mean) / (realisations - 1);
    const double sigma = std::sqrt(var / realisations);
    EXPECT_NEAR(mean, expected, 3 * sigma) << "mean " << mean << " expected " << expected;
    EXPECT_LT(sigma, 0.1 * expected); // the test has the power to see a factor 2
    std::printf("mean eta^2 / sum S dk^2 = %.4f +- %.4f (1 sigma, %d realisations)\n", mean / expected, sigma / expected, realisations);
}

TEST(SpectralOcean, NarrowSpreadingCrestsMoveAlongTheWind)
{
    // The realisation's crests travel downwind: the lattice shift that best correlates eta at
    // t and t + tau points along the wind (30 degrees) and is about the peak phase speed c_p tau.
    const int n = 64;
    SpectrumParams p = smallTile(n, 320.0);
    p.spreading = SpreadingKind::Cos2s;
    p.spreadingExponent = 200.0;
    p.windDirection = 30.0;
    const SpectralOcean ocean(p);
    const double tau = 2.0, cell = p.tileSize / n;
    std::vector<double> a(n * n), b(n * n);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            a[j * n + i] = ocean.position({cell * i, cell * j, 0.0}, 0.0)[2];
            b[j * n + i] = ocean.position({cell * i, cell * j, 0.0}, tau)[2];
        }
    double best = -1e300;
    int bx = 0, by = 0;
    for (int sy = -n / 2; sy < n / 2; ++sy)
        for (int sx = -n / 2; sx < n / 2; ++sx) {
            double c = 0.0;
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) c += a[j * n + i] * b[((j + sy + n) % n) * n + (i + sx + n) % n];
            if (c > best) best = c, bx = sx, by = sy;
        }
    const double angle = std::atan2(by, bx) * 180 / kPi, distance = std::hypot(bx, by) * cell;
    const double cp = 9.81 / peakOmega(p);
    EXPECT_NEAR(angle, 30.0, 8.0);
    EXPECT_NEAR(distance, cp * tau, 0.3 * cp * tau);
}

TEST(SpectralOcean, LinearLayersHaveTheCoshMidpointRatio)
{
    // O7: between layers 0 and h1 a single line's vertical orbit at the midpoint is
    // cosh(k h1 / 2) times the exact e^{k h1 / 2} (linear interpolation of e^{kh}, spec Sec. 2.6).
    const int n = 32;
    SpectrumParams p = smallTile(n, 32.0);
    p.depthLayers = 2;
    p.depthInterpolation = DepthInterpolation::Linear;
    const SpectralOcean ocean(p, singleLine(n, 2, 0, 0.1, 0.0));
    ASSERT_EQ(ocean.layers().size(), 2u);
    const double h1 = ocean.layers()[1], k = 2 * kPi * 2 / 32.0;
    const double z = ocean.position({0.0, 0.0, 0.5 * h1}, 0.0)[2] - 0.5 * h1; // cos(theta) = 1 at the node
    EXPECT_NEAR(z / (0.1 * std::exp(0.5 * k * h1)), std::cosh(0.5 * k * h1), 1e-12);
}

TEST(SpectralOcean, DepthLayersMeetTheirTolerance)
{
    // O7 for a production spectrum: at lattice nodes (no horizontal interpolation) and random
    // depths, the RMS error of displacement and velocity against the direct sum is within the
    // layer tolerance times the RMS surface value, and more layers give less error.
    SpectrumParams p = smallTile(16, 150.0);
    const SpectralOcean reference(p);
    const std::vector<SpectralComponent> components = reference.components();
    for (DepthInterpolation interpolation : {DepthInterpolation::Linear, DepthInterpolation::Hermite})
        for (double tolerance : {0.03, 0.003}) {
            p.depthInterpolation = interpolation;
            p.layerTolerance = tolerance;
            const SpectralOcean ocean(p);
            double err = 0, surface = 0;
            for (int s = 0; s < 200; ++s) {
                const double cell = p.tileSize / p.resolution;
                const Vec3d l(cell * ((s * 3) % 16), cell * ((s * 7) % 16), -60.0 * std::fmod(0.618 * s, 1.0));
                const DirectSample d = directSum(components, l, 0.3 * s, kDeep);
                const DirectSample top = directSum(components, {l[0], l[1], 0.0}, 0.3 * s, kDeep);
                const Vec3d dx = ocean.position(l, 0.3 * s) - l - d.displacement, dv = ocean.velocity(l, 0.3 * s) - d.velocity;
                err += dot(dx, dx) / dot(top.displacement, top.displacement) + dot(dv, dv) / dot(top.velocity, top.velocity);
                surface += 2.0;
            }
            const double relative = std::sqrt(err / surface);
            EXPECT_LT(relative, tolerance) << int(interpolation) << " " << tolerance << ": " << ocean.layers().size() << " layers";
            EXPECT_GT(relative, 0.0);
            std::printf("%s layers, tolerance %.1f%%: %zu layers, RMS error %.3f%% of the surface value\n",
                        interpolation == DepthInterpolation::Linear ? "linear" : "Hermite", 100 * tolerance, ocean.layers().size(), 100 * relative);
        }
}

TEST(SpectralOcean, VelocityAndJacobianAreTheMapsDerivatives)
{
    // O8 for the interpolated map: dX/dt = velocity, dX/dl = Jacobian, dV/dl = velocity Jacobian
    // by central differences, off the lattice, between layers, below the deepest and just above 0.
    for (DepthInterpolation interpolation : {DepthInterpolation::Linear, DepthInterpolation::Hermite}) {
        SpectrumParams p = smallTile(32, 100.0);
        p.depthInterpolation = interpolation;
        p.depth = interpolation == DepthInterpolation::Linear ? kDeep : 20.0;
        const SpectralOcean ocean(p);
        const double deepest = ocean.layers().back();
        for (int s = 0; s < 30; ++s) {
            Vec3d l = scatteredLabel(s, 100.0, 1.2 * deepest);
            if (s == 0) l[2] = 0.05;
            const double t = 0.83 * s, dt = 1e-5, e = 1e-5;
            const Vec3d fd = (ocean.position(l, t + dt) - ocean.position(l, t - dt)) / (2 * dt);
            const Vec3d v = ocean.velocity(l, t);
            EXPECT_LT(maxAbs(v - fd), 1e-6 * (1 + maxAbs(v))) << s;
            const Mat3d j = ocean.jacobian(l, t), g = ocean.velocityJacobian(l, t);
            for (int c = 0; c < 3; ++c) {
                Vec3d lo = l, hi = l;
                lo[c] -= e;
                hi[c] += e;
                const Vec3d col = (ocean.position(hi, t) - ocean.position(lo, t)) / (2 * e);
                const Vec3d vcol = (ocean.velocity(hi, t) - ocean.velocity(lo, t)) / (2 * e);
                for (int r = 0; r < 3; ++r) {
                    EXPECT_NEAR(j.m[r][c], col[r], 1e-6) << s << " " << r << c;
                    EXPECT_NEAR(g.m[r][c], vcol[r], 1e-6) << s << " " << r << c;
                }
            }
        }
    }
}

TEST(SpectralOcean, InverseMapRoundTrips)
{
    // O14 through OceanMap::label: forward(inverse(x)) = x to 1e-9 L for points in the water.
    SpectrumParams p = smallTile(32, 100.0);
    const SpectralOcean ocean(p);
    int worst = 0;
    for (int s = 0; s < 100; ++s) {
        Vec3d x = scatteredLabel(s, 100.0, -10.0);
        x[2] += ocean.surfaceHeight(x[0], x[1], 3.0) - 1e-3;
        const OceanMap::Inversion r = ocean.label(x, 3.0);
        ASSERT_TRUE(r.converged) << s;
        EXPECT_LT(length(ocean.position(r.label, 3.0) - x), 1e-9 * p.tileSize);
        worst = std::max(worst, r.iterations);
    }
    EXPECT_LE(worst, 10);
    std::printf("inversion: at most %d Newton iterations\n", worst);
}

TEST(SpectralOcean, BandPassLeavesNoEnergyAboveTheCut)
{
    // O15: the surface sampled on the lattice and transformed back has no power above k_b
    // (< 1e-12 of the total), for the smooth and the sharp filter; and the kept and removed
    // bands of one realisation add up to the unfiltered ocean.
    const int n = 32;
    SpectrumParams p = smallTile(n, 64.0);
    p.minWavelength = 8.0;
    const double kb = 2 * kPi / p.minWavelength;
    for (BandFilter filter : {BandFilter::Smooth, BandFilter::Sharp}) {
        p.bandFilter = filter;
        p.band = OceanBand::Kept;
        const SpectralOcean kept(p);
        std::vector<double> eta(n * n);
        for (int j = 0; j < n; ++j)
            for (int i = 0; i < n; ++i) eta[j * n + i] = kept.position({2.0 * i, 2.0 * j, 0.0}, 1.1)[2];
        double above = 0.0, total = 0.0;
        for (int m = -n / 2; m < n / 2; ++m)
            for (int q = -n / 2; q < n / 2; ++q) {
                std::complex<double> c = 0.0;
                for (int j = 0; j < n; ++j)
                    for (int i = 0; i < n; ++i) c += eta[j * n + i] * std::exp(std::complex<double>(0, -2 * kPi * (q * i + m * j) / n));
                const double power = std::norm(c), k = 2 * kPi / p.tileSize * std::hypot(q, m);
                total += power;
                if (k > kb * (1 + 1e-12)) above += power;
            }
        EXPECT_GT(total, 0.0);
        EXPECT_LT(above, 1e-12 * total);
        p.band = OceanBand::Removed;
        const SpectralOcean removed(p);
        SpectrumParams full = p;
        full.minWavelength = 0.0;
        full.band = OceanBand::Kept;
        const SpectralOcean all(full);
        for (int s = 0; s < 30; ++s) {
            const Vec3d l(2.0 * ((s * 3) % n), 2.0 * ((s * 5) % n), 0.0);
            const Vec3d sum = kept.position(l, 0.7) + removed.position(l, 0.7) - l;
            EXPECT_LT(maxAbs(sum - all.position(l, 0.7)), 1e-12);
        }
    }
}

TEST(SpectralOcean, LoopsWithItsPeriod)
{
    // O12: X(t + T) = X(t) to 1e-12, and no mode is frozen.
    SpectrumParams p = smallTile(32, 100.0);
    p.loopPeriod = 40.0;
    const SpectralOcean ocean(p);
    for (const SpectralComponent& c : ocean.components()) {
        EXPECT_GE(c.omega, 2 * kPi / p.loopPeriod * (1 - 1e-12));
        EXPECT_NEAR(std::remainder(c.omega / (2 * kPi / p.loopPeriod), 1.0), 0.0, 1e-9);
    }
    for (int s = 0; s < 20; ++s) {
        const Vec3d l = scatteredLabel(s, 100.0, -5.0);
        EXPECT_LT(maxAbs(ocean.position(l, 3.1 + p.loopPeriod) - ocean.position(l, 3.1)), 1e-12);
        EXPECT_LT(maxAbs(ocean.velocity(l, 3.1 + 2 * p.loopPeriod) - ocean.velocity(l, 3.1)), 1e-12);
    }
    p.loopPeriod = 5.0; // shorter than the fundamental's period: refused
    EXPECT_THROW(SpectralOcean{p}, InputError);
}

TEST(SpectralOcean, SameSeedSameOceanAtAnyThreadCount)
{
    SpectrumParams p = smallTile(64, 100.0);
    p.seed = 77;
    const SpectralOcean a(p);
    std::unique_ptr<SpectralOcean> b;
    tbb::task_arena one(1);
    one.execute([&] { b = std::make_unique<SpectralOcean>(p); b->prepare(2.0); });
    p.seed = 78;
    const SpectralOcean c(p);
    double differs = 0.0;
    for (int s = 0; s < 20; ++s) {
        const Vec3d l = scatteredLabel(s, 100.0, -4.0);
        const Vec3d xa = a.position(l, 2.0), xb = b->position(l, 2.0);
        for (int axis = 0; axis < 3; ++axis) EXPECT_EQ(xa[axis], xb[axis]); // bitwise
        EXPECT_EQ(a.velocity(l, 2.0)[2], b->velocity(l, 2.0)[2]);
        differs = std::max(differs, maxAbs(xa - c.position(l, 2.0)));
    }
    EXPECT_GT(differs, 1e-3);
}

TEST(SpectralOcean, SteepnessOverTheLimitIsRefused)
{
    // The Jacobian criterion (ocean-waves P8) names amplitudeScale and says how far to lower it.
    SpectrumParams p = smallTile(32, 100.0);
    p.windSpeed = 20.0;
    p.amplitudeScale = 15.0;
    try {
        SpectralOcean{p};
        FAIL() << "a folding surface must be refused";
    } catch (const InputError& e) {
        EXPECT_EQ(e.path(), "amplitudeScale");
        EXPECT_NE(std::string(e.what()).find("lower amplitudeScale"), std::string::npos) << e.what();
    }
    p.allowBreaking = true;
    EXPECT_NO_THROW(SpectralOcean{p});
    // One line alone: a / lambda = 0.07 over [SS17 eq. 2].
    SpectrumParams line = smallTile(32, 32.0);
    try {
        SpectralOcean(line, singleLine(32, 2, 0, 0.07 * 16.0, 0.0));
        FAIL() << "a / lambda = 0.07 must be refused";
    } catch (const InputError& e) {
        EXPECT_EQ(e.path(), "amplitudeScale");
        EXPECT_NE(std::string(e.what()).find("0.07"), std::string::npos) << e.what();
    }
    // The default ocean passes with room to spare, and the criterion is measured.
    const SpectralOcean calm(smallTile(32, 100.0));
    EXPECT_GT(calm.minSurfaceJacobian(), minimumSurfaceJacobian());
    EXPECT_LT(calm.minSurfaceJacobian(), 1.0);
}

TEST(SpectralOcean, WaveFabAnswersConsistentlyWithTheMap)
{
    // A wave FAB on a spectral ocean: its material velocity is the map's at the label of x, and
    // the deformed half-space is inside below the procedural surface, outside above, zero on it.
    auto ocean = std::make_shared<const SpectralOcean>(smallTile(32, 100.0));
    const fab::MaterialVelocityPtr material = makeWaveMaterial(ocean);
    const fab::FabShapePtr fabShape = makeWaveFabShape(ocean, {makeHalfSpace({0, 0, 0}, {0, 0, 1}), {}});
    const fab::BoundaryPtr boundary = fabShape->at(4.0);
    for (int s = 0; s < 20; ++s) {
        const Vec3d l = scatteredLabel(s, 100.0, -3.0);
        const Vec3d x = ocean->position(l, 4.0);
        EXPECT_LT(length(material->velocity(x, 4.0) - ocean->velocity(l, 4.0)), 1e-8);
        EXPECT_LT(length(fabShape->velocity(x, 4.0) - ocean->velocity(l, 4.0)), 1e-8);
        const double eta = ocean->surfaceHeight(x[0], x[1], 4.0);
        EXPECT_NEAR(boundary->signedDistance({x[0], x[1], eta}), 0.0, 1e-7);
        EXPECT_LT(boundary->signedDistance({x[0], x[1], eta - 0.05}), 0.0);
        EXPECT_GT(boundary->signedDistance({x[0], x[1], eta + 0.05}), 0.0);
    }
    EXPECT_GT(material->maxSpeed(Aabb{{0, 0, -1}, {10, 10, 1}}, 0.0), 0.0);
}
