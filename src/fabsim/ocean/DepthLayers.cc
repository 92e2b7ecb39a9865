/// @brief Depth layers for a stated interpolation tolerance (ocean-waves.md Sec. 2.6).
#include "fabsim/ocean/DepthLayers.h"

#include <algorithm>
#include <cmath>

namespace fabsim::ocean {

namespace {

constexpr int kSamplesPerInterval = 16; ///< depths checked inside one interval
constexpr int kWavenumberSamples = 32;  ///< log-spaced k checked in [kMin, kMax]

/// Worst error of one component over the interval [lower, upper] (upper > lower), relative to
/// the surface factors.
double intervalError(double k, double upper, double lower, double depth, DepthInterpolation interpolation)
{
    double c0, s0, c1, s1, cTop, sTop;
    depthFactors(k, upper, depth, c0, s0);
    depthFactors(k, lower, depth, c1, s1);
    depthFactors(k, 0.0, depth, cTop, sTop);
    const double delta = upper - lower;
    double worst = 0.0;
    for (int n = 1; n < kSamplesPerInterval; ++n) {
        const double u = double(n) / kSamplesPerInterval; // 0 at upper, 1 at lower
        double c, s;
        depthFactors(k, upper - u * delta, depth, c, s);
        double ci, si;
        if (interpolation == DepthInterpolation::Linear) {
            ci = (1 - u) * c0 + u * c1;
            si = (1 - u) * s0 + u * s1;
        } else {
            // Hermite in u with d/du = -delta d/dh, dC/dh = k S, dS/dh = k C.
            const double h00 = (1 + 2 * u) * (1 - u) * (1 - u), h10 = u * (1 - u) * (1 - u);
            const double h01 = u * u * (3 - 2 * u), h11 = u * u * (u - 1);
            ci = h00 * c0 - h10 * delta * k * s0 + h01 * c1 - h11 * delta * k * s1;
            si = h00 * s0 - h10 * delta * k * c0 + h01 * s1 - h11 * delta * k * c1;
        }
        worst = std::max({worst, std::abs(ci - c) / cTop, std::abs(si - s) / std::max(sTop, 1e-300)});
    }
    return worst;
}

double worstOverBand(double kMin, double kMax, double upper, double lower, double depth, DepthInterpolation interpolation)
{
    double worst = 0.0;
    for (int n = 0; n < kWavenumberSamples; ++n) {
        const double k = kMin * std::pow(kMax / kMin, double(n) / (kWavenumberSamples - 1));
        worst = std::max(worst, intervalError(k, upper, lower, depth, interpolation));
    }
    return worst;
}

std::vector<double> greedyLayers(double kMin, double kMax, double depth, double tolerance, DepthInterpolation interpolation)
{
    // The bottom of the layered range: the bed, or where the longest wave has decayed to the tolerance.
    const double bottom = std::isfinite(depth) ? -depth : std::log(tolerance) / kMin;
    std::vector<double> h{0.0};
    while (h.back() > bottom) {
        const double upper = h.back();
        if (worstOverBand(kMin, kMax, upper, bottom, depth, interpolation) <= tolerance) {
            h.push_back(bottom);
            break;
        }
        double good = upper, bad = bottom; // bisection on the next layer's depth
        for (int it = 0; it < 30; ++it) {
            const double mid = 0.5 * (good + bad);
            (worstOverBand(kMin, kMax, upper, mid, depth, interpolation) <= tolerance ? good : bad) = mid;
        }
        h.push_back(good < upper ? good : upper - 1e-6 * (upper - bottom));
        if (h.size() > 200) break; // a tolerance no layer spacing meets (cannot happen for tolerance > 0)
    }
    return h;
}

} // namespace

void depthFactors(double k, double h, double depth, double& c, double& s)
{
    // cosh(k(h+d)) / sinh(kd) = (e^{kh} + e^{-k(h+2d)}) / (1 - e^{-2kd}): no overflow for large kd.
    const double e = std::exp(k * h);
    if (!std::isfinite(depth)) {
        c = s = e;
        return;
    }
    const double reflected = std::exp(-k * (h + 2.0 * depth));
    const double denominator = -std::expm1(-2.0 * k * depth);
    c = (e + reflected) / denominator;
    s = (e - reflected) / denominator;
}

double layerError(const std::vector<double>& h, double k, double depth, DepthInterpolation interpolation)
{
    double worst = 0.0;
    for (size_t j = 0; j + 1 < h.size(); ++j) worst = std::max(worst, intervalError(k, h[j], h[j + 1], depth, interpolation));
    if (!std::isfinite(depth) && h.size() > 1) worst = std::max(worst, std::exp(k * h.back())); // the decayed tail
    return h.size() > 1 ? worst : 1.0;
}

DepthLayers chooseDepthLayers(double kMin, double kMax, double depth, double tolerance, int count, DepthInterpolation interpolation)
{
    kMax = std::max(kMax, kMin);
    DepthLayers r;
    if (count <= 0) {
        r.h = greedyLayers(kMin, kMax, depth, tolerance, interpolation);
        r.tolerance = tolerance;
        return r;
    }
    // The smallest tolerance with at most `count` layers: bisection in log(tolerance).
    double lo = std::log(1e-9), hi = std::log(0.49);
    r.h = greedyLayers(kMin, kMax, depth, std::exp(hi), interpolation);
    r.tolerance = std::exp(hi);
    for (int it = 0; it < 20; ++it) {
        const double mid = 0.5 * (lo + hi);
        std::vector<double> h = greedyLayers(kMin, kMax, depth, std::exp(mid), interpolation);
        if (int(h.size()) <= count) {
            hi = mid;
            r.h = std::move(h);
            r.tolerance = std::exp(mid);
        } else {
            lo = mid;
        }
    }
    return r;
}

} // namespace fabsim::ocean
