/// @brief Particle storage: sorting by cell groups particles and keeps attributes together.
#include "fabsim/core/Particles.h"
#include "fabsim/core/Random.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace fabsim;

TEST(Particles, SortByCellGroupsParticlesStablyAndKeepsAttributes)
{
    const GridSpec spec{{4, 3, 5}, 0.5, {0, 0, 0}};
    Particles p;
    p.setHasAffine(true);
    for (int n = 0; n < 500; ++n) {
        const Vec3d x(uniform01(7, n, 0) * 2.0, uniform01(7, n, 1) * 1.5, uniform01(7, n, 2) * 2.5);
        Mat3d c; // every entry keyed to n: the sort moves C in several chunks
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k) c.m[r][k] = n + 0.1 * (3 * r + k);
        p.append(x, x * 2.0, c);
    }
    std::vector<uint32_t> start;
    p.sortByCell(spec, start);
    ASSERT_EQ(start.size(), spec.cellCount() + 1);
    EXPECT_EQ(start.back(), 500u);
    for (size_t c = 0; c < spec.cellCount(); ++c)
        for (uint32_t n = start[c]; n < start[c + 1]; ++n) {
            if (n > start[c]) {
                EXPECT_LT(p.affine(n - 1).m[0][0], p.affine(n).m[0][0]); // stable
            }
            const Vec3i cell = spec.cellOf(p.position(n));
            EXPECT_EQ(size_t(cell[0] + 4 * (cell[1] + 3 * cell[2])), c);
            const Mat3d a = p.affine(n);
            const double key = a.m[0][0];
            for (int r = 0; r < 3; ++r)
                for (int k = 0; k < 3; ++k) EXPECT_EQ(a.m[r][k], double(float(key + 0.1 * (3 * r + k))));
            EXPECT_EQ(p.velocity(n), p.position(n) * 2.0);
        }
}

TEST(Particles, IdsBirthTimesAndFabsTravelWithTheirParticlesAndIdsAreNeverReused)
{
    const GridSpec spec{{4, 3, 5}, 0.5, {0, 0, 0}};
    Particles p;
    for (int n = 0; n < 300; ++n) {
        const Vec3d x(uniform01(3, n, 0) * 2.0, uniform01(3, n, 1) * 1.5, uniform01(3, n, 2) * 2.5);
        p.append(x, Vec3d(double(n), 0, 0), Mat3d(), {0.01 * n, n % 3 - 1});
    }
    // The key of every attribute is the velocity's x, which was the append index n = the id.
    const auto expectConsistent = [&](const char* when) {
        for (size_t i = 0; i < p.size(); ++i) {
            const int n = int(p.velocity(i)[0]);
            ASSERT_EQ(p.id()[i], n) << when;
            EXPECT_EQ(p.birthTime()[i], 0.01 * n) << when;
            EXPECT_EQ(p.sourceFab()[i], n % 3 - 1) << when;
        }
    };
    std::vector<uint32_t> start;
    p.sortByCell(spec, start);
    expectConsistent("after sorting");
    std::vector<uint8_t> remove(p.size(), 0);
    for (size_t i = 0; i < p.size(); i += 2) remove[i] = 1;
    EXPECT_EQ(p.removeFlagged(remove), 150u);
    expectConsistent("after removal");
    Particles copy;
    copy.append(p);
    EXPECT_EQ(copy.id(), p.id());
    EXPECT_EQ(copy.nextId(), 300);
    // New particles continue the count, after removals and even after clear().
    p.append(Vec3d(0.1), Vec3d(300.0, 0, 0), Mat3d(), {3.0, -1});
    EXPECT_EQ(p.id().back(), 300);
    p.clear();
    EXPECT_TRUE(p.id().empty() && p.birthTime().empty() && p.sourceFab().empty());
    p.append(Vec3d(0.1), Vec3d(0.0));
    EXPECT_EQ(p.id().back(), 301);
}

TEST(Particles, SinglePrecisionOffsetsKeepPositionsToFloatRoundingOfTheDomainWhereverItSits)
{
    // A 256-cell domain of dx = 0.1 m placed 5 km from the world origin: stored relative to its
    // corner, a position keeps 2^-24 of the 25.6 m extent (1.5e-6 m, 1.5e-5 cells); stored as
    // absolute floats it would keep only 2^-24 of 5 km (3e-4 m, 3e-3 cells).
    const Vec3d origin(5000.0, -3000.0, 120.0);
    const double extent = 25.6, bound = extent * std::ldexp(1.0, -24);
    Particles p(origin);
    p.setHasAffine(true);
    Mat3d c;
    c.m[0][1] = 1.0 / 3.0;
    std::vector<Vec3d> xs;
    for (int n = 0; n < 200; ++n) {
        xs.push_back(origin + Vec3d(uniform01(5, n, 0), uniform01(5, n, 1), uniform01(5, n, 2)) * extent);
        p.append(xs.back(), Vec3d(1.0 / 7.0, -2.0, 3.0), c);
    }
    double worst = 0.0;
    for (size_t n = 0; n < p.size(); ++n) worst = std::max(worst, length(p.position(n) - xs[n]));
    EXPECT_GT(worst, 0.0); // rounded: the storage is float
    EXPECT_LE(worst, bound);
    EXPECT_LE(std::abs(p.velocity(0)[0] - 1.0 / 7.0), std::ldexp(1.0 / 7.0, -24));
    EXPECT_LE(std::abs(p.affine(0).m[0][1] - 1.0 / 3.0), std::ldexp(1.0 / 3.0, -24));

    // setPosition rounds the same way; a copy under another origin converts. (Bounds, not bit
    // equality, for a read right after a write: GCC 12.2 at -O3 forwards the unrounded x and y
    // of a vectorised store to such a read, a wrong-code of its SLP pass seen here.)
    p.setPosition(3, origin + Vec3d(12.8));
    EXPECT_LE(length(p.position(3) - (origin + Vec3d(12.8))), bound);
    Particles moved(origin + Vec3d(1.0, 2.0, 3.0));
    moved.append(p);
    worst = 0.0;
    for (size_t n = 0; n < p.size(); ++n) worst = std::max(worst, length(moved.position(n) - p.position(n)));
    EXPECT_LE(worst, 2.0 * bound);
    p.setOrigin(origin + Vec3d(1.0, 2.0, 3.0));
    for (size_t n = 0; n < p.size(); ++n) EXPECT_EQ(p.position(n), moved.position(n));

    // 4 + 4 + 4 bytes per vector, 36 per matrix: half of double storage.
    EXPECT_EQ(sizeof(p.storedPositions()[0]) + sizeof(p.storedVelocities()[0]) + sizeof(p.storedAffine()[0]), 60u);
}
