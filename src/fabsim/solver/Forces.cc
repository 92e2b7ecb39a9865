/// @brief Explicit gravity on valid faces: u_a += g_a dt.
#include "fabsim/solver/Forces.h"

#include "fabsim/core/Parallel.h"

namespace fabsim::forces {

void applyGravity(MacGrid& grid, const Vec3d& gravity, double dt, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Forces);
    for (int axis = 0; axis < 3; ++axis) {
        if (gravity[axis] == 0.0) continue;
        Array3<double>& u = grid.velocity()[axis];
        const Array3<uint8_t>& valid = grid.valid()[axis];
        const double du = gravity[axis] * dt;
        parallelFor(0, u.count(), [&](size_t n) { u[n] += valid[n] ? du : 0.0; }, 8192);
    }
}

} // namespace fabsim::forces
