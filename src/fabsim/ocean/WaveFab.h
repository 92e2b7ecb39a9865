/// @brief Wave FABs [SS17 Secs. 5.1, 6.1, Fig. 12]: a shape given in label space, deformed by an
/// ocean's map (OceanMap: a wave train or a spectrum) at any time, and its material velocity,
/// through the FAB interfaces (fab::FabShape, fab::MaterialVelocity), so the solver never learns
/// about waves.
///
/// The label-space shape is what an artist draws on the still sea: the Fig. 12 box clamped to
/// h <= 0 and eroded, or the cavity of simulated water. Its points move with the material, so
/// the deformed shape's velocity is the material velocity and the FAB neither emits nor takes
/// water through its own surface; the window's water is exchanged where material crosses the
/// shape it leaves, seeded from the labels (`FabShape::leavingMaterial`: a label lattice in
/// strata under the still sea, mapped exactly).
#pragma once

#include "fabsim/core/Motion.h"
#include "fabsim/core/Shape.h"
#include "fabsim/fab/FabShape.h"
#include "fabsim/fab/MaterialVelocity.h"
#include "fabsim/ocean/InverseLattice.h"
#include "fabsim/ocean/OceanMap.h"

#include <atomic>
#include <memory>
#include <mutex>

namespace fabsim::ocean {

/// How the material velocity varies with depth.
enum class MaterialDepth {
    Orbital,     ///< the map's own velocity at the label: orbits decaying as e^{kh} (correct)
    SurfaceOnly, ///< the surface's velocity carried to every depth: the SS17 Fig. 9b mistake, for comparisons
};

/// v(x, t) = dX/dt at the label of x; displacement(x, t) = x - X(label, 0) (the lattice the
/// material set update carries where the FAB shape does not seed from labels itself, see
/// WaveFabShape::leavingMaterial); gradient analytic, through J^{-1}.
/// With `inverse` (the cache the ocean's FAB shapes fill, for the same map), velocities and
/// gradients at a time that has a lattice are interpolated from it (InverseLattice.h; third
/// order); the displacement always inverts exactly.
fab::MaterialVelocityPtr makeWaveMaterial(OceanMapPtr ocean, MaterialDepth depth = MaterialDepth::Orbital,
                                          InverseCachePtr inverse = nullptr);

/// `labelShape` (signed distance in label coordinates (x0, y0, h), inside h <= 0: the water),
/// carried through label space by its rigid motion (a window keyframed on the still sea) and
/// deformed by the map at t. Points with no label (air above a steep trough) are outside.
/// Distances are first order: each feature of the label shape (a CSG's member, a box's face)
/// takes its label distance over the norm of its own gradient mapped by J^{-T}, combined as
/// the shape combines them (Shape::mappedDistance), so that the distance does not jump where
/// the nearest feature changes (an offset box maps its nearest face alone); exact on the zero
/// level, which is all that decides inside and outside.
class DeformedShape final : public Shape {
public:
    /// With `lattice` (the map's InverseLattice at t), labels come from it where it answers.
    DeformedShape(OceanMapPtr ocean, MovingShape labelShape, double t,
                  std::shared_ptr<const InverseLattice> lattice = nullptr);
    /// The lattice `cache` holds at t now; if it holds none and `make`, the one this shape's first
    /// query makes there (InverseCache).
    DeformedShape(OceanMapPtr ocean, MovingShape labelShape, double t, InverseCachePtr cache, bool make);
    /// A label shape at rest on the still sea.
    DeformedShape(OceanMapPtr ocean, ShapePtr labelShape, double t, std::shared_ptr<const InverseLattice> lattice = nullptr)
        : DeformedShape(std::move(ocean), MovingShape{std::move(labelShape), {}}, t, std::move(lattice))
    {
    }
    double signedDistance(const Vec3d& x) const override;
    /// The label shape's distance at x's label: the sign of `signedDistance` (whose features
    /// each divide their distance by a positive |J^{-T} n|, combined by the same min and max),
    /// without the normalisation or the exact Jacobian near the zero level.
    double sideOf(const Vec3d& x) const override;
    /// Deep in the water, without inverting the map: x's label l lies within the displacement
    /// bound D of x, so the label shape's distance there is within D of its distance at x
    /// itself; and |J^{-T} grad| <= |J^{-1}| <= 1 / (1 - s) below the surface (s the map's slope
    /// bound; the lattice's J^{-1} is a convex mean of its nodes'). D and s are the map's bounds
    /// over the labels x or a lattice node around it can have (OceanMap::boundsBetween: a wave
    /// train's decay with depth, mirrored under its bed), which must lie under the still surface. Where the label
    /// shape's distance at x passes D: (|d| - D) (1 - s) with d's sign, D taken with a margin for
    /// the lattice's label error. Elsewhere 0.
    double distanceBound(const Vec3d& x) const;
    Aabb bounds() const override;
    /// The label of x at this shape's time (the lattice, or Newton; `x` itself if it does not converge).
    Vec3d labelOf(const Vec3d& x) const;
    double time() const { return mTime; }
    /// The lattice labels come from (null: Newton everywhere).
    const InverseLattice* lattice() const;

private:
    OceanMapPtr mOcean;
    MovingShape mLabelShape;
    RigidState mState; ///< the label motion at mTime
    double mTime;
    InverseCachePtr mCache; ///< where the first query makes mLattice (null: it is given, or none)
    mutable std::mutex mLatticeMutex; ///< guards mLattice's making
    mutable std::atomic<const InverseLattice*> mLatticeTaken{nullptr};
    mutable std::shared_ptr<const InverseLattice> mLattice;
    double mDeepReach = 0.0; ///< m: how much higher than x its label or a lattice node's can lie
    void setDeepReach();
};

/// The FAB shape: `labelShape` deformed at every substep time. Its points move with the
/// material, plus the label motion mapped by J: the shape velocity is dX/dt + J V(l), with V the
/// rigid label-space velocity, so a moving window lets material cross it and the material set
/// update exchanges water [SS17 Fig. 3d]; a label-static shape neither emits nor takes water.
/// With `inverse` (for the same map), each instant the shape is frozen at (`at(t)`: the bands,
/// the boundary, damping) takes the cache's lattice at t for its distances and velocities.
fab::FabShapePtr makeWaveFabShape(OceanMapPtr ocean, MovingShape labelShape, InverseCachePtr inverse = nullptr);

/// The SS17 Fig. 9b mistake of building the FAB from the ocean *surface* alone, as a height-field
/// or level-set export carries it: `labelShape` shifted up by the procedural height eta(x, y, t)
/// (no horizontal motion), with the surface's own vertical velocity d eta / dt as its shape
/// velocity. Used with the shape velocity as material (`{"type": "shape"}`), for comparisons.
fab::FabShapePtr makeHeightFieldFabShape(OceanMapPtr ocean, ShapePtr labelShape);

} // namespace fabsim::ocean
