/// @brief The particle surface's curvature bias [Zhu & Bridson 2005's kernel] and its correction.
#include "fabsim/solver/SurfaceCurvature.h"

#include "fabsim/core/Parallel.h"

#include <array>
#include <cmath>
#include <limits>
#include <mutex>

namespace fabsim::surface {

/// The Zhu-Bridson zero of a particle-filled half-space bent to mean curvature kappa lies
/// c kappa dx^2 inside the bent surface, to first order in kappa: this returns c for the
/// kernel's radius R and the particles' radius r (both in cells). Computed once per (R, r) on
/// the continuum (uniform particle density), with the kernel's weights integrated exactly
/// along z and a 256^2 quadrature across: 0.200 for R = 2, r = 0.5054 (a layered lattice of
/// particles under a small wave at 32 cells per wavelength read 0.203), and the function's
/// slope across a flat surface at its zero (0.61 there), which the output surface, sampling the
/// function itself rather than the distance to its zero, needs. Where the function has no zero
/// (r >= R: every point within the kernel reads liquid) both are 0: no correction.
KernelCurvature kernelCurvature(double R, double r)
{
    static std::mutex mutex;
    static std::vector<std::pair<std::array<double, 2>, KernelCurvature>> known;
    std::lock_guard lock(mutex);
    for (const auto& [key, value] : known)
        if (key[0] == R && key[1] == r) return value;
    constexpr int kN = 256;
    struct Column {
        double x, length, a;
    };
    std::vector<Column> columns;
    for (int i = 0; i < kN; ++i)
        for (int j = 0; j < kN; ++j) {
            const double x = ((i + 0.5) / kN * 2.0 - 1.0) * R, y = ((j + 0.5) / kN * 2.0 - 1.0) * R;
            const double a = R * R - x * x - y * y;
            if (a > 0) columns.push_back({x, std::sqrt(a), a});
        }
    // phi at height h above the vertex of the cylinder z = -kappa x^2 / 2 (liquid below), R^6
    // times the kernel (1 - s^2)^3 = (a - z^2)^3 / R^6 integrated over z up to the surface.
    const auto phiAt = [&](double h, double kappa) {
        double w = 0, wx = 0, wz = 0;
        for (const Column& c : columns) {
            const double a = c.a;
            const auto f0 = [a](double z) { return z * (a * a * a - a * a * z * z + 0.6 * a * z * z * z * z - z * z * z * z * z * z / 7.0); };
            const auto f1 = [a](double z) {
                const double z2 = z * z;
                return z2 * (0.5 * a * a * a - 0.75 * a * a * z2 + 0.5 * a * z2 * z2 - z2 * z2 * z2 / 8.0);
            };
            const double top = std::clamp(-0.5 * kappa * c.x * c.x - h, -c.length, c.length);
            const double w0 = f0(top) - f0(-c.length);
            w += w0;
            wx += w0 * c.x;
            wz += f1(top) - f1(-c.length);
        }
        return w > 0 ? std::hypot(wx / w, wz / w) - r : std::numeric_limits<double>::quiet_NaN(); // no particle reached
    };
    const auto zero = [&](double kappa) {
        double lo = -R, hi = R;
        for (int it = 0; it < 60; ++it) (phiAt(0.5 * (lo + hi), kappa) < 0 ? lo : hi) = 0.5 * (lo + hi); // NaN: above
        return 0.5 * (lo + hi);
    };
    KernelCurvature result;
    const double flat = zero(0.0);
    // A zero only where particles still reach both sides of it (with r >= R the function is
    // negative wherever any particle is in reach, and the bisection would stop at the kernel's edge).
    const double below = phiAt(flat - 0.05, 0.0), above = phiAt(flat + 0.05, 0.0);
    if (r < R && std::isfinite(below) && std::isfinite(above) && below < 0 && above > 0) {
        constexpr double kKappa = 0.02;
        result.bias = (zero(-kKappa) - zero(kKappa)) / (2.0 * kKappa);
        result.slope = (phiAt(flat + 0.01, 0.0) - phiAt(flat - 0.01, 0.0)) / 0.02;
    }
    known.push_back({{R, r}, result});
    return result;
}

namespace {

constexpr double kFullUpTo = 0.25, kNoneFrom = 0.5; ///< |kappa| dx: the correction's full range and its end

/// The axis along which phi changes most at cell c (central differences, one-sided at the
/// grid's ends) and phi's gradient there; -1 where phi is flat.
int dominantAxis(const Array3<double>& phi, const Vec3i& c, Vec3d& g)
{
    const Vec3i res = phi.size();
    for (int a = 0; a < 3; ++a) {
        Vec3i lo = c, hi = c;
        lo[a] = std::max(c[a] - 1, 0);
        hi[a] = std::min(c[a] + 1, res[a] - 1);
        g[a] = hi[a] > lo[a] ? (phi(hi[0], hi[1], hi[2]) - phi(lo[0], lo[1], lo[2])) / (hi[a] - lo[a]) : 0.0;
    }
    int a = 0;
    for (int b = 1; b < 3; ++b)
        if (std::abs(g[b]) > std::abs(g[a])) a = b;
    return g[a] == 0.0 ? -1 : a;
}

/// The columns along axis `a` through the cells next to c, and the zero's height in them.
struct Columns {
    const Array3<Vec3<float>>& crossing;
    const Array3<double>& phi;
    Vec3i c;
    int a, b1, b2;
    bool airAbove; ///< along +a the columns leave the liquid

    /// The height (cells along a, from c) of the crossing of the right orientation nearest to
    /// `predicted`, within `reach` edges of it, in the column at offsets (o1, o2) across
    /// (mirrored at the walls); infinity where there is none.
    double height(int o1, int o2, double predicted, int reach) const
    {
        const Vec3i res = phi.size();
        double best = std::numeric_limits<double>::infinity();
        // The edges c[a] + t for t in from .. to that lie inside (an edge needs its upper cell),
        // walked by the axis' stride.
        const int from = std::max(int(std::floor(predicted)) - reach, -c[a]);
        const int to = std::min(int(std::floor(predicted)) + reach, res[a] - 2 - c[a]);
        if (from > to) return best;
        Vec3i q = c;
        q[b1] = mirrorIndex(c[b1] + o1, res[b1]);
        q[b2] = mirrorIndex(c[b2] + o2, res[b2]);
        q[a] = c[a] + from;
        const size_t stride = phi.strides()[size_t(a)], first = phi.index(q[0], q[1], q[2]);
        const Vec3<float>* edge = crossing.data() + first; // crossing and phi share the grid
        const double* side = phi.data() + first;
        for (int t = from; t <= to; ++t, edge += stride, side += stride) {
            const float f = (*edge)[a];
            if (f < 0 || (*side < 0) != airAbove) continue;
            const double hgt = t + double(f);
            if (std::abs(hgt - predicted) < std::abs(best - predicted)) best = hgt;
        }
        return best;
    }
};

/// The liquid's mean curvature (1 / cells, positive where convex) of the least-squares quadric
/// through heights H(u, v), u, v in -2 .. 2 (orthogonal sums on the symmetric grid).
double quadricCurvature(const double (&height)[5][5], bool airAbove)
{
    double hx = 0, hy = 0, hxx = 0, hyy = 0, hxy = 0;
    for (int o1 = 0; o1 < 5; ++o1)
        for (int o2 = 0; o2 < 5; ++o2) {
            const double u = o1 - 2, v = o2 - 2, hgt = height[o1][o2];
            hx += u * hgt / 50.0;
            hy += v * hgt / 50.0;
            hxx += (u * u - 2.0) * hgt / 35.0;
            hyy += (v * v - 2.0) * hgt / 35.0;
            hxy += u * v * hgt / 100.0;
        }
    const double q = 1.0 + hx * hx + hy * hy;
    // Liquid below the heights (air above): convex where the heights peak.
    return (airAbove ? -1.0 : 1.0) * (hxx * (1.0 + hy * hy) + hyy * (1.0 + hx * hx) - 2.0 * hxy * hx * hy) / (q * std::sqrt(q));
}

/// The mean curvature at cell c next to the surface, from the 5 x 5 columns along phi's
/// dominant axis; NaN where some column holds no crossing near where the plane through c's own
/// crossing, with phi's slope, meets it (thin sheets, spray, corners).
double curvatureAt(const Array3<Vec3<float>>& crossing, const Array3<double>& phi, const Vec3i& c)
{
    constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
    Vec3d g;
    const int a = dominantAxis(phi, c, g);
    if (a < 0) return kNone;
    const Columns columns{crossing, phi, c, a, (a + 1) % 3, (a + 2) % 3, g[a] > 0};
    const double own = columns.height(0, 0, 0.0, 1);
    if (!std::isfinite(own)) return kNone;
    const Vec3i res = phi.size();
    const int b1 = columns.b1, b2 = columns.b2;
    const double slope1 = -g[b1] / g[a], slope2 = -g[b2] / g[a];
    double height[5][5];
    for (int o1 = 0; o1 < 5; ++o1)
        for (int o2 = 0; o2 < 5; ++o2) {
            // Past a wall the column is the mirror image of one inside: predicted there.
            const int at1 = mirrorIndex(c[b1] + o1 - 2, res[b1]) - c[b1], at2 = mirrorIndex(c[b2] + o2 - 2, res[b2]) - c[b2];
            height[o1][o2] = columns.height(o1 - 2, o2 - 2, own + slope1 * at1 + slope2 * at2, 2);
            if (!std::isfinite(height[o1][o2])) return kNone;
        }
    return quadricCurvature(height, columns.airAbove);
}

} // namespace

/// Moves the zero level of `phi` out by c kappa dx^2 (kernelCurvature) at every cell next to it,
/// kappa the mean curvature of the liquid (positive where it is convex) from the heights of the
/// exact crossings (`crossing`, the fraction along +axis from each cell) in the 5 x 5 columns
/// along the surface's dominant axis, through a least-squares quadric. The correction sharpens:
/// a one-cell second difference would raise grid-scale noise of the surface by up to 1.8x along
/// an axis (2.6x on the diagonal checkerboard), the five-point least-squares one by at most
/// 1.18x, and it damps the grid's Nyquist mode (0.89x).
/// The bias is a resolved surface's: the correction fades out between kappa dx = 0.25 and 0.5
/// (balls of 8 and 4 cells' radius), so that spray, thin sheets and corners keep their surface.
/// `moves` lists what moved (for the output surface).
void correctCurvatureBias(const Array3<Vec3<float>>& crossing, Array3<double>& phi, const GridSpec& spec, double bias,
                          const Vec3i& lo, const Vec3i& hi, std::vector<SurfaceShift>* moves)
{
    const Vec3i res = spec.resolution;
    const double dx = spec.dx;
    // Computed from phi and the crossings as they are, then applied: a cell's move never feeds
    // its neighbours' fits, and the result does not depend on the thread count. Only cells next
    // to a crossing move, and every crossing and both its cells lie in [lo, hi): the scan stays there.
    std::vector<std::vector<std::pair<size_t, double>>> shifts(static_cast<size_t>(res[2]));
    parallelForLayers(lo[2], hi[2], [&](int k) {
        for (int j = lo[1]; j < hi[1]; ++j) {
            // Through pointers (most of a grid has no crossing: the scan is the cost there).
            const CrossingRow row(crossing, j, k);
            for (int i = lo[0]; i < hi[0]; ++i) {
                bool next = false; // a crossing on one of the cell's edges
                for (int a = 0; a < 3 && !next; ++a) next = row.up(i, a) >= 0 || row.below(i, a) >= 0;
                if (!next) continue;
                const double kappa = curvatureAt(crossing, phi, {i, j, k});
                if (std::isnan(kappa)) continue;
                const double size = std::abs(kappa);
                const double weight = size <= kFullUpTo ? 1.0 : size >= kNoneFrom ? 0.0 : (kNoneFrom - size) / (kNoneFrom - kFullUpTo);
                if (weight > 0.0) shifts[size_t(k)].push_back({phi.index(i, j, k), bias * kappa * weight * dx});
            }
        }
    });
    for (const auto& layer : shifts)
        for (const auto& [cell, shift] : layer) {
            phi[cell] -= shift;
            if (moves) moves->push_back({uint32_t(cell), float(shift)});
        }
}

} // namespace fabsim::surface
