/// @brief Shape claims: exact primitive distances, CSG signs, offsets, sampled SDFs.
#include "fabsim/core/Shape.h"
#include "fabsim/solver/Boundary.h"

#include <gtest/gtest.h>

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

TEST(Boundary, AreaFractionIsExactForPlanes)
{
    EXPECT_DOUBLE_EQ(boundary::areaFractionInside(-1, -1, -1, -1), 1.0);
    EXPECT_DOUBLE_EQ(boundary::areaFractionInside(1, 1, 1, 1), 0.0);
    // phi = x - 0.3: a vertical line at 30% of the square.
    EXPECT_NEAR(boundary::areaFractionInside(-0.3, 0.7, -0.3, 0.7), 0.3, 1e-12);
    // phi = x + y - 1: the diagonal halves the square.
    EXPECT_NEAR(boundary::areaFractionInside(-1, 0, 0, 1), 0.5, 1e-12);
}
