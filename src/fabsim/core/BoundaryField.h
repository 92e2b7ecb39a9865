/// @brief A boundary frozen at one instant: where it is and which velocity it imposes.
///
/// Both kinematic solids and FABs reach the pressure projection through this interface
/// [SS17 Sec. 4.1]: a solid imposes the velocity of its shape, a FAB the velocity of its
/// *material*. Implementations are immutable and thread-safe.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Motion.h"
#include "fabsim/core/Shape.h"

#include <memory>
#include <span>
#include <vector>

namespace fabsim {

class BoundaryField {
public:
    virtual ~BoundaryField() = default;
    /// Signed distance (m), negative inside the boundary.
    virtual double signedDistance(const Vec3d& xyz) const = 0;
    /// A value with the sign of `signedDistance(xyz)`, zero where it is zero, and no meaning in
    /// its magnitude: what an inside-or-outside test reads. A boundary whose distance costs more
    /// than its sign (a wave FAB normalises by the map's Jacobian) overrides it.
    virtual double sideOf(const Vec3d& xyz) const { return signedDistance(xyz); }
    /// A bound of `signedDistance(xyz)` that costs less than it: a value with its sign and at
    /// most its magnitude, or 0 where the boundary has none cheaper than the distance itself
    /// (then ask that). A wave FAB's deep water answers without inverting its map
    /// (ocean::DeformedShape); FabBand takes it for the bounds of tiles far from its surface.
    /// Default: 0.
    virtual double distanceBound(const Vec3d& /*xyz*/) const { return 0.0; }
    /// Velocity (m/s) that the boundary imposes on liquid faces it covers.
    virtual Vec3d velocity(const Vec3d& xyz) const = 0;
    /// `velocity` at a span of points (the boundary solve asks for whole layers of faces at once).
    virtual void velocities(std::span<const Vec3d> xs, std::span<Vec3d> out) const
    {
        for (size_t n = 0; n < xs.size(); ++n) out[n] = velocity(xs[n]);
    }
    /// For a boundary whose velocity is the mean of its velocities at two instants (a FAB over a
    /// step, fab::FabBoundary): the velocities at the earlier (`early`) or the later instant, so
    /// that a caller may keep the later ones for the next step, whose earlier instant it is
    /// (`velocities` is then (early + late) * 0.5, bit for bit; each point's value depends on
    /// the point and the instant alone: MaterialVelocity::sample). False otherwise. Default: false.
    virtual bool velocitiesAt(bool /*early*/, std::span<const Vec3d>, std::span<Vec3d>) const { return false; }
    /// True, with the velocity in `v`, when the boundary imposes one velocity everywhere (a FAB
    /// whose material is uniform): the same values as `velocities`, bit for bit. Default: false.
    virtual bool uniformVelocity(Vec3d& /*v*/) const { return false; }
    /// The two instants of such a boundary (equal for any other).
    virtual double earlyTime() const { return 0.0; }
    virtual double lateTime() const { return 0.0; }
    /// Box enclosing the inside (may be infinite).
    virtual Aabb bounds() const = 0;
    /// Upper bound of |velocity| over the boundary's support within `region` (a finite box: the
    /// part of space the simulation can see, not the boundary's whole extent, which may reach far
    /// outside the domain), for the CFL condition and the FAB seeding band.
    virtual double maxSpeed(const Aabb& region) const = 0;
    /// True when every grid cell whose centre is inside is a boundary cell with all faces closed
    /// (FABs: the material there is prescribed, never solved for). Solids keep fractional faces.
    virtual bool closesCells() const { return false; }
    /// The boundary at this instant within the ball of `radius` around `centre`, as a set and as a
    /// distance (Shape::localForm); `Other` unless overridden.
    virtual LocalForm localForm(const Vec3d&, double) const { return {}; }

    /// Outward unit normal from a central difference of the distance with step h.
    Vec3d normal(const Vec3d& xyz, double h) const
    {
        return centralDifferenceNormal([this](const Vec3d& x) { return signedDistance(x); }, xyz, h);
    }
};

using BoundaryList = std::vector<std::shared_ptr<const BoundaryField>>;

/// A rigidly moving shape evaluated at one instant; its velocity is the shape velocity.
class RigidBoundary final : public BoundaryField {
public:
    RigidBoundary(const MovingShape& shape, double t) : mShape(shape), mState(shape.motion.at(t)) {}
    double signedDistance(const Vec3d& xyz) const override { return mShape.signedDistance(mState, xyz); }
    Vec3d velocity(const Vec3d& xyz) const override { return mShape.motion.pointVelocity(mState, xyz); }
    Aabb bounds() const override { return mShape.bounds(mState); }
    LocalForm localForm(const Vec3d& centre, double radius) const override
    {
        // The local plane x_l . n < o at x_l = R^T (x - pivot - T) + pivot is x . (R n) < o - pivot . n + (pivot + T) . (R n).
        LocalForm f = mShape.shape->localForm(mShape.motion.toLocal(mState, centre), radius);
        if (f.kind != LocalForm::Kind::Plane) return f;
        const Vec3d& pivot = mShape.motion.pivot();
        const Vec3d n = mState.rotation * f.normal;
        f.offset = f.offset - dot(pivot, f.normal) + dot(pivot + mState.translate, n);
        f.normal = n;
        return f;
    }
    double maxSpeed(const Aabb& region) const override
    {
        // The velocity is affine in x, so its norm over a box is largest at a corner.
        const Aabb b = bounds().intersected(region);
        if (b.isEmpty()) return 0.0;
        double s = 0.0;
        for (int c = 0; c < 8; ++c) {
            const Vec3d corner((c & 1) ? b.max[0] : b.min[0], (c & 2) ? b.max[1] : b.min[1],
                               (c & 4) ? b.max[2] : b.min[2]);
            s = std::max(s, length(velocity(corner)));
        }
        return s;
    }

private:
    const MovingShape& mShape;
    RigidState mState;
};

} // namespace fabsim
