/// @brief Keyframed rigid motion and animated shapes with exact velocities.
///
/// A rigid transform maps local to world: x = R(t) (x_local - pivot) + pivot + T(t).
/// Translation is interpolated linearly and rotation by slerp between keyframes, so the
/// velocity is exact for that interpolation: v(x, t) = dT/dt + omega x (x - pivot - T(t)),
/// piecewise constant dT/dt and omega between keys. Before the first and after the last key
/// the transform holds still (zero velocity). At a key the velocity is that of the motion being
/// entered (the segment that starts there): a time step starting at t = 0 of a motion keyed
/// from t = 0 sees it moving, not holding still. Times in seconds, angles in radians.
#pragma once

#include "fabsim/core/Math.h"
#include "fabsim/core/Shape.h"

#include <vector>

namespace fabsim {

struct Keyframe {
    double time = 0.0;
    Vec3d translate{0, 0, 0};
    Quat rotate;
};

/// Rigid transform and its time derivative at one instant.
struct RigidState {
    Vec3d translate{0, 0, 0};
    Mat3d rotation = Mat3d::identity();
    Vec3d linearVelocity{0, 0, 0};  ///< dT/dt, m/s
    Vec3d angularVelocity{0, 0, 0}; ///< omega, rad/s (world frame)
};

class RigidMotion {
public:
    RigidMotion() = default;
    /// Keys must be sorted by strictly increasing time (the scene loader checks this).
    RigidMotion(std::vector<Keyframe> keys, const Vec3d& pivot);

    bool isStatic() const { return mKeys.size() < 2; }
    RigidState at(double t) const;
    const Vec3d& pivot() const { return mPivot; }

    Vec3d toLocal(const RigidState& s, const Vec3d& world) const
    {
        return s.rotation.transposed() * (world - mPivot - s.translate) + mPivot;
    }
    Vec3d toWorld(const RigidState& s, const Vec3d& local) const
    {
        return s.rotation * (local - mPivot) + mPivot + s.translate;
    }
    Vec3d pointVelocity(const RigidState& s, const Vec3d& world) const
    {
        return s.linearVelocity + cross(s.angularVelocity, world - mPivot - s.translate);
    }
    /// Upper bound of |pointVelocity| over the points of `region` (a finite box) and the times
    /// [t0, t1], keys inside the interval included. Between keys the velocity at a fixed point is
    /// an affine function of t and of x, so its norm is largest at a corner of the box at one end
    /// of a piece: the bound is exact.
    double maxPointSpeed(double t0, double t1, const Aabb& region) const;
    /// The linear velocities of the pieces over [t0, t1] (entered at t0 and at each key inside)
    /// into `velocities`; false when the motion turns anywhere in [t0, t1].
    bool translationsOver(double t0, double t1, std::vector<Vec3d>& velocities) const;

private:
    std::vector<Keyframe> mKeys;
    Vec3d mPivot{0, 0, 0};
};

/// A shape carried by a rigid motion. Cheap to copy (the shape is shared).
struct MovingShape {
    ShapePtr shape;
    RigidMotion motion;

    double signedDistance(const RigidState& s, const Vec3d& world) const
    {
        return shape->signedDistance(motion.toLocal(s, world));
    }
    double signedDistance(const Vec3d& world, double t) const { return signedDistance(motion.at(t), world); }
    /// The distance at state `s` and its world-space gradient (Shape::distanceAndGradient, rotated).
    double distanceAndGradient(const RigidState& s, const Vec3d& world, Vec3d& gradient) const
    {
        Vec3d local;
        const double d = shape->distanceAndGradient(motion.toLocal(s, world), local);
        gradient = s.rotation * local;
        return d;
    }
    /// Shape::mappedDistance at state `s`, `m` acting on world-space gradients.
    double mappedDistance(const RigidState& s, const Vec3d& world, const Mat3d& m) const
    {
        return shape->mappedDistance(motion.toLocal(s, world), m * s.rotation, 0.0);
    }
    /// World-space box enclosing the shape at state `s` (the rotated local box).
    Aabb bounds(const RigidState& s) const;
};

} // namespace fabsim
