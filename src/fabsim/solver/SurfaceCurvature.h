/// @brief The particle surface's curvature bias and its correction (issue #8 section 0).
///
/// On a curved surface the Zhu-Bridson kernel's weighted mean of the particles lies inside
/// their surface: its zero sits c kappa dx^2 inside, to first order in the mean curvature kappa
/// (the sum of the principal curvatures, positive where the liquid is convex). A small wave
/// reads flattened (0.8% of its amplitude at 32 cells per wavelength, R = 2), which weakens its
/// restoring force and slows it; a ball reads shrunk. `correctCurvatureBias` moves the zero of
/// the cells next to the surface back out, after the exact crossings of `buildLiquidSdf`.
/// Measured figures: bench/RESULTS.md, issue #8 section 0.
#pragma once

#include "fabsim/core/Array3.h"
#include "fabsim/core/MacGrid.h"

#include <cstdint>
#include <vector>

namespace fabsim::surface {

/// The kernel's curvature bias c (the zero lies c kappa dx^2 inside a surface of mean curvature
/// kappa, in cells) and the function's slope at the zero of a flat surface, for kernel radius R
/// and particle radius r (cells). Both 0 where the function has no zero (r >= R).
struct KernelCurvature {
    double bias = 0.0, slope = 0.0;
};
KernelCurvature kernelCurvature(double R, double r);

/// A cell's move of the zero level by the curvature correction: phi there was lowered by `shift` (m).
struct SurfaceShift {
    uint32_t cell;
    float shift;
};

/// Moves the zero level of the cell-centred distance `phi` out by bias kappa dx^2 at every cell
/// next to it; `crossing` holds the exact crossings (the fraction along +axis from each cell to
/// the zero, -1 where none). With `moves`, what moved is listed (for the output surface).
void correctCurvatureBias(const Array3<Vec3<float>>& crossing, Array3<double>& phi, const GridSpec& spec, double bias,
                          std::vector<SurfaceShift>* moves);

} // namespace fabsim::surface
