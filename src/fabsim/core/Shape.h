/// @brief Signed-distance shapes: analytic primitives, CSG, offsets and sampled grids.
///
/// Convention: `signedDistance` is negative inside, positive outside, in metres. Primitives
/// return exact distances; CSG combinations return the usual min/max bounds, which are exact
/// near the surface and lower bounds away from it (enough for inside tests, push-out and face
/// fractions, which only use values within a few voxels of the surface).
/// All shapes are immutable after construction, so queries are thread-safe.
#pragma once

#include "fabsim/core/Array3.h"
#include "fabsim/core/Math.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

namespace fabsim {

struct Aabb {
    Vec3d min{std::numeric_limits<double>::infinity()};
    Vec3d max{-std::numeric_limits<double>::infinity()};

    static Aabb infinite()
    {
        const double inf = std::numeric_limits<double>::infinity();
        return {Vec3d(-inf), Vec3d(inf)};
    }
    bool isEmpty() const { return min[0] > max[0] || min[1] > max[1] || min[2] > max[2]; }
    Aabb united(const Aabb& o) const { return {cwiseMin(min, o.min), cwiseMax(max, o.max)}; }
    Aabb intersected(const Aabb& o) const { return {cwiseMax(min, o.min), cwiseMin(max, o.max)}; }
    Aabb expanded(double d) const { return {min - Vec3d(d), max + Vec3d(d)}; }
    bool contains(const Vec3d& p) const
    {
        return p[0] >= min[0] && p[1] >= min[1] && p[2] >= min[2] && p[0] <= max[0] && p[1] <= max[1] &&
               p[2] <= max[2];
    }
    /// Distance from p to the box (0 inside it): a lower bound of the distance to any shape inside it.
    double distanceTo(const Vec3d& p) const
    {
        double s = 0.0;
        for (int a = 0; a < 3; ++a) {
            const double d = std::max({min[a] - p[a], p[a] - max[a], 0.0});
            s += d * d;
        }
        return std::sqrt(s);
    }
};

/// What a shape is within a ball (`Shape::localForm`): the whole ball inside, the whole ball
/// outside, the one half-space {x : dot(x, normal) < offset} (normal of unit length), or
/// something else (curved, a corner, or not known).
struct LocalForm {
    enum class Kind { Inside, Outside, Plane, Other };
    Kind kind = Kind::Other;
    Vec3d normal{0.0};
    double offset = 0.0;

    /// The form of the shape's complement (a difference's subtrahend).
    LocalForm complement() const;
};

class Shape {
public:
    virtual ~Shape() = default;
    /// Signed distance in metres, negative inside.
    virtual double signedDistance(const Vec3d& xyz) const = 0;
    /// A value with the sign of `signedDistance(xyz)`, zero where it is zero, no meaning in its
    /// magnitude (BoundaryField::sideOf).
    virtual double sideOf(const Vec3d& xyz) const { return signedDistance(xyz); }
    /// Box containing the inside of the shape (possibly infinite, e.g. a half-space).
    virtual Aabb bounds() const = 0;
    /// The shape within the ball of `radius` around `centre`: exact for the primitives and their
    /// CSG; `Other` wherever it cannot be shown (sphere surfaces, edges, offsets, sampled grids).
    /// As a distance too, since the primitives' distances are exact (by induction over the CSG's
    /// min and max): for x in the ball and g = radius - |x - centre|, `Inside` means
    /// signedDistance(x) <= -g, `Outside` >= g, and `Plane` that signedDistance(x) is the
    /// plane's distance dot(x, normal) - offset (to rounding) wherever that is under g in
    /// magnitude, and at least g in magnitude, of the same sign, wherever the plane's is. A FAB whose surface is one plane there can tell that its material does not
    /// cross it (FabShape::keepsMaterialNear), and its band takes the plane's distance (FabBand).
    virtual LocalForm localForm(const Vec3d& centre, double radius) const;
    /// Where `localForm` sees more than one plane (an edge or corner of a box, a lake's surface
    /// meeting its end): the outward normals of half-spaces whose intersections and unions,
    /// with no complement, make the shape within the ball, appended to `normals`. A point then
    /// leaves the shape only by leaving one of them (FabShape::keepsMaterialNear). A difference
    /// takes its subtrahend's normals turned (the complement of a half-space is a half-space). A
    /// member wholly inside or outside the ball adds none. False where the shape cannot say
    /// (curved surfaces, offsets, sampled grids): the default; `normals` may then hold a part of
    /// the list.
    virtual bool localHalfSpaces(const Vec3d& /*centre*/, double /*radius*/, std::vector<Vec3d>& /*normals*/) const
    {
        return false;
    }

    /// The signed distance and its gradient. Analytic for the primitives and CSG below (where
    /// the distance has a kink, the gradient of the branch that gives the distance); by default
    /// central differences with steps of kGradientStep.
    virtual double distanceAndGradient(const Vec3d& xyz, Vec3d& gradient) const;
    static constexpr double kGradientStep = 1e-4; ///< m
    /// The first-order distance of this shape less `shift` (an offset's), mapped by a
    /// deformation whose inverse Jacobian's transpose at `xyz` is `m` (gradients map as
    /// g -> m g): each feature's distance less `shift` over |m g| of its own gradient, combined
    /// as the shape combines them, so that it does not jump where the nearest feature changes (a
    /// CSG's member, a box's face; an offset distributes over the members, but an offset box
    /// takes its nearest face alone, whose value meets the outside's at its surface). By default
    /// the distance less `shift` over |m g| of its gradient.
    virtual double mappedDistance(const Vec3d& xyz, const Mat3d& m, double shift) const;

    bool isInside(const Vec3d& xyz) const { return signedDistance(xyz) < 0.0; }
    /// Outward unit normal from a central difference of the distance with step h.
    Vec3d normal(const Vec3d& xyz, double h) const;
};

using ShapePtr = std::shared_ptr<const Shape>;

ShapePtr makeBox(const Vec3d& min, const Vec3d& max);
ShapePtr makeSphere(const Vec3d& center, double radius);
/// Half-space {x : (x - point) . normal < 0}: the side the normal points away from.
ShapePtr makeHalfSpace(const Vec3d& point, const Vec3d& normal);
ShapePtr makeUnion(std::vector<ShapePtr> shapes);
ShapePtr makeIntersection(std::vector<ShapePtr> shapes);
/// `a` minus `b`.
ShapePtr makeDifference(ShapePtr a, ShapePtr b);
/// Dilate (distance > 0) or erode (distance < 0) by `distance` metres.
ShapePtr makeOffset(ShapePtr shape, double distance);

/// A signed distance sampled on a regular grid (from a mesh or a VDB level set), trilinear
/// between samples. Values at sample (i, j, k) sit at origin + voxelSize * (i, j, k).
/// Outside the sampled box the distance is continued by the distance to the box, which keeps
/// the sign right as long as the box encloses the surface with some padding.
class SampledSdf final : public Shape {
public:
    SampledSdf(Array3<float> values, const Vec3d& origin, double voxelSize);
    double signedDistance(const Vec3d& xyz) const override;
    Aabb bounds() const override { return mInsideBounds; }
    double voxelSize() const { return mVoxelSize; }
    const Array3<float>& values() const { return mValues; }
    const Vec3d& origin() const { return mOrigin; }
    /// Box spanned by the samples (their first and last nodes).
    const Aabb& sampleBox() const { return mSampleBox; }

    /// The sampling rule above for any node values (origin, spacing h), for grids being built.
    static double sample(const Array3<float>& values, const Vec3d& origin, double h, const Vec3d& xyz);

private:
    Array3<float> mValues;
    Vec3d mOrigin;
    double mVoxelSize;
    Aabb mSampleBox, mInsideBounds;
};

/// Replace the values of `phi` (node spacing h) whose magnitude is at least `bandLimit` (the
/// clamped background of a narrow-band level set) by the distance continued outward from the
/// band: fast sweeping on |grad phi| = 1 with the Godunov upwind update, the 8 sweep orderings once
/// [Zhao 2005] (a second round changed nothing on the tests), signs kept. First order: the test
/// measures 0.2-0.4 voxels of error within 6 voxels of the surface, up to 0.8 within 12.
/// Values inside the band are not changed, so sharp features survive.
void extendSignedDistance(Array3<float>& phi, double h, float bandLimit);

} // namespace fabsim
