/// @brief The box of cells that hold particles, from the particles' sorted cell starts.
#pragma once

#include "fabsim/core/Math.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace fabsim {

/// Cells [lo, hi) of a grid.
struct CellBox {
    Vec3i lo{0}, hi{0};
    bool empty() const { return lo[0] >= hi[0] || lo[1] >= hi[1] || lo[2] >= hi[2]; }
    bool covers(const Vec3i& res) const { return lo == Vec3i(0) && hi == res; }
    Vec3i size() const { return hi - lo; }
    /// Grown to hold the cells [from, to) (an empty box becomes them).
    void include(const Vec3i& from, const Vec3i& to)
    {
        if (empty()) {
            lo = from;
            hi = to;
            return;
        }
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], from[a]);
            hi[a] = std::max(hi[a], to[a]);
        }
    }
    /// Every cell of a grid of `res` cells.
    static CellBox whole(const Vec3i& res) { return {Vec3i(0), res}; }
    /// Clipped to a grid of `res` cells.
    CellBox clipped(const Vec3i& res) const { return grown(0, res); }
    /// Its cells that are not on a side it shares with no wall of the grid of `res` cells: the
    /// cells whose 3^3 neighbours it holds, or that lie against the grid's wall.
    CellBox inner(const Vec3i& res) const
    {
        if (empty()) return *this;
        CellBox b = *this;
        for (int a = 0; a < 3; ++a) {
            if (b.lo[a] > 0) ++b.lo[a];
            if (b.hi[a] < res[a]) --b.hi[a];
        }
        return b;
    }
    /// Grown by n cells on each side and clipped to a grid of `res` cells (empty stays empty).
    CellBox grown(int n, const Vec3i& res) const
    {
        if (empty()) return *this;
        CellBox g;
        for (int a = 0; a < 3; ++a) {
            g.lo[a] = std::max(0, lo[a] - n);
            g.hi[a] = std::min(res[a], hi[a] + n);
        }
        return g;
    }
    /// Whether cell (i, j, k) is one of the box's.
    bool contains(int i, int j, int k) const
    {
        return i >= lo[0] && i < hi[0] && j >= lo[1] && j < hi[1] && k >= lo[2] && k < hi[2];
    }
    /// The faces normal to `axis` of the box's cells: one more along the axis (none if empty).
    CellBox faces(int axis) const
    {
        CellBox f = *this;
        if (!empty()) ++f.hi[axis];
        return f;
    }
};

/// The cells [lo, hi) where a particle's kernel can reach: the cells holding particles grown by
/// `grow` on each side and clipped to the grid (`res` cells), the low corner rounded down to
/// even (the particle surface's 2^3 blocks' alignment, so that a block's single-precision sums
/// are the same as over the whole grid); empty without particles. `cellStart` is
/// Particles::sortByCell's. Beyond the box every cell sees no particle: a window in a large
/// domain (the lake x4) pays for its water's box instead of passes over every cell
/// (bench/RESULTS.md, issue #9).
inline CellBox particleBox(const std::vector<uint32_t>& cellStart, const Vec3i& res, int grow)
{
    // The sorted particles' cell starts are a prefix sum: a layer's or a row's particles are
    // one difference, and a row's first and last occupied cells two binary searches.
    CellBox occupied;
    const size_t nx = size_t(res[0]), layer = nx * size_t(res[1]);
    for (int k = 0; k < res[2]; ++k) {
        if (cellStart[(size_t(k) + 1) * layer] == cellStart[size_t(k) * layer]) continue;
        for (int j = 0; j < res[1]; ++j) {
            const uint32_t* c = cellStart.data() + size_t(k) * layer + size_t(j) * nx;
            if (c[nx] == c[0]) continue;
            const int first = int(std::upper_bound(c, c + nx + 1, c[0]) - c) - 1;
            const int last = int(std::lower_bound(c, c + nx + 1, c[nx]) - c) - 1;
            occupied.include({first, j, k}, {last + 1, j + 1, k + 1});
        }
    }
    CellBox box;
    if (occupied.empty()) return box;
    for (int a = 0; a < 3; ++a) {
        box.lo[a] = std::max(0, occupied.lo[a] - grow) & ~1;
        box.hi[a] = std::min(res[a], occupied.hi[a] + grow);
    }
    return box;
}

} // namespace fabsim
