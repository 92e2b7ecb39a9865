/// @brief The depths at which a spectral ocean's fields are transformed [SS17 Sec. 5.2], chosen
/// so that interpolating between them keeps every component within a stated tolerance.
///
/// A component of wavenumber k carries the depth factors C(h) = cosh(k(h + d)) / sinh(k d)
/// (horizontal) and S(h) = sinh(k(h + d)) / sinh(k d) (vertical), both e^{kh} in deep water
/// (ocean-waves.md Sec. 2.5). The fields are exact at the layers h_0 = 0 > h_1 > ... and
/// interpolated between them, linearly [SS17 Sec. 5.2] (midpoint error cosh(k Delta / 2) - 1,
/// about (k Delta)^2 / 8, spec Sec. 2.6) or by cubic Hermite with the analytic d/dh
/// (about (k Delta)^4 / 384). The layer error of a component is the largest |interpolated -
/// exact| over the layer's depths, divided by the component's surface factor C(0) or S(0): a
/// relative error of displacement and velocity, since both carry the same factors. Below the
/// deepest layer (deep water) every field decays as e^{k_min (h - h_last)}, within the tolerance
/// because e^{k_min h_last} <= tolerance; in finite depth the deepest layer is the bed.
#pragma once

#include "fabsim/ocean/Spectrum.h"

#include <vector>

namespace fabsim::ocean {

/// C(h) and S(h) of one component (deep water: depth = infinity), stable for any k d.
void depthFactors(double k, double h, double depth, double& c, double& s);

/// The worst relative error over all depths, of one component k, for layers `h` (descending from 0).
double layerError(const std::vector<double>& h, double k, double depth, DepthInterpolation interpolation);

/// Layers for wavenumbers in [kMin, kMax]: greedily as deep as the tolerance allows, from 0
/// down to where e^{kMin h} <= tolerance (deep) or to the bed. With `count` > 0, the smallest
/// tolerance that needs no more than `count` layers (then the returned `tolerance` says what
/// it achieves).
struct DepthLayers {
    std::vector<double> h; ///< m, h[0] = 0, descending
    double tolerance = 0;  ///< worst relative error over [kMin, kMax] by construction
};
DepthLayers chooseDepthLayers(double kMin, double kMax, double depth, double tolerance, int count,
                              DepthInterpolation interpolation);

} // namespace fabsim::ocean
