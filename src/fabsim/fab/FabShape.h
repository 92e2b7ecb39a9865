/// @brief Where a FAB is at any time t: rigidly moving shapes and per-frame level-set sequences.
///
/// Solvers step adaptively (CFL), so the FAB shape is needed at arbitrary substep times, not
/// only at the 24 fps frames animation is done at [SS17 Sec. 4.3]. A `FabShape` hands out the
/// shape frozen at time t as a `BoundaryField` whose velocity is the *shape* velocity; `Fab`
/// pairs it with a material velocity. Implementations are thread-safe; `at` may cache.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Motion.h"
#include "fabsim/fab/MaterialVelocity.h"

#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

namespace fabsim::fab {

using BoundaryPtr = std::shared_ptr<const BoundaryField>;

class FabShape {
public:
    virtual ~FabShape() = default;
    /// The shape at time t: signed distance (m), shape velocity (m/s), bounds, speed bound.
    virtual BoundaryPtr at(double t) const = 0;
    /// Shape velocity at (x, t) without building the frozen shape (the "shape" material mode).
    virtual Vec3d velocity(const Vec3d& x, double t) const = 0;
    /// d(shape velocity)_i / dx_j; central differences with step h unless overridden.
    virtual Mat3d velocityGradient(const Vec3d& x, double t, double h) const;
    /// True when the shape never moves (the boundary rasterisation can then be cached).
    virtual bool isStatic() const = 0;
    /// Upper bound of the shape speed over the times [t0, t1] and the points of `region` (finite).
    /// A step that spans a keyframe must see the motion it enters, so the bound covers the whole
    /// interval; the default takes the larger of the two ends.
    virtual double maxSpeed(double t0, double t1, const Aabb& region) const;
    /// Upper bound of |material velocity - shape velocity| over [t0, t1] and `region`, when this
    /// shape knows one tighter than the sum of the two speeds (a wave FAB's shape is carried by
    /// the ocean it is built on: only its label motion moves it through the material); negative
    /// when it does not. The seeding band is this deep [SS17 Fig. 7].
    virtual double maxSpeedRelativeTo(const MaterialVelocity&, double, double, const Aabb&) const
    {
        return -1.0;
    }
    /// False only where `material` at x, outside the shape at t0, provably stays outside it
    /// until t1, so that the seeding need not follow it in sub-steps (updateMaterialSet). An
    /// ocean FAB whose label shape lies in the water says so for the air over the sea: the
    /// FAB's material is water, and the air's velocity (the surface's) keeps it above the
    /// surface. Default: true.
    virtual bool mayEnter(const MaterialVelocity&, const Vec3d&, double, double) const { return true; }
    /// A ball of world space (the seeding asks for its tiles' balls together).
    struct Ball {
        Vec3d centre;
        double radius = 0.0;
    };
    /// keeps[n] = 1 only where no point of `material` in ball n at t0 can be inside the shape at
    /// t0 and outside it at t1, nor enter and leave it in between: there the seeding has
    /// nothing to emit (updateMaterialSet); 0 where the shape cannot say. A rigidly translating
    /// shape says so where it is wholly inside or outside near the ball, or its surface there is
    /// one plane the material does not cross outward, dot(m - s, n) <= 0 (the lake of a lake
    /// window away from the window, which the lake's motion slides along its own plane), or
    /// several planes none of which it crosses outward (an edge or corner of such faces, a
    /// lake's surface meeting its end: Shape::localHalfSpaces): exactly, up to candidates
    /// within rounding of such a plane. The balls are asked together
    /// so that what depends on the step alone (the motion's state and pieces) is found once.
    /// Default: 0 everywhere.
    virtual void keepsMaterialNear(const MaterialVelocity&, std::span<const Ball>, double, double,
                                   std::span<uint8_t> keeps) const
    {
        std::fill(keeps.begin(), keeps.end(), uint8_t(0));
    }
    /// The material that may leave the shape over [t0, t1] from the world cell `cell`, for a
    /// shape that knows where each point of `material` is at any time (a wave FAB on its own
    /// ocean: its material keeps its label): the points of a lattice of spacing `stratum` in the
    /// material's reference space whose position at t0 lies in the cell and that the shape
    /// holds at t0 and not at t1 (or nearly: the seeding decides both with the shape itself), as
    /// (position at t0, position at t1) pairs appended to `out`. Such a lattice is carried
    /// exactly and lies in strata along the reference space's free surface. True replaces all
    /// of the cell's candidates, the air's too: for a shape whose air never enters
    /// (`mayEnter`). False where the shape cannot say (the seeding then places and follows the
    /// cell's candidates itself). Default: false.
    virtual bool leavingMaterial(const MaterialVelocity&, const GridSpec&, const Vec3i&, double, double, double,
                                 std::vector<std::pair<Vec3d, Vec3d>>&) const
    {
        return false;
    }
    /// True when `leavingMaterial` answers for `material` over [t0, t1] (but at a cell whose
    /// label it cannot find) and `mayEnter` is false in the air: then a stratified seeding reads
    /// the shape's band no farther outside than a cell's reach (seedingReach). Default: false.
    virtual bool seedsFromLabels(const MaterialVelocity&, double /*t0*/, double /*t1*/) const { return false; }
    /// The shape at t for a few point queries (inside tests along seeding trajectories at times
    /// between the step's ends): cheaper to build than `at(t)` where that builds a grid, possibly
    /// dearer per query. Distances are only needed near the surface. Default: `at(t)`.
    virtual BoundaryPtr sampleAt(double t) const { return at(t); }
    /// The shape at t for another thread (the outputs, written while the next frame simulates):
    /// like `at(t)`, but it must not change any state the stages share (a wave FAB's inverse
    /// lattices). Default: `at(t)`.
    virtual BoundaryPtr outputAt(double t) const { return at(t); }
};

using FabShapePtr = std::shared_ptr<const FabShape>;

/// A shape carried by keyframed rigid motion: exact distances and velocities at any t.
FabShapePtr makeRigidFabShape(MovingShape shape);

} // namespace fabsim::fab
