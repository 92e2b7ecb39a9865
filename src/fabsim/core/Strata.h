/// @brief Jittered stratified points in a cell, from a counter-based RNG [Bridson 2008, Sec. 7.5].
///
/// Each cell is split into s x s x s strata (s^3 = points per cell when it is a cube, otherwise
/// the points are independent and uniform); one point per stratum, jittered by `jitter` of the
/// stratum size, keyed by (seed, cell, point), so the points do not depend on the thread count.
/// A non-zero unit `normal` removes the jitter along it.
#pragma once

#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Random.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace fabsim {

/// Spacing of the strata (and of the particle layers) for `pointsPerCell` points per cell of size dx.
inline double stratumSpacing(double dx, int pointsPerCell)
{
    return dx / std::max(1.0, std::round(std::cbrt(double(pointsPerCell))));
}

/// True when `pointsPerCell` is a cube s^3: then `forEachStratumPoint` puts one point in each
/// of the cell's s^3 strata; otherwise its points lie anywhere in the cell.
inline bool isStratified(int pointsPerCell)
{
    const int s = int(std::lround(std::cbrt(double(pointsPerCell))));
    return s * s * s == pointsPerCell;
}

/// The farthest an unjittered point of `forEachStratumPoint` lies from its cell's centre.
inline double stratumReach(double dx, int pointsPerCell)
{
    return std::sqrt(3.0) * 0.5 * (isStratified(pointsPerCell) ? dx - stratumSpacing(dx, pointsPerCell) : dx);
}

template <typename Fn>
void forEachStratumPoint(const GridSpec& spec, const Vec3i& c, int pointsPerCell, uint64_t seed, double jitter,
                         const Vec3d& normal, Fn&& fn)
{
    const int s = int(std::lround(std::cbrt(double(pointsPerCell))));
    const bool stratified = isStratified(pointsPerCell);
    const uint64_t key = uint64_t(c[0]) +
                         uint64_t(spec.resolution[0]) * (uint64_t(c[1]) + uint64_t(spec.resolution[1]) * uint64_t(c[2]));
    const Vec3d corner = spec.node(c[0], c[1], c[2]);
    for (int n = 0; n < pointsPerCell; ++n) {
        Vec3d x, offset;
        for (int a = 0; a < 3; ++a) {
            const double u = uniform01(seed, key, uint64_t(n) * 3 + uint64_t(a));
            if (stratified) {
                const int cell = a == 0 ? n % s : a == 1 ? (n / s) % s : n / (s * s);
                x[a] = corner[a] + spec.dx * (cell + 0.5) / s;
                offset[a] = spec.dx * jitter * (u - 0.5) / s;
            } else {
                x[a] = corner[a] + spec.dx * u;
            }
        }
        fn(x + offset - normal * dot(offset, normal));
    }
}

/// The points of the lattice {(n + 1/2) spacing + shift} (spacing = `stratumSpacing`, shift per
/// axis in [0, spacing)) that lie in cell `c`: the unjittered strata translated by `shift`, with
/// the points the shift carries out of the cell left to the neighbour they enter and the
/// neighbour's points that enter this cell taken in, so the cells partition the lattice: no point
/// is counted twice at a border and no gap opens (carrying each cell's own strata, next to
/// jittered cells, biased the FAB flux by -0.4..-0.8%).
/// Falls back to shifted strata when `pointsPerCell` is not a cube.
template <typename Fn>
void forEachLatticePoint(const GridSpec& spec, const Vec3i& c, int pointsPerCell, const Vec3d& shift, Fn&& fn)
{
    const int s = int(std::lround(std::cbrt(double(pointsPerCell))));
    if (s * s * s != pointsPerCell) {
        forEachStratumPoint(spec, c, pointsPerCell, 0, 0.0, Vec3d(0.0), [&](const Vec3d& x) { fn(x + shift); });
        return;
    }
    const double h = spec.dx / s;
    const Vec3d corner = spec.node(c[0], c[1], c[2]);
    const Vec3d top = corner + Vec3d(spec.dx);
    for (int mz = -1; mz < s; ++mz)
        for (int my = -1; my < s; ++my)
            for (int mx = -1; mx < s; ++mx) {
                const Vec3d x = corner + Vec3d(mx + 0.5, my + 0.5, mz + 0.5) * h + shift;
                if (x[0] >= corner[0] && x[1] >= corner[1] && x[2] >= corner[2] && x[0] < top[0] && x[1] < top[1] &&
                    x[2] < top[2])
                    fn(x);
            }
}

} // namespace fabsim
