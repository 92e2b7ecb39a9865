/// @brief The inverse of an ocean's map and its material velocity at one time, sampled once
/// per lattice node and interpolated, so that a FAB's bands and boundary ask Newton once per
/// node instead of once per point (bench/RESULTS.md, issue #8: the ocean's share of the step).
///
/// A wave FAB's stages ask the label of an Eulerian point, l(x, t) (OceanMap::label, Newton on
/// the map), at every band point, node and closed face of the grid and at every damped particle:
/// about 500,000 queries per step in the JONSWAP window, most of its step. The label and the material velocity are smooth
/// at the lattice scale (the simulated ocean is band-limited to waves of 16 cells and more), so
/// they are sampled exactly (Newton to 1e-10 m) at the nodes of a lattice of spacing H, with
/// their gradients (d l / d x = J^{-1}; d v / d x = (d v / d l) J^{-1}), and interpolated by
///     f(x) = sum_c w_c(x) (f_c + (1/2) grad f_c . (x - x_c)),
/// w_c the trilinear weights of the cell's 8 corners: the mean of trilinear interpolation and
/// of the corners' first-order Taylor expansions, whose second-order errors are equal and
/// opposite (1-D: +-(1/2) f'' H^2 s (1 - s)), so the scheme is third order. It reproduces every
/// quadratic and the mixed cubics (x^2 y, x y z) exactly; each axis's pure cube errs by at most
/// H^3 |f_aaa| / 125 (|s (1 - s) (2 s - 1)| / 12 <= 0.0080), so a wave component of amplitude a
/// and direction khat errs by at most 0.0080 (k H)^3 a e^{kh} (|khat_x|^3 + |khat_y|^3 + 1):
/// 0.39% to 0.77% of a at the surface at H = lambda / 8 (tested; the gradient is the trilinear
/// mean of the corners', second order).
///
/// The lattice answers only where this holds; elsewhere the caller inverts exactly (`false`):
/// outside its region, next to a node whose inversion did not converge (air above a steep
/// trough) or whose label lies higher above the still surface than the map's `latticeHeight`
/// (2.5 / k_max: wave trains and spectra continue their maps to first order above h = 0, whose
/// curvature grows as 1 + k h there), and, for the velocity (whose label is clamped to the
/// water, h <= 0, WaveFab.cc), in a cell whose corners lie on both sides of the surface (the
/// clamp's kink; the wave material then takes the exact velocity at the interpolated label).
/// The label itself needs no clamp: the map continues above the surface, C1 across it (the
/// interpolation is second order in the cells across the surface).
///
/// Nodes are filled lazily in tiles of 4^3 (the labels and the velocities separately), on the
/// first query that needs them, so a lattice costs what its queries reach: a FAB's bands, not
/// its region. A node's values are a pure function of its position and time, so results do not
/// depend on the thread count or on which queries came first. Thread-safe; a fill that throws
/// leaves its tile empty for the next query.
/// Units: metres, seconds.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"
#include "fabsim/ocean/OceanMap.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

namespace fabsim::ocean {

class InverseLattice {
public:
    /// The lattice of spacing `spacing` (m) whose nodes cover `region`, for the map at time t.
    InverseLattice(OceanMapPtr ocean, double t, const Aabb& region, double spacing);
    ~InverseLattice();
    InverseLattice(const InverseLattice&) = delete;
    InverseLattice& operator=(const InverseLattice&) = delete;

    double time() const { return mTime; }
    double spacing() const { return mSpacing; }

    /// The label of x and, when asked, d label / d x (J^{-1}); false where the lattice does not
    /// answer (then nothing is written).
    bool label(const Vec3d& x, Vec3d& l, Mat3d* inverseJacobian = nullptr) const;
    /// The material velocity at x (the velocity of its label with h clamped to 0) and, when
    /// asked, d v / d x; false where the lattice does not answer, also across the surface.
    bool velocity(const Vec3d& x, Vec3d& v, Mat3d* gradient = nullptr) const;

    /// Nodes whose labels (velocities) have been computed so far.
    size_t labelNodes() const;
    size_t velocityNodes() const;

private:
    struct Tile;
    /// Tile t (filled with labels, and velocities if `withVelocity`).
    const Tile& tile(const Vec3i& t, bool withVelocity) const;
    /// visit(tile, node index in it, trilinear weight) for the 8 corners of x's cell,
    /// stopping at the first false; false when x is outside or a visit stops.
    template <typename Visit>
    bool forEachCorner(const Vec3d& x, bool withVelocity, Visit&& visit) const;
    void fillLabels(Tile& tile, const Vec3i& first) const;
    void fillVelocities(Tile& tile, const Vec3i& first) const;
    /// The cell of x (its lowest corner) and x's fractions in it; false outside the lattice.
    bool locate(const Vec3d& x, Vec3i& corner, Vec3d& fraction) const;

    OceanMapPtr mOcean;
    double mTime;
    double mSpacing;
    Vec3d mOrigin;
    double mMaxHeight; ///< m: nodes whose label h is higher are not used (OceanMap::latticeHeight)
    Vec3i mNodes;      ///< nodes per axis
    Vec3i mTileCount;  ///< tiles per axis
    mutable std::unique_ptr<std::atomic<Tile*>[]> mTiles;
    mutable std::atomic<size_t> mLabelNodes{0}, mVelocityNodes{0};
};

/// The lattices of an ocean at the last kTimes times used, shared by the ocean's FAB shapes and
/// material velocities. Only a shape frozen for the stages (`WaveFabShape::at`, on the
/// simulation's thread) makes one, on its first distance or velocity query: in a step, its two
/// ends (the bands, the boundary, damping, the material set's deletion). Bounds-only uses (the
/// CFL's), the material set's sub-step samples (`sampleAt`) and the output thread's shapes
/// (`outputAt`) make none, and a material uses a lattice only where one exists (`find`), so
/// which points interpolate does not depend on threads or timing. Thread-safe.
class InverseCache {
public:
    /// Lattices of spacing `spacing` over `region` (the domain, with a margin).
    InverseCache(OceanMapPtr ocean, const Aabb& region, double spacing);
    /// The lattice at t, made if there is none (the least recently used of kTimes is dropped).
    std::shared_ptr<const InverseLattice> at(double t) const;
    /// The lattice at t if the cache holds one, else null (it counts as used).
    std::shared_ptr<const InverseLattice> held(double t) const;
    /// The lattice at t if the cache holds one, else null. The calling thread holds it until its
    /// next `find` that misses its hint (another time or cache, or a change of the cache since):
    /// a thread-local hint, so a span of queries takes no lock; it is checked against the
    /// cache's generation, so a lattice the cache has dropped is not used. Not a use (no lock).
    const InverseLattice* find(double t) const;
    double spacing() const { return mSpacing; }
    const Aabb& region() const { return mRegion; }
    const OceanMap* ocean() const { return mOcean.get(); }

    /// Times kept. A simulation uses two at once (its step's ends, each asked every step through
    /// `at` or `held`), so several simulations of one scene (Python) can share a cache.
    static constexpr size_t kTimes = 8;

private:
    OceanMapPtr mOcean;
    Aabb mRegion;
    double mSpacing;
    uint64_t mId; ///< unique per cache, for the threads' hints
    mutable std::atomic<uint64_t> mGeneration{0}; ///< changes whenever a lattice is added or dropped
    mutable std::mutex mMutex;
    /// The lattice at t, moved to the back as the most recently used, or null; under mMutex.
    std::shared_ptr<const InverseLattice> usedLocked(double t) const;

    mutable std::vector<std::shared_ptr<const InverseLattice>> mLattices; ///< least recently used first
};

using InverseCachePtr = std::shared_ptr<const InverseCache>;

/// The lattice spacing for an ocean on a grid of cell dx: the shortest carried wave over
/// `nodesPerWavelength` (at 8 the interpolation errs by at most 0.39-0.77% of a component's
/// amplitude at the surface), within [dx / 2, 2 dx] (finer than half a cell would cost more
/// nodes than the points they serve).
double inverseLatticeSpacing(const OceanMap& ocean, double dx, double nodesPerWavelength = 8.0);

} // namespace fabsim::ocean
