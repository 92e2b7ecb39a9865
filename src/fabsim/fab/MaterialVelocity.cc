/// @brief Analytic material velocity fields.
#include "fabsim/fab/MaterialVelocity.h"

namespace fabsim::fab {

Mat3d MaterialVelocity::gradient(const Vec3d& x, double t, double h) const
{
    return centralDifferenceJacobian([&](const Vec3d& p) { return velocity(p, t); }, x, h);
}

void MaterialVelocity::sample(std::span<const Vec3d> xs, double t, std::span<Vec3d> velocities,
                              std::span<Mat3d> gradients, double h) const
{
    for (size_t n = 0; n < xs.size(); ++n) velocities[n] = velocity(xs[n], t);
    if (!gradients.empty())
        for (size_t n = 0; n < xs.size(); ++n) gradients[n] = gradient(xs[n], t, h);
}

namespace {

class ConstantVelocity final : public MaterialVelocity {
public:
    explicit ConstantVelocity(const Vec3d& v) : mV(v) {}
    Vec3d velocity(const Vec3d&, double) const override { return mV; }
    Mat3d gradient(const Vec3d&, double, double) const override { return Mat3d(); }
    double maxSpeed(const Aabb&, double) const override { return length(mV); }
    double maxAlong(const Aabb&, double, const Vec3d& direction) const override { return dot(mV, direction); }
    bool isSteady() const override { return true; }
    bool isUniform(Vec3d& v) const override
    {
        v = mV;
        return true;
    }

private:
    Vec3d mV;
};

class RigidVelocity final : public MaterialVelocity {
public:
    RigidVelocity(const Vec3d& v, const Vec3d& w, const Vec3d& c) : mV(v), mW(w), mC(c) {}
    Vec3d velocity(const Vec3d& x, double) const override { return mV + cross(mW, x - mC); }
    Mat3d gradient(const Vec3d&, double, double) const override { return crossMatrix(mW); }
    double maxSpeed(const Aabb& region, double) const override
    {
        double r = 0;
        for (int c = 0; c < 8; ++c) {
            const Vec3d corner((c & 1) ? region.max[0] : region.min[0], (c & 2) ? region.max[1] : region.min[1],
                               (c & 4) ? region.max[2] : region.min[2]);
            r = std::max(r, length(corner - mC));
        }
        return length(mV) + length(mW) * r;
    }
    bool isSteady() const override { return true; }

private:
    Vec3d mV, mW, mC;
};

} // namespace

MaterialVelocityPtr makeConstantVelocity(const Vec3d& v) { return std::make_shared<ConstantVelocity>(v); }
MaterialVelocityPtr makeRigidVelocity(const Vec3d& v, const Vec3d& w, const Vec3d& c)
{
    return std::make_shared<RigidVelocity>(v, w, c);
}

} // namespace fabsim::fab
