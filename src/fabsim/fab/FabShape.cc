/// @brief Rigid FAB shapes and the default shape-velocity gradient.
#include "fabsim/fab/FabShape.h"

#include <algorithm>
#include <limits>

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
    void keepsMaterialNear(const MaterialVelocity& material, std::span<const Ball> balls, double t0, double t1,
                           std::span<uint8_t> keeps) const override
    {
        std::fill(keeps.begin(), keeps.end(), uint8_t(0));
        // Translations only: then the shape's frame moves every point alike (at the speed S of
        // the fastest piece), and a plane keeps its normal.
        const RigidMotion& m = mShape.motion;
        std::vector<Vec3d> pieces;
        if (balls.empty() || !m.translationsOver(t0, t1, pieces)) return;
        const double dt = t1 - t0;
        double shapeSpeed = 0.0;
        for (const Vec3d& v : pieces) shapeSpeed = std::max(shapeSpeed, length(v));
        const RigidState s0 = m.at(t0);
        std::vector<Vec3d> normals; // a ball's half-spaces, where its shape is more than one plane
        for (size_t b = 0; b < balls.size(); ++b) {
            const Vec3d& centre = balls[b].centre;
            const double radius = balls[b].radius;
            // A point starting in the ball moves at most V dt; with V bounded over the ball twice
            // as wide, and V dt within the radius, its path stays in that wider ball. The
            // material's bound over [t0, t1] is the larger of its bounds at the two ends, as for
            // the seeding band and the CFL bound.
            const Aabb wide{centre - Vec3d(2.0 * radius), centre + Vec3d(2.0 * radius)};
            const double materialSpeed = std::max(material.maxSpeed(wide, t0), material.maxSpeed(wide, t1));
            if (materialSpeed * dt > radius) continue;
            // In the shape's frame at t0 the path lies within the wider ball plus the frame's own
            // displacement: the shape there is inside, outside, one half-space or several (below).
            const Vec3d local = m.toLocal(s0, centre);
            const double reach = 2.0 * radius + shapeSpeed * dt;
            const LocalForm form = mShape.shape->localForm(local, reach);
            if (form.kind == LocalForm::Kind::Inside || form.kind == LocalForm::Kind::Outside) {
                keeps[b] = 1;
                continue;
            }
            // A point's distance to a plane changes at dot(m - dT/dt, n): at most the material's
            // largest speed along n less the frame's least (to rounding: where that is exactly
            // 0, a candidate within rounding of the plane may have flipped sides; the lake's
            // plane is axis-aligned, and its distances are exact).
            const auto crossesOutward = [&](const Vec3d& localNormal) {
                const Vec3d n = s0.rotation * localNormal;
                double frame = std::numeric_limits<double>::infinity();
                for (const Vec3d& v : pieces) frame = std::min(frame, dot(v, n));
                const double along = std::max(material.maxAlong(wide, t0, n), material.maxAlong(wide, t1, n));
                return along - frame > 0.0;
            };
            // One plane, or several (an edge or a corner, the lake's surface meeting its end):
            // the material leaves the shape only by leaving one of their half-spaces, so none
            // may be crossed outward (Shape::localHalfSpaces).
            normals.clear();
            if (form.kind == LocalForm::Kind::Plane) normals.push_back(form.normal);
            else if (!mShape.shape->localHalfSpaces(local, reach, normals)) continue;
            keeps[b] = std::none_of(normals.begin(), normals.end(), crossesOutward);
        }
    }

private:
    MovingShape mShape;
};

} // namespace

FabShapePtr makeRigidFabShape(MovingShape shape) { return std::make_shared<RigidFabShape>(std::move(shape)); }

} // namespace fabsim::fab
