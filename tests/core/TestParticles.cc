/// @brief Particle storage: sorting by cell groups particles and keeps attributes together.
#include "fabsim/core/Particles.h"
#include "fabsim/core/Random.h"

#include <gtest/gtest.h>

using namespace fabsim;

TEST(Particles, SortByCellGroupsParticlesStablyAndKeepsAttributes)
{
    const GridSpec spec{{4, 3, 5}, 0.5, {0, 0, 0}};
    Particles p;
    p.setHasAffine(true);
    for (int n = 0; n < 500; ++n) {
        const Vec3d x(uniform01(7, n, 0) * 2.0, uniform01(7, n, 1) * 1.5, uniform01(7, n, 2) * 2.5);
        Mat3d c;
        c.m[0][0] = n;
        p.append(x, x * 2.0, c);
    }
    std::vector<uint32_t> start;
    p.sortByCell(spec, start);
    ASSERT_EQ(start.size(), spec.cellCount() + 1);
    EXPECT_EQ(start.back(), 500u);
    for (size_t c = 0; c < spec.cellCount(); ++c)
        for (uint32_t n = start[c]; n < start[c + 1]; ++n) {
            if (n > start[c]) {
                EXPECT_LT(p.affine()[n - 1].m[0][0], p.affine()[n].m[0][0]); // stable
            }
            const Vec3i cell = spec.cellOf(p.position()[n]);
            EXPECT_EQ(size_t(cell[0] + 4 * (cell[1] + 3 * cell[2])), c);
            EXPECT_EQ(p.velocity()[n], p.position()[n] * 2.0);
        }
}
