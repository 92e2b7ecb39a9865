/// @brief Thin-band seeding cost [SS17 Sec. 4.3]: temporary particles per step for a source FAB
/// (a 0.25 m cube, material 1 m/s, static shape) at dx and dx/2. The band is CFL-deep, so the
/// count should grow like the surface area in cells (4x per halving of dx), not the volume (8x).
#include "fabsim/solver/Simulation.h"

#include <cstdio>

using namespace fabsim;

int main()
{
    double perStep[2] = {0, 0};
    for (int level = 0; level < 2; ++level) {
        const int n = 32 << level;
        SimulationParams p;
        p.grid.resolution = {2 * n, n, n};
        p.grid.dx = 1.0 / n;
        p.gravity = Vec3d(0.0);
        fab::Fab cube;
        cube.name = "cube";
        cube.shape = fab::makeRigidFabShape({makeBox({0.625, 0.375, 0.375}, {0.875, 0.625, 0.625}), {}});
        cube.material = fab::makeConstantVelocity({1, 0, 0});
        Simulation sim(p, {}, {cube});
        long steps = 0, temporary = 0;
        for (int f = 0; f < 6; ++f) {
            const FrameReport r = sim.advanceFrame();
            steps += r.substeps;
            temporary += long(r.temporaryParticles);
        }
        perStep[level] = double(temporary) / double(steps);
        std::printf("dx = 1/%d: %.0f temporary particles per step (%ld steps), %zu particles\n", n, perStep[level], steps,
                    sim.particles().size());
    }
    std::printf("ratio dx/2 : dx = %.2f (surface-like 4, volume-like 8)\n", perStep[1] / perStep[0]);
    return 0;
}
