/// @brief Keyframed rigid motion and animated shapes with exact velocities.
///
/// A rigid transform maps local to world: x = R(t) (x_local - pivot) + pivot + T(t).
/// Translation is interpolated linearly and rotation by slerp between keyframes, so the
/// velocity is exact for that interpolation: v(x, t) = dT/dt + omega x (x - pivot - T(t)),
/// piecewise constant dT/dt and omega between keys. Before the first and after the last key
/// the transform holds still (zero velocity). Times in seconds, angles in radians.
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
    /// World-space box enclosing the shape at state `s` (the rotated local box).
    Aabb bounds(const RigidState& s) const;
};

} // namespace fabsim
