/// @brief The inverse of an ocean's Lagrangian map, and its free-surface height.
#include "fabsim/ocean/OceanMap.h"

#include <cmath>

namespace fabsim::ocean {

Vec3d OceanMap::position(const Vec3d& l, double t) const
{
    Vec3d x;
    evaluate(l, t, x, nullptr);
    return x;
}

Mat3d OceanMap::jacobian(const Vec3d& l, double t) const
{
    Vec3d x;
    Mat3d j;
    evaluate(l, t, x, &j);
    return j;
}

namespace {
/// Newton steps shorter than this times sqrt(tolerance) are the last (OceanMap::label).
constexpr double kFinalStep = 0.1;
/// Step halvings tried from a label in the air (h > 0) before giving up. There the continued map
/// folds above steep troughs and a point may have no label: in the deep-water window such
/// points took 25 map evaluations each to fail with 12 halvings, 7.4 with 4, and 5 of 2.97
/// million inversions that converged before no longer do (they take the caller's fallback).
constexpr int kAirHalvings = 4;
} // namespace

OceanMap::Inversion OceanMap::label(const Vec3d& x, double t, double tolerance) const
{
    // Newton from one fixed-point step, l = x - D(x) (O((ka)^2) off instead of O(ka)), with
    // backtracking: a full step near a steep crest can overshoot into labels high above the
    // surface, where e^{kh} makes the map fold. Position and Jacobian share one evaluation.
    Inversion r;
    Vec3d at;
    evaluate(x, t, at, nullptr);
    const Vec3d fromX = at - x;
    r.label = x - fromX;
    evaluate(r.label, t, at, &r.jacobian);
    Vec3d residual = at - x;
    if (length(residual) > length(fromX)) { // a fold in the way: start from x
        r.label = x;
        evaluate(x, t, at, &r.jacobian);
        residual = at - x;
    }
    const bool foldFreeBelow = slopeBound() < 1.0; // det J >= 1 - sum k a e^{kh} > 0 for h <= 0
    for (r.iterations = 0; r.iterations < 50; ++r.iterations) {
        const double size = length(residual);
        if (size <= tolerance) {
            r.converged = true;
            return r;
        }
        const double det = determinant(r.jacobian);
        if (!(det > 1e-6)) return r; // the map folds here: no unique label
        const Vec3d step = solve(r.jacobian, residual, det);
        if (length(step) <= kFinalStep * std::sqrt(tolerance)) {
            // Newton's last step: what it leaves is about |d2X| |step|^2 / 2, under `tolerance`
            // for maps whose second derivative (sum of k^2 a) stays under 200 / m, so it is taken
            // without evaluating the map again; the Jacobian, from |step| away, stays (one
            // evaluation of about 3.8 per inversion saved, bench/RESULTS.md issue #8).
            r.label = r.label - step;
            r.converged = true;
            ++r.iterations;
            return r;
        }
        double scale = 1.0;
        bool moved = false;
        const int halvings = r.label[2] > 0.0 ? kAirHalvings : 12;
        for (int halving = 0; halving < halvings && !moved; ++halving, scale *= 0.5) {
            const Vec3d candidate = r.label - step * scale;
            Mat3d j;
            evaluate(candidate, t, at, &j);
            const Vec3d next = at - x;
            if (length(next) < size && ((candidate[2] <= 0.0 && foldFreeBelow) || determinant(j) > 1e-6)) {
                r.label = candidate;
                r.jacobian = j;
                residual = next;
                moved = true;
            }
        }
        if (!moved) return r; // no descent: give up rather than wander
    }
    return r;
}

double OceanMap::surfaceHeight(double x, double y, double t) const
{
    // Newton on the horizontal map at h = 0 (Kepler's equation for one wave).
    double x0 = x, y0 = y;
    Vec3d p;
    Mat3d j;
    for (int it = 0; it < 50; ++it) {
        evaluate({x0, y0, 0.0}, t, p, &j);
        const double rx = p[0] - x, ry = p[1] - y;
        if (std::hypot(rx, ry) < 1e-12) return p[2];
        const double det = j.m[0][0] * j.m[1][1] - j.m[0][1] * j.m[1][0];
        if (!(det > 1e-9)) break;
        x0 -= (j.m[1][1] * rx - j.m[0][1] * ry) / det;
        y0 -= (-j.m[1][0] * rx + j.m[0][0] * ry) / det;
    }
    return position({x0, y0, 0.0}, t)[2];
}

} // namespace fabsim::ocean
