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
    bool keepsMaterialNear(const MaterialVelocity& material, const Vec3d& centre, double radius, double t0,
                           double t1) const override
    {
        // A point starting in the ball moves at most V dt; with V bounded over the ball twice
        // as wide, and V dt within the radius, its path stays in that wider ball. Translations
        // only: then the shape's frame moves every point alike, and a plane keeps its normal.
        // The material's bound over [t0, t1] is the larger of its bounds at the two ends, as for
        // the seeding band and the CFL bound.
        const RigidMotion& m = mShape.motion;
        const double dt = t1 - t0;
        double frame = 0.0;
        if (!m.leastTranslationAlong(t0, t1, Vec3d(1.0, 0.0, 0.0), frame)) return false;
        const Aabb wide{centre - Vec3d(2.0 * radius), centre + Vec3d(2.0 * radius)};
        const double materialSpeed = std::max(material.maxSpeed(wide, t0), material.maxSpeed(wide, t1));
        const double shapeSpeed = m.maxPointSpeed(t0, t1, wide);
        if (materialSpeed * dt > radius) return false;
        // In the shape's frame at t0 the path lies within the wider ball plus the frame's own
        // displacement: the shape there is inside, outside or one half-space.
        const RigidState s0 = m.at(t0);
        const LocalForm form = mShape.shape->localForm(m.toLocal(s0, centre), 2.0 * radius + shapeSpeed * dt);
        if (form.kind == LocalForm::Kind::Inside || form.kind == LocalForm::Kind::Outside) return true;
        if (form.kind != LocalForm::Kind::Plane) return false;
        // A translating frame keeps the plane's normal: a point's distance to it changes at
        // dot(m - dT/dt, n), at most the material's largest speed along n less the frame's least
        // (to rounding: where that is exactly 0, a candidate within rounding of the plane may
        // have flipped sides; the lake's plane is axis-aligned, and its distances are exact).
        const Vec3d n = s0.rotation * form.normal;
        m.leastTranslationAlong(t0, t1, n, frame);
        const double along = std::max(material.maxAlong(wide, t0, n), material.maxAlong(wide, t1, n));
        return along - frame <= 0.0;
    }

private:
    MovingShape mShape;
};

} // namespace

FabShapePtr makeRigidFabShape(MovingShape shape) { return std::make_shared<RigidFabShape>(std::move(shape)); }

} // namespace fabsim::fab
