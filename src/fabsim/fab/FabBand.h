/// @brief A FAB's narrow band: its signed distance on the grid's cell centres or nodes at one
/// instant, queried only near its surface.
///
/// Every stage a FAB reaches needs its distance on a lattice of the grid at t or t + dt: the
/// liquid union and the surface ghosts at the cell centres at t, the seeding band at t, the
/// deletion and the closed cells of the boundary solve at t + dt, the face fractions at the nodes
/// at t + dt [SS17 Sec. 4.1, Fig. 5]. One `FabBand` per FAB, lattice and instant holds it for all
/// of them, so each point is queried once per step rather than once per stage (a wave FAB
/// inverts its map per query), and only where a stage can use the exact value: within the band's
/// inside width below the surface and its outside width above it (`Width`). The two differ: the
/// surface ghosts reach (R + 1) dx into the FAB, while outside it the liquid union reads no value
/// past the particle surface's kernel radius R (the particles' phi is at most R there) and the
/// seeding only as far as the material travels relative to the surface in a step.
///
/// The lattice is visited in tiles of 4^3 points. A distance is 1-Lipschitz, so the query at a
/// tile's centre bounds the whole tile: a tile whose centre lies farther than inside + L r from the
/// surface (r the tile's radius, L = 1.5 covering the first-order distance of deformed wave shapes
/// and interpolated level sets) on the inside, or farther than outside + L r on the outside, is
/// wholly inside or outside, and its points hold that bound (beyond the width on their side, the
/// sign exact) without a query. Tiles outside the shape's box hold the
/// distance to the box, without a query. The remaining tiles are the band, listed (the FAB's
/// active set) for the stages that work in the band only; within them blocks of 2^3 points are
/// bounded the same way, and the points of the rest are queried.
///
/// Stored per tile, so a band's values cost memory in its band tiles only: every tile of the
/// lattice has a 48-byte entry in a table (0.75 bytes a point of whole tiles), a bounded tile
/// keeps its bound there, a plane tile its plane (its values are computed when read, by the
/// expression that gave them when they were stored), and only the other band tiles keep their
/// kTile^3 values.
/// A lake's band is mostly plane tiles. The dense lattice of doubles it replaces (8 bytes a
/// point, three bands a FAB) was 28 bytes a cell of the lake x4 scene (bench/RESULTS.md, issue #9).
///
/// Only near the simulated water must the band be exact (`NearWater`): far from every particle
/// (an ocean window's sea beyond its walls, a lake's far end) only the union, the closed cells
/// and the face fractions read it, and their cells there touch no particle (the union's cells
/// under the FAB's surface enter the pressure solve, and move its solution near the water by
/// rounding only, bench/RESULTS.md). There a band tile that is not one
/// plane is *coarse*: its values are the trilinear interpolation of the shape's distances at
/// the tile's eight corner points, 8 queries instead of up to 64 (`exactAt` is false). A reader
/// that needs the exact value or bound (the seeding, the deletion, the damping, the ghosts)
/// asks the shape there itself; `refine` makes coarse tiles exact where the water has come near.
/// Units: metres. Thread-safe to read after `build`.
#pragma once

#include "fabsim/core/Array3.h"
#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/Error.h"
#include "fabsim/core/MacGrid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

namespace fabsim {
class Particles;
}

namespace fabsim::fab {

/// Blocks of kBlock^3 grid cells within a margin of the cells that hold particles: where the FAB
/// bands are exact (FabBand). Thread-safe to read after `build`.
class NearWater {
public:
    static constexpr int kBlock = 4;
    /// The blocks within `marginCells` cells of a cell holding one of `particles`, and those
    /// `boxes` (world space) touch.
    void build(const Particles& particles, const GridSpec& spec, int marginCells, std::span<const Aabb> boxes = {});
    /// True when the world box [lo, hi] touches a near block (clamped to the grid).
    bool touches(const Vec3d& lo, const Vec3d& hi) const;

private:
    GridSpec mSpec;
    Vec3i mBlocks{0};
    std::vector<uint8_t> mNear; ///< per block, x fastest
};

class FabBand {
public:
    enum class Lattice : uint8_t { CellCentres, Nodes };
    static constexpr int kTile = 4;          ///< points per tile edge
    static constexpr double kLipschitz = 1.5; ///< safety on the distance's slope for the tile test

    /// The band's half-widths (m): exact for -inside <= d <= outside.
    struct Width {
        double inside = 0.0, outside = 0.0;
        bool holds(const Width& w) const { return inside >= w.inside && outside >= w.outside; }
    };

    /// Sample `shape` at time `time` on `lattice`, exact within `width` of its surface; with
    /// `near`, only in the tiles it touches (elsewhere coarse: see above).
    void build(const BoundaryField& shape, const GridSpec& spec, Lattice lattice, Width width, double time,
               const NearWater* near = nullptr);
    /// The coarse tiles (their first points) that `near` touches: `refine` builds them exactly
    /// from `shape` (the shape at `time()`). Empty: nothing to refine (the shape need not be made).
    std::vector<Vec3i> tilesToRefine(const NearWater& near) const;
    void refine(const BoundaryField& shape, std::span<const Vec3i> tiles);
    /// Forget the samples (the next `covers` is false).
    void clear() { mBuilt = false; }

    /// True when built at `time` on `lattice` with a band at least `width` wide on each side.
    bool covers(Lattice lattice, const Width& width, double time) const
    {
        return mBuilt && mLattice == lattice && mWidth.holds(width) && mTime == time;
    }
    /// Keep these samples for another instant (a FAB that does not move).
    void retime(double time) { mTime = time; }

    /// The distance at lattice point (i, j, k): exact within the band (to rounding in a tile
    /// that takes a plane's distance, FabBand.cc), a bound of the right sign beyond it (|value|
    /// greater than the width on its side); in a coarse tile (`exactAt` false) an interpolated
    /// value, neither.
    double operator()(int i, int j, int k) const
    {
        const Tile& t = mTileData[tileOf({i, j, k})];
        switch (t.kind) {
        case Tile::Kind::Bound: return t.value;
        case Tile::Kind::Values: return mValues[t.slot * kTilePoints + localIndex(i, j, k)];
        case Tile::Kind::Plane: break;
        }
        return planeValue(t, i, j, k);
    }
    /// The values of the points (lo .. hi - 1, j, k) into out[0 .. hi - lo): a row, read a tile's
    /// run at a time.
    void readRow(int j, int k, int lo, int hi, double* out) const;
    /// field = min(field, this band) at every lattice point (`field` of the lattice's size).
    void lowerTo(Array3<double>& field) const;
    /// The lattice's points per axis.
    const Vec3i& size() const { return mSize; }
    /// Bytes the band holds (its tiles' table, the band tiles' values and lists).
    size_t bytes() const
    {
        return mTileData.capacity() * sizeof(Tile) + mValues.capacity() * sizeof(double) + mCoarse.capacity() +
               mBandTiles.capacity() * sizeof(Vec3i);
    }
    const Width& width() const { return mWidth; }
    double time() const { return mTime; }

    /// Tiles within the band (their first lattice point, in z, y, x order), and one tile's end.
    const std::vector<Vec3i>& bandTiles() const { return mBandTiles; }
    Vec3i tileEnd(const Vec3i& first) const
    {
        const Vec3i& n = mSize;
        return {std::min(first[0] + kTile, n[0]), std::min(first[1] + kTile, n[1]), std::min(first[2] + kTile, n[2])};
    }
    /// False at a point of a coarse tile: its value is interpolated, neither exact nor a bound.
    bool exactAt(int i, int j, int k) const { return mCoarseTiles == 0 || !mCoarse[tileOf({i, j, k})]; }
    /// The value at (i, j, k) where it is exact, else `shape`'s own there (the shape this band
    /// samples): for the readers that need the value or the bound in coarse tiles too.
    double exactOr(const BoundaryField& shape, int i, int j, int k) const
    {
        return exactAt(i, j, k) ? (*this)(i, j, k) : shape.signedDistance(point(i, j, k));
    }
    /// Band tiles the last build (and refines) left coarse.
    size_t coarseTiles() const { return mCoarseTiles; }
    /// Distance queries spent by the last build and the refines since (tile centres included).
    size_t queries() const { return mQueries; }
    /// Band tiles the last build left as they were: their plane was the one their values came
    /// from at the build before.
    size_t keptTiles() const { return mKeptTiles; }

private:
    static constexpr int kTilePoints = kTile * kTile * kTile;
    static constexpr uint32_t kNoSlot = ~uint32_t(0);

    /// One tile of the lattice: what its points hold.
    struct Tile {
        enum class Kind : uint8_t {
            Bound,  ///< every point the one bound `value` (a tile wholly inside or outside)
            Plane,  ///< the plane's distance, clamped to +-(radius - |x - centre|) if `clamp`
            Values, ///< kTilePoints values at `slot` (queried, bounded in blocks, or coarse)
        };
        // The plane the tile's values came from at the last build (FabBand.cc), so a build that
        // finds the same plane with the same reach leaves the tile as it is.
        Vec3d normal{0.0};
        double value = 0.0;                ///< Bound: the bound; Plane: the plane's offset
        double reach = -1.0;               ///< the plane's reach; < 0: the tile holds no plane's values
        uint32_t slot = kNoSlot;           ///< Values
        Kind kind = Kind::Bound;
        bool clamp = false;
        /// The values are this plane's at this reach: bit for bit (a -0 and a +0 component give
        /// values that differ in their sign bits).
        bool holds(const LocalForm& form, double atReach) const
        {
            const auto same = [](double x, double y) { return std::bit_cast<uint64_t>(x) == std::bit_cast<uint64_t>(y); };
            return kind == Kind::Plane && same(reach, atReach) && same(value, form.offset) &&
                   same(normal[0], form.normal[0]) && same(normal[1], form.normal[1]) && same(normal[2], form.normal[2]);
        }
    };

    static_assert(sizeof(Tile) == 48, "the table's entry size that the header's figures state");

    /// The ball a plane tile's values are the plane's within (FabBand.cc): around the centre of
    /// the tile's points, their half diagonal plus the reach.
    struct Ball {
        Vec3d centre;
        double halfDiagonal, radius;
        /// d clamped to +-(radius - |x - centre|): a plane tile's value at x where d is its plane's.
        double clamp(const Vec3d& x, double d) const
        {
            const double g = radius - length(x - centre);
            return std::clamp(d, -g, g);
        }
    };
    /// The first point of the tile that holds (i, j, k).
    static Vec3i tileFirst(int i, int j, int k) { return {i / kTile * kTile, j / kTile * kTile, k / kTile * kTile}; }
    Ball ballOf(const Vec3i& first, double reach) const
    {
        const Vec3i end = tileEnd(first);
        const Vec3d lo = point(first[0], first[1], first[2]), hi = point(end[0] - 1, end[1] - 1, end[2] - 1);
        const double halfDiagonal = 0.5 * length(hi - lo);
        return {0.5 * (lo + hi), halfDiagonal, halfDiagonal + reach};
    }
    /// A plane tile's value at (i, j, k). The clamp's g is at least the reach at every point of
    /// the tile (FabBand.cc), so within 0.999 of it (a margin for g's rounding) d is returned
    /// as the clamp would, without the ball. Out of line, in FabBand.cc with `readRow`: that file
    /// is built without floating-point contraction, so the two give the same bits.
    double planeValue(const Tile& t, int i, int j, int k) const;
    static size_t localIndex(int i, int j, int k)
    {
        return size_t(unsigned(i) % kTile) + size_t(kTile) * (size_t(unsigned(j) % kTile) + size_t(kTile) * size_t(unsigned(k) % kTile));
    }
    double& valueAt(const Tile& t, int i, int j, int k) { return mValues[t.slot * kTilePoints + localIndex(i, j, k)]; }
    /// The tile at `first` made a Values tile (holding no plane's values) in its slot.
    const Tile& valuesTile(const Vec3i& first)
    {
        Tile& t = mTileData[tileOf(first)];
        if (t.slot == kNoSlot) throw InternalError("FabBand: a band tile without its values' slot");
        t.kind = Tile::Kind::Values;
        t.reach = -1.0;
        return t;
    }

    /// A band tile's values: one plane's (true), or else from its points' queries within the
    /// band (blocks of 2^3 bounded as the tiles are).
    bool planeTile(const BoundaryField& shape, const Vec3i& first, double reach, size_t& queried, size_t& kept);
    void exactTile(const BoundaryField& shape, const Vec3i& first, size_t& queried);
    void coarseTile(const BoundaryField& shape, const Vec3i& first, size_t& queried);
    /// The bound a box of lattice points [lo, hi) takes from the shape's cheap bound at its
    /// centre (BoundaryField::distanceBound) where that decides it, else from one distance query
    /// there; false when the box may hold a point within the band.
    bool boundOf(const BoundaryField& shape, const Vec3i& lo, const Vec3i& hi, double& bound, size_t& queried) const;
    /// A Values tile's points [lo, hi) set to `value`.
    void fill(const Tile& tile, const Vec3i& lo, const Vec3i& hi, double value);
    Vec3d point(double i, double j, double k) const { return mSpec.origin + Vec3d(i + mOffset, j + mOffset, k + mOffset) * mSpec.dx; }
    size_t tileOf(const Vec3i& first) const
    {
        return size_t(first[0] / kTile) + size_t(mTiles[0]) * (size_t(first[1] / kTile) + size_t(mTiles[1]) * size_t(first[2] / kTile));
    }
    /// A node is a corner of the cells on both sides of it: the tile's box reaches half a cell
    /// lower on the node lattice, into the cells its first nodes are the upper corners of.
    bool touches(const NearWater& near, const Vec3i& first) const
    {
        const Vec3i end = tileEnd(first);
        const double below = mOffset == 0.0 ? 0.5 : 0.0;
        return near.touches(point(first[0] - below, first[1] - below, first[2] - below), point(end[0] - 1, end[1] - 1, end[2] - 1));
    }

    Vec3i mSize{0};  ///< the lattice's points per axis
    GridSpec mSpec; ///< the grid of the last build
    double mOffset = 0.5; ///< the lattice's offset from the grid's nodes, in cells
    Vec3i mTiles{0};
    Aabb mBox;          ///< the shape's bounds at the last build
    double mReach = 0.0; ///< a band tile's plane reach at the last build
    std::vector<uint8_t> mCoarse; ///< per tile of the lattice (x fastest): a coarse band tile
    size_t mCoarseTiles = 0;
    std::vector<Tile> mTileData;   ///< per tile of the lattice (x fastest)
    std::vector<double> mValues;   ///< the Values tiles' points, kTilePoints per slot
    std::vector<Vec3i> mBandTiles;
    Lattice mLattice = Lattice::CellCentres;
    Width mWidth;
    double mTime = 0.0;
    size_t mQueries = 0, mKeptTiles = 0;
    bool mBuilt = false;
};

} // namespace fabsim::fab
