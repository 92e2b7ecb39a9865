/// @brief Rigid FAB shapes and the default shape-velocity gradient.
#include "fabsim/fab/FabShape.h"

namespace fabsim::fab {

Mat3d FabShape::velocityGradient(const Vec3d& x, double t, double h) const
{
    return centralDifferenceJacobian([&](const Vec3d& p) { return velocity(p, t); }, x, h);
}

double FabShape::maxSpeed(double t0, double t1, const Aabb& region) const
{
    return std::max(at(t0)->maxSpeed(region), at(t1)->maxSpeed(region));
}

namespace {

/// Owns its MovingShape so that the RigidBoundary snapshots it hands out can refer to it.
class RigidFabShape final : public FabShape {
public:
    explicit RigidFabShape(MovingShape shape) : mShape(std::move(shape)) {}
    BoundaryPtr at(double t) const override { return std::make_shared<RigidBoundary>(mShape, t); }
    Vec3d velocity(const Vec3d& x, double t) const override
    {
        return mShape.motion.pointVelocity(mShape.motion.at(t), x);
    }
    Mat3d velocityGradient(const Vec3d&, double t, double) const override
    {
        return crossMatrix(mShape.motion.at(t).angularVelocity);
    }
    bool isStatic() const override { return mShape.motion.isStatic(); }
    double maxSpeed(double t0, double t1, const Aabb& region) const override
    {
        const RigidMotion& m = mShape.motion;
        const Aabb box = mShape.bounds(m.at(t0)).united(mShape.bounds(m.at(t1))).intersected(region);
        return m.maxPointSpeed(t0, t1, box);
    }

private:
    MovingShape mShape;
};

} // namespace

FabShapePtr makeRigidFabShape(MovingShape shape) { return std::make_shared<RigidFabShape>(std::move(shape)); }

} // namespace fabsim::fab
