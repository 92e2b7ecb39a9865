/// @brief Allocation of the MAC grid fields.
#include "fabsim/core/MacGrid.h"

#include <algorithm>
#include <utility>

namespace fabsim {

void MacGrid::reset(const GridSpec& spec)
{
    mSpec = spec;
    mVelocity.resize(spec);
    mTransferred = FaceField(); // FLIP only: allocated when the step first stores it
    mWeighted.resize(spec);
    mOpen.resize(spec, 1.0);
    mBoundaryVelocity = FaceField(); // allocated by the boundary rasterisation when a boundary exists
    mBoundaryVelocityCells = CellBox();
    mValid.resize(spec);
    mPrescribed.resize(spec);
    mBoundaryRegion = CellBox::whole(spec.resolution);
    mSolidPhi.resize(spec.nodeResolution(), 1e30);
    mSolidOwner.resize(spec.nodeResolution(), -1);
    mLiquidPhi.resize(spec.resolution, 1e30);
    mPressure.resize(spec.resolution);
}

void MacGrid::setBoundaryVelocityCells(const CellBox& cells, bool keep)
{
    const CellBox box = cells.clipped(mSpec.resolution);
    if (box.empty()) {
        mBoundaryVelocity = FaceField();
        mBoundaryVelocityCells = CellBox();
        return;
    }
    for (int axis = 0; axis < 3; ++axis) {
        const CellBox faces = box.faces(axis);
        Array3<double>& held = mBoundaryVelocity[axis];
        if (held.count() && held.size() == faces.hi - faces.lo) continue;
        // A new array (resize would keep the old capacity: the largest region so far).
        Array3<double> fresh(faces.hi - faces.lo, 0.0);
        if (keep && held.count()) {
            const CellBox was = mBoundaryVelocityCells.faces(axis);
            for (int k = std::max(faces.lo[2], was.lo[2]); k < std::min(faces.hi[2], was.hi[2]); ++k)
                for (int j = std::max(faces.lo[1], was.lo[1]); j < std::min(faces.hi[1], was.hi[1]); ++j)
                    for (int i = std::max(faces.lo[0], was.lo[0]); i < std::min(faces.hi[0], was.hi[0]); ++i)
                        fresh(i - faces.lo[0], j - faces.lo[1], k - faces.lo[2]) = held(i - was.lo[0], j - was.lo[1], k - was.lo[2]);
        }
        held = std::move(fresh);
    }
    mBoundaryVelocityCells = box;
}

} // namespace fabsim
