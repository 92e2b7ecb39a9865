/// @brief Layered velocity extrapolation and free-slip boundary velocities.
#include "fabsim/solver/Extrapolation.h"

#include "fabsim/core/Parallel.h"

namespace fabsim::extrapolation {

void extrapolate(Array3<double>& u, Array3<uint8_t>& valid, int layers, const Array3<uint8_t>* allowed,
                 bool linearFirstLayer)
{
    const Vec3i n = u.size();
    Array3<uint8_t> next = valid;
    for (int layer = 0; layer < layers; ++layer) {
        parallelForLayers(n[2], [&](int k) {
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) {
                    if (valid(i, j, k) || (allowed && !(*allowed)(i, j, k))) continue;
                    double sum = 0;
                    int count = 0;
                    const Vec3i c(i, j, k);
                    for (int a = 0; a < 3; ++a)
                        for (int d = -1; d <= 1; d += 2) {
                            Vec3i nb = c;
                            nb[a] += d;
                            if (nb[a] < 0 || nb[a] >= n[a] || !valid(nb[0], nb[1], nb[2])) continue;
                            Vec3i nb2 = nb;
                            nb2[a] += d;
                            const bool linear = linearFirstLayer && layer == 0 && nb2[a] >= 0 && nb2[a] < n[a] &&
                                                valid(nb2[0], nb2[1], nb2[2]);
                            sum += linear ? 2.0 * u(nb[0], nb[1], nb[2]) - u(nb2[0], nb2[1], nb2[2])
                                          : u(nb[0], nb[1], nb[2]);
                            ++count;
                        }
                    if (count == 0) continue;
                    u(i, j, k) = sum / count;
                    next(i, j, k) = 1;
                }
        });
        // A face is written only while unknown, and unknown faces are never read in the same
        // layer, so the sweep is race-free and independent of the thread count.
        valid = next;
    }
}

void extrapolateVelocity(MacGrid& grid, int layers, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Extrapolation);
    for (int axis = 0; axis < 3; ++axis) extrapolate(grid.velocity()[axis], grid.valid()[axis], layers);
}

void applyBoundaryVelocity(MacGrid& grid, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Extrapolation);
    const GridSpec& spec = grid.spec();
    const Array3<double>& solidPhi = grid.solidPhi();
    const auto phiAt = [&](const Vec3d& x) { return solidPhi.sampleLinear(spec.worldToIndex(x)); };
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = grid.velocity()[axis];
        const Array3<double>& open = grid.openFraction()[axis];
        const Array3<double>& ub = grid.boundaryVelocity()[axis];
        const Vec3i n = u.size();
        parallelForLayers(n[2], [&](int k) {
            for (int j = 0; j < n[1]; ++j)
                for (int i = 0; i < n[0]; ++i) {
                    if (open(i, j, k) > 0.0) continue;
                    const Vec3i f(i, j, k);
                    if (f[axis] == 0 || f[axis] == spec.resolution[axis]) {
                        u(i, j, k) = 0.0;
                        continue;
                    }
                    const Vec3d x = spec.faceCenter(axis, i, j, k);
                    Vec3d g;
                    for (int a = 0; a < 3; ++a) {
                        Vec3d lo = x, hi = x;
                        lo[a] -= 0.5 * spec.dx;
                        hi[a] += 0.5 * spec.dx;
                        g[a] = phiAt(hi) - phiAt(lo);
                    }
                    const Vec3d normal = normalized(g);
                    const double tangential = 1.0 - normal[axis] * normal[axis];
                    u(i, j, k) = ub(i, j, k) + (u(i, j, k) - ub(i, j, k)) * tangential;
                }
        });
    }
}

} // namespace fabsim::extrapolation
