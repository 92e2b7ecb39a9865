/// @brief A FAB's distance on a grid lattice, queried in its narrow band only (FabBand.h).
#include "fabsim/fab/FabBand.h"

#include "fabsim/core/Parallel.h"

#include <algorithm>
#include <atomic>
#include <cmath>

namespace fabsim::fab {

namespace {

/// Distance from x to the box (0 inside it); a lower bound of the distance to any shape inside it.
double distanceToBox(const Aabb& box, const Vec3d& x)
{
    double s = 0.0;
    for (int a = 0; a < 3; ++a) {
        const double d = std::max({box.min[a] - x[a], x[a] - box.max[a], 0.0});
        s += d * d;
    }
    return std::sqrt(s);
}

} // namespace

void FabBand::build(const BoundaryField& shape, const GridSpec& spec, Lattice lattice, Width width, double time)
{
    const Vec3i n = lattice == Lattice::Nodes ? spec.nodeResolution() : spec.resolution;
    const double offset = lattice == Lattice::Nodes ? 0.0 : 0.5;
    const Vec3i tiles((n[0] + kTile - 1) / kTile, (n[1] + kTile - 1) / kTile, (n[2] + kTile - 1) / kTile);
    const size_t tileCount = size_t(tiles[0]) * size_t(tiles[1]) * size_t(tiles[2]);
    // The values a tile's plane left are those of this lattice of this grid only.
    if (mDistance.size() != n || !mBuilt || mLattice != lattice || mSpec != spec) {
        mDistance.resize(n);
        mPlaneTiles.assign(tileCount, PlaneTile());
    }
    mSpec = spec;
    const Aabb box = shape.bounds();
    const double dx = spec.dx;
    const auto point = [&](double i, double j, double k) { return spec.origin + Vec3d(i + offset, j + offset, k + offset) * dx; };
    const auto firstOf = [&](size_t t) {
        return Vec3i(int(t % size_t(tiles[0])) * kTile, int((t / size_t(tiles[0])) % size_t(tiles[1])) * kTile,
                     int(t / (size_t(tiles[0]) * size_t(tiles[1]))) * kTile);
    };

    // The bound a box of points [lo, hi) takes from one query at its centre, or false when the
    // box may hold a point within the band (then its points are queried). Queries are counted
    // per task and added once: an atomic counted per query is one cache line both threads
    // write, which made this stage slower on two threads than on one.
    std::atomic<size_t> queries{0};
    const auto boundOf = [&](const Vec3i& lo, const Vec3i& hi, double& bound, size_t& queried) {
        Vec3d mid;
        double r2 = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double half = 0.5 * (hi[a] - 1 - lo[a]);
            mid[a] = lo[a] + half;
            r2 += half * half;
        }
        const double radius = std::sqrt(r2) * dx;
        const Vec3d centre = point(mid[0], mid[1], mid[2]);
        const double outside = distanceToBox(box, centre);
        if (outside > width.outside + radius) {
            bound = outside - radius; // the distance to the box is 1-Lipschitz: no safety needed
            return true;
        }
        const double d = shape.signedDistance(centre);
        ++queried;
        const double reach = kLipschitz * radius;
        if (d - reach <= width.outside && d + reach >= -width.inside) return false;
        bound = std::copysign(std::abs(d) - reach, d);
        return true;
    };
    const auto fill = [&](const Vec3i& lo, const Vec3i& hi, double value) {
        for (int k = lo[2]; k < hi[2]; ++k)
            for (int j = lo[1]; j < hi[1]; ++j)
                for (int i = lo[0]; i < hi[0]; ++i) mDistance(i, j, k) = value;
    };

    // Pass 1: one query (or the box distance) per tile; far tiles get their bound, band tiles a flag.
    std::vector<uint8_t> inBand(tileCount, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tileCount, 16), [&](const tbb::blocked_range<size_t>& r) {
        size_t queried = 0;
        for (size_t t = r.begin(); t != r.end(); ++t) {
            const Vec3i lo = firstOf(t), hi = tileEnd(lo);
            double bound;
            if (boundOf(lo, hi, bound, queried)) {
                fill(lo, hi, bound);
                mPlaneTiles[t].reach = -1.0;
            } else {
                inBand[t] = 1;
            }
        }
        queries.fetch_add(queried, std::memory_order_relaxed);
    });

    mBandTiles.clear();
    for (size_t t = 0; t < tileCount; ++t)
        if (inBand[t]) mBandTiles.push_back(firstOf(t));
    const auto tileOf = [&](const Vec3i& first) { // firstOf's inverse
        return size_t(first[0] / kTile) + size_t(tiles[0]) * (size_t(first[1] / kTile) + size_t(tiles[1]) * size_t(first[2] / kTile));
    };

    // Pass 2: the band's tiles in blocks of 2^3 points, bounded the same way (the tile's reach
    // is 2.6 dx, a block's 0.87 dx: the points queried hug the band); the rest queried.
    std::atomic<size_t> kept{0};
    // Counted per chunk of tiles and added once per chunk, as in pass 1: an atomic per tile (two
    // for a kept plane tile) on one shared line made this pass slower on two threads than on one
    // (bench/RESULTS.md, issue #9: the lake x4's fab_bands 1.77 ms per step on one thread, 2.52
    // on two).
    // A tile where the shape is one plane within the band's reach of every point (a lake's
    // surface away from its window) takes the plane's distance at one query for the tile: it
    // is the shape's (to rounding) at x wherever it is under g = R - |x - c| in magnitude, R
    // and c the ball's, which holds in the band (|d| <= width < reach <= g); beyond g the
    // shape's is at least g in magnitude (Shape::localForm), so +-g bounds it there.
    const double reach = std::max(width.inside, width.outside) + 0.5 * dx;
    const auto buildTile = [&](size_t b, size_t& queried, size_t& keptHere) {
        const Vec3i first = mBandTiles[b], end = tileEnd(first);
        {
            const Vec3d lo = point(first[0], first[1], first[2]), hi = point(end[0] - 1, end[1] - 1, end[2] - 1);
            const Vec3d centre = 0.5 * (lo + hi);
            const double halfDiagonal = 0.5 * length(hi - lo), radius = halfDiagonal + reach;
            const LocalForm form = shape.localForm(centre, radius);
            PlaneTile& held = mPlaneTiles[tileOf(first)];
            if (form.kind == LocalForm::Kind::Plane) {
                // The plane the tile's values came from last time (a lake's surface that its
                // window slides along): its values are these, bit for bit.
                if (held.holds(form, reach)) {
                    ++queried;
                    ++keptHere;
                    return;
                }
                held = {form.normal, form.offset, reach};
                // g >= reach at every point of the tile: where no point's plane distance can
                // reach it (the centre's plus the half diagonal, with a margin for rounding),
                // nothing is clamped.
                const bool clamp = std::abs(dot(centre, form.normal) - form.offset) + halfDiagonal >= 0.999 * reach;
                for (int k = first[2]; k < end[2]; ++k)
                    for (int j = first[1]; j < end[1]; ++j)
                        for (int i = first[0]; i < end[0]; ++i) {
                            const Vec3d x = point(i, j, k);
                            const double d = dot(x, form.normal) - form.offset;
                            if (!clamp) {
                                mDistance(i, j, k) = d;
                                continue;
                            }
                            const double g = radius - length(x - centre);
                            mDistance(i, j, k) = std::clamp(d, -g, g);
                        }
                ++queried;
                return;
            }
        }
        mPlaneTiles[tileOf(first)].reach = -1.0; // its points are queried (or bounded in blocks) below
        for (int bk = first[2]; bk < end[2]; bk += 2)
            for (int bj = first[1]; bj < end[1]; bj += 2)
                for (int bi = first[0]; bi < end[0]; bi += 2) {
                    const Vec3i lo(bi, bj, bk), hi(std::min(bi + 2, end[0]), std::min(bj + 2, end[1]), std::min(bk + 2, end[2]));
                    const bool single = hi[0] - lo[0] == 1 && hi[1] - lo[1] == 1 && hi[2] - lo[2] == 1;
                    double bound;
                    if (!single && boundOf(lo, hi, bound, queried)) {
                        fill(lo, hi, bound);
                        continue;
                    }
                    for (int k = lo[2]; k < hi[2]; ++k)
                        for (int j = lo[1]; j < hi[1]; ++j)
                            for (int i = lo[0]; i < hi[0]; ++i) {
                                mDistance(i, j, k) = shape.signedDistance(point(i, j, k));
                                ++queried;
                            }
                }
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mBandTiles.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
        size_t queried = 0, keptHere = 0;
        for (size_t b = r.begin(); b != r.end(); ++b) buildTile(b, queried, keptHere);
        queries.fetch_add(queried, std::memory_order_relaxed);
        kept.fetch_add(keptHere, std::memory_order_relaxed);
    });
    mQueries = queries.load();
    mKeptTiles = kept.load();
    mLattice = lattice;
    mWidth = width;
    mTime = time;
    mBuilt = true;
}

} // namespace fabsim::fab
