/// @brief Liquid signed distance at cell centres from particles [Zhu & Bridson 2005, Sec. 4].
///
/// phi(x) = |x - xbar(x)| - rbar(x), where xbar and rbar are the kernel-weighted means of the
/// positions and radii of the particles within radius R, with k(s) = max(0, (1 - s^2)^3). Unlike
/// a union of spheres it gives a flat surface for a flat block of jittered particles, which the
/// ghost-fluid free-surface condition [Enright, Nguyen, Gibou & Fedkiw 2003] needs to reach
/// second order. Particles among many have radius `particleRadius`, sparse ones (spray, sheets
/// one particle thick) `sparseRadius`, so that they enclose about their own volume.
/// The domain walls act as mirrors, so the surface does not sag next to a wall.
///
/// Only cells within R of both an occupied and an empty cell are evaluated; cells deep in the
/// liquid get -r and cells far from any particle get +R. The others are summed in blocks of
/// 2 x 2 x 2 cells over one gather of the particles that can reach the block, in single
/// precision relative to the block (1e-7 dx), eight points to two vectors of lanes; the exact
/// crossings next to the zero level (`Params::exactCrossings`) are then searched per block the
/// same way, Newton's rounds on all of the block's edges sharing one gather, with the analytic
/// slope summed beside the value in single precision (the crossings to about 1e-5 dx).
/// On a curved surface the kernel's weighted mean lies inside the particles' surface, by
/// c kappa dx^2 to first order in the mean curvature kappa (c = 0.200 for R = 2, r = 0.5054, on
/// the continuum): a small wave reads flattened, a ball shrunk. With `curvatureCorrection` the
/// cells next to the surface move the zero out by that much, kappa from a least-squares quadric
/// through the exact crossings' heights in the 5 x 5 columns around the cell.
/// Threading: the block passes are parallel over rows of blocks, the rest over z-layers; the
/// result does not depend on the thread count.
/// @note phi follows every sub-voxel irregularity of the particles, and the ghost-fluid pressure
/// follows phi: see seeding::Params::surfaceBand for why seeding keeps surface particles layered.
#pragma once

#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Timing.h"
#include "fabsim/solver/SurfaceCurvature.h"

#include <cstdint>
#include <vector>

namespace fabsim::surface {

struct Params {
    double kernelRadius = 2.0;    ///< R, in voxels
    double particleRadius = 0.5054; ///< r, in voxels; puts the zero level of a layered flat block (R = 2) on its top
    double sparseRadius = 0.25;   ///< r of sparse particles (spray, one-particle sheets), in voxels: their own volume
    int particlesPerCell = 8;     ///< the seeding density, which says what "sparse" is
    /// Cells next to the surface take the distance to the function's exact zero (buildLiquidSdf).
    bool exactCrossings = true;
    /// With the exact crossings, the zero level next to the surface moves out by the kernel's
    /// curvature bias (c kappa dx^2, c = 0.200 at R = 2), which otherwise flattens a small wave
    /// by 0.8% at 32 cells per wavelength and shrinks a sphere of 8 cells by 0.05 cells.
    bool curvatureCorrection = true;
};

/// The most cells the kernel may reach (h = ceil(kernelRadius)): what the particle gather's
/// tables hold. Scenes stop at 4 voxels (kernel_radius).
constexpr int kMaxKernelCells = 6;
/// h = ceil(kernelRadius), the cells the kernel reaches; throws std::invalid_argument unless
/// 0 < kernelRadius <= kMaxKernelCells.
int kernelCells(const Params& params);

/// With `shifts`, the curvature correction's moves are listed too (the output surface, which
/// samples the kernel function between cell centres, applies them interpolated).
void buildLiquidSdf(const Particles& particles, const std::vector<uint32_t>& cellStart, MacGrid& grid,
                    const Params& params, StageTimes* times = nullptr, std::vector<SurfaceShift>* shifts = nullptr);

/// The same distance at arbitrary points (outputs sample it at dx / 2): `cellStart` bins the
/// particles on `spec`. Points outside the domain are evaluated from the nearest cell.
/// Consecutive points in one cell are summed together over one gather of the particles that
/// can reach them, in single precision relative to the cell (within 1e-6 dx of the solver's
/// distance; tested): list a cell's points together for speed.
void sampleLiquidSdf(const Particles& particles, const std::vector<uint32_t>& cellStart, const GridSpec& spec,
                     const Params& params, const std::vector<Vec3d>& points, std::vector<float>& phi);

/// Fraction of cell `ijk` inside the zero level of the cell-centred distance `phi` (trilinear),
/// integrated exactly along the cell's steepest axis on 4 x 4 lines.
double liquidFraction(const Array3<double>& phi, const Vec3i& ijk, double dx);

/// Liquid volume (m^3) enclosed by the zero level of the cell-centred distance: the sum of
/// `liquidFraction` over the cells.
double liquidVolume(const MacGrid& grid);

/// Height (m, along z) of the free surface above the point `probe`: the first liquid-to-air
/// crossing going up from the probe, or minus the distance down to the first air-to-liquid
/// crossing if the probe is in air. NaN if the column holds no liquid.
double surfaceHeightAbove(const MacGrid& grid, const Vec3d& probe);

} // namespace fabsim::surface
