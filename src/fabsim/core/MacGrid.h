/// @brief Staggered (MAC) grid over a box domain [Harlow & Welch 1965; Bridson 2008 ch. 2].
///
/// Cell (i, j, k) spans origin + dx * [i, i+1] x [j, j+1] x [k, k+1]. The velocity component
/// along `axis` lives on the faces normal to that axis, at origin + dx * (ijk + 0.5 - 0.5 e_axis),
/// so its array has one extra layer along `axis`. Pressure and the liquid signed distance live at
/// cell centres; the solid signed distance lives at cell corners (nodes), which is where the
/// variational face fractions [Batty et al. 2007] are computed from.
///
/// Stages touch the grid only through this class, so a sparse or tiled grid can replace the
/// dense arrays later without changing them (see docs/architecture.md).
#pragma once

#include "fabsim/core/Array3.h"
#include "fabsim/core/CellBox.h"
#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"

#include <cstdint>

namespace fabsim {

/// Where the grid is and how fine it is. dx in metres.
struct GridSpec {
    Vec3i resolution{1, 1, 1};
    double dx = 1.0;
    Vec3d origin{0, 0, 0};

    bool operator==(const GridSpec&) const = default;
    Vec3d extent() const { return {resolution[0] * dx, resolution[1] * dx, resolution[2] * dx}; }
    Vec3d maxCorner() const { return origin + extent(); }
    size_t cellCount() const { return size_t(resolution[0]) * resolution[1] * resolution[2]; }
    Vec3i faceResolution(int axis) const
    {
        Vec3i r = resolution;
        r[axis] += 1;
        return r;
    }
    Vec3i nodeResolution() const { return {resolution[0] + 1, resolution[1] + 1, resolution[2] + 1}; }

    Vec3d cellCenter(int i, int j, int k) const
    {
        return origin + Vec3d(i + 0.5, j + 0.5, k + 0.5) * dx;
    }
    Vec3d faceCenter(int axis, int i, int j, int k) const
    {
        Vec3d p = cellCenter(i, j, k);
        p[axis] -= 0.5 * dx;
        return p;
    }
    Vec3d node(int i, int j, int k) const { return origin + Vec3d(i, j, k) * dx; }
    /// World position to continuous cell-index coordinates (cell centres at integer + 0.5).
    Vec3d worldToIndex(const Vec3d& xyz) const { return (xyz - origin) / dx; }
    /// Cells [lo, hi) overlapping `box` (clamped to the grid; empty when lo >= hi on an axis).
    void cellRange(const Aabb& box, Vec3i& lo, Vec3i& hi) const
    {
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::clamp(int(std::floor((box.min[a] - origin[a]) / dx)), 0, resolution[a]);
            hi[a] = std::clamp(int(std::ceil((box.max[a] - origin[a]) / dx)), 0, resolution[a]);
        }
    }
    Vec3i cellOf(const Vec3d& xyz) const
    {
        const Vec3d f = worldToIndex(xyz);
        Vec3i c;
        for (int a = 0; a < 3; ++a) c[a] = std::clamp(int(std::floor(f[a])), 0, resolution[a] - 1);
        return c;
    }
};

/// One `Array3` per face orientation (component `axis` lives on the faces normal to it).
template <typename T>
struct FaceArrays {
    Array3<T> component[3];

    void resize(const GridSpec& spec, T value = T())
    {
        for (int a = 0; a < 3; ++a) component[a].resize(spec.faceResolution(a), value);
    }
    Array3<T>& operator[](int axis) { return component[axis]; }
    const Array3<T>& operator[](int axis) const { return component[axis]; }
};

/// Face-centred vector field (velocities, momenta).
using FaceField = FaceArrays<double>;
/// Per-face flags (e.g. which face velocities are known).
using FaceMask = FaceArrays<uint8_t>;
/// Per-face fractions in [0, 1], stored in single precision (0 and 1 exact).
using FaceFractions = FaceArrays<float>;

/// The simulation grid: velocities, transfer weights, boundary data and pressure.
class MacGrid {
public:
    MacGrid() = default;
    explicit MacGrid(const GridSpec& spec) { reset(spec); }

    void reset(const GridSpec& spec);
    const GridSpec& spec() const { return mSpec; }
    double voxelSize() const { return mSpec.dx; }

    /// Face velocity (m/s), the state the stages transform.
    FaceField& velocity() { return mVelocity; }
    const FaceField& velocity() const { return mVelocity; }
    /// Face velocity right after particle-to-grid, kept for the FLIP update (empty unless the
    /// transfer is FLIP: PIC and APIC never read it).
    FaceField& transferredVelocity() { return mTransferred; }
    const FaceField& transferredVelocity() const { return mTransferred; }
    /// 1 on faces that some particle's kernel reached in the last particle-to-grid (its weight
    /// sum, a temporary of that stage, is above 0).
    FaceMask& weighted() { return mWeighted; }
    const FaceMask& weighted() const { return mWeighted; }
    /// 1 where the face velocity is known (transferred, projected or extrapolated).
    FaceMask& valid() { return mValid; }
    const FaceMask& valid() const { return mValid; }

    /// Open (non-solid) fraction of each face in [0, 1] [Batty et al. 2007].
    FaceFractions& openFraction() { return mOpen; }
    const FaceFractions& openFraction() const { return mOpen; }
    /// Velocity prescribed by the boundary (kinematic solid or FAB material velocity) per face,
    /// held over the faces of `boundaryVelocityCells()` only (the last rasterisation's region:
    /// a moving window in a large domain pays for its water's box), component `axis` indexed
    /// from `boundaryVelocityCells().lo` (the box's faces start at its cells' low corner);
    /// empty while the scene has no boundary or the region no cell. Read it through
    /// `boundaryVelocityAt`, which gives 0 beyond the box and while it is empty.
    FaceField& boundaryVelocity() { return mBoundaryVelocity; }
    const FaceField& boundaryVelocity() const { return mBoundaryVelocity; }
    const CellBox& boundaryVelocityCells() const { return mBoundaryVelocityCells; }
    /// Holds the boundary velocity over the faces of `cells` (clipped; an empty box frees it).
    /// A box of the same size keeps its storage and values where they lie (boundary::rasterize
    /// writes every face of its region). Another size is allocated zero, and with `keep` takes
    /// the old box's values where the two overlap (a pass that writes some faces only).
    void setBoundaryVelocityCells(const CellBox& cells, bool keep = false);
    double boundaryVelocityAt(int axis, int i, int j, int k) const
    {
        const Array3<double>& a = mBoundaryVelocity[axis];
        if (!a.count()) return 0.0;
        const Vec3i& lo = mBoundaryVelocityCells.lo;
        const int li = i - lo[0], lj = j - lo[1], lk = k - lo[2];
        return a.inBounds(li, lj, lk) ? a(li, lj, lk) : 0.0;
    }
    /// 1 on faces of cells inside a FAB: their whole velocity is prescribed (the material's).
    FaceMask& prescribed() { return mPrescribed; }
    const FaceMask& prescribed() const { return mPrescribed; }
    /// The cells whose faces hold the last rasterisation's boundary data (`openFraction`,
    /// `prescribed`, `boundaryVelocity`): the whole grid, unless boundary::rasterize was given a
    /// region (a moving scene's: the particles' box grown by the reach of the stages that read
    /// those faces, Simulation::boundaryReach). Beyond it the open fractions and prescribed flags
    /// keep what an earlier rasterisation wrote and the boundary velocity is not held (reads 0):
    /// the stages read faces of its cells only (the projection's unknowns
    /// lie in its inner cells, CellBox::inner, so their neighbours' faces are its own too), and
    /// the written `vel` grid takes a FAB's material velocity past it. `solidPhi` and
    /// `solidOwner` are current over the whole grid.
    const CellBox& boundaryRegion() const { return mBoundaryRegion; }
    /// Set by boundary::rasterize.
    void setBoundaryRegion(const CellBox& region) { mBoundaryRegion = region; }
    /// Signed distance to the union of solids at cell corners (negative inside), metres.
    Array3<double>& solidPhi() { return mSolidPhi; }
    const Array3<double>& solidPhi() const { return mSolidPhi; }
    /// Index of the boundary closest to each corner (-1: none), set with `solidPhi`.
    Array3<int16_t>& solidOwner() { return mSolidOwner; }
    const Array3<int16_t>& solidOwner() const { return mSolidOwner; }

    /// Signed distance to the liquid surface at cell centres (negative in liquid), metres.
    Array3<double>& liquidPhi() { return mLiquidPhi; }
    const Array3<double>& liquidPhi() const { return mLiquidPhi; }
    /// Pressure at cell centres (Pa); zero outside the liquid.
    Array3<double>& pressure() { return mPressure; }
    const Array3<double>& pressure() const { return mPressure; }

    /// Trilinear interpolation of one face-centred component at a world position.
    static double sampleComponent(const GridSpec& spec, const Array3<double>& field, int axis,
                                  const Vec3d& xyz)
    {
        Vec3d ijk = spec.worldToIndex(xyz) - Vec3d(0.5);
        ijk[axis] += 0.5;
        return field.sampleLinear(ijk);
    }
    /// Trilinear interpolation of a face field at a world position.
    static Vec3d sample(const GridSpec& spec, const FaceField& field, const Vec3d& xyz)
    {
        return {sampleComponent(spec, field[0], 0, xyz), sampleComponent(spec, field[1], 1, xyz),
                sampleComponent(spec, field[2], 2, xyz)};
    }
    Vec3d sampleVelocity(const Vec3d& xyz) const { return sample(mSpec, mVelocity, xyz); }
    /// Liquid signed distance at a world position (trilinear between cell centres).
    double sampleLiquidPhi(const Vec3d& xyz) const
    {
        return mLiquidPhi.sampleLinear(mSpec.worldToIndex(xyz) - Vec3d(0.5));
    }

private:
    GridSpec mSpec;
    FaceField mVelocity, mTransferred, mBoundaryVelocity;
    FaceFractions mOpen;
    FaceMask mValid, mPrescribed, mWeighted;
    Array3<double> mSolidPhi, mLiquidPhi, mPressure;
    Array3<int16_t> mSolidOwner;
    CellBox mBoundaryRegion, mBoundaryVelocityCells;
};

} // namespace fabsim
