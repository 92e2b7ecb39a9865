/// @brief Exact answers for FAB tests: the volume a set of FABs emits [SS17 Sec. 4.1, Fig. 7].
///
/// A FAB is always full of its material, and material outside every FAB is simulated. So, for
/// FABs whose shapes hold still relative to a material that moves at the constant velocity w, the
/// simulated material present after T is exactly the set of points outside the FABs whose
/// straight path back over w T meets a FAB. Its volume is measured along lines parallel to w:
/// on each line the FAB union is a set of intervals, and the emitted part is what lies outside
/// them within |w| T after an interval ends. No convexity is assumed (overlaps, gaps, corners).
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"

#include <cmath>
#include <functional>

namespace fabsim::oracles {

/// Emitted volume (m^3) within `region` of the FAB union with signed distance `unionDistance`,
/// in the frame where the shapes hold still and the material moves at w, over T seconds.
/// Lines are `h` apart and marched at h / 4.
inline double emittedVolume(const std::function<double(const Vec3d&)>& unionDistance, const Vec3d& w, double T,
                            const Aabb& region, double h)
{
    const double speed = length(w);
    if (speed == 0.0 || T <= 0.0) return 0.0;
    const Vec3d e = w / speed;
    const Vec3d helper = std::abs(e[0]) < 0.9 ? Vec3d(1, 0, 0) : Vec3d(0, 1, 0);
    const Vec3d u = normalized(cross(e, helper)), v = cross(e, u);
    // Extent of the region in the (u, v, e) frame.
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int c = 0; c < 8; ++c) {
        const Vec3d p((c & 1) ? region.max[0] : region.min[0], (c & 2) ? region.max[1] : region.min[1],
                      (c & 4) ? region.max[2] : region.min[2]);
        const double q[3] = {dot(p, u), dot(p, v), dot(p, e)};
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], q[a]);
            hi[a] = std::max(hi[a], q[a]);
        }
    }
    const double reach = speed * T, step = 0.25 * h;
    double volume = 0.0;
    for (double a = lo[0] + 0.5 * h; a < hi[0]; a += h)
        for (double b = lo[1] + 0.5 * h; b < hi[1]; b += h) {
            double lastInside = -1e300, length = 0.0;
            for (double s = lo[2] - reach + 0.5 * step; s < hi[2]; s += step) {
                const Vec3d p = u * a + v * b + e * s;
                if (unionDistance(p) < 0.0) lastInside = s;
                else if (s - lastInside <= reach && region.contains(p)) length += step;
            }
            volume += length * h * h;
        }
    return volume;
}

/// Projected area of a cube of side L with unit face normals n0, n1, n2 along the unit vector d.
inline double cubeProjectedArea(double L, const Vec3d& n0, const Vec3d& n1, const Vec3d& n2, const Vec3d& d)
{
    return L * L * (std::abs(dot(n0, d)) + std::abs(dot(n1, d)) + std::abs(dot(n2, d)));
}

} // namespace fabsim::oracles
