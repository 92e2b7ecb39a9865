/// @brief Allocation of the MAC grid fields.
#include "fabsim/core/MacGrid.h"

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

void MacGrid::setBoundaryVelocityCells(const CellBox& cells)
{
    const CellBox box = cells.clipped(mSpec.resolution);
    if (box.empty()) {
        mBoundaryVelocity = FaceField();
        mBoundaryVelocityCells = CellBox();
        return;
    }
    // A box of the same size keeps its storage (a moving region's faces are all written by the
    // rasterisation that sets it); another size is allocated afresh, zero.
    for (int axis = 0; axis < 3; ++axis) {
        const CellBox faces = box.faces(axis);
        if (mBoundaryVelocity[axis].size() != faces.hi - faces.lo) mBoundaryVelocity[axis].resize(faces.hi - faces.lo, 0.0);
    }
    mBoundaryVelocityCells = box;
}

} // namespace fabsim
