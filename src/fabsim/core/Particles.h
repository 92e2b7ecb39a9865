/// @brief Liquid particles stored as a structure of arrays, plus cell binning.
///
/// Each attribute is its own contiguous array so that a stage streams only what it reads
/// (advection reads position and velocity, never the APIC matrix). `sortByCell` reorders all
/// attributes by cell, z-slowest, which gives particle-to-grid its cache locality and makes a
/// z-slab of cells a contiguous particle range (used for race-free parallel scatter).
///
/// Bookkeeping attributes for outputs travel with every particle through appends, removals and
/// sorts: a unique `id` (from a counter, in append order, never reused), the birth time (s; age
/// = time - birth) and the FAB that seeded the particle (index in scene order, -1 for none).
#pragma once

#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Math.h"

#include <cstdint>
#include <vector>

namespace fabsim {

/// Where a new particle comes from: its birth time (s) and the seeding FAB (-1: none).
struct ParticleOrigin {
    double birthTime = 0.0;
    int32_t fab = -1;
};

class Particles {
public:
    size_t size() const { return mPosition.size(); }
    bool empty() const { return mPosition.empty(); }
    /// Whether the APIC affine matrix C is stored (only for the APIC transfer).
    bool hasAffine() const { return mHasAffine; }
    void setHasAffine(bool on);

    std::vector<Vec3d>& position() { return mPosition; }
    const std::vector<Vec3d>& position() const { return mPosition; }
    std::vector<Vec3d>& velocity() { return mVelocity; }
    const std::vector<Vec3d>& velocity() const { return mVelocity; }
    /// APIC affine velocity matrix C (1/s); empty unless `hasAffine()`.
    std::vector<Mat3d>& affine() { return mAffine; }
    const std::vector<Mat3d>& affine() const { return mAffine; }

    /// Unique particle ids (in append order, stable across sorts and removals, never reused).
    const std::vector<int64_t>& id() const { return mId; }
    /// Birth times (s): the time the particle was seeded.
    const std::vector<double>& birthTime() const { return mBirth; }
    /// The FAB that seeded each particle (index in scene order), -1 for none.
    const std::vector<int32_t>& sourceFab() const { return mFab; }
    /// The id the next appended particle gets.
    int64_t nextId() const { return mNextId; }

    void reserve(size_t n);
    /// Remove every particle; the id counter keeps counting (ids are never reused).
    void clear();
    /// Append one particle with the next id.
    void append(const Vec3d& x, const Vec3d& v, const Mat3d& c = Mat3d(), const ParticleOrigin& origin = {});
    /// Append all of `other`'s particles with their ids, birth times and FABs (C is zero when
    /// `other` has none); used for working copies, whose ids are those of the originals.
    void append(const Particles& other);
    /// Replace every particle by stored attribute arrays (a checkpoint's), in their order, and set
    /// the id counter. `c` is empty unless `hasAffine()`. Throws InternalError when the sizes differ
    /// or `nextId` is not above every id.
    void assign(std::vector<Vec3d> x, std::vector<Vec3d> v, std::vector<Mat3d> c, std::vector<int64_t> id,
                std::vector<double> birth, std::vector<int32_t> fab, int64_t nextId);
    /// Remove particles whose flag is non-zero, keeping the order of the rest. Returns count removed.
    size_t removeFlagged(const std::vector<uint8_t>& flags);

    /// Reorder by cell index (z slowest) and fill `cellStart` (size cellCount + 1) so that cell c
    /// holds particles [cellStart[c], cellStart[c + 1]). Stable, so the order is deterministic.
    void sortByCell(const GridSpec& spec, std::vector<uint32_t>& cellStart);

private:
    std::vector<Vec3d> mPosition, mVelocity;
    std::vector<Mat3d> mAffine;
    std::vector<int64_t> mId;
    std::vector<double> mBirth;
    std::vector<int32_t> mFab;
    int64_t mNextId = 0;
    bool mHasAffine = false;
    // Scratch for sortByCell, kept between steps so sorting does not allocate.
    std::vector<uint32_t> mCellOf, mOrder, mScratchIndex;
    std::vector<Vec3d> mScratchVec;
    std::vector<Mat3d> mScratchMat;
    std::vector<int64_t> mScratchId;
    std::vector<double> mScratchBirth;
    std::vector<int32_t> mScratchFab;
};

} // namespace fabsim
