/// @brief Where a FAB is at any time t: rigidly moving shapes and per-frame level-set sequences.
///
/// Solvers step adaptively (CFL), so the FAB shape is needed at arbitrary substep times, not
/// only at the 24 fps frames animation is done at [SS17 Sec. 4.3]. A `FabShape` hands out the
/// shape frozen at time t as a `BoundaryField` whose velocity is the *shape* velocity; `Fab`
/// pairs it with a material velocity. Implementations are thread-safe; `at` may cache.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/Motion.h"
#include "fabsim/fab/MaterialVelocity.h"

#include <memory>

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
    /// False only where `material` at x, inside the shape at t0, is provably still inside it at
    /// t1, so that the seeding need not advect it (updateMaterialSet keeps a candidate inside at
    /// t0 only if it ends outside). An ocean FAB on its own ocean says so from the label, which
    /// its material keeps: most of its band lies along the sea surface, which no material
    /// crosses. Default: true.
    virtual bool mayLeave(const MaterialVelocity&, const Vec3d&, double, double) const { return true; }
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
