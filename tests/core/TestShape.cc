/// @brief Shape claims: exact primitive distances, CSG signs, offsets, sampled SDFs.
#include "fabsim/core/Shape.h"
#include "fabsim/solver/Boundary.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <tuple>

using namespace fabsim;

TEST(Shape, BoxAndSphereDistancesAreExact)
{
    const ShapePtr box = makeBox({0, 0, 0}, {1, 2, 3});
    EXPECT_DOUBLE_EQ(box->signedDistance({0.5, 1.0, 1.5}), -0.5);
    EXPECT_DOUBLE_EQ(box->signedDistance({2.0, 1.0, 1.5}), 1.0);
    EXPECT_NEAR(box->signedDistance({2.0, 3.0, 1.5}), std::sqrt(2.0), 1e-12);
    const ShapePtr sphere = makeSphere({1, 1, 1}, 0.5);
    EXPECT_DOUBLE_EQ(sphere->signedDistance({1, 1, 2}), 0.5);
    EXPECT_DOUBLE_EQ(sphere->signedDistance({1, 1, 1}), -0.5);
}

TEST(Shape, CsgBuildsTheWindowOfFigure12)
{
    // Box clamped to the water level and eroded: [SS17 Fig. 12 a-c].
    const ShapePtr box = makeBox({-2, -2, -2}, {2, 2, 1});
    const ShapePtr water = makeIntersection({box, makeHalfSpace({0, 0, 0}, {0, 0, 1})});
    const ShapePtr cavity = makeOffset(water, -0.5);
    const ShapePtr fab = makeDifference(water, cavity);
    EXPECT_TRUE(fab->isInside({1.8, 0, -1}));   // in the wall
    EXPECT_FALSE(fab->isInside({0, 0, -1}));    // in the cavity
    EXPECT_FALSE(fab->isInside({1.8, 0, 0.5})); // above the water level
    EXPECT_NEAR(cavity->signedDistance({0, 0, -1}), -0.5, 1e-12); // 1 m below the top, eroded by 0.5
    EXPECT_TRUE(water->bounds().max[2] == 0.0);
}

TEST(Shape, LocalFormsAgreeWithTheInsideTestsAndFindThePlanes)
{
    // A lake minus a window, a turned half-space, a union with a sphere: in balls of random
    // centres and radii, every point of the ball is on the side the form says (a plane's
    // points on its side of the plane), and the lake's surface away from the window is a plane.
    const ShapePtr lake = makeDifference(makeIntersection({makeBox({-10, -10, -10}, {10, 10, 10}),
                                                           makeHalfSpace({0, 0, 0.5}, {0, 0, 1})}),
                                         makeBox({-0.5, -0.5, -1.0}, {0.5, 0.5, 5.0}));
    const ShapePtr turned = makeHalfSpace({0.2, -0.1, 0.3}, {0.3, -0.5, 0.8});
    const ShapePtr mixed = makeUnion({makeSphere({1, 1, 0}, 0.6), makeDifference(makeBox({-1, -1, -1}, {1, 1, 1}), turned)});
    uint64_t state = 12345;
    const auto uniform = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * 0x1.0p-53;
    };
    int forms[4] = {0, 0, 0, 0};
    for (const ShapePtr& shape : {lake, turned, mixed})
        for (int ball = 0; ball < 400; ++ball) {
            const Vec3d c(4 * uniform() - 2, 4 * uniform() - 2, 3 * uniform() - 1.5);
            const double r = 0.05 + 0.5 * uniform();
            const LocalForm f = shape->localForm(c, r);
            ++forms[int(f.kind)];
            if (f.kind == LocalForm::Kind::Other) continue;
            for (int n = 0; n < 200; ++n) {
                Vec3d x;
                do x = Vec3d(2 * uniform() - 1, 2 * uniform() - 1, 2 * uniform() - 1);
                while (length(x) > 1.0);
                x = c + x * r;
                // As a distance: g = r - |x - c| bounds it inside and outside; on a plane it is
                // the plane's distance under g, and at least g of the plane's sign beyond.
                const double d = shape->signedDistance(x), g = r - length(x - c);
                if (f.kind == LocalForm::Kind::Inside) ASSERT_LE(d, -g);
                else if (f.kind == LocalForm::Kind::Outside) ASSERT_GE(d, g);
                else {
                    const double plane = dot(x, f.normal) - f.offset;
                    if (std::abs(plane) < g) ASSERT_NEAR(d, plane, 1e-12);
                    else {
                        ASSERT_EQ(d < 0.0, plane < 0.0);
                        ASSERT_GE(std::abs(d), g - 1e-12);
                    }
                }
            }
        }
    std::printf("forms: %d inside, %d outside, %d planes, %d other\n", forms[0], forms[1], forms[2], forms[3]);
    EXPECT_GT(forms[int(LocalForm::Kind::Plane)], 100);
    const LocalForm surface = lake->localForm({3.0, 2.0, 0.45}, 0.3);
    ASSERT_EQ(surface.kind, LocalForm::Kind::Plane);
    EXPECT_EQ(surface.normal, Vec3d(0, 0, 1));
    EXPECT_EQ(surface.offset, 0.5);
    EXPECT_EQ(lake->localForm({0.5, 0.0, 0.45}, 0.3).kind, LocalForm::Kind::Other); // the window's wall meets it
    EXPECT_EQ(lake->localForm({0.5, 0.0, -0.2}, 0.3).kind, LocalForm::Kind::Plane);  // the wall alone, normal -x
    EXPECT_EQ(lake->localForm({0.5, 0.0, -0.2}, 0.3).normal, Vec3d(-1, 0, 0));
}

TEST(Shape, LocalHalfSpacesKeepEveryPointThatLeavesNoneOfThem)
{
    // Shape::localHalfSpaces: where it answers, a point inside the shape that moves by d with
    // dot(d, n) <= 0 for every normal n it lists stays inside (within the ball). A lake with its
    // end and a window, a box minus a turned half-space, in balls of random centres and radii.
    const ShapePtr lake = makeDifference(makeIntersection({makeBox({-10, -10, -10}, {1, 10, 10}),
                                                           makeHalfSpace({0, 0, 0.5}, {0, 0, 1})}),
                                         makeBox({-0.5, -0.5, -1.0}, {0.5, 0.5, 5.0}));
    const ShapePtr turned = makeDifference(makeBox({-1, -1, -1}, {1, 1, 1}), makeHalfSpace({0.2, -0.1, 0.3}, {0.3, -0.5, 0.8}));
    uint64_t state = 777;
    const auto uniform = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) * 0x1.0p-53;
    };
    int answered = 0, moves = 0;
    std::vector<Vec3d> normals;
    for (const ShapePtr& shape : {lake, turned})
        for (int ball = 0; ball < 400; ++ball) {
            const Vec3d c(3 * uniform() - 1.5, 3 * uniform() - 1.5, 2 * uniform() - 1.0);
            const double r = 0.05 + 0.5 * uniform();
            normals.clear();
            ASSERT_TRUE(shape->localHalfSpaces(c, r, normals)); // boxes and half-spaces only
            answered += normals.size() >= 2;
            for (int pair = 0; pair < 200; ++pair) {
                const auto inBall = [&] {
                    for (;;) {
                        const Vec3d u(2 * uniform() - 1, 2 * uniform() - 1, 2 * uniform() - 1);
                        if (dot(u, u) <= 1.0) return c + u * r;
                    }
                };
                const Vec3d x = inBall(), y = inBall();
                if (!shape->isInside(x)) continue;
                bool leavesNone = true;
                for (const Vec3d& n : normals) leavesNone = leavesNone && dot(y - x, n) <= 0.0;
                if (!leavesNone) continue;
                ++moves;
                ASSERT_TRUE(shape->isInside(y)) << "ball " << ball << ": " << normals.size() << " half-spaces";
            }
        }
    std::printf("%d balls with two or more half-spaces, %d moves that leave none\n", answered, moves);
    EXPECT_GT(answered, 50);
    EXPECT_GT(moves, 5000);
    // The lake's surface meeting its end: the end's +x and the surface's +z.
    normals.clear();
    ASSERT_TRUE(lake->localHalfSpaces({1.0, 2.0, 0.45}, 0.2, normals));
    ASSERT_EQ(normals.size(), 2u);
    EXPECT_EQ(normals[0], Vec3d(1, 0, 0));
    EXPECT_EQ(normals[1], Vec3d(0, 0, 1));
    // The window's wall meeting the surface: the window's +x face, turned, is the lake's wall,
    // whose outward normal points into the window (-x).
    normals.clear();
    ASSERT_TRUE(lake->localHalfSpaces({0.5, 0.0, 0.45}, 0.2, normals));
    EXPECT_EQ(normals.back(), Vec3d(-1, 0, 0));
    // A sphere's surface in the ball: no answer.
    normals.clear();
    EXPECT_FALSE(makeSphere({0, 0, 0}, 1.0)->localHalfSpaces({1.0, 0.0, 0.0}, 0.1, normals));
    EXPECT_TRUE(makeSphere({0, 0, 0}, 1.0)->localHalfSpaces({3.0, 0.0, 0.0}, 0.1, normals));
}

TEST(Shape, SampledSdfInterpolatesAndExtendsOutside)
{
    const double h = 0.1;
    Array3<float> values({21, 21, 21});
    const ShapePtr sphere = makeSphere({1, 1, 1}, 0.6);
    for (int k = 0; k < 21; ++k)
        for (int j = 0; j < 21; ++j)
            for (int i = 0; i < 21; ++i) values(i, j, k) = float(sphere->signedDistance(Vec3d(i, j, k) * h));
    const SampledSdf sdf(values, {0, 0, 0}, h);
    EXPECT_NEAR(sdf.signedDistance({1.0, 1.0, 1.63}), 0.03, 0.01);
    EXPECT_GT(sdf.signedDistance({3.0, 1.0, 1.0}), 1.0);
    EXPECT_LT(sdf.signedDistance({1.0, 1.0, 1.0}), -0.55);
}

namespace {

/// A torus about z through (0.5, 0.5, 0.5), radii 0.25 and 0.1: concave, with an exact distance
/// (CSG differences only bound the distance away from their surface, so they cannot be the oracle).
class Torus final : public Shape {
public:
    double signedDistance(const Vec3d& x) const override
    {
        const Vec3d p = x - Vec3d(0.5);
        const double ring = std::hypot(p[0], p[1]) - 0.25;
        return std::hypot(ring, p[2]) - 0.1;
    }
    Aabb bounds() const override { return {Vec3d(0.15, 0.15, 0.4), Vec3d(0.85, 0.85, 0.6)}; }
};

} // namespace

TEST(Shape, NarrowBandIsContinuedToTheTrueDistance)
{
    // A sphere, a box and a torus sampled with a 3-voxel band (as VDB files come), continued by fast
    // sweeping: out to 12 voxels the distance is right to a fraction of a voxel, and the band's
    // own values (the sharp box corners) are untouched.
    const double h = 0.02;
    const std::vector<std::pair<const char*, ShapePtr>> shapes = {
        {"sphere", makeSphere(Vec3d(0.5), 0.25)},
        {"box", makeBox(Vec3d(0.3, 0.35, 0.4), Vec3d(0.7, 0.65, 0.6))},
        {"torus", std::make_shared<Torus>()}};
    for (const auto& [name, shape] : shapes) {
        const Vec3i n(51, 51, 51);
        Array3<float> phi(n);
        const float band = float(3 * h);
        for (int k = 0; k < n[2]; ++k)
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) {
                    const double d = shape->signedDistance(Vec3d(i, j, k) * h);
                    phi(i, j, k) = float(std::clamp(d, -double(band), double(band)));
                }
        extendSignedDistance(phi, h, band * (1.0f - 1e-5f));
        double worst = 0, near = 0, bandChange = 0;
        for (int k = 0; k < n[2]; ++k)
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) {
                    const double d = shape->signedDistance(Vec3d(i, j, k) * h);
                    if (std::abs(d) < 0.99 * band) bandChange = std::max(bandChange, std::abs(phi(i, j, k) - d));
                    else if (std::abs(d) < 12 * h) worst = std::max(worst, std::abs(phi(i, j, k) - d));
                    if (std::abs(d) >= 0.99 * band && std::abs(d) < 6 * h) near = std::max(near, std::abs(phi(i, j, k) - d));
                }
        std::printf("%s: continued band worst %.3f voxels out to 6 voxels, %.3f out to 12; band values changed by %.1e\n",
                    name, near / h, worst / h, bandChange / h);
        // First-order upwind sweeping: the error grows with the distance from curved fronts.
        EXPECT_LT(near, 0.5 * h) << name;
        EXPECT_LT(worst, 1.0 * h) << name;
        EXPECT_LT(bandChange, 1e-6) << name;
    }
}

TEST(Boundary, AreaFractionIsExactForPlanes)
{
    EXPECT_DOUBLE_EQ(boundary::areaFractionInside(-1, -1, -1, -1), 1.0);
    EXPECT_DOUBLE_EQ(boundary::areaFractionInside(1, 1, 1, 1), 0.0);
    // phi = x - 0.3: a vertical line at 30% of the square.
    EXPECT_NEAR(boundary::areaFractionInside(-0.3, 0.7, -0.3, 0.7), 0.3, 1e-12);
    // phi = x + y - 1: the diagonal halves the square.
    EXPECT_NEAR(boundary::areaFractionInside(-1, 0, 0, 1), 0.5, 1e-12);
}

TEST(Shape, AMappedDistanceDoesNotJumpWhereTheNearestFeatureChanges)
{
    // A deformation's first-order distance (Shape::mappedDistance, what a wave FAB's shape
    // takes: ocean/WaveFab.h). A window's box cut from the sea, as in the wave windows, and the
    // union of two half-spaces (x < 0 or y < 0); m stretches x-gradients by 1.3 and y-gradients
    // by 0.7 (J^{-T}) and shears them.
    const ShapePtr window = makeDifference(makeHalfSpace({0, 0, 0}, {0, 0, 1}), makeBox({-1, -1, -5}, {1, 1, 5}));
    const ShapePtr corner = makeUnion({makeHalfSpace({0, 0, 0}, {1, 0, 0}), makeHalfSpace({0, 0, 0}, {0, 1, 0})});
    Mat3d m = Mat3d::identity();
    m.m[0][0] = 1.3;
    m.m[1][1] = 0.7;
    m.m[0][2] = 0.2;
    // With no deformation it is the distance.
    for (const Vec3d& p : {Vec3d(0.3, 0.4, 0.5), Vec3d(0.9, -0.2, -0.3), Vec3d(1.5, 0.2, -0.4), Vec3d(-0.2, 0.7, 1.2)}) {
        EXPECT_NEAR(window->mappedDistance(p, Mat3d::identity(), 0.0), window->signedDistance(p), 1e-12);
        EXPECT_NEAR(corner->mappedDistance(p, Mat3d::identity(), 0.0), corner->signedDistance(p), 1e-12);
    }
    // Along lines across the box's diagonal (over the sea its x and y walls tie there, and each
    // with the sea's level) and across the union's diagonal, the
    // mapped distance moves by at most its slope bound times the step; the label distance over
    // the norm of the nearest feature's mapped gradient alone jumps.
    const double step = 1e-3;
    const double slope = 1.0 / 0.7; // 1 / the smallest |m n| of the features' unit normals
    for (const auto& [shape, from, to] : {std::tuple{window, Vec3d(0.2, 0.7, 0.5), Vec3d(0.7, 0.2, 0.5)},
                                          std::tuple{corner, Vec3d(0.2, 0.7, 0.5), Vec3d(0.7, 0.2, 0.5)}}) {
        double worstMapped = 0.0, worstNearest = 0.0;
        double lastMapped = 0.0, lastNearest = 0.0;
        const int n = int(std::lround(length(to - from) / step));
        for (int s = 0; s <= n; ++s) {
            const Vec3d p = from + (to - from) * (double(s) / n);
            Vec3d g;
            const double d = shape->distanceAndGradient(p, g);
            const double mapped = shape->mappedDistance(p, m, 0.0), nearest = d / length(m * g);
            if (s > 0) {
                worstMapped = std::max(worstMapped, std::abs(mapped - lastMapped));
                worstNearest = std::max(worstNearest, std::abs(nearest - lastNearest));
            }
            lastMapped = mapped;
            lastNearest = nearest;
        }
        const double h = length(to - from) / n;
        std::printf("largest change over a step of %.2g m: mapped %.3g m, nearest feature's %.3g m\n", h, worstMapped, worstNearest);
        EXPECT_LE(worstMapped, slope * h * (1.0 + 1e-9));
        EXPECT_GT(worstNearest, 50.0 * slope * h); // the jump this removes
    }
}

TEST(Shape, AMappedDistanceTurnsWithItsShapeAndOffsetsEachFeature)
{
    // A moving shape's mapped distance takes world-space gradients: a half-space turned by R
    // maps its world normal R n, not R^T n. An offset shifts each feature before the mapping
    // (min(d_i) - r = min(d_i - r), and max alike, a difference's subtrahend by -r). At the
    // first two points the feature nearest in the mapped metric is not the nearest one, so the
    // nearest feature's value alone (an offset that forwarded nothing) would differ.
    Mat3d m = Mat3d::identity();
    m.m[0][0] = 1.3;
    m.m[1][1] = 0.7;
    m.m[0][2] = 0.2;
    m.m[2][1] = -0.3;
    const Vec3d localNormal = normalized(Vec3d(1, 2, 0.5));
    const Quat turn = Quat::fromAxisAngle(normalized(Vec3d(1, -2, 3)), 0.9);
    const MovingShape plane{makeHalfSpace(Vec3d(0.0), localNormal), RigidMotion({Keyframe{0.0, {0.2, -0.1, 0.3}, turn}}, Vec3d(0.0))};
    const RigidState at = plane.motion.at(0.0);
    for (const Vec3d& x : {Vec3d(0.5, 0.4, -0.2), Vec3d(-0.7, 0.1, 0.9)}) {
        const double expected = plane.signedDistance(at, x) / length(m * (at.rotation * localNormal));
        EXPECT_NEAR(plane.mappedDistance(at, x, m), expected, 1e-12);
        EXPECT_GT(std::abs(plane.mappedDistance(at, x, m) - plane.signedDistance(at, x) / length(m * (at.rotation.transposed() * localNormal))),
                  1e-3); // the other rotation would be told apart
    }
    const ShapePtr a = makeHalfSpace(Vec3d(0.0), {1, 0, 0}), b = makeHalfSpace(Vec3d(0.0), {0, 1, 0});
    const ShapePtr grown = makeOffset(makeUnion({a, b}), 0.25), windowEroded = makeOffset(makeDifference(a, b), -0.1);
    const double na = length(m * Vec3d(1, 0, 0)), nb = length(m * Vec3d(0, 1, 0));
    const auto nearestAlone = [&](const ShapePtr& s, const Vec3d& x) {
        Vec3d g;
        const double d = s->distanceAndGradient(x, g);
        return d / length(m * g);
    };
    EXPECT_GT(std::abs(grown->mappedDistance({0.55, 0.45, 0.0}, m, 0.0) - nearestAlone(grown, {0.55, 0.45, 0.0})), 0.02);
    EXPECT_GT(std::abs(windowEroded->mappedDistance({0.2, -0.1, 0.0}, m, 0.0) - nearestAlone(windowEroded, {0.2, -0.1, 0.0})), 0.02);
    for (const Vec3d& x : {Vec3d(0.55, 0.45, 0.0), Vec3d(0.2, -0.1, 0.0), Vec3d(0.6, 0.3, 0.1), Vec3d(0.2, 0.9, -0.4), Vec3d(-0.3, 0.5, 0.2)}) {
        EXPECT_NEAR(grown->mappedDistance(x, m, 0.0), std::min((x[0] - 0.25) / na, (x[1] - 0.25) / nb), 1e-12);
        EXPECT_NEAR(windowEroded->mappedDistance(x, m, 0.0), std::max((x[0] + 0.1) / na, (-x[1] + 0.1) / nb), 1e-12);
        EXPECT_NEAR(grown->mappedDistance(x, Mat3d::identity(), 0.0), grown->signedDistance(x), 1e-12);
    }
    // An offset box takes its nearest face alone (Shape.h): its value meets the outside's at
    // the box's surface, where the faces' shifted values would not.
    const ShapePtr eroded = makeOffset(makeBox({-1, -1, -1}, {1, 1, 1}), -0.1);
    for (const Vec3d& x : {Vec3d(0.4, 0.3, 0.2), Vec3d(0.99, 0.95, 0.0)})
        EXPECT_NEAR(eroded->mappedDistance(x, m, 0.0), nearestAlone(eroded, x), 1e-12);
    EXPECT_NEAR(eroded->mappedDistance({1.0 - 1e-9, 0.95, 0.0}, m, 0.0), eroded->mappedDistance({1.0 + 1e-9, 0.95, 0.0}, m, 0.0), 1e-8);
}
