/// @brief The inverse of an ocean's Lagrangian map, and its free-surface height.
#include "fabsim/ocean/OceanMap.h"

#include <cmath>
#include <limits>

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

double OceanMap::latticeHeight() const
{
    const double k = maxWavenumber();
    return k > 0.0 ? kLinearContinuationHeight / k : std::numeric_limits<double>::infinity();
}

namespace {
/// Newton steps shorter than this times sqrt(tolerance) are the last (OceanMap::label).
constexpr double kFinalStep = 0.1;
/// Step halvings tried from a label in the air (h > 0) before giving up (12 in the water). There
/// the continued map folds above steep troughs and a point may have no label: in the
/// deep-water window such points took 25 map evaluations each to fail with 12 halvings. A point
/// below the surface whose iterate overshot into the air and stopped is searched again with 12
/// (OceanMap::label), so only points in the air can lose a label to the limit.
constexpr int kAirHalvings = 4;

/// Newton on `map` (OceanMap::label); `stoppedInAir` tells whether it gave up for want of a
/// descent after `airHalvings` halvings from a label in the air.
OceanMap::Inversion invert(const OceanMap& map, const Vec3d& x, double t, double tolerance, int airHalvings,
                           bool& stoppedInAir)
{
    stoppedInAir = false;
    // Newton from one fixed-point step, l = x - D(x) (O((ka)^2) off instead of O(ka)), with
    // backtracking: a full step near a steep crest can overshoot into labels high above the
    // surface, where the continued map folds. Position and Jacobian share one evaluation.
    OceanMap::Inversion r;
    Vec3d at;
    map.evaluate(x, t, at, nullptr);
    const Vec3d fromX = at - x;
    r.label = x - fromX;
    map.evaluate(r.label, t, at, &r.jacobian);
    Vec3d residual = at - x;
    if (length(residual) > length(fromX)) { // a fold in the way: start from x
        r.label = x;
        map.evaluate(x, t, at, &r.jacobian);
        residual = at - x;
    }
    const bool foldFreeBelow = map.slopeBound() < 1.0; // det J >= 1 - |J - I| > 0 for h <= 0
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
        const bool inAir = r.label[2] > 0.0;
        const int halvings = inAir ? airHalvings : 12;
        for (int halving = 0; halving < halvings && !moved; ++halving, scale *= 0.5) {
            const Vec3d candidate = r.label - step * scale;
            Mat3d j;
            map.evaluate(candidate, t, at, &j);
            const Vec3d next = at - x;
            if (length(next) < size && ((candidate[2] <= 0.0 && foldFreeBelow) || determinant(j) > 1e-6)) {
                r.label = candidate;
                r.jacobian = j;
                residual = next;
                moved = true;
            }
        }
        if (!moved) { // no descent: give up rather than wander
            stoppedInAir = inAir && halvings < 12;
            return r;
        }
    }
    return r;
}

} // namespace

OceanMap::Inversion OceanMap::label(const Vec3d& x, double t, double tolerance) const
{
    bool stoppedInAir = false;
    const Inversion r = invert(*this, x, t, tolerance, kAirHalvings, stoppedInAir);
    // A point in the water whose iterate overshot into the air gets the full search again (a
    // point above every crest is in the air without asking the surface).
    if (stoppedInAir && x[2] <= displacementBound() && x[2] <= surfaceHeight(x[0], x[1], t))
        return invert(*this, x, t, tolerance, 12, stoppedInAir);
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
