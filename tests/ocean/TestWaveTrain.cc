/// @brief Oracles for the Stokes wave map (../shared/reference/ocean-waves.md Sec. 5: O1, O7,
/// O8, O9, O10, O11, O14), off the grid axes and in finite depth.
#include "fabsim/core/Error.h"
#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>

using namespace fabsim;
using namespace fabsim::ocean;

namespace {

constexpr double kDeep = std::numeric_limits<double>::infinity();

StokesWave wave(double amplitude, double wavelength, double degrees, double phase = 0.0)
{
    const double r = degrees * kPi / 180.0;
    return {{std::cos(r), std::sin(r), 0.0}, amplitude, wavelength, phase};
}

} // namespace

TEST(WaveTrain, DispersionMatchesClosedFormsAndLimits)
{
    // O1: omega^2 = g k tanh(k d); d omega / d k against a central difference.
    for (double depth : {0.05, 1.0, 10.0, kDeep})
        for (double k : {0.5, 2.0, 6.0}) {
            const double w = dispersionOmega(k, depth, 9.81);
            EXPECT_NEAR(w * w, 9.81 * k * (std::isfinite(depth) ? std::tanh(k * depth) : 1.0), 1e-12 * w * w);
            const double h = 1e-5 * k;
            const double fd = (dispersionOmega(k + h, depth, 9.81) - dispersionOmega(k - h, depth, 9.81)) / (2 * h);
            EXPECT_NEAR(dispersionSlope(k, depth, 9.81), fd, 1e-8 * std::abs(fd));
        }
    EXPECT_NEAR(dispersionOmega(1.0, 11.0, 9.81) / std::sqrt(9.81), 1.0, 1e-9);       // deep
    EXPECT_NEAR(dispersionOmega(1.0, 0.005, 9.81) / std::sqrt(9.81 * 0.005), 1.0, 1e-5); // shallow: k sqrt(g d)
}

TEST(WaveTrain, SteepnessOverTheLimitIsAnInputErrorWithTheNumbers)
{
    try {
        WaveTrain({wave(0.01, 1.0, 0.0), wave(0.07, 1.0, 30.0)});
        FAIL() << "a / lambda = 0.07 must be refused";
    } catch (const InputError& e) {
        EXPECT_EQ(e.path(), "waves[1].amplitude");
        EXPECT_NE(std::string(e.what()).find("0.0700"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("0.069"), std::string::npos) << e.what();
    } catch (...) {
        FAIL() << "wrong exception";
    }
    EXPECT_NO_THROW(WaveTrain({wave(0.07, 1.0, 0.0)}, kDeep, 9.81, true)); // breaking asked for
    EXPECT_THROW(WaveTrain({wave(0.01, -1.0, 0.0)}), InputError);
    EXPECT_THROW(WaveTrain({wave(0.01, 1.0, 0.0)}, -2.0), InputError);
}

TEST(WaveTrain, VelocityAndJacobianAreTheMapsDerivatives)
{
    // Three waves off the axes over finite depth: dX/dt and dX/dl against central differences,
    // in the water, just under the surface (the map is C1 there, not C2: a central difference
    // across h = 0 errs by its step) and in the air, where it continues to first order.
    const WaveTrain train({wave(0.03, 1.3, 20.0, 0.4), wave(0.02, 0.7, 115.0, 1.0), wave(0.01, 0.45, -60.0, 2.0)}, 0.8);
    for (const Vec3d l : {Vec3d(0.1, 0.2, -0.05), Vec3d(-1.3, 0.7, -0.4), Vec3d(2.0, -0.3, -1e-5), Vec3d(0.6, 1.1, 0.2)})
        for (double t : {0.0, 0.37, 3.1}) {
            const double dt = 1e-6;
            const Vec3d fd = (train.position(l, t + dt) - train.position(l, t - dt)) / (2 * dt);
            EXPECT_LT(length(train.velocity(l, t) - fd), 1e-8);
            const Mat3d j = train.jacobian(l, t);
            for (int c = 0; c < 3; ++c) {
                Vec3d lo = l, hi = l;
                lo[c] -= 1e-6;
                hi[c] += 1e-6;
                const Vec3d col = (train.position(hi, t) - train.position(lo, t)) / 2e-6;
                for (int r = 0; r < 3; ++r) EXPECT_NEAR(j.m[r][c], col[r], 1e-8);
            }
        }
}

namespace {

/// dX/dt, dX/dl and dV/dl of `train` against central differences at labels off the axes (in
/// water 0.3 m deep or more, just under the surface, and in the air),
/// returning the worst error of each (m/s, 1, 1/s).
std::array<double, 3> derivativeErrors(const WaveTrain& train)
{
    std::array<double, 3> worst{0, 0, 0};
    for (const Vec3d l : {Vec3d(0.1, 0.2, -0.05), Vec3d(-1.3, 0.7, -0.25), Vec3d(2.0, -0.3, -1e-5), Vec3d(0.6, 1.1, 0.2)})
        for (double t : {0.0, 0.37, 3.1}) {
            const double dt = 1e-6;
            const Vec3d fd = (train.position(l, t + dt) - train.position(l, t - dt)) / (2 * dt);
            worst[0] = std::max(worst[0], length(train.velocity(l, t) - fd));
            const Mat3d j = train.jacobian(l, t), g = train.velocityJacobian(l, t);
            for (int c = 0; c < 3; ++c) {
                Vec3d lo = l, hi = l;
                lo[c] -= 1e-6;
                hi[c] += 1e-6;
                const Vec3d col = (train.position(hi, t) - train.position(lo, t)) / 2e-6;
                const Vec3d vcol = (train.velocity(hi, t) - train.velocity(lo, t)) / 2e-6;
                for (int r = 0; r < 3; ++r) {
                    worst[1] = std::max(worst[1], std::abs(j.m[r][c] - col[r]));
                    worst[2] = std::max(worst[2], std::abs(g.m[r][c] - vcol[r]));
                }
            }
        }
    return worst;
}

/// The largest change over one long period of det dX/dl at labels from the surface down, for
/// the train's waves: what the superposition does to the volume of its material.
double volumeChange(const WaveTrain& train)
{
    double worst = 0.0;
    for (const Vec3d x0 : {Vec3d(0.3, -0.2, 0.0), Vec3d(-1.1, 0.8, 0.0)})
        for (double h : {0.0, -0.1, -0.25}) { // above the bed of the finite-depth case
            double lo = 1e30, hi = -1e30;
            for (double t = 0.0; t < 6.0; t += 0.01) {
                const double det = determinant(train.jacobian({x0[0], x0[1], h}, t));
                lo = std::min(lo, det);
                hi = std::max(hi, det);
            }
            worst = std::max(worst, hi - lo);
        }
    return worst;
}

} // namespace

TEST(WaveTrain, TheVolumeCorrectedSumKeepsItsMaterialsVolumeToSecondOrder)
{
    // Three waves off the axes, two of them one wavelength (the pair's equal-k integrals), in
    // deep water and over 0.3 m (k d = 0.94 and 1.45). The linear sum's det dX/dl changes in time by
    // O(k_i a_i k_j a_j); the corrected one by O((k a)^3) only: halving the amplitudes divides
    // the change by about 4 for the linear sum and by about 8 for the corrected one.
    const auto train = [](double scale, double depth, Superposition s) {
        return WaveTrain({wave(0.08 * scale, 2.0, 20.0, 0.4), wave(0.04 * scale, 1.3, 115.0, 1.0), wave(0.05 * scale, 2.0, -50.0, 2.0)},
                         depth, 9.81, false, s);
    };
    for (double depth : {kDeep, 0.3}) {
        // k a = 0.126, 0.097 and 0.079 (the deep_water_window example's are 0.19, 0.13, 0.13).
        const double linear = volumeChange(train(0.5, depth, Superposition::Linear));
        const double corrected = volumeChange(train(0.5, depth, Superposition::VolumeCorrected));
        const double linearHalf = volumeChange(train(0.25, depth, Superposition::Linear));
        const double correctedHalf = volumeChange(train(0.25, depth, Superposition::VolumeCorrected));
        std::printf("depth %g: det J changes by %.2e (linear) and %.2e (corrected); at half amplitude %.2e and %.2e\n", depth,
                    linear, corrected, linearHalf, correctedHalf);
        // What is left is third order: it falls 8x per halving (asserted below), and is 9% of
        // the linear sum's change here in deep water, 17% over the shallow bed (k d ~ 1).
        EXPECT_GT(linear, 0.03);
        EXPECT_LT(corrected, (std::isfinite(depth) ? 0.25 : 0.15) * linear);
        EXPECT_NEAR(linear / linearHalf, 4.0, 0.6);
        EXPECT_GT(corrected / correctedHalf, 6.5);
        // The derivatives the inverse, the FABs and the CFL bound read are the map's.
        const std::array<double, 3> e = derivativeErrors(train(1.0, depth, Superposition::VolumeCorrected));
        EXPECT_LT(e[0], 1e-8);
        EXPECT_LT(e[1], 1e-8);
        EXPECT_LT(e[2], 1e-7);
        // The bounds hold the correction: speed, displacement and slope over the water.
        const WaveTrain c = train(1.0, depth, Superposition::VolumeCorrected);
        double speed = 0.0, lift = 0.0, slope = 0.0;
        for (double t = 0.0; t < 6.0; t += 0.05)
            for (const Vec3d x0 : {Vec3d(0.3, -0.2, 0.0), Vec3d(-1.1, 0.8, 0.0), Vec3d(0.9, 2.1, 0.0)}) {
                speed = std::max(speed, length(c.velocity(x0, t)));
                lift = std::max(lift, length(c.position(x0, t) - x0));
                const Mat3d j = c.jacobian(x0, t);
                for (int r = 0; r < 3; ++r)
                    for (int q = 0; q < 3; ++q) slope = std::max(slope, std::abs(j.m[r][q] - (r == q ? 1.0 : 0.0)));
            }
        EXPECT_LE(speed, c.maxSpeed(0.0));
        EXPECT_LE(lift, c.displacementBound());
        EXPECT_LE(slope, c.slopeBound());
        EXPECT_GT(c.displacementBound(), train(1.0, depth, Superposition::Linear).displacementBound());
    }
    // Two collinear halves of one wave are that wave: their pair's difference-frequency term is
    // constant in time and is left alone (it lifted the surface by k a^2 / 4 when corrected).
    for (double depth : {kDeep, 0.3}) {
        const WaveTrain whole({wave(0.05, 1.0, 37.0, 0.3)}, depth, 9.81, false, Superposition::VolumeCorrected);
        const WaveTrain halves({wave(0.025, 1.0, 37.0, 0.3), wave(0.025, 1.0, 37.0, 0.3)}, depth, 9.81, false,
                               Superposition::VolumeCorrected);
        for (const Vec3d l : {Vec3d(0.3, -0.2, 0.0), Vec3d(-1.1, 0.8, -0.2)})
            for (double t : {0.0, 0.9}) {
                EXPECT_LT(length(whole.position(l, t) - halves.position(l, t)), 1e-14) << depth;
                EXPECT_LT(length(whole.velocity(l, t) - halves.velocity(l, t)), 1e-13) << depth;
            }
    }
    // One wave has no pair: the two sums are the same map, bit for bit.
    const WaveTrain one({wave(0.05, 1.0, 37.0)}, kDeep, 9.81, false, Superposition::VolumeCorrected);
    const WaveTrain oneLinear({wave(0.05, 1.0, 37.0)});
    EXPECT_EQ(one.position({0.3, -0.2, -0.1}, 0.7), oneLinear.position({0.3, -0.2, -0.1}, 0.7));
}

TEST(WaveTrain, DeepWaveJacobianIsConstantInTime)
{
    // O8: det dX/dl = 1 - (k a e^{kh})^2 for one deep wave, at every t (incompressible).
    const double a = 0.05, lambda = 1.0, k = 2 * kPi / lambda;
    const WaveTrain train({wave(a, lambda, 37.0)});
    for (double h : {0.0, -0.1, -0.5})
        for (double t : {0.0, 0.3, 1.7, 12.0}) {
            const double r = k * a * std::exp(k * h);
            EXPECT_NEAR(determinant(train.jacobian({0.3, -0.2, h}, t)), 1 - r * r, 1e-12);
        }
}

TEST(WaveTrain, FiniteDepthOrbitsHaveTheLinearSemiAxes)
{
    // O7 (finite depth): horizontal a cosh(k(h+d))/sinh(kd), vertical a sinh(k(h+d))/sinh(kd).
    const double a = 0.02, lambda = 2.0, k = 2 * kPi / lambda, d = 0.5;
    const WaveTrain train({wave(a, lambda, 0.0)}, d);
    for (double h : {0.0, -0.25, -0.5}) {
        double horizontal = 0, vertical = 0;
        const Vec3d l(0.3, 0.0, h);
        for (int s = 0; s < 400; ++s) {
            const Vec3d x = train.position(l, s * (2 * kPi / train.omega(0)) / 400) - l;
            horizontal = std::max(horizontal, std::abs(x[0]));
            vertical = std::max(vertical, std::abs(x[2]));
        }
        EXPECT_NEAR(horizontal, a * std::cosh(k * (h + d)) / std::sinh(k * d), 1e-6 * a);
        EXPECT_NEAR(vertical, a * std::sinh(k * (h + d)) / std::sinh(k * d), 1e-6 * a + 1e-15);
    }
}

TEST(WaveTrain, DisplacementAndSlopeBoundsHoldInShallowWater)
{
    // At k d = 1 a wave's horizontal excursion at the surface is a coth(k d) = 1.31 a: the map's
    // displacement and slope bounds (the CFL, the fold test, the bands' cheap bounds, the label
    // regions) must carry that factor, as its bounds per depth do. Sampled over labels at and
    // under the surface, and under the bed: one wave, whose excursion reaches the bound, and a plain and a
    // volume-corrected sum of two waves off the axes, which must stay within theirs.
    struct Case {
        const char* name;
        WaveTrain train;
    };
    const std::vector<Case> cases{
        {"one wave", WaveTrain({wave(0.05, 2.0 * kPi, 30.0)}, 1.0)},
        {"two waves", WaveTrain({wave(0.05, 2.0 * kPi, 30.0), wave(0.03, 4.0, -50.0, 0.7)}, 1.0, 9.81, false, Superposition::Linear)},
        {"two waves, volume-corrected",
         WaveTrain({wave(0.05, 2.0 * kPi, 30.0), wave(0.03, 4.0, -50.0, 0.7)}, 1.0, 9.81, false, Superposition::VolumeCorrected)}};
    double oneWaveReached = 0.0;
    for (const Case& c : cases) {
        std::mt19937_64 rng(3);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        double displacement = 0.0, slope = 0.0, perDepth = 0.0;
        for (int n = 0; n < 20000; ++n) {
            const Vec3d l(20.0 * u(rng), 20.0 * u(rng), n % 2 ? 0.0 : -1.5 * u(rng)); // the bed at -1 m
            Vec3d x;
            Mat3d j;
            c.train.evaluate(l, 0.37 + 3.0 * u(rng), x, &j);
            const Vec3d v = normalized(Vec3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
            displacement = std::max(displacement, length(x - l));
            slope = std::max(slope, length(j * v - v));
            double d, s;
            c.train.boundsBetween(l[2], l[2], d, s);
            perDepth = std::max({perDepth, length(x - l) / d, length(j * v - v) / s});
        }
        std::printf("%s, k d = 1: displacement %.4f m (bound %.4f, amplitudes %.4f), slope %.4f (bound %.4f), at most %.3f of "
                    "the bounds per depth\n",
                    c.name, displacement, c.train.displacementBound(), c.train.amplitudeSum(), slope, c.train.slopeBound(), perDepth);
        EXPECT_LE(displacement, c.train.displacementBound() * (1.0 + 1e-12)) << c.name; // one wave reaches it
        EXPECT_LE(slope, c.train.slopeBound() * (1.0 + 1e-12)) << c.name;
        EXPECT_LE(perDepth, 1.0 + 1e-12) << c.name;
        if (&c == &cases[0]) oneWaveReached = displacement;
    }
    // One wave's excursion reaches a coth(k d), past its amplitude: the bound is that, not a.
    const WaveTrain& one = cases[0].train;
    EXPECT_NEAR(one.displacementBound(), 0.05 / std::tanh(1.0), 1e-12);
    EXPECT_NEAR(one.slopeBound(), 0.05 / std::tanh(1.0), 1e-12);
    EXPECT_GT(oneWaveReached, 0.995 * one.displacementBound());
    EXPECT_GT(oneWaveReached, 1.25 * one.amplitudeSum());
    // Under the bed C grows again, evenly (the samples above reach 0.5 m under it); farther under
    // it than it lies deep there is no bound.
    double d, s;
    one.boundsBetween(-2.5, -0.5, d, s);
    EXPECT_TRUE(std::isinf(d) && std::isinf(s));
}

TEST(WaveTrain, InverseMapRoundTripsAndDetectsFolding)
{
    // O14: forward(inverse(x)) = x to 1e-9 L with bounded iterations for k a up to 0.43.
    const double lambda = 1.0;
    const WaveTrain train({wave(0.43 / (2 * kPi), lambda, 25.0), wave(0.004, 0.3, 140.0, 0.5)});
    int worst = 0;
    for (int n = 0; n < 200; ++n) {
        // Points in the water (labels h <= 0): in the air above a steep trough no label exists,
        // the h > 0 label surfaces fold before they get there.
        Vec3d x(std::fmod(n * 0.618, 2.0), std::fmod(n * 0.377, 1.0), 0.0);
        x[2] = train.surfaceHeight(x[0], x[1], 0.7) - 0.3 * std::fmod(n * 0.123, 1.0) - 1e-4;
        const WaveTrain::Inversion r = train.label(x, 0.7);
        ASSERT_TRUE(r.converged) << n;
        EXPECT_LT(length(train.position(r.label, 0.7) - x), 1e-9 * lambda);
        worst = std::max(worst, r.iterations);
    }
    EXPECT_LE(worst, 12);
    // Past the cusp (k a = 1.3) the map folds: no silent garbage.
    const WaveTrain folded({wave(1.3 / (2 * kPi), lambda, 0.0)}, kDeep, 9.81, true);
    int refused = 0;
    for (int n = 0; n < 50; ++n) refused += !folded.label({n * 0.02, 0.0, 0.0}, 0.0).converged;
    EXPECT_GT(refused, 0);
}

namespace {
/// A map that counts its evaluations (the cost of an inversion).
class CountingMap final : public OceanMap {
public:
    explicit CountingMap(const OceanMap& map) : mMap(map) {}
    void evaluate(const Vec3d& l, double t, Vec3d& x, Mat3d* j) const override
    {
        ++evaluations;
        mMap.evaluate(l, t, x, j);
    }
    Vec3d velocity(const Vec3d& l, double t) const override { return mMap.velocity(l, t); }
    Mat3d velocityJacobian(const Vec3d& l, double t) const override { return mMap.velocityJacobian(l, t); }
    double maxSpeed(double h) const override { return mMap.maxSpeed(h); }
    double displacementBound() const override { return mMap.displacementBound(); }
    double slopeBound() const override { return mMap.slopeBound(); }
    bool isStill() const override { return mMap.isStill(); }
    double maxWavenumber() const override { return mMap.maxWavenumber(); }
    mutable long evaluations = 0;

private:
    const OceanMap& mMap;
};
} // namespace

TEST(WaveTrain, AirWithoutALabelIsFoundCheaply)
{
    // Over the trough of a steep wave (sum k a = 0.455) the h > 0 continuation folds (the
    // first-order one higher than e^{kh} did: points up to 0.6 lambda over the surface are asked,
    // 0.2 lambda sufficed before), and points high enough in the air have no label. Newton gives
    // up after 4 halvings from a label in the air (12 in the water): 4.5 map evaluations per
    // failure (6.6 under e^{kh}, where 12 halvings took 20.9). Points that have a label still get
    // it, to 1e-9.
    const double lambda = 1.0;
    const WaveTrain train({wave(0.43 / (2 * kPi), lambda, 25.0), wave(0.004, 0.3, 140.0, 0.5)});
    const CountingMap counted(train);
    long failedEvaluations = 0;
    int failed = 0, found = 0;
    for (int n = 0; n < 400; ++n) {
        Vec3d x(std::fmod(n * 0.618, 2.0), std::fmod(n * 0.377, 1.0), 0.0);
        x[2] = train.surfaceHeight(x[0], x[1], 0.7) + 1e-3 + 0.6 * lambda * std::fmod(n * 0.123, 1.0);
        const long before = counted.evaluations;
        const OceanMap::Inversion r = counted.label(x, 0.7);
        if (r.converged) {
            ++found;
            EXPECT_LT(length(train.position(r.label, 0.7) - x), 1e-9 * lambda);
        } else {
            ++failed;
            failedEvaluations += counted.evaluations - before;
        }
    }
    const double perFailure = double(failedEvaluations) / std::max(1, failed);
    std::printf("air over a steep wave: %d of 400 points have a label; %d fail after %.1f map evaluations each\n", found,
                failed, perFailure);
    EXPECT_GT(failed, 40);
    EXPECT_GT(found, 80); // 333 measured (113 under e^{kh}, 0.2 lambda up)
    EXPECT_LT(perFailure, 12.0);
    // Just under the surface, where an iterate can overshoot into the air, every point keeps
    // its label (searched again with 12 halvings when it stopped in the air).
    for (int n = 0; n < 400; ++n) {
        Vec3d x(std::fmod(n * 0.618, 2.0), std::fmod(n * 0.377, 1.0), 0.0);
        x[2] = train.surfaceHeight(x[0], x[1], 0.7) - 1e-6 - 0.02 * lambda * std::fmod(n * 0.123, 1.0);
        const OceanMap::Inversion r = train.label(x, 0.7);
        ASSERT_TRUE(r.converged) << n;
        EXPECT_LE(r.label[2], 1e-9) << n;
        EXPECT_LT(length(train.position(r.label, 0.7) - x), 1e-9 * lambda);
    }
}

TEST(WaveTrain, TrochoidSurfaceHasTheStokesProfileAndTravelsAlongItsDirection)
{
    // O10: mean level -k a^2 / 2 and first harmonic a (1 - 3/8 (ka)^2), error O((ka)^4); the
    // profile moves at c along khat (a direction off the axes).
    const double lambda = 1.0, k = 2 * kPi / lambda;
    double previous = 0;
    for (double ka : {0.2, 0.1}) {
        const double a = ka / k;
        const WaveTrain train({wave(a, lambda, 0.0)});
        const int n = 256;
        double mean = 0, first = 0;
        for (int i = 0; i < n; ++i) {
            const double x = lambda * i / n, eta = train.surfaceHeight(x, 0.0, 0.0);
            mean += eta / n;
            first += 2 * eta * std::cos(k * x) / n;
        }
        const double error = std::abs(mean + k * a * a / 2) / a + std::abs(first - a * (1 - 3.0 / 8 * ka * ka)) / a;
        EXPECT_LT(error, 2 * std::pow(ka, 4));
        if (previous > 0) {
            EXPECT_LT(error, previous / 8); // O(eps^4): about 16x per halving
        }
        previous = error;
    }
    const WaveTrain oblique({wave(0.02, lambda, 30.0)});
    const double c = oblique.omega(0) / oblique.wavenumber(0), t = 0.83;
    const Vec3d khat(std::cos(kPi / 6), std::sin(kPi / 6), 0.0);
    for (double s : {0.0, 0.21, 0.6}) {
        const Vec3d x0 = Vec3d(0.1, 0.4, 0.0) + Vec3d(-khat[1], khat[0], 0.0) * s;
        const Vec3d x1 = x0 + khat * (c * t);
        EXPECT_NEAR(oblique.surfaceHeight(x1[0], x1[1], t), oblique.surfaceHeight(x0[0], x0[1], 0.0), 1e-10);
    }
}

TEST(WaveFab, MaterialGradientIsTheVelocityFieldsJacobian)
{
    // The analytic d v / d x = (d v / d l) J^{-1} against central differences of the Eulerian
    // field (each sample inverts the map), off the axes, over finite depth.
    auto train = std::make_shared<const WaveTrain>(
        std::vector<StokesWave>{wave(0.03, 1.1, 15.0, 0.3), wave(0.015, 0.6, 100.0, 1.1), wave(0.01, 0.4, -50.0)}, 0.7);
    const fab::MaterialVelocityPtr material = makeWaveMaterial(train);
    for (const Vec3d x : {Vec3d(0.2, 0.3, -0.05), Vec3d(1.4, -0.6, -0.3), Vec3d(-0.7, 0.9, -0.6)})
        for (double t : {0.0, 0.8}) {
            const Mat3d g = material->gradient(x, t, 1e-4);
            const Mat3d fd = centralDifferenceJacobian([&](const Vec3d& p) { return material->velocity(p, t); }, x, 1e-5);
            for (int r = 0; r < 3; ++r)
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(g.m[r][c], fd.m[r][c], 1e-6) << r << c;
        }
}

TEST(WaveFab, DeformedShapeZeroIsTheProceduralSurface)
{
    // The h <= 0 half-space deformed by the map: its zero level is the surface the probes read,
    // and a carried label shape moves with J V on top of the orbits.
    auto train = std::make_shared<const WaveTrain>(std::vector<StokesWave>{wave(0.04, 1.0, 30.0), wave(0.02, 0.7, -80.0)});
    const ShapePtr water = makeHalfSpace({0, 0, 0}, {0, 0, 1});
    const DeformedShape shape(train, water, 0.6);
    for (double x : {0.0, 0.37, 1.2})
        for (double y : {0.0, 0.55}) {
            const double eta = train->surfaceHeight(x, y, 0.6);
            EXPECT_NEAR(shape.signedDistance({x, y, eta}), 0.0, 1e-9);
            EXPECT_LT(shape.signedDistance({x, y, eta - 0.01}), 0.0);
            EXPECT_GT(shape.signedDistance({x, y, eta + 0.01}), 0.0);
        }
    // Keyed from t = 0: the motion is seen from the first instant.
    const RigidMotion twoMetresPerSecond({Keyframe{0.0, {}, {}}, Keyframe{10.0, {20.0, 0.0, 0.0}, {}}}, Vec3d(0.0));
    const fab::FabShapePtr carried = makeWaveFabShape(train, {makeBox({-1, -1, -1}, {0.5, 1, 0}), twoMetresPerSecond});
    const Vec3d p(0.3, 0.1, -0.2);
    const Vec3d l = train->label(p, 0.6).label;
    const Vec3d expected = train->velocity(l, 0.6) + train->jacobian(l, 0.6) * Vec3d(2.0, 0.0, 0.0);
    EXPECT_LT(length(carried->velocity(p, 0.6) - expected), 1e-9);
    // The carried box's face x0 = 0.5 + 2 t: at t = 0.6 the label x0 = 1.7 lies on it.
    const Vec3d onFace = train->position({1.7, 0.1, -0.2}, 0.6);
    EXPECT_NEAR(carried->at(0.6)->signedDistance(onFace), 0.0, 1e-6);
}

TEST(WaveTrain, CrestsCompressHorizontallyWithTheSmallestJacobianOneMinusKa)
{
    // O9 (the choppy sign): along the wave's own direction the surface labels crowd at the
    // crests, d(khat . X) / d(khat . x0) = 1 - k a C(0) cos(theta), below 1 where the surface
    // stands above still water and smallest, 1 - k a C(0), at the crest. C(0) = 1 in deep water,
    // coth(k d) over a bed. A direction off the axes, deep and finite depth. (fabsim has no
    // closed-form surface normal to check against the displaced tangents: the written ocean
    // mesh takes its normals from its own heights, cli/OceanCommand.cc.)
    for (const double depth : {kDeep, 0.6}) {
        const double a = 0.04, lambda = 1.2, k = 2 * kPi / lambda;
        const WaveTrain train({wave(a, lambda, 35.0, 0.3)}, depth);
        const Vec3d n = train.wave(0).direction;
        const double c0 = std::isfinite(depth) ? 1.0 / std::tanh(k * depth) : 1.0;
        double smallest = 2.0, zAtSmallest = 0.0, worstCrestSide = -1.0;
        for (int s = 0; s < 720; ++s) {
            const Vec3d l = n * (lambda * s / 720.0) + Vec3d(-0.4 * n[1], 0.4 * n[0], 0.0); // off the origin's line
            const Mat3d j = train.jacobian(l, 1.7);
            double along = 0.0; // khat . J khat
            for (int r = 0; r < 2; ++r)
                for (int q = 0; q < 2; ++q) along += n[r] * j.m[r][q] * n[q];
            const double z = train.position(l, 1.7)[2];
            if (along < smallest) smallest = along, zAtSmallest = z;
            if (z > 1e-9) worstCrestSide = std::max(worstCrestSide, along - 1.0);
        }
        EXPECT_NEAR(smallest, 1.0 - k * a * c0, 1e-4 * k * a) << "depth " << depth;
        EXPECT_GT(zAtSmallest, 0.999 * a) << "the crowding is at the crest (its height a S(0) = a)";
        EXPECT_LT(worstCrestSide, 0.0) << "above still water the labels crowd (J < 1)";
    }
}

TEST(WaveTrain, TracersInTheEulerianFieldCloseTheirOrbitsWhereAiryTracersDrift)
{
    // O11: tracers advected by RK4 (dt = T / 200) for 10 periods through the wave's Eulerian
    // velocity, v(x, t) = dX/dt at the label of x (OceanMap::label), return to their start:
    // the map's orbits are closed. The same harness through the Airy Eulerian field
    // u = a omega e^{kz} cos(theta) khat, w = a omega e^{kz} sin(theta) (evaluated at x) drifts
    // by omega k a^2 e^{2kz} t along khat [ocean-waves Sec. 5, O11], which shows the harness
    // sees a drift where there is one. Deep water, a direction off the axes.
    const double a = 0.015, lambda = 1.0, k = 2 * kPi / lambda; // k a = 0.094
    const WaveTrain train({wave(a, lambda, -25.0, 0.6)});
    const Vec3d n = train.wave(0).direction;
    const double omega = train.omega(0), period = 2 * kPi / omega, dt = period / 200;
    const auto eulerian = [&](const Vec3d& x, double t) {
        const OceanMap::Inversion r = train.label(x, t);
        EXPECT_TRUE(r.converged);
        return train.velocity(r.label, t);
    };
    const auto airy = [&](const Vec3d& x, double t) {
        const double theta = k * (n[0] * x[0] + n[1] * x[1]) - omega * t + 0.6;
        const double e = a * omega * std::exp(k * x[2]);
        return Vec3d(e * std::cos(theta) * n[0], e * std::cos(theta) * n[1], e * std::sin(theta));
    };
    // The drift is the tracer's mean position along khat over the last period less its mean
    // over the first, over the 9 periods between them (the orbit averages out of a period's
    // mean; the end point alone would carry a part of an orbit, since the drift shifts the
    // phase the tracer ends at); the depth factor at the tracer's mean height.
    double meanZ = 0.0, slope = 0.0;
    const auto advect = [&](auto&& field, Vec3d x) {
        double t = 0.0, first = 0.0, last = 0.0;
        const int steps = 2000, perPeriod = 200;
        meanZ = 0.0;
        for (int s = 0; s < steps; ++s, t += dt) {
            const double along = dot(x, n); // at t, before the step
            if (s < perPeriod) first += along / perPeriod;
            if (s >= steps - perPeriod) last += along / perPeriod;
            meanZ += x[2] / steps;
            const Vec3d k1 = field(x, t), k2 = field(x + k1 * (0.5 * dt), t + 0.5 * dt);
            const Vec3d k3 = field(x + k2 * (0.5 * dt), t + 0.5 * dt), k4 = field(x + k3 * dt, t + dt);
            x += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (dt / 6.0);
        }
        slope = (last - first) / (9 * period);
        return x;
    };
    for (const double z0 : {-0.05, -0.2}) {
        const Vec3d start = train.position(Vec3d(0.3, -0.2, z0), 0.0); // a water point at t = 0
        const Vec3d closed = advect(eulerian, start) - start;
        const double closedSlope = slope;
        advect(airy, start);
        const double drifted = slope * 10 * period;
        const double stokes = omega * k * a * a * std::exp(2 * k * meanZ) * 10 * period;
        std::printf("  z0 = %.2f: Stokes drift %.5f m over 10 periods; the map's field: back within %.2e m, drift %.2e m; "
                    "the Airy field's drift %.5f m\n",
                    z0, stokes, length(closed), closedSlope * 10 * period, drifted);
        EXPECT_LT(length(closed), 1e-6 * stokes) << "z0 " << z0;
        EXPECT_LT(std::abs(closedSlope * 10 * period), 1e-6 * stokes) << "z0 " << z0;
        EXPECT_NEAR(drifted, stokes, 0.02 * stokes) << "z0 " << z0;
    }
}
