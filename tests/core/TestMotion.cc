/// @brief Keyframed rigid motion: interpolation, and velocities that match finite differences.
#include "fabsim/core/Motion.h"

#include <gtest/gtest.h>

using namespace fabsim;

TEST(RigidMotion, VelocityMatchesFiniteDifferenceOfThePath)
{
    std::vector<Keyframe> keys(3);
    keys[0] = {0.0, {0, 0, 0}, Quat()};
    keys[1] = {1.0, {1, 0, 0.5}, Quat::fromAxisAngle({0, 0, 1}, 0.5)};
    keys[2] = {2.0, {1, 1, 0.5}, Quat::fromAxisAngle({1, 1, 0}, 1.0)};
    const RigidMotion motion(keys, {0.2, 0.1, 0.0});
    const Vec3d local(0.3, -0.4, 0.7);
    for (double t : {0.25, 0.6, 1.3, 1.8}) {
        const double h = 1e-6;
        const Vec3d x0 = motion.toWorld(motion.at(t - h), local);
        const Vec3d x1 = motion.toWorld(motion.at(t + h), local);
        const Vec3d fd = (x1 - x0) / (2 * h);
        const RigidState s = motion.at(t);
        const Vec3d v = motion.pointVelocity(s, motion.toWorld(s, local));
        EXPECT_LT(length(v - fd), 1e-6) << "t=" << t;
        EXPECT_LT(length(motion.toLocal(s, motion.toWorld(s, local)) - local), 1e-12);
    }
    EXPECT_EQ(motion.at(5.0).linearVelocity, Vec3d(0.0)); // holds after the last key
    EXPECT_LT(length(motion.at(1.0).translate - Vec3d(1, 0, 0.5)), 1e-12);
}

TEST(Motion, ARotationHeldBetweenKeysDoesNotTurn)
{
    // Two keys with the same turned rotation: no angular velocity (q1 q0^-1 read a few 1e-18
    // rad/s), the keys' rotation itself, and the motion a translation for translationsOver.
    const Quat turn = Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 0.6);
    const RigidMotion m({Keyframe{0.0, {0.5, 0.5, 0.5}, turn}, Keyframe{1.0, {0.9, 0.7, 0.5}, turn}}, Vec3d(0.0));
    const RigidState s = m.at(0.37);
    EXPECT_EQ(s.angularVelocity, Vec3d(0.0));
    const Mat3d held = turn.toMatrix();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(s.rotation.m[r][c], held.m[r][c]);
    std::vector<Vec3d> pieces;
    EXPECT_TRUE(m.translationsOver(0.2, 0.3, pieces));
    ASSERT_EQ(pieces.size(), 1u);
    EXPECT_NEAR(dot(pieces[0], normalized(Vec3d(1, 1, 0))), dot(Vec3d(0.4, 0.2, 0.0), normalized(Vec3d(1, 1, 0))), 1e-12);
    const RigidMotion turning({Keyframe{0.0, Vec3d(0.0), Quat()}, Keyframe{1.0, Vec3d(0.0), turn}}, Vec3d(0.0));
    EXPECT_FALSE(turning.translationsOver(0.2, 0.3, pieces));
}
