/// @brief A FAB's distance on a grid lattice, queried in its narrow band only (FabBand.h).
#include "fabsim/fab/FabBand.h"

#include "fabsim/core/Allocator.h"
#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/core/Particles.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <optional>
#include <vector>

namespace fabsim::fab {

void NearWater::build(const Particles& particles, const GridSpec& spec, int marginCells, std::span<const Aabb> boxes)
{
    mSpec = spec;
    for (int a = 0; a < 3; ++a) mBlocks[a] = (spec.resolution[a] + kBlock - 1) / kBlock;
    const size_t count = size_t(mBlocks[0]) * size_t(mBlocks[1]) * size_t(mBlocks[2]);
    std::vector<uint8_t> marked(count, 0);
    const auto blockIndex = [&](const Vec3i& b) { return size_t(b[0]) + size_t(mBlocks[0]) * (size_t(b[1]) + size_t(mBlocks[1]) * size_t(b[2])); };
    parallelFor(0, particles.size(), [&](size_t p) {
        const Vec3i c = spec.cellOf(particles.position(p));
        std::atomic_ref<uint8_t>(marked[blockIndex({c[0] / kBlock, c[1] / kBlock, c[2] / kBlock})]).store(1, std::memory_order_relaxed);
    }, 4096);
    // Dilated by the margin in whole blocks, one axis at a time: a cell within the margin of a
    // particle's cell lies within ceil(margin / kBlock) blocks of the particle's block.
    const int reach = (std::max(marginCells, 0) + kBlock - 1) / kBlock;
    std::vector<uint8_t> next(count, 0);
    for (int axis = 0; axis < 3; ++axis) {
        Vec3i b;
        for (b[2] = 0; b[2] < mBlocks[2]; ++b[2])
            for (b[1] = 0; b[1] < mBlocks[1]; ++b[1])
                for (b[0] = 0; b[0] < mBlocks[0]; ++b[0]) {
                    uint8_t any = 0;
                    Vec3i o = b;
                    for (o[axis] = std::max(b[axis] - reach, 0); o[axis] <= std::min(b[axis] + reach, mBlocks[axis] - 1) && !any; ++o[axis])
                        any = marked[blockIndex(o)];
                    next[blockIndex(b)] = any;
                }
        std::swap(marked, next);
    }
    for (const Aabb& box : boxes) {
        const Vec3i lo = spec.cellOf(box.min) / kBlock, hi = spec.cellOf(box.max) / kBlock;
        for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j)
                for (int i = lo[0]; i <= hi[0]; ++i) marked[blockIndex({i, j, k})] = 1;
    }
    mNear = std::move(marked);
}

bool NearWater::touches(const Vec3d& lo, const Vec3d& hi) const
{
    if (mNear.empty()) return false;
    const Vec3i first = mSpec.cellOf(lo) / kBlock, last = mSpec.cellOf(hi) / kBlock;
    for (int k = first[2]; k <= last[2]; ++k)
        for (int j = first[1]; j <= last[1]; ++j)
            for (int i = first[0]; i <= last[0]; ++i)
                if (mNear[size_t(i) + size_t(mBlocks[0]) * (size_t(j) + size_t(mBlocks[1]) * size_t(k))]) return true;
    return false;
}

bool FabBand::boundOf(const BoundaryField& shape, const Vec3i& lo, const Vec3i& hi, double& bound, size_t& queried) const
{
    const double dx = mSpec.dx;
    Vec3d mid;
    double r2 = 0.0;
    for (int a = 0; a < 3; ++a) {
        const double half = 0.5 * (hi[a] - 1 - lo[a]);
        mid[a] = lo[a] + half;
        r2 += half * half;
    }
    const double radius = std::sqrt(r2) * dx;
    const Vec3d centre = point(mid[0], mid[1], mid[2]);
    const double outside = mBox.distanceTo(centre);
    if (outside > mWidth.outside + radius) {
        bound = outside - radius; // the distance to the box is 1-Lipschitz: no safety needed
        return true;
    }
    const double reach = kLipschitz * radius;
    // A cheaper bound of the distance where the shape has one (a wave FAB's deep water): it
    // bounds the distance at the centre, and so the tile, as the distance would, more loosely.
    if (const double cheap = shape.distanceBound(centre);
        cheap != 0.0 && std::abs(cheap) - reach > (cheap > 0.0 ? mWidth.outside : mWidth.inside)) {
        bound = std::copysign(std::abs(cheap) - reach, cheap);
        return true;
    }
    const double d = shape.signedDistance(centre);
    ++queried;
    if (d - reach <= mWidth.outside && d + reach >= -mWidth.inside) return false;
    bound = std::copysign(std::abs(d) - reach, d);
    return true;
}

void FabBand::fill(const Tile& tile, const Vec3i& lo, const Vec3i& hi, double value)
{
    for (int k = lo[2]; k < hi[2]; ++k)
        for (int j = lo[1]; j < hi[1]; ++j)
            for (int i = lo[0]; i < hi[0]; ++i) valueAt(tile, i, j, k) = value;
}

double FabBand::planeValue(const Tile& t, int i, int j, int k) const
{
    const Vec3d x = point(i, j, k);
    const double d = dot(x, t.normal) - t.value;
    if (!t.clamp || std::abs(d) < 0.999 * t.reach) return d;
    return ballOf(tileFirst(i, j, k), t.reach).clamp(x, d);
}

void FabBand::readRow(int j, int k, int lo, int hi, double* out) const
{
    // The row's tiles are consecutive in the table, and its points at one offset in each tile.
    const size_t rowTiles = tileOf({0, j, k}), inTile = localIndex(0, j, k);
    const double dx = mSpec.dx;
    const double y = mSpec.origin[1] + (j + mOffset) * dx, z = mSpec.origin[2] + (k + mOffset) * dx;
    for (int i = lo; i < hi;) {
        const Tile& t = mTileData[rowTiles + size_t(i / kTile)];
        const int first = i / kTile * kTile, end = std::min(hi, first + kTile);
        switch (t.kind) {
        case Tile::Kind::Bound:
            for (int n = i; n < end; ++n) out[n - lo] = t.value;
            break;
        case Tile::Kind::Values: {
            const double* values = mValues.data() + t.slot * kTilePoints + inTile; // the tile's row, from `first`
            for (int n = i; n < end; ++n) out[n - lo] = values[n - first];
            break;
        }
        case Tile::Kind::Plane: {
            // planeValue's expression (the same sum: this file is built without contraction, so
            // the two round alike), its y and z products taken once for the row; the clamp where
            // it may act, after, with the tile's ball made once.
            const double py = y * t.normal[1], pz = z * t.normal[2], n0 = t.normal[0], offset = t.value;
            for (int n = i; n < end; ++n) out[n - lo] = (mSpec.origin[0] + (n + mOffset) * dx) * n0 + py + pz - offset;
            if (!t.clamp) break;
            std::optional<Ball> ball;
            for (int n = i; n < end; ++n) {
                double& d = out[n - lo];
                if (std::abs(d) < 0.999 * t.reach) continue;
                if (!ball) ball = ballOf(tileFirst(n, j, k), t.reach);
                d = ball->clamp(point(n, j, k), d);
            }
            break;
        }
        }
        i = end;
    }
}

void FabBand::lowerTo(Array3<double>& field) const
{
    if (field.size() != mSize) throw InternalError("FabBand::lowerTo: a field of another lattice");
    parallelForLayers(0, mSize[2], [&](int k) {
        std::vector<double> row(static_cast<size_t>(mSize[0]));
        for (int j = 0; j < mSize[1]; ++j) {
            readRow(j, k, 0, mSize[0], row.data());
            double* f = field.data() + field.index(0, j, k);
            for (int i = 0; i < mSize[0]; ++i) f[i] = std::min(f[i], row[size_t(i)]);
        }
    });
}

// A tile where the shape is one plane within the band's reach of every point (a lake's
// surface away from its window) takes the plane's distance at one query for the tile: it
// is the shape's (to rounding) at x wherever it is under g = R - |x - c| in magnitude, R
// and c the ball's, which holds in the band (|d| <= width < reach <= g); beyond g the
// shape's is at least g in magnitude (Shape::localForm), so +-g bounds it there.
bool FabBand::planeTile(const BoundaryField& shape, const Vec3i& first, double reach, size_t& queried, size_t& kept)
{
    const Ball ball = ballOf(first, reach);
    const LocalForm form = shape.localForm(ball.centre, ball.radius);
    if (form.kind != LocalForm::Kind::Plane) return false;
    Tile& held = mTileData[tileOf(first)];
    ++queried;
    // The plane the tile's values came from last time (a lake's surface that its window
    // slides along): its values are these, bit for bit.
    if (held.holds(form, reach)) {
        ++kept;
        return true;
    }
    held.kind = Tile::Kind::Plane;
    held.normal = form.normal;
    held.value = form.offset;
    held.reach = reach;
    // g >= reach at every point of the tile: where no point's plane distance can reach it
    // (the centre's plus the half diagonal, with a margin for rounding), nothing is clamped.
    held.clamp = std::abs(dot(ball.centre, form.normal) - form.offset) + ball.halfDiagonal >= 0.999 * reach;
    return true;
}

// The band's tiles in blocks of 2^3 points, bounded as the tiles are (the tile's reach is
// 2.6 dx, a block's 0.87 dx: the points queried hug the band); the rest queried.
void FabBand::exactTile(const BoundaryField& shape, const Vec3i& first, size_t& queried)
{
    const Vec3i end = tileEnd(first);
    const Tile& tile = valuesTile(first);
    for (int bk = first[2]; bk < end[2]; bk += 2)
        for (int bj = first[1]; bj < end[1]; bj += 2)
            for (int bi = first[0]; bi < end[0]; bi += 2) {
                const Vec3i lo(bi, bj, bk), hi(std::min(bi + 2, end[0]), std::min(bj + 2, end[1]), std::min(bk + 2, end[2]));
                const bool single = hi[0] - lo[0] == 1 && hi[1] - lo[1] == 1 && hi[2] - lo[2] == 1;
                double bound;
                if (!single && boundOf(shape, lo, hi, bound, queried)) {
                    fill(tile, lo, hi, bound);
                    continue;
                }
                for (int k = lo[2]; k < hi[2]; ++k)
                    for (int j = lo[1]; j < hi[1]; ++j)
                        for (int i = lo[0]; i < hi[0]; ++i) {
                            valueAt(tile, i, j, k) = shape.signedDistance(point(i, j, k));
                            ++queried;
                        }
            }
}

// Far from the water: the trilinear interpolation of the distances at the tile's corner points
// (one point on an axis where the tile is one point thick).
void FabBand::coarseTile(const BoundaryField& shape, const Vec3i& first, size_t& queried)
{
    const Vec3i end = tileEnd(first), last(end[0] - 1, end[1] - 1, end[2] - 1);
    const Tile& tile = valuesTile(first);
    double corner[2][2][2] = {};
    for (int c = 0; c < 8; ++c) {
        const int a = c & 1, b = (c >> 1) & 1, e = c >> 2;
        if ((a && last[0] == first[0]) || (b && last[1] == first[1]) || (e && last[2] == first[2])) continue;
        corner[e][b][a] = shape.signedDistance(point(a ? last[0] : first[0], b ? last[1] : first[1], e ? last[2] : first[2]));
        ++queried;
    }
    const auto weight = [&](int axis, int n) { return last[axis] == first[axis] ? 0.0 : double(n - first[axis]) / double(last[axis] - first[axis]); };
    for (int k = first[2]; k < end[2]; ++k) {
        const double wz = weight(2, k);
        for (int j = first[1]; j < end[1]; ++j) {
            const double wy = weight(1, j);
            for (int i = first[0]; i < end[0]; ++i) {
                const double wx = weight(0, i);
                double v = 0.0;
                for (int c = 0; c < 8; ++c) {
                    const int a = c & 1, b = (c >> 1) & 1, e = c >> 2;
                    const double w = (a ? wx : 1.0 - wx) * (b ? wy : 1.0 - wy) * (e ? wz : 1.0 - wz);
                    if (w != 0.0) v += w * corner[e][b][a];
                }
                valueAt(tile, i, j, k) = v;
            }
        }
    }
}

void FabBand::build(const BoundaryField& shape, const GridSpec& spec, Lattice lattice, Width width, double time,
                    const NearWater* near)
{
    const bool wasBuilt = mBuilt;
    mBuilt = false; // until this build is whole: one that throws leaves no band that `covers`
    const Vec3i n = lattice == Lattice::Nodes ? spec.nodeResolution() : spec.resolution;
    mOffset = lattice == Lattice::Nodes ? 0.0 : 0.5;
    const Vec3i tiles((n[0] + kTile - 1) / kTile, (n[1] + kTile - 1) / kTile, (n[2] + kTile - 1) / kTile);
    const size_t tileCount = size_t(tiles[0]) * size_t(tiles[1]) * size_t(tiles[2]);
    // The planes tiles hold are those of this lattice of this grid only (and of a whole build).
    if (mSize != n || !wasBuilt || mLattice != lattice || mSpec != spec) mTileData.assign(tileCount, Tile());
    mSize = n;
    mSpec = spec;
    mTiles = tiles;
    mBox = shape.bounds();
    mWidth = width;
    mCoarse.assign(tileCount, 0);
    mCoarseTiles = 0;
    const auto firstOf = [&](size_t t) {
        return Vec3i(int(t % size_t(tiles[0])) * kTile, int((t / size_t(tiles[0])) % size_t(tiles[1])) * kTile,
                     int(t / (size_t(tiles[0]) * size_t(tiles[1]))) * kTile);
    };

    // Pass 1: one query (or the box distance) per tile; far tiles get their bound, band tiles a
    // flag. Queries are counted per task and added once: an atomic counted per query is one
    // cache line both threads write, which made this stage slower on two threads than on one.
    std::atomic<size_t> queries{0};
    std::vector<uint8_t> inBand(tileCount, 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tileCount, 16), [&](const tbb::blocked_range<size_t>& r) {
        size_t queried = 0;
        for (size_t t = r.begin(); t != r.end(); ++t) {
            const Vec3i lo = firstOf(t), hi = tileEnd(lo);
            double bound;
            if (boundOf(shape, lo, hi, bound, queried)) {
                Tile& tile = mTileData[t];
                tile.kind = Tile::Kind::Bound;
                tile.value = bound;
                tile.reach = -1.0;
                tile.slot = kNoSlot;
            } else {
                inBand[t] = 1;
            }
        }
        queries.fetch_add(queried, std::memory_order_relaxed);
    });

    mBandTiles.clear();
    for (size_t t = 0; t < tileCount; ++t)
        if (inBand[t]) mBandTiles.push_back(firstOf(t));

    // Pass 2: the band's tiles: one plane's, else (pass 3) exact or, far from the water, coarse.
    // Counted per chunk of 4 tiles and added once per chunk, as in pass 1: an atomic per tile (two
    // for a kept plane tile) on one shared line made this pass slower on two threads than on one
    // (bench/RESULTS.md, issue #9: the lake x4's fab_bands 1.77 ms per step on one thread, 2.52
    // on two).
    mReach = std::max(width.inside, width.outside) + 0.5 * spec.dx;
    std::atomic<size_t> kept{0}, coarse{0};
    std::vector<uint8_t> notPlane(mBandTiles.size(), 0);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, mBandTiles.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
        size_t queried = 0, keptHere = 0;
        for (size_t b = r.begin(); b != r.end(); ++b) notPlane[b] = !planeTile(shape, mBandTiles[b], mReach, queried, keptHere);
        queries.fetch_add(queried, std::memory_order_relaxed);
        kept.fetch_add(keptHere, std::memory_order_relaxed);
    });
    // Slots for the values of the tiles that are not a plane's, in band order.
    std::vector<size_t> valued;
    for (size_t b = 0; b < mBandTiles.size(); ++b) {
        Tile& tile = mTileData[tileOf(mBandTiles[b])];
        tile.slot = notPlane[b] ? uint32_t(valued.size()) : kNoSlot;
        if (notPlane[b]) valued.push_back(b);
    }
    if (valued.size() >= size_t(kNoSlot) / kTilePoints) throw InternalError("FabBand: too many band tiles");
    resizeFitted(mValues, valued.size() * kTilePoints);
    // Pass 3: their values.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, valued.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
        size_t queried = 0, coarseHere = 0;
        for (size_t v = r.begin(); v != r.end(); ++v) {
            const Vec3i first = mBandTiles[valued[v]];
            if (near && !touches(*near, first)) {
                coarseTile(shape, first, queried);
                mCoarse[tileOf(first)] = 1;
                ++coarseHere;
                continue;
            }
            exactTile(shape, first, queried);
        }
        queries.fetch_add(queried, std::memory_order_relaxed);
        coarse.fetch_add(coarseHere, std::memory_order_relaxed);
    });
    mQueries = queries.load();
    mKeptTiles = kept.load();
    mCoarseTiles = coarse.load();
    mLattice = lattice;
    mTime = time;
    mBuilt = true;
}

std::vector<Vec3i> FabBand::tilesToRefine(const NearWater& near) const
{
    std::vector<Vec3i> tiles;
    if (mCoarseTiles == 0) return tiles;
    for (const Vec3i& first : mBandTiles)
        if (mCoarse[tileOf(first)] && touches(near, first)) tiles.push_back(first);
    return tiles;
}

void FabBand::refine(const BoundaryField& shape, std::span<const Vec3i> tiles)
{
    for (const Vec3i& first : tiles) { // each still coarse, and listed once (2: listed)
        if (mCoarseTiles == 0 || mCoarse[tileOf(first)] != 1)
            throw InternalError("FabBand::refine: a tile that is not coarse or is listed twice (a stale tilesToRefine list)");
        mCoarse[tileOf(first)] = 2;
    }
    std::atomic<size_t> queries{0};
    parallelFor(0, tiles.size(), [&](size_t b) {
        size_t queried = 0, keptHere = 0;
        if (!planeTile(shape, tiles[b], mReach, queried, keptHere)) exactTile(shape, tiles[b], queried);
        mCoarse[tileOf(tiles[b])] = 0;
        queries.fetch_add(queried, std::memory_order_relaxed);
    }, 1);
    mCoarseTiles -= tiles.size();
    mQueries += queries.load();
}

} // namespace fabsim::fab
