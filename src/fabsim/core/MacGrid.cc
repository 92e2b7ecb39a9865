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
    mValid.resize(spec);
    mPrescribed.resize(spec);
    mBoundaryRegion = CellBox::whole(spec.resolution);
    mSolidPhi.resize(spec.nodeResolution(), 1e30);
    mSolidOwner.resize(spec.nodeResolution(), -1);
    mLiquidPhi.resize(spec.resolution, 1e30);
    mPressure.resize(spec.resolution);
}

} // namespace fabsim
