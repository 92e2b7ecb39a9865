/// @brief core/SinCos.h against libm: the wave trains' phases take their sin and cos from it.
#include "fabsim/core/SinCos.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

namespace fabsim {
namespace {

/// Distance in units in the last place of the reference: the spacing just below |ref| (the
/// smaller one at a power of two), the smallest normal's below it.
double ulps(double value, double reference)
{
    const double magnitude = std::max(std::abs(reference), std::numeric_limits<double>::min());
    return std::abs(value - reference) / (magnitude - std::nextafter(magnitude, 0.0));
}

TEST(SinCos, WithinTwoUlpOfLibmAndNearItsZerosWithin2e20More)
{
    // Angles as the waves make them (a few hundred rad over a long shot), then out to the
    // range's end; values near the quadrants' ends, where the reduction cancels most, out to
    // the range's end too.
    std::vector<double> x;
    for (int i = -200000; i <= 200000; ++i) x.push_back(i * 1e-3 + 1e-7 * std::sin(double(i)));
    for (int i = 0; i < 100000; ++i) x.push_back(kSinCosRange * (i / 100000.0) * (i % 2 ? 1 : -1));
    for (int m = -1000; m <= 1000; ++m) {
        const double n = m * (m % 2 ? 1.0 : 1000.0); // to |n| = 10^6, below the range's 1.02e6
        const double q = n * 1.5707963267948966;
        x.insert(x.end(), {q, std::nextafter(q, 2e6), std::nextafter(q, -2e6)});
    }
    double worstSin = 0, worstCos = 0, worstNearZero = -1.0;
    size_t nonFinite = 0, nearZero = 0;
    const auto check = [&](double value, double reference, double& worst) {
        nonFinite += !std::isfinite(value);
        if (std::abs(reference) > 1e-3) {
            worst = std::max(worst, ulps(value, reference));
        } else {
            // Near a zero the error beyond 2 ulp of the value is the reduction's: n times the
            // tail of pi/2 rounded, under 1.4e-20 at the range's end (libm's value a rounding
            // of the same remainder).
            const double magnitude = std::max(std::abs(reference), std::numeric_limits<double>::min());
            const double twoUlp = 2.0 * (magnitude - std::nextafter(magnitude, 0.0));
            worstNearZero = std::max(worstNearZero, std::abs(value - reference) - twoUlp);
            ++nearZero;
        }
    };
    for (const double xi : x) {
        double s, c;
        sinCos(xi, s, c);
        check(s, std::sin(xi), worstSin);
        check(c, std::cos(xi), worstCos);
    }
    std::printf("  worst: sin %.2f ulp, cos %.2f ulp, %.3g beyond 2 ulp at %zu values under 1e-3, over %zu angles\n", worstSin,
                worstCos, worstNearZero, nearZero, x.size());
    EXPECT_EQ(nonFinite, 0u);
    EXPECT_LE(worstSin, 2.0);
    EXPECT_LE(worstCos, 2.0);
    EXPECT_GT(nearZero, 6000u);
    EXPECT_LE(worstNearZero, 2e-20);

    // The batch gives the single calls' values bit for bit.
    std::vector<double> s(x.size()), c(x.size());
    sinCos(x.data(), s.data(), c.data(), x.size());
    size_t differ = 0;
    for (size_t i = 0; i < x.size(); ++i) {
        double si, ci;
        sinCos(x[i], si, ci);
        differ += si != s[i] || ci != c[i];
    }
    EXPECT_EQ(differ, 0u);
}

TEST(SinCos, BeyondTheRangeAndForNonFiniteAnglesLibmAnswers)
{
    const double inf = std::numeric_limits<double>::infinity();
    const std::vector<double> x = {2 * kSinCosRange, -1e12, 1e300, inf, -inf, std::numeric_limits<double>::quiet_NaN()};
    std::vector<double> s(x.size()), c(x.size());
    sinCos(x.data(), s.data(), c.data(), x.size());
    for (size_t i = 0; i < x.size(); ++i) {
        double si, ci;
        sinCos(x[i], si, ci);
        if (std::isfinite(x[i])) {
            EXPECT_EQ(si, std::sin(x[i])) << x[i];
            EXPECT_EQ(ci, std::cos(x[i])) << x[i];
            EXPECT_EQ(s[i], si) << x[i];
            EXPECT_EQ(c[i], ci) << x[i];
        } else {
            EXPECT_TRUE(std::isnan(si) && std::isnan(ci) && std::isnan(s[i]) && std::isnan(c[i])) << x[i];
        }
    }
    // The exact values at zero (the sign of a zero sine is not kept: sin(-0) reads +0).
    double s0, c0;
    sinCos(0.0, s0, c0);
    EXPECT_EQ(s0, 0.0);
    EXPECT_EQ(c0, 1.0);
}

} // namespace
} // namespace fabsim
