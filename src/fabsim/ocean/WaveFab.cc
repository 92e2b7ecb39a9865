/// @brief Wave FABs: deformed label-space shapes and the wave material velocity.
#include "fabsim/ocean/WaveFab.h"

#include <cmath>

namespace fabsim::ocean {

namespace {

/// The label of x with h clamped to the water (h <= 0): above the surface the material is the
/// surface's (e^{kh} would amplify short waves there, ocean-waves P9).
Vec3d waterLabel(const WaveTrain& train, const Vec3d& x, double t)
{
    const WaveTrain::Inversion r = train.label(x, t);
    Vec3d l = r.converged ? r.label : x;
    l[2] = std::min(l[2], 0.0);
    return l;
}

/// Material speed bound: labels in the water only, h <= min(0, top of region + sum a).
double speedBound(const WaveTrain& train, const Aabb& region)
{
    return train.maxSpeed(std::min(0.0, region.max[2] + train.amplitudeSum()));
}

class WaveMaterial final : public fab::MaterialVelocity {
public:
    explicit WaveMaterial(WaveTrainPtr train) : mTrain(std::move(train)) {}
    Vec3d velocity(const Vec3d& x, double t) const override { return mTrain->velocity(waterLabel(*mTrain, x, t), t); }
    /// Analytic: d v / d x = (d v / d l) J^{-1} (one inversion instead of six velocity samples).
    Mat3d gradient(const Vec3d& x, double t, double h) const override
    {
        const WaveTrain::Inversion r = mTrain->label(x, t);
        const double det = determinant(r.jacobian);
        if (!r.converged || !(det > 1e-9)) return MaterialVelocity::gradient(x, t, h);
        Vec3d l = r.label;
        const bool above = l[2] > 0.0; // the surface's velocity continues upward: no h dependence
        l[2] = std::min(l[2], 0.0);
        Mat3d vl = mTrain->velocityJacobian(l, t);
        if (above)
            for (int i = 0; i < 3; ++i) vl.m[i][2] = 0.0;
        // Row i of G solves J^T g_i = (row i of d v / d l).
        const Mat3d jt = r.jacobian.transposed();
        Mat3d g;
        for (int i = 0; i < 3; ++i) g.setRow(i, solve(jt, vl.row(i), det));
        return g;
    }
    Vec3d displacement(const Vec3d& x, double t) const override
    {
        return x - mTrain->position(mTrain->label(x, t).label, 0.0);
    }
    double maxSpeed(const Aabb& region, double) const override { return speedBound(*mTrain, region); }

private:
    WaveTrainPtr mTrain;
};

/// Velocity of the shape point at x: the material's, plus the label motion mapped by J.
Vec3d shapeVelocity(const WaveTrain& train, const Vec3d& x, double t, const Vec3d& labelVelocity)
{
    const Vec3d l = waterLabel(train, x, t);
    Vec3d v = train.velocity(l, t);
    if (labelVelocity != Vec3d(0.0)) v += train.jacobian(l, t) * labelVelocity;
    return v;
}

/// |J V| <= (1 + sum k a) |V| for labels in the water.
double shapeSpeedBound(const WaveTrain& train, const Aabb& region, const Vec3d& labelVelocity)
{
    double ka = 0;
    for (size_t i = 0; i < train.size(); ++i) ka += train.wavenumber(i) * train.wave(i).amplitude;
    return speedBound(train, region) + (1.0 + ka) * length(labelVelocity);
}

/// The deformed shape frozen at t; its velocity is the shape's (the material's for a label-static shape).
class WaveBoundary final : public BoundaryField {
public:
    WaveBoundary(WaveTrainPtr train, ShapePtr labelShape, double t, const Vec3d& labelVelocity)
        : mShape(train, std::move(labelShape), t, labelVelocity * t), mTrain(train), mLabelVelocity(labelVelocity)
    {
    }
    double signedDistance(const Vec3d& x) const override { return mShape.signedDistance(x); }
    Vec3d velocity(const Vec3d& x) const override { return shapeVelocity(*mTrain, x, mShape.time(), mLabelVelocity); }
    Aabb bounds() const override { return mShape.bounds(); }
    double maxSpeed(const Aabb& region) const override { return shapeSpeedBound(*mTrain, region, mLabelVelocity); }

private:
    DeformedShape mShape;
    WaveTrainPtr mTrain;
    Vec3d mLabelVelocity;
};

class WaveFabShape final : public fab::FabShape {
public:
    WaveFabShape(WaveTrainPtr train, ShapePtr labelShape, const Vec3d& labelVelocity)
        : mTrain(std::move(train)), mLabelShape(std::move(labelShape)), mLabelVelocity(labelVelocity)
    {
    }
    fab::BoundaryPtr at(double t) const override { return std::make_shared<WaveBoundary>(mTrain, mLabelShape, t, mLabelVelocity); }
    Vec3d velocity(const Vec3d& x, double t) const override { return shapeVelocity(*mTrain, x, t, mLabelVelocity); }
    bool isStatic() const override { return mTrain->size() == 0 && mLabelVelocity == Vec3d(0.0); }
    double maxSpeed(double, double, const Aabb& region) const override
    {
        return shapeSpeedBound(*mTrain, region, mLabelVelocity);
    }

private:
    WaveTrainPtr mTrain;
    ShapePtr mLabelShape;
    Vec3d mLabelVelocity;
};

} // namespace

fab::MaterialVelocityPtr makeWaveMaterial(WaveTrainPtr train) { return std::make_shared<WaveMaterial>(std::move(train)); }

DeformedShape::DeformedShape(WaveTrainPtr train, ShapePtr labelShape, double t, const Vec3d& labelShift)
    : mTrain(std::move(train)), mLabelShape(std::move(labelShape)), mTime(t), mShift(labelShift)
{
}

Vec3d DeformedShape::labelOf(const Vec3d& x) const
{
    const WaveTrain::Inversion r = mTrain->label(x, mTime);
    return r.converged ? r.label : Vec3d(x[0], x[1], std::min(x[2], 0.0));
}

double DeformedShape::signedDistance(const Vec3d& x) const
{
    const WaveTrain::Inversion r = mTrain->label(x, mTime);
    if (!r.converged) // in the air above a steep trough: outside every shape within h <= 0
        return std::max(x[2] - mTrain->surfaceHeight(x[0], x[1], mTime), 1e-6);
    const Vec3d l = r.label;
    const auto labelDistance = [&](const Vec3d& p) { return mLabelShape->signedDistance(p - mShift); };
    const double d = labelDistance(l);
    // grad_x d = J^{-T} grad_l d, so |grad_x d| = |J^{-T} g|; solve J^T y = g.
    const double h = 1e-4 * std::max(1.0, mTrain->amplitudeSum());
    Vec3d g;
    for (int a = 0; a < 3; ++a) {
        Vec3d lo = l, hi = l;
        lo[a] -= h;
        hi[a] += h;
        g[a] = (labelDistance(hi) - labelDistance(lo)) / (2 * h);
    }
    const Mat3d jt = r.jacobian.transposed();
    const double det = determinant(jt);
    if (!(det > 1e-9)) return d;
    const Vec3d y = solve(jt, g, det);
    const double norm = length(y);
    return norm > 1e-12 ? d / norm : d;
}

Aabb DeformedShape::bounds() const
{
    const Aabb b = mLabelShape->bounds();
    if (b.isEmpty()) return b;
    return Aabb{b.min + mShift, b.max + mShift}.expanded(mTrain->amplitudeSum() * 1.01);
}

fab::FabShapePtr makeWaveFabShape(WaveTrainPtr train, ShapePtr labelShape, const Vec3d& labelVelocity)
{
    return std::make_shared<WaveFabShape>(std::move(train), std::move(labelShape), labelVelocity);
}

} // namespace fabsim::ocean
