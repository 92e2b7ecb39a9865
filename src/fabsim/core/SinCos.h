/// @brief sin and cos of one angle together, branch-free so that a loop over many angles
/// vectorises: the wave trains' phases (ocean/WaveTrain.cc), where libm's sincos was half of
/// a wave window's ocean time (bench/RESULTS.md, issue #8).
///
/// The angle is reduced to r = x - n pi/2, |r| <= pi/4 (Cody and Waite's split of pi/2 into a
/// head whose product with n is exact and a tail), and sin r, cos r are their Taylor
/// polynomials to r^15 and r^16, whose first dropped terms are under 5e-17 on |r| <= pi/4;
/// the quadrant n mod 4 picks and signs them. For |x| <= kSinCosRange: within 2 ulp of libm
/// where the value exceeds 1e-3 in magnitude, and within about 1e-20 absolute nearer the zeros,
/// where the tail's rounding in the reduction (n times 6e-11) decides (tests/core/TestSinCos.cc);
/// sin(-0) reads +0. Beyond the range (or for inf / NaN) the libm functions answer.
#pragma once

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace fabsim {

/// Largest |x| reduced here: n = x 2 / pi stays below 2^20, so n times the head of pi/2
/// (31 significant bits) is exact.
constexpr double kSinCosRange = 1.6e6;

namespace detail {

/// pi/2 as head + tail: the head is pi/2 (to double) with its last 20 mantissa bits cleared;
/// the tail is the rest, with pi/2 - double(pi/2) = 6.123233995736766e-17 added.
constexpr double kHalfPiHead = std::bit_cast<double>(std::bit_cast<uint64_t>(1.5707963267948966) & ~uint64_t(0xFFFFF));
constexpr double kHalfPiTail = (1.5707963267948966 - kHalfPiHead) + 6.123233995736766e-17;

/// The reduction and polynomials, without the range check: for |x| <= kSinCosRange.
inline void sinCosReduced(double x, double& s, double& c)
{
    constexpr double kTwoOverPi = 0.63661977236758134308;
    constexpr double kShift = 6755399441055744.0; // 1.5 * 2^52: adding it rounds to an integer
    const double shifted = x * kTwoOverPi + kShift;
    const double n = shifted - kShift;
    const uint64_t quadrant = std::bit_cast<uint64_t>(shifted); // n in its low bits
    const double r = (x - n * kHalfPiHead) - n * kHalfPiTail;
    const double r2 = r * r;
    // sin r = r - r^3/3! + ... - r^15/15!, cos r = 1 - r^2/2! + ... + r^16/16!, Horner in r^2.
    double ps = -1.0 / 1307674368000.0;
    ps = ps * r2 + 1.0 / 6227020800.0;
    ps = ps * r2 - 1.0 / 39916800.0;
    ps = ps * r2 + 1.0 / 362880.0;
    ps = ps * r2 - 1.0 / 5040.0;
    ps = ps * r2 + 1.0 / 120.0;
    ps = ps * r2 - 1.0 / 6.0;
    const double sinR = r + r * r2 * ps;
    double pc = 1.0 / 20922789888000.0;
    pc = pc * r2 - 1.0 / 87178291200.0;
    pc = pc * r2 + 1.0 / 479001600.0;
    pc = pc * r2 - 1.0 / 3628800.0;
    pc = pc * r2 + 1.0 / 40320.0;
    pc = pc * r2 - 1.0 / 720.0;
    pc = pc * r2 + 1.0 / 24.0;
    const double cosR = 1.0 - 0.5 * r2 + r2 * r2 * pc;
    // Quadrant n: odd swaps sin and cos; sin's sign flips for n mod 4 in {2, 3}, cos's for {1, 2}.
    // Bit selects rather than branches, so the compiler keeps the loop in vector registers.
    const uint64_t swap = uint64_t(0) - (quadrant & 1);
    const uint64_t bs = std::bit_cast<uint64_t>(sinR), bc = std::bit_cast<uint64_t>(cosR);
    s = std::bit_cast<double>(((bs & ~swap) | (bc & swap)) ^ ((quadrant & 2) << 62));
    c = std::bit_cast<double>(((bc & ~swap) | (bs & swap)) ^ (((quadrant + 1) & 2) << 62));
}

} // namespace detail

/// s = sin x, c = cos x.
inline void sinCos(double x, double& s, double& c)
{
    if (std::abs(x) <= kSinCosRange) {
        detail::sinCosReduced(x, s, c);
        return;
    }
    s = std::sin(x);
    c = std::cos(x);
}

/// s[i] = sin x[i], c[i] = cos x[i] for i < n (the arrays must not overlap).
inline void sinCos(const double* __restrict x, double* __restrict s, double* __restrict c, size_t n)
{
    bool inRange = true;
    for (size_t i = 0; i < n; ++i) {
        detail::sinCosReduced(x[i], s[i], c[i]);
        inRange &= std::abs(x[i]) <= kSinCosRange;
    }
    if (inRange) return;
    for (size_t i = 0; i < n; ++i)
        if (!(std::abs(x[i]) <= kSinCosRange)) {
            s[i] = std::sin(x[i]);
            c[i] = std::cos(x[i]);
        }
}

} // namespace fabsim
