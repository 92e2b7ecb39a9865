#include "fabsim/solver/Simulation.h"
#include <cstdio>
#include <cstdlib>
#include <algorithm>
using namespace fabsim;
int main(int argc, char** argv)
{
    const double speed = 1.0, dx = 1.0 / 16, depth = 0.5;
    SimulationParams params;
    if (argc > 1) params.cfl = atof(argv[1]);
    if (argc > 2) params.transfer.scheme = transfer::Scheme(atoi(argv[2]));
    if (argc > 3) params.seeding.jitter = atof(argv[3]);
    params.grid.resolution = {96, 24, 16};
    params.grid.dx = dx;
    const ShapePtr water = makeIntersection({makeBox({-10, -10, -10}, {10, 10, 10}), makeHalfSpace({0, 0, depth}, {0, 0, 1})});
    const ShapePtr cavity = makeBox({-0.5, -0.5, -1.0}, {0.5, 0.5, 5.0});
    fab::Fab lake;
    lake.shape = fab::makeRigidFabShape({makeDifference(water, cavity),
        RigidMotion({Keyframe{0.0, {1, 0.75, 0}, Quat()}, Keyframe{100.0, {101, 0.75, 0}, Quat()}}, Vec3d(0.0))});
    lake.material = fab::makeConstantVelocity(Vec3d(0.0));
    Simulation sim(params, {}, {lake});
    sim.addLiquid(*makeIntersection({water, makeBox({0.5, 0.25, -1.0}, {1.5, 1.25, 5.0})}), Vec3d(0.0));
    for (int f = 0; f < 96; ++f) {
        sim.advanceFrame();
        const double centre = 1.0 + speed * sim.time();
        double vmax = 0; Vec3d at, vel;
        for (size_t p = 0; p < sim.particles().size(); ++p) {
            const Vec3d& x = sim.particles().position()[p];
            const double v = length(sim.particles().velocity()[p]);
            if (std::abs(x[0] - centre) < 0.5 - dx && std::abs(x[1] - 0.75) < 0.5 - dx && v > vmax) { vmax = v; at = x; vel = sim.particles().velocity()[p]; }
        }
        if (f % 24 == 23) std::printf("t=%.2f max %.4f at rel (%.3f %.3f %.3f) v (%.3f %.3f %.3f)\n", sim.time(), vmax, at[0]-centre, at[1]-0.75, at[2], vel[0], vel[1], vel[2]);
    }
}
