/// @brief Analytic signed-distance primitives and CSG [Quilez, "distance functions"; Hart 1996].
#include "fabsim/core/Shape.h"

#include "fabsim/core/Error.h"

#include <tbb/parallel_for.h>

#include <algorithm>

namespace fabsim {

Vec3d Shape::normal(const Vec3d& p, double h) const
{
    return centralDifferenceNormal([this](const Vec3d& x) { return signedDistance(x); }, p, h);
}

double Shape::distanceAndGradient(const Vec3d& p, Vec3d& gradient) const
{
    for (int a = 0; a < 3; ++a) {
        Vec3d lo = p, hi = p;
        lo[a] -= kGradientStep;
        hi[a] += kGradientStep;
        gradient[a] = (signedDistance(hi) - signedDistance(lo)) / (2.0 * kGradientStep);
    }
    return signedDistance(p);
}

namespace {

/// A distance d over the norm n of its mapped gradient (d itself where n vanishes).
double overNorm(double d, double n) { return n > 1e-12 ? d / n : d; }

} // namespace

double Shape::mappedDistance(const Vec3d& p, const Mat3d& m, double shift) const
{
    Vec3d g;
    const double d = distanceAndGradient(p, g) - shift;
    return overNorm(d, length(m * g));
}

LocalForm LocalForm::complement() const
{
    switch (kind) {
    case Kind::Inside: return {Kind::Outside};
    case Kind::Outside: return {Kind::Inside};
    case Kind::Plane: return {Kind::Plane, normal * -1.0, -offset};
    case Kind::Other: break;
    }
    return {};
}

LocalForm Shape::localForm(const Vec3d&, double) const { return {}; }

namespace {

using Kind = LocalForm::Kind;

/// The half-space {x : dot(x, normal) < offset} within the ball: `distance` is the centre's
/// signed distance to its plane.
LocalForm halfSpaceForm(double distance, double radius, const Vec3d& normal, double offset)
{
    if (distance < -radius) return {Kind::Inside};
    if (distance > radius) return {Kind::Outside};
    return {Kind::Plane, normal, offset};
}

/// A union's or an intersection's form from its members' forms (`formAt(n)`, asked in turn):
/// `absorbing` (inside for a union, outside for an intersection) where one member is, the other
/// of the two where all are, else the one member that is neither (two planes meet in an edge:
/// `Other`).
template <typename FormAt>
LocalForm combinedForm(size_t count, FormAt&& formAt, Kind absorbing)
{
    const Kind neutral = absorbing == Kind::Inside ? Kind::Outside : Kind::Inside;
    LocalForm only{neutral};
    int open = 0;
    for (size_t n = 0; n < count; ++n) {
        const LocalForm f = formAt(n);
        if (f.kind == absorbing) return f;
        if (f.kind == neutral) continue;
        only = f;
        ++open;
    }
    return open <= 1 ? only : LocalForm{};
}

/// The members' half-spaces (Shape::localHalfSpaces), or false where one cannot say.
bool membersHalfSpaces(const std::vector<ShapePtr>& members, const Vec3d& c, double radius, std::vector<Vec3d>& normals)
{
    for (const ShapePtr& m : members)
        if (!m->localHalfSpaces(c, radius, normals)) return false;
    return true;
}

class Box final : public Shape {
public:
    Box(const Vec3d& min, const Vec3d& max) : mCenter((min + max) * 0.5), mHalf((max - min) * 0.5) {}
    double signedDistance(const Vec3d& p) const override
    {
        const Vec3d q = cwiseAbs(p - mCenter) - mHalf;
        const Vec3d outside = cwiseMax(q, Vec3d(0.0));
        return length(outside) + std::min(maxComponent(q), 0.0);
    }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        const Vec3d r = p - mCenter;
        const Vec3d q = cwiseAbs(r) - mHalf;
        const Vec3d outside = cwiseMax(q, Vec3d(0.0));
        const double away = length(outside);
        gradient = Vec3d(0.0);
        if (away > 0.0) { // outside: toward the nearest point of the box
            for (int a = 0; a < 3; ++a) gradient[a] = std::copysign(outside[a] / away, r[a]);
            return away;
        }
        const int a = q[0] >= q[1] && q[0] >= q[2] ? 0 : q[1] >= q[2] ? 1 : 2; // the nearest face
        gradient[a] = std::copysign(1.0, r[a]);
        return q[a];
    }
    double mappedDistance(const Vec3d& p, const Mat3d& m, double shift) const override
    {
        const Vec3d q = cwiseAbs(p - mCenter) - mHalf;
        // Outside: one nearest point. Offset (shift != 0): the nearest face alone as well, since
        // the faces' shifted values would part from the outside's at the box's surface near an
        // edge (each face's (q - shift) / |m n| against the nearest one's).
        if (q[0] > 0.0 || q[1] > 0.0 || q[2] > 0.0 || shift != 0.0) return Shape::mappedDistance(p, m, shift);
        double best = -std::numeric_limits<double>::infinity();
        for (int a = 0; a < 3; ++a) { // inside: the nearest face in the mapped metric
            const double n = length(Vec3d(m.m[0][a], m.m[1][a], m.m[2][a])); // |m n| of the face's normal +-e_a
            best = std::max(best, overNorm(q[a], n));
        }
        return best;
    }
    Aabb bounds() const override { return {mCenter - mHalf, mCenter + mHalf}; }
    LocalForm localForm(const Vec3d& c, double radius) const override
    {
        LocalForm faces[6];
        faceForms(c, radius, faces);
        return combinedForm(6, [&](size_t n) { return faces[n]; }, Kind::Outside);
    }
    bool localHalfSpaces(const Vec3d& c, double radius, std::vector<Vec3d>& normals) const override
    {
        LocalForm faces[6];
        faceForms(c, radius, faces);
        for (const LocalForm& f : faces)
            if (f.kind == Kind::Plane) normals.push_back(f.normal);
        return true;
    }

private:
    /// Its six face half-spaces within the ball (it is their intersection): x_a < max_a and
    /// -x_a < -min_a.
    void faceForms(const Vec3d& c, double radius, LocalForm (&faces)[6]) const
    {
        for (int a = 0; a < 3; ++a) {
            const double lo = mCenter[a] - mHalf[a], hi = mCenter[a] + mHalf[a];
            Vec3d e(0.0);
            e[a] = 1.0;
            faces[2 * a] = halfSpaceForm(c[a] - hi, radius, e, hi);
            faces[2 * a + 1] = halfSpaceForm(lo - c[a], radius, e * -1.0, -lo);
        }
    }

    Vec3d mCenter, mHalf;
};

class Sphere final : public Shape {
public:
    Sphere(const Vec3d& c, double r) : mCenter(c), mRadius(r) {}
    double signedDistance(const Vec3d& p) const override { return length(p - mCenter) - mRadius; }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        const double r = length(p - mCenter);
        gradient = r > 0.0 ? (p - mCenter) / r : Vec3d(0.0, 0.0, 1.0);
        return r - mRadius;
    }
    Aabb bounds() const override { return {mCenter - Vec3d(mRadius), mCenter + Vec3d(mRadius)}; }
    LocalForm localForm(const Vec3d& c, double radius) const override
    {
        const double d = signedDistance(c);
        if (d < -radius) return {Kind::Inside};
        if (d > radius) return {Kind::Outside};
        return {};
    }
    bool localHalfSpaces(const Vec3d& c, double radius, std::vector<Vec3d>&) const override
    {
        return localForm(c, radius).kind != Kind::Other; // wholly inside or outside: no plane
    }

private:
    Vec3d mCenter;
    double mRadius;
};

class HalfSpace final : public Shape {
public:
    HalfSpace(const Vec3d& p, const Vec3d& n) : mPoint(p), mNormal(normalized(n)) {}
    double signedDistance(const Vec3d& p) const override { return dot(p - mPoint, mNormal); }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        gradient = mNormal;
        return dot(p - mPoint, mNormal);
    }
    Aabb bounds() const override
    {
        // Finite only along an axis-aligned normal, e.g. the water level plane of Fig. 12b.
        Aabb b = Aabb::infinite();
        for (int a = 0; a < 3; ++a) {
            if (std::abs(mNormal[a]) != 1.0) continue;
            if (mNormal[a] > 0) b.max[a] = mPoint[a];
            else b.min[a] = mPoint[a];
        }
        return b;
    }
    LocalForm localForm(const Vec3d& c, double radius) const override
    {
        return halfSpaceForm(signedDistance(c), radius, mNormal, dot(mPoint, mNormal));
    }
    bool localHalfSpaces(const Vec3d& c, double radius, std::vector<Vec3d>& normals) const override
    {
        const LocalForm f = localForm(c, radius);
        if (f.kind == Kind::Plane) normals.push_back(f.normal);
        return true;
    }

private:
    Vec3d mPoint, mNormal;
};

class Union final : public Shape {
public:
    explicit Union(std::vector<ShapePtr> s) : mShapes(std::move(s)) {}
    double signedDistance(const Vec3d& p) const override
    {
        double d = std::numeric_limits<double>::infinity();
        for (const ShapePtr& s : mShapes) d = std::min(d, s->signedDistance(p));
        return d;
    }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        double d = std::numeric_limits<double>::infinity();
        gradient = Vec3d(0.0);
        for (const ShapePtr& s : mShapes) {
            Vec3d g;
            const double e = s->distanceAndGradient(p, g);
            if (e < d) {
                d = e;
                gradient = g;
            }
        }
        return d;
    }
    double mappedDistance(const Vec3d& p, const Mat3d& m, double shift) const override
    {
        double d = std::numeric_limits<double>::infinity();
        for (const auto& shape : mShapes) d = std::min(d, shape->mappedDistance(p, m, shift));
        return d;
    }
    Aabb bounds() const override
    {
        Aabb b;
        for (const ShapePtr& s : mShapes) b = b.united(s->bounds());
        return b;
    }
    LocalForm localForm(const Vec3d& c, double radius) const override
    {
        return combinedForm(mShapes.size(), [&](size_t n) { return mShapes[n]->localForm(c, radius); }, Kind::Inside);
    }
    bool localHalfSpaces(const Vec3d& c, double radius, std::vector<Vec3d>& normals) const override
    {
        return membersHalfSpaces(mShapes, c, radius, normals);
    }

private:
    std::vector<ShapePtr> mShapes;
};

class Intersection final : public Shape {
public:
    explicit Intersection(std::vector<ShapePtr> s) : mShapes(std::move(s)) {}
    double signedDistance(const Vec3d& p) const override
    {
        double d = -std::numeric_limits<double>::infinity();
        for (const ShapePtr& s : mShapes) d = std::max(d, s->signedDistance(p));
        return d;
    }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        double d = -std::numeric_limits<double>::infinity();
        gradient = Vec3d(0.0);
        for (const ShapePtr& s : mShapes) {
            Vec3d g;
            const double e = s->distanceAndGradient(p, g);
            if (e > d) {
                d = e;
                gradient = g;
            }
        }
        return d;
    }
    double mappedDistance(const Vec3d& p, const Mat3d& m, double shift) const override
    {
        double d = -std::numeric_limits<double>::infinity();
        for (const auto& shape : mShapes) d = std::max(d, shape->mappedDistance(p, m, shift));
        return d;
    }
    Aabb bounds() const override
    {
        Aabb b = Aabb::infinite();
        for (const ShapePtr& s : mShapes) b = b.intersected(s->bounds());
        return b;
    }
    LocalForm localForm(const Vec3d& c, double radius) const override
    {
        return combinedForm(mShapes.size(), [&](size_t n) { return mShapes[n]->localForm(c, radius); }, Kind::Outside);
    }
    bool localHalfSpaces(const Vec3d& c, double radius, std::vector<Vec3d>& normals) const override
    {
        return membersHalfSpaces(mShapes, c, radius, normals);
    }

private:
    std::vector<ShapePtr> mShapes;
};

class Difference final : public Shape {
public:
    Difference(ShapePtr a, ShapePtr b) : mA(std::move(a)), mB(std::move(b)) {}
    double signedDistance(const Vec3d& p) const override
    {
        return std::max(mA->signedDistance(p), -mB->signedDistance(p));
    }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        Vec3d ga, gb;
        const double a = mA->distanceAndGradient(p, ga), b = -mB->distanceAndGradient(p, gb);
        gradient = a >= b ? ga : gb * -1.0;
        return std::max(a, b);
    }
    double mappedDistance(const Vec3d& p, const Mat3d& m, double shift) const override
    {
        // max(a, -b) - shift = max(a - shift, -(b + shift)).
        return std::max(mA->mappedDistance(p, m, shift), -mB->mappedDistance(p, m, -shift));
    }
    Aabb bounds() const override { return mA->bounds(); }
    LocalForm localForm(const Vec3d& c, double radius) const override
    {
        const LocalForm forms[2] = {mA->localForm(c, radius), mB->localForm(c, radius).complement()};
        return combinedForm(2, [&](size_t n) { return forms[n]; }, Kind::Outside);
    }
    bool localHalfSpaces(const Vec3d& c, double radius, std::vector<Vec3d>& normals) const override
    {
        if (!mA->localHalfSpaces(c, radius, normals)) return false;
        const size_t subtrahend = normals.size();
        if (!mB->localHalfSpaces(c, radius, normals)) return false;
        // Outside B is the union and intersection of B's half-spaces' complements (De Morgan).
        for (size_t n = subtrahend; n < normals.size(); ++n) normals[n] = normals[n] * -1.0;
        return true;
    }

private:
    ShapePtr mA, mB;
};

class Offset final : public Shape {
public:
    Offset(ShapePtr s, double d) : mShape(std::move(s)), mDistance(d) {}
    double signedDistance(const Vec3d& p) const override { return mShape->signedDistance(p) - mDistance; }
    double distanceAndGradient(const Vec3d& p, Vec3d& gradient) const override
    {
        return mShape->distanceAndGradient(p, gradient) - mDistance;
    }
    double mappedDistance(const Vec3d& p, const Mat3d& m, double shift) const override
    {
        return mShape->mappedDistance(p, m, shift + mDistance);
    }
    Aabb bounds() const override
    {
        const Aabb b = mShape->bounds();
        return mDistance > 0 ? b.expanded(mDistance) : b;
    }

private:
    ShapePtr mShape;
    double mDistance;
};

} // namespace

ShapePtr makeBox(const Vec3d& min, const Vec3d& max) { return std::make_shared<Box>(min, max); }
ShapePtr makeSphere(const Vec3d& c, double r) { return std::make_shared<Sphere>(c, r); }
ShapePtr makeHalfSpace(const Vec3d& p, const Vec3d& n) { return std::make_shared<HalfSpace>(p, n); }
ShapePtr makeUnion(std::vector<ShapePtr> s)
{
    return s.size() == 1 ? s.front() : std::make_shared<Union>(std::move(s));
}
ShapePtr makeIntersection(std::vector<ShapePtr> s)
{
    return s.size() == 1 ? s.front() : std::make_shared<Intersection>(std::move(s));
}
ShapePtr makeDifference(ShapePtr a, ShapePtr b) { return std::make_shared<Difference>(std::move(a), std::move(b)); }
ShapePtr makeOffset(ShapePtr s, double d) { return std::make_shared<Offset>(std::move(s), d); }

SampledSdf::SampledSdf(Array3<float> values, const Vec3d& origin, double voxelSize)
    : mValues(std::move(values)), mOrigin(origin), mVoxelSize(voxelSize)
{
    if (mValues.count() == 0) throw InternalError("SampledSdf: no samples");
    const Vec3i n = mValues.size();
    mSampleBox = {origin, origin + Vec3d(n[0] - 1, n[1] - 1, n[2] - 1) * voxelSize};
    // Index box of the negative samples, one z-layer per task.
    std::vector<Aabb> layers(static_cast<size_t>(n[2]));
    tbb::parallel_for(0, n[2], [&](int k) {
        Aabb& box = layers[size_t(k)];
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i)
                if (mValues(i, j, k) < 0.f) box = box.united({Vec3d(i, j, k), Vec3d(i, j, k)});
    });
    Aabb inside;
    for (const Aabb& box : layers) inside = inside.united(box);
    if (!inside.isEmpty())
        mInsideBounds = {origin + inside.min * voxelSize - Vec3d(voxelSize), origin + inside.max * voxelSize + Vec3d(voxelSize)};
}

namespace {

/// Trilinear inside the sample box, continued outside by the distance to the box.
double sampleInBox(const Array3<float>& values, const Vec3d& origin, double h, const Aabb& box, const Vec3d& p)
{
    const Vec3d clamped = cwiseMin(cwiseMax(p, box.min), box.max);
    return values.sampleLinear((clamped - origin) / h) + length(p - clamped);
}

} // namespace

double SampledSdf::sample(const Array3<float>& values, const Vec3d& origin, double h, const Vec3d& p)
{
    const Vec3i n = values.size();
    return sampleInBox(values, origin, h, {origin, origin + Vec3d(n[0] - 1, n[1] - 1, n[2] - 1) * h}, p);
}

double SampledSdf::signedDistance(const Vec3d& p) const
{
    return sampleInBox(mValues, mOrigin, mVoxelSize, mSampleBox, p);
}

void extendSignedDistance(Array3<float>& phi, double h, float bandLimit)
{
    const Vec3i n = phi.size();
    const float far = std::numeric_limits<float>::max();
    std::vector<float> d(phi.count());
    std::vector<uint8_t> fixed(phi.count());
    for (size_t m = 0; m < phi.count(); ++m) {
        fixed[m] = std::abs(phi[m]) < bandLimit;
        d[m] = fixed[m] ? std::abs(phi[m]) : far;
    }
    const Vec3<size_t> stride = phi.strides();
    const auto neighbourMin = [&](size_t m, int i, int axis) {
        float v = far;
        if (i > 0) v = std::min(v, d[m - stride[axis]]);
        if (i < n[axis] - 1) v = std::min(v, d[m + stride[axis]]);
        return double(v);
    };
    const double hh = h;
    for (int sweep = 0; sweep < 8; ++sweep) { // the 8 orderings once
        const int sx = (sweep & 1) ? -1 : 1, sy = (sweep & 2) ? -1 : 1, sz = (sweep & 4) ? -1 : 1;
        for (int kk = 0; kk < n[2]; ++kk) {
            const int k = sz > 0 ? kk : n[2] - 1 - kk;
            for (int jj = 0; jj < n[1]; ++jj) {
                const int j = sy > 0 ? jj : n[1] - 1 - jj;
                for (int ii = 0; ii < n[0]; ++ii) {
                    const int i = sx > 0 ? ii : n[0] - 1 - ii;
                    const size_t m = phi.index(i, j, k);
                    if (fixed[m]) continue;
                    double a[3] = {neighbourMin(m, i, 0), neighbourMin(m, j, 1), neighbourMin(m, k, 2)};
                    std::sort(a, a + 3);
                    if (a[0] >= double(far)) continue;
                    double u = a[0] + hh;
                    if (u > a[1]) {
                        u = 0.5 * (a[0] + a[1] + std::sqrt(std::max(0.0, 2 * hh * hh - (a[0] - a[1]) * (a[0] - a[1]))));
                        if (u > a[2]) {
                            const double sum = a[0] + a[1] + a[2];
                            const double q = sum * sum - 3 * (a[0] * a[0] + a[1] * a[1] + a[2] * a[2] - hh * hh);
                            u = (sum + std::sqrt(std::max(0.0, q))) / 3.0;
                        }
                    }
                    d[m] = std::min(d[m], float(u));
                }
            }
        }
    }
    for (size_t m = 0; m < phi.count(); ++m)
        if (!fixed[m] && d[m] < far) phi[m] = phi[m] < 0.f ? -d[m] : d[m];
}

} // namespace fabsim
