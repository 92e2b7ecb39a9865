/// @brief core/SinCos.h against libm: the wave trains' phases take their sin and cos from it.
#include "fabsim/core/SinCos.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace fabsim {
namespace {

/// Distance in units in the last place of the reference (its spacing at |ref|, the smallest
/// normal's below it so that a zero reference does not divide by a denormal).
double ulps(double value, double reference)
{
    const double spacing = std::nextafter(std::max(std::abs(reference), std::numeric_limits<double>::min()),
                                          std::numeric_limits<double>::infinity()) -
                           std::max(std::abs(reference), std::numeric_limits<double>::min());
    return std::abs(value - reference) / spacing;
}

TEST(SinCos, WithinTwoUlpOfLibmOverTheReducedRangeAndLibmBeyondIt)
{
    // Angles as the waves make them (a few hundred rad over a long shot), then out to the
    // range's end; values near the quadrants' ends, where the reduction cancels most.
    std::vector<double> x;
    for (int i = -200000; i <= 200000; ++i) x.push_back(i * 1e-3 + 1e-7 * std::sin(double(i)));
    for (int i = 0; i < 100000; ++i) x.push_back(kSinCosRange * (i / 100000.0) * (i % 2 ? 1 : -1));
    for (int n = -1000; n <= 1000; ++n) {
        const double q = n * 1.5707963267948966;
        x.insert(x.end(), {q, std::nextafter(q, 1e9), std::nextafter(q, -1e9)});
    }
    double worstSin = 0, worstCos = 0, worstAbsolute = 0;
    for (const double xi : x) {
        double s, c;
        sinCos(xi, s, c);
        // Relative in ulp where the value is not tiny; absolute where it is (at a multiple of
        // pi/2 the reference itself is a rounding of the reduction's remainder).
        if (std::abs(std::sin(xi)) > 1e-3) worstSin = std::max(worstSin, ulps(s, std::sin(xi)));
        if (std::abs(std::cos(xi)) > 1e-3) worstCos = std::max(worstCos, ulps(c, std::cos(xi)));
        worstAbsolute = std::max({worstAbsolute, std::abs(s - std::sin(xi)), std::abs(c - std::cos(xi))});
    }
    std::printf("  worst: sin %.2f ulp, cos %.2f ulp, absolute %.3g over %zu angles\n", worstSin, worstCos, worstAbsolute,
                x.size());
    EXPECT_LE(worstSin, 2.0);
    EXPECT_LE(worstCos, 2.0);
    EXPECT_LE(worstAbsolute, 2e-16 * kSinCosRange);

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

TEST(SinCos, OutsideTheRangeAndNonFiniteAnglesAreLibms)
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
