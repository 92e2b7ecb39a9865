/// @brief Thin-band seeding cost [SS17 Sec. 4.3]: temporary particles per step for a source FAB
/// (a static cube, material 1 m/s) at dx and dx/2. The band is CFL-deep, so the count should grow
/// like the surface area in cells (4x per halving of dx), not the volume (8x). The band is not
/// infinitely thin (about one cell), so the printed geometric ratio, (band-shell volume at dx/2 /
/// band-shell volume at dx) x 8, is what a perfect implementation measures.
#include "fabsim/solver/Simulation.h"

#include <cmath>
#include <cstdio>

using namespace fabsim;

namespace {

struct Level {
    double perStep = 0, band = 0;
};

/// `substeps` > 0 fixes the substeps per frame (to compare at the same CFL number).
Level run(int n, double side, int substeps)
{
    SimulationParams p;
    if (substeps > 0) p.minSubsteps = p.maxSubsteps = substeps;
    p.grid.resolution = {2 * n, n, n};
    p.grid.dx = 1.0 / n;
    p.gravity = Vec3d(0.0);
    fab::Fab cube;
    cube.name = "cube";
    const Vec3d lo(0.75 - side / 2, 0.5 - side / 2, 0.5 - side / 2);
    cube.shape = fab::makeRigidFabShape({makeBox(lo, lo + Vec3d(side)), {}});
    cube.material = fab::makeConstantVelocity({1, 0, 0});
    Simulation sim(p, {}, {cube});
    long steps = 0, temporary = 0;
    for (int f = 0; f < 6; ++f) {
        const FrameReport r = sim.advanceFrame();
        steps += r.substeps;
        temporary += long(r.temporaryParticles);
    }
    Level level;
    level.perStep = double(temporary) / double(steps);
    const double dt = 1.0 / (24.0 * double(steps) / 6.0);
    level.band = 1.0 * dt + cube.bandMargin * p.grid.dx; // (material + shape speed) dt + margin
    std::printf("  dx = 1/%d: %.0f temporary particles per step (%ld steps, band %.4f m), %zu particles\n", n,
                level.perStep, steps, level.band, sim.particles().size());
    return level;
}

} // namespace

int main()
{
    for (double side : {0.25, 0.5})
        for (bool sameCfl : {false, true}) {
            std::printf("source cube, side %.2f m, %s:\n", side,
                        sameCfl ? "2 and 4 substeps per frame (same CFL number, 0.67)" : "CFL-chosen substeps");
            const Level coarse = run(32, side, sameCfl ? 2 : 0), fine = run(64, side, sameCfl ? 4 : 0);
            const auto shell = [side](double b) { return std::pow(side, 3) - std::pow(std::max(0.0, side - 2 * b), 3); };
            std::printf("  ratio dx/2 : dx = %.2f (geometric for these bands %.2f; surface-like 4, volume-like 8)\n",
                        fine.perStep / coarse.perStep, 8.0 * shell(fine.band) / shell(coarse.band));
        }
    return 0;
}
