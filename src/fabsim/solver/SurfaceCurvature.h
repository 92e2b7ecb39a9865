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

/// The exact crossings (fraction along +axis from a cell to the zero, -1 where none) of the
/// cells of row (j, k) and of the cells below them along each axis, through pointers: the
/// crossing on the edge from the cell below along `axis` up to cell (i, j, k) is `below(i, axis)`.
class CrossingRow {
public:
    CrossingRow(const Array3<Vec3<float>>& crossing, int j, int k)
        : mRow(&crossing(0, j, k)), mBelowY(j > 0 ? &crossing(0, j - 1, k) : nullptr),
          mBelowZ(k > 0 ? &crossing(0, j, k - 1) : nullptr)
    {
    }
    float up(int i, int axis) const { return mRow[i][axis]; }
    float below(int i, int axis) const
    {
        if (axis == 0) return i > 0 ? mRow[i - 1][0] : -1.0f;
        const Vec3<float>* r = axis == 1 ? mBelowY : mBelowZ;
        return r ? r[i][axis] : -1.0f;
    }

private:
    const Vec3<float>* mRow;
    const Vec3<float>* mBelowY;
    const Vec3<float>* mBelowZ;
};

/// Moves the zero level of the cell-centred distance `phi` out by bias kappa dx^2 at every cell
/// next to it; `crossing` holds the exact crossings (the fraction along +axis from each cell to
/// the zero, -1 where none), all of them in the cells [lo, hi). With `moves`, what moved is
/// listed (for the output surface).
void correctCurvatureBias(const Array3<Vec3<float>>& crossing, Array3<double>& phi, const GridSpec& spec, double bias,
                          const Vec3i& lo, const Vec3i& hi, std::vector<SurfaceShift>* moves);

} // namespace fabsim::surface
