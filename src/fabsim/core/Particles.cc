/// @brief Particle storage, compaction and counting sort by cell.
///
/// Threading: `sortByCell` computes cell indices and applies the permutation in parallel (TBB);
/// the counting pass is sequential and O(cells + particles).
#include "fabsim/core/Particles.h"

#include "fabsim/core/Error.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <memory>
#include <type_traits>

namespace fabsim {

void Particles::setHasAffine(bool on)
{
    mHasAffine = on;
    if (on) mAffine.resize(mPosition.size());
    else mAffine.clear();
}

namespace {
/// A stored offset from `from` re-expressed as one from `to`.
inline Vec3f reexpress(const Vec3f& x, const Vec3d& from, const Vec3d& to) { return narrow(widen(x) + (from - to)); }
} // namespace

void Particles::setOrigin(const Vec3d& origin)
{
    if (origin == mOrigin) return;
    for (Vec3f& x : mPosition) x = reexpress(x, mOrigin, origin);
    mOrigin = origin;
}

void Particles::reserve(size_t n)
{
    mPosition.reserve(n);
    mVelocity.reserve(n);
    mId.reserve(n);
    mBirth.reserve(n);
    mFab.reserve(n);
    if (mHasAffine) mAffine.reserve(n);
}

void Particles::clear()
{
    mPosition.clear();
    mVelocity.clear();
    mAffine.clear();
    mId.clear();
    mBirth.clear();
    mFab.clear();
}

void Particles::append(const Vec3d& x, const Vec3d& v, const Mat3d& c, const ParticleOrigin& origin)
{
    mPosition.push_back(narrow(x - mOrigin));
    mVelocity.push_back(narrow(v));
    mId.push_back(mNextId++);
    mBirth.push_back(origin.birthTime);
    mFab.push_back(origin.fab);
    if (mHasAffine) mAffine.push_back(narrow(c));
}

void Particles::assign(std::vector<Vec3f> x, std::vector<Vec3f> v, std::vector<Mat3f> c, std::vector<int64_t> id,
                       std::vector<double> birth, std::vector<int32_t> fab, int64_t nextId)
{
    const size_t n = x.size();
    if (v.size() != n || id.size() != n || birth.size() != n || fab.size() != n || c.size() != (mHasAffine ? n : 0))
        throw InternalError("Particles::assign: attribute arrays of different sizes");
    for (int64_t i : id)
        if (i >= nextId) throw InternalError("Particles::assign: an id at or above the id counter");
    mPosition = std::move(x);
    mVelocity = std::move(v);
    mAffine = std::move(c);
    mId = std::move(id);
    mBirth = std::move(birth);
    mFab = std::move(fab);
    mNextId = nextId;
}

void Particles::append(const Particles& other)
{
    if (other.mOrigin == mOrigin) {
        mPosition.insert(mPosition.end(), other.mPosition.begin(), other.mPosition.end());
    } else {
        for (const Vec3f& x : other.mPosition) mPosition.push_back(reexpress(x, other.mOrigin, mOrigin));
    }
    mVelocity.insert(mVelocity.end(), other.mVelocity.begin(), other.mVelocity.end());
    mId.insert(mId.end(), other.mId.begin(), other.mId.end());
    mBirth.insert(mBirth.end(), other.mBirth.begin(), other.mBirth.end());
    mFab.insert(mFab.end(), other.mFab.begin(), other.mFab.end());
    mNextId = std::max(mNextId, other.mNextId);
    if (!mHasAffine) return;
    if (other.mHasAffine) mAffine.insert(mAffine.end(), other.mAffine.begin(), other.mAffine.end());
    else mAffine.resize(mPosition.size());
}

size_t Particles::removeFlagged(const std::vector<uint8_t>& flags)
{
    size_t out = 0;
    for (size_t n = 0; n < mPosition.size(); ++n) {
        if (flags[n]) continue;
        if (out != n) {
            mPosition[out] = mPosition[n];
            mVelocity[out] = mVelocity[n];
            mId[out] = mId[n];
            mBirth[out] = mBirth[n];
            mFab[out] = mFab[n];
            if (mHasAffine) mAffine[out] = mAffine[n];
        }
        ++out;
    }
    const size_t removed = mPosition.size() - out;
    mPosition.resize(out);
    mVelocity.resize(out);
    mId.resize(out);
    mBirth.resize(out);
    mFab.resize(out);
    if (mHasAffine) mAffine.resize(out);
    return removed;
}

namespace {
/// values[n] = values[order[n]], gathered through `scratch` kChunk bytes of each value at a
/// time: a pass reads bytes [o, o + kChunk) of every value before it writes them, so the other
/// bytes are still those of the unsorted values. One 12-byte buffer per particle then serves
/// every attribute (APIC's 36-byte C in three passes): 12 bytes instead of the largest
/// attribute's 36 (a whole copy of each was 68), for two more passes over C: the sort took 1.5x
/// as long, 1.7% of a 64^3 step (bench/RESULTS.md, issue #9).
constexpr size_t kChunk = 12;

template <typename T>
void applyOrder(std::vector<T>& values, const uint32_t* order, std::byte* scratch)
{
    constexpr size_t len = std::min(kChunk, sizeof(T)); // a compile-time size: the copies inline
    static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % len == 0);
    const size_t n = values.size();
    std::byte* base = reinterpret_cast<std::byte*>(values.data());
    std::byte* out = scratch;
    for (size_t offset = 0; offset < sizeof(T); offset += len) {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t i = r.begin(); i != r.end(); ++i)
                std::memcpy(out + i * len, base + size_t(order[i]) * sizeof(T) + offset, len);
        });
        tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
            if constexpr (len == sizeof(T)) { // whole values: one streaming copy
                std::memcpy(base + r.begin() * len, out + r.begin() * len, (r.end() - r.begin()) * len);
            } else {
                for (size_t i = r.begin(); i != r.end(); ++i) std::memcpy(base + i * sizeof(T) + offset, out + i * len, len);
            }
        });
    }
}
} // namespace

void Particles::sortByCell(const GridSpec& spec, std::vector<uint32_t>& cellStart)
{
    // The scratch lives for the sort only (16 bytes per particle): held between steps it added
    // to every later stage's peak, where freed it is the heap the next stage's temporaries reuse
    // (`reuseFreedMemoryAcrossSteps`), so the step's peak is the largest stage's, not the sum
    // (bench/RESULTS.md issue #9). The particles' cells are kept in the first 4 n bytes of the
    // gather buffer, which the gathers overwrite only once the order is built.
    const size_t n = size();
    const size_t cells = spec.cellCount();
    // Uninitialised: every byte is written before it is read.
    const std::unique_ptr<std::byte[]> scratch(new std::byte[std::max<size_t>(n, 1) * kChunk]);
    uint32_t* const cellOf = reinterpret_cast<uint32_t*>(scratch.get());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p != r.end(); ++p) {
            const Vec3i c = spec.cellOf(position(p));
            cellOf[p] = uint32_t(c[0] + spec.resolution[0] * (c[1] + spec.resolution[1] * c[2]));
        }
    });
    cellStart.assign(cells + 1, 0);
    for (size_t p = 0; p < n; ++p) ++cellStart[cellOf[p] + 1];
    for (size_t c = 0; c < cells; ++c) cellStart[c + 1] += cellStart[c];
    const std::unique_ptr<uint32_t[]> order(new uint32_t[std::max<size_t>(n, 1)]);
    {
        // Stable scatter: `next` walks each cell's slot range in particle order.
        std::vector<uint32_t> next(cellStart.begin(), cellStart.end() - 1);
        for (size_t p = 0; p < n; ++p) order[next[cellOf[p]]++] = uint32_t(p);
    }
    applyOrder(mPosition, order.get(), scratch.get());
    applyOrder(mVelocity, order.get(), scratch.get());
    applyOrder(mId, order.get(), scratch.get());
    applyOrder(mBirth, order.get(), scratch.get());
    applyOrder(mFab, order.get(), scratch.get());
    if (mHasAffine) applyOrder(mAffine, order.get(), scratch.get());
}

} // namespace fabsim
