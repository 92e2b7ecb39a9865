/// @brief An ocean's inverse map and material velocity on a lattice (InverseLattice.h).
#include "fabsim/ocean/InverseLattice.h"

#include "fabsim/core/Error.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <thread>

namespace fabsim::ocean {

namespace {

constexpr int kTile = 4;                           ///< nodes per tile edge
constexpr int kTileNodes = kTile * kTile * kTile;

enum : uint8_t { kEmpty = 0, kFilling = 1, kReady = 2 };

/// Node n (x fastest) of the tile whose first node is `first`.
Vec3i tileNode(const Vec3i& first, int n) { return first + Vec3i(n % kTile, (n / kTile) % kTile, n / (kTile * kTile)); }

/// Throws unless `spacing` and `region` give a lattice of a sane size.
void checkLattice(const Aabb& region, double spacing, const char* who)
{
    if (!(spacing > 0.0) || region.isEmpty())
        throw InternalError(std::string(who) + ": a positive spacing and a non-empty region are needed");
    for (int a = 0; a < 3; ++a)
        if (!((region.max[a] - region.min[a]) / spacing < double(1 << 24)))
            throw InternalError(std::string(who) + ": the region is too many nodes wide; raise the spacing");
}

/// Runs `fill` once for `state` (kEmpty -> kFilling -> kReady); other threads wait for it.
template <typename Fill>
void fillOnce(std::atomic<uint8_t>& state, Fill&& fill)
{
    if (state.load(std::memory_order_acquire) == kReady) return;
    for (;;) {
        uint8_t expected = kEmpty;
        if (state.compare_exchange_strong(expected, kFilling, std::memory_order_acq_rel)) {
            try {
                fill();
            } catch (...) {
                state.store(kEmpty, std::memory_order_release); // a waiter fills it (or throws) itself
                throw;
            }
            state.store(kReady, std::memory_order_release);
            return;
        }
        while ((expected = state.load(std::memory_order_acquire)) == kFilling) std::this_thread::yield();
        if (expected == kReady) return;
    }
}

} // namespace

struct InverseLattice::Tile {
    /// A node at y (relative to the lattice's origin) holds f - (1/2) grad f . y and grad f, so
    /// that sum_c w_c (f_c + (1/2) grad f_c . (x - y_c)) = sum_c w_c offset_c + (1/2) (sum_c w_c grad f_c) x.
    struct Label {
        Vec3d offset;
        Mat3d inverseJacobian;
        bool converged = false;
        bool above = false; ///< label h > 0: in the air, where the velocity is the surface's
    };
    struct Velocity {
        Vec3d offset;
        Mat3d gradient;
    };
    std::atomic<uint8_t> labelState{kEmpty}, velocityState{kEmpty};
    Label labels[kTileNodes];
    Velocity velocities[kTileNodes];
};

InverseLattice::InverseLattice(OceanMapPtr ocean, double t, const Aabb& region, double spacing)
    : mOcean(std::move(ocean)), mTime(t), mSpacing(spacing), mOrigin(region.min),
      mMaxHeight(mOcean->maxWavenumber() > 0.0 ? mOcean->latticeHeight() : spacing)
{
    checkLattice(region, spacing, "InverseLattice");
    for (int a = 0; a < 3; ++a) {
        mNodes[a] = std::max(2, int(std::ceil((region.max[a] - region.min[a]) / spacing)) + 1);
        mTileCount[a] = (mNodes[a] + kTile - 1) / kTile;
    }
    const size_t tiles = size_t(mTileCount[0]) * size_t(mTileCount[1]) * size_t(mTileCount[2]);
    mTiles = std::make_unique<std::atomic<Tile*>[]>(tiles);
    for (size_t n = 0; n < tiles; ++n) mTiles[n].store(nullptr, std::memory_order_relaxed);
}

InverseLattice::~InverseLattice()
{
    const size_t tiles = size_t(mTileCount[0]) * size_t(mTileCount[1]) * size_t(mTileCount[2]);
    for (size_t n = 0; n < tiles; ++n) delete mTiles[n].load(std::memory_order_relaxed);
}

size_t InverseLattice::labelNodes() const { return mLabelNodes.load(std::memory_order_relaxed); }
size_t InverseLattice::velocityNodes() const { return mVelocityNodes.load(std::memory_order_relaxed); }

void InverseLattice::fillLabels(Tile& tile, const Vec3i& first) const
{
    size_t filled = 0;
    for (int n = 0; n < kTileNodes; ++n) {
        const Vec3i node = tileNode(first, n);
        if (node[0] >= mNodes[0] || node[1] >= mNodes[1] || node[2] >= mNodes[2]) continue;
        const Vec3d x = mOrigin + Vec3d(node[0], node[1], node[2]) * mSpacing;
        const OceanMap::Inversion r = mOcean->label(x, mTime);
        const double det = determinant(r.jacobian);
        Tile::Label& out = tile.labels[n];
        // Above the surface the continued map's curvature grows with h (as 1 + k h) and the
        // inverse turns nonlinear toward its fold: nodes higher than the map's latticeHeight
        // are left to the exact inverse.
        out.converged = r.converged && det > 1e-9 && r.label[2] <= mMaxHeight;
        if (!out.converged) continue;
        out.inverseJacobian = inverse(r.jacobian, det);
        out.offset = r.label - out.inverseJacobian * (x - mOrigin) * 0.5;
        out.above = r.label[2] > 0.0;
        ++filled;
    }
    mLabelNodes.fetch_add(filled, std::memory_order_relaxed);
}

void InverseLattice::fillVelocities(Tile& tile, const Vec3i& first) const
{
    size_t filled = 0;
    for (int n = 0; n < kTileNodes; ++n) {
        const Tile::Label& node = tile.labels[n];
        if (!node.converged) continue;
        const Vec3i at = tileNode(first, n);
        const Vec3d y = Vec3d(at[0], at[1], at[2]) * mSpacing;
        Vec3d l = node.offset + node.inverseJacobian * y * 0.5;
        l[2] = std::min(l[2], 0.0);
        Tile::Velocity& out = tile.velocities[n];
        // d v / d x = (d v / d l) J^{-1}; above the surface the velocity does not vary with h.
        Vec3d v;
        Mat3d vl;
        mOcean->velocityAndJacobian(l, mTime, v, vl);
        if (node.above)
            for (int i = 0; i < 3; ++i) vl.m[i][2] = 0.0;
        out.gradient = vl * node.inverseJacobian;
        out.offset = v - out.gradient * y * 0.5;
        ++filled;
    }
    mVelocityNodes.fetch_add(filled, std::memory_order_relaxed);
}

const InverseLattice::Tile& InverseLattice::tile(const Vec3i& t, bool withVelocity) const
{
    std::atomic<Tile*>& slot = mTiles[(size_t(t[2]) * size_t(mTileCount[1]) + size_t(t[1])) * size_t(mTileCount[0]) + size_t(t[0])];
    Tile* tile = slot.load(std::memory_order_acquire);
    if (!tile) {
        auto made = std::make_unique<Tile>();
        if (slot.compare_exchange_strong(tile, made.get(), std::memory_order_acq_rel)) tile = made.release();
    }
    const Vec3i first = t * kTile;
    fillOnce(tile->labelState, [&] { fillLabels(*tile, first); });
    if (withVelocity) fillOnce(tile->velocityState, [&] { fillVelocities(*tile, first); });
    return *tile;
}

bool InverseLattice::locate(const Vec3d& x, Vec3i& corner, Vec3d& fraction) const
{
    for (int a = 0; a < 3; ++a) {
        const double s = (x[a] - mOrigin[a]) / mSpacing;
        if (!(s >= 0.0 && s <= double(mNodes[a] - 1))) return false;
        corner[a] = std::min(int(s), mNodes[a] - 2);
        fraction[a] = s - corner[a];
    }
    return true;
}

namespace {

void addScaled(Mat3d& a, const Mat3d& b, double w)
{
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) a.m[i][j] += w * b.m[i][j];
}

} // namespace

template <typename Visit>
bool InverseLattice::forEachCorner(const Vec3d& x, bool withVelocity, Visit&& visit) const
{
    Vec3i corner;
    Vec3d f;
    if (!locate(x, corner, f)) return false;
    // The cell's corners lie in at most 2 tiles per axis: the next tile only where the corner
    // is the last node of its tile. Each tile is looked up once.
    Vec3i tile0, local0, step;
    for (int a = 0; a < 3; ++a) {
        tile0[a] = corner[a] / kTile;
        local0[a] = corner[a] % kTile;
        step[a] = local0[a] == kTile - 1;
    }
    const Tile* tiles[8] = {};
    for (int c = 0; c < 8; ++c) {
        const Vec3i o(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        const Vec3i to(o[0] & step[0], o[1] & step[1], o[2] & step[2]);
        const int slot = to[0] | to[1] << 1 | to[2] << 2;
        if (!tiles[slot]) tiles[slot] = &tile(tile0 + to, withVelocity);
        Vec3i local;
        for (int a = 0; a < 3; ++a) local[a] = to[a] ? 0 : local0[a] + o[a];
        const int n = (local[2] * kTile + local[1]) * kTile + local[0];
        const double w = (o[0] ? f[0] : 1.0 - f[0]) * (o[1] ? f[1] : 1.0 - f[1]) * (o[2] ? f[2] : 1.0 - f[2]);
        if (!visit(*tiles[slot], n, w)) return false;
    }
    return true;
}

bool InverseLattice::label(const Vec3d& x, Vec3d& l, Mat3d* inverseJacobian) const
{
    Vec3d sum(0.0);
    Mat3d jacobian;
    const bool answered = forEachCorner(x, false, [&](const Tile& t, int n, double w) {
        const Tile::Label& node = t.labels[n];
        if (!node.converged) return false;
        sum += node.offset * w;
        addScaled(jacobian, node.inverseJacobian, w);
        return true;
    });
    if (!answered) return false;
    l = sum + jacobian * (x - mOrigin) * 0.5;
    if (inverseJacobian) *inverseJacobian = jacobian;
    return true;
}

bool InverseLattice::velocity(const Vec3d& x, Vec3d& v, Mat3d* gradient) const
{
    Vec3d sum(0.0);
    Mat3d g;
    int above = 0;
    const bool answered = forEachCorner(x, true, [&](const Tile& t, int n, double w) {
        const Tile::Label& node = t.labels[n];
        if (!node.converged) return false;
        above += node.above;
        const Tile::Velocity& s = t.velocities[n];
        sum += s.offset * w;
        addScaled(g, s.gradient, w);
        return true;
    });
    if (!answered || (above != 0 && above != 8)) return false; // across the surface: the clamp's kink
    v = sum + g * (x - mOrigin) * 0.5;
    if (gradient) *gradient = g;
    return true;
}

namespace {
std::atomic<uint64_t> gNextCacheId{1};

/// The last lattice a thread found: its cache's id, generation and time (null: none there).
struct FoundLattice {
    uint64_t cache = 0, generation = 0;
    double time = 0.0;
    std::shared_ptr<const InverseLattice> lattice;
};
thread_local FoundLattice tFound;
} // namespace

InverseCache::InverseCache(OceanMapPtr ocean, const Aabb& region, double spacing)
    : mOcean(std::move(ocean)), mRegion(region), mSpacing(spacing), mId(gNextCacheId.fetch_add(1))
{
    checkLattice(region, spacing, "InverseCache"); // here, not at the first lattice
}

std::shared_ptr<const InverseLattice> InverseCache::usedLocked(double t) const
{
    for (size_t n = 0; n < mLattices.size(); ++n)
        if (mLattices[n]->time() == t) {
            std::rotate(mLattices.begin() + std::ptrdiff_t(n), mLattices.begin() + std::ptrdiff_t(n) + 1, mLattices.end());
            return mLattices.back(); // the most recently used last
        }
    return nullptr;
}

std::shared_ptr<const InverseLattice> InverseCache::at(double t) const
{
    const std::lock_guard lock(mMutex);
    if (auto lattice = usedLocked(t)) return lattice;
    auto made = std::make_shared<const InverseLattice>(mOcean, t, mRegion, mSpacing);
    if (mLattices.size() >= kTimes) mLattices.erase(mLattices.begin());
    mLattices.push_back(made);
    mGeneration.fetch_add(1, std::memory_order_release);
    return made;
}

std::shared_ptr<const InverseLattice> InverseCache::held(double t) const
{
    const std::lock_guard lock(mMutex);
    return usedLocked(t);
}

const InverseLattice* InverseCache::find(double t) const
{
    const uint64_t generation = mGeneration.load(std::memory_order_acquire);
    if (tFound.cache == mId && tFound.generation == generation && tFound.time == t) return tFound.lattice.get();
    std::shared_ptr<const InverseLattice> found;
    uint64_t seen;
    {
        const std::lock_guard lock(mMutex);
        seen = mGeneration.load(std::memory_order_relaxed);
        for (const auto& lattice : mLattices)
            if (lattice->time() == t) found = lattice;
    }
    tFound = {mId, seen, t, std::move(found)}; // a miss is remembered too, until the cache changes
    return tFound.lattice.get();
}

double inverseLatticeSpacing(const OceanMap& ocean, double dx, double nodesPerWavelength)
{
    const double k = ocean.maxWavenumber();
    if (!(k > 0.0)) return 2.0 * dx;
    return std::clamp(2.0 * std::numbers::pi / k / nodesPerWavelength, 0.5 * dx, 2.0 * dx);
}

} // namespace fabsim::ocean
