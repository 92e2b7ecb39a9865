/// @brief A vector field sampled at the nodes of a regular grid (velocity volumes, rasterised
/// particle velocities), with a mask of which nodes hold data.
///
/// Node (i, j, k) sits at origin + h * (i, j, k). Sampling is trilinear; outside the box the
/// nearest boundary node's value is used (the field is continued by nearest neighbour).
#pragma once

#include "fabsim/core/Array3.h"
#include "fabsim/core/Math.h"

#include <cstdint>

namespace fabsim {

struct VectorSamples {
    Array3<Vec3d> values;
    Array3<uint8_t> known; ///< 1 where `values` holds data, 0 where it must be filled in
    Vec3d origin{0, 0, 0};
    double h = 0.0;

    Vec3d node(int i, int j, int k) const { return origin + Vec3d(i, j, k) * h; }
    Vec3d sample(const Vec3d& x) const { return values.sampleLinear((x - origin) / h); }
};

} // namespace fabsim
