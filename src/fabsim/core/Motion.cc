/// @brief Keyframe interpolation for rigid motion; quaternion helpers.
#include "fabsim/core/Motion.h"

#include <algorithm>

namespace fabsim {

Quat Quat::fromAxisAngle(const Vec3d& axis, double radians)
{
    const Vec3d n = normalized(axis);
    const double s = std::sin(0.5 * radians);
    return {std::cos(0.5 * radians), n[0] * s, n[1] * s, n[2] * s};
}

Mat3d Quat::toMatrix() const
{
    Mat3d r;
    r.m[0][0] = 1 - 2 * (y * y + z * z);
    r.m[0][1] = 2 * (x * y - w * z);
    r.m[0][2] = 2 * (x * z + w * y);
    r.m[1][0] = 2 * (x * y + w * z);
    r.m[1][1] = 1 - 2 * (x * x + z * z);
    r.m[1][2] = 2 * (y * z - w * x);
    r.m[2][0] = 2 * (x * z - w * y);
    r.m[2][1] = 2 * (y * z + w * x);
    r.m[2][2] = 1 - 2 * (x * x + y * y);
    return r;
}

Vec3d Quat::log() const
{
    Quat q = *this;
    if (q.w < 0) q = {-w, -x, -y, -z};
    const double s = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
    if (s < 1e-12) return {2 * q.x, 2 * q.y, 2 * q.z};
    const double angle = 2.0 * std::atan2(s, q.w);
    return Vec3d(q.x, q.y, q.z) * (angle / s);
}

Quat slerp(const Quat& a, const Quat& bIn, double s)
{
    Quat b = bIn;
    double c = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
    if (c < 0) {
        b = {-b.w, -b.x, -b.y, -b.z};
        c = -c;
    }
    double wa = 1.0 - s, wb = s;
    if (c < 0.9999) {
        const double theta = std::acos(c);
        wa = std::sin((1.0 - s) * theta) / std::sin(theta);
        wb = std::sin(s * theta) / std::sin(theta);
    }
    Quat q{wa * a.w + wb * b.w, wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z};
    const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    return {q.w / n, q.x / n, q.y / n, q.z / n};
}

RigidMotion::RigidMotion(std::vector<Keyframe> keys, const Vec3d& pivot) : mKeys(std::move(keys)), mPivot(pivot) {}

RigidState RigidMotion::at(double t) const
{
    RigidState s;
    if (mKeys.empty()) return s;
    // Strictly before the first key it holds still; at the first key it is entering its motion.
    if (mKeys.size() == 1 || t < mKeys.front().time || t >= mKeys.back().time) {
        const Keyframe& k = t < mKeys.front().time ? mKeys.front() : mKeys.back();
        s.translate = k.translate;
        s.rotation = k.rotate.toMatrix();
        return s;
    }
    const auto next = std::upper_bound(mKeys.begin(), mKeys.end(), t,
                                       [](double v, const Keyframe& k) { return v < k.time; });
    const Keyframe& k1 = *next;
    const Keyframe& k0 = *(next - 1);
    const double span = k1.time - k0.time;
    const double u = (t - k0.time) / span;
    s.translate = k0.translate + (k1.translate - k0.translate) * u;
    s.linearVelocity = (k1.translate - k0.translate) / span;
    // A rotation held between two keys does not turn: q1 q0^-1 of equal keys reads a few 1e-18
    // rad/s, and slerp of equal keys a rotation a rounding away from theirs.
    const Quat& q0 = k0.rotate;
    const Quat& q1 = k1.rotate;
    if (q0.w == q1.w && q0.x == q1.x && q0.y == q1.y && q0.z == q1.z) {
        s.rotation = q0.toMatrix();
        return s;
    }
    s.rotation = slerp(q0, q1, u).toMatrix();
    // Slerp turns at a constant rate about a fixed world axis: omega = log(q1 q0^-1) / span.
    s.angularVelocity = (q1 * q0.conjugate()).log() / span;
    return s;
}

double RigidMotion::maxPointSpeed(double t0, double t1, const Aabb& region) const
{
    if (isStatic() || region.isEmpty()) return 0.0;
    // Piece boundaries: the interval's ends and every key strictly inside it.
    std::vector<double> cuts{t0};
    for (const Keyframe& k : mKeys)
        if (k.time > t0 && k.time < t1) cuts.push_back(k.time);
    cuts.push_back(std::max(t0, t1));
    double speed = 0.0;
    for (size_t p = 0; p + 1 < cuts.size(); ++p) {
        const double a = cuts[p], b = cuts[p + 1];
        const RigidState piece = at(a); // the velocities of the piece entered at a
        for (const double end : {a, b}) {
            RigidState s = piece;
            s.translate = at(end).translate;
            for (int c = 0; c < 8; ++c) {
                const Vec3d corner((c & 1) ? region.max[0] : region.min[0], (c & 2) ? region.max[1] : region.min[1],
                                   (c & 4) ? region.max[2] : region.min[2]);
                speed = std::max(speed, length(pointVelocity(s, corner)));
            }
        }
    }
    return speed;
}

bool RigidMotion::translationsOver(double t0, double t1, std::vector<Vec3d>& velocities) const
{
    velocities.clear();
    if (isStatic()) {
        velocities.push_back(Vec3d(0.0));
        return true;
    }
    bool still = true;
    const auto piece = [&](double t) {
        const RigidState s = at(t);
        still = still && s.angularVelocity[0] == 0.0 && s.angularVelocity[1] == 0.0 && s.angularVelocity[2] == 0.0;
        velocities.push_back(s.linearVelocity);
    };
    piece(t0);
    for (const Keyframe& k : mKeys)
        if (k.time > t0 && k.time < t1) piece(k.time);
    return still;
}

Aabb MovingShape::bounds(const RigidState& s) const
{
    const Aabb local = shape->bounds();
    if (local.isEmpty()) return local;
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(local.min[a]) || !std::isfinite(local.max[a])) return Aabb::infinite();
    Aabb world;
    for (int c = 0; c < 8; ++c) {
        const Vec3d corner((c & 1) ? local.max[0] : local.min[0], (c & 2) ? local.max[1] : local.min[1],
                           (c & 4) ? local.max[2] : local.min[2]);
        const Vec3d w = motion.toWorld(s, corner);
        world.min = cwiseMin(world.min, w);
        world.max = cwiseMax(world.max, w);
    }
    return world;
}

} // namespace fabsim
