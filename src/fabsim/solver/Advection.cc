/// @brief RK2 particle advection and solid push-out.
#include "fabsim/solver/Advection.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"

#include <atomic>
#include <cmath>
#include <string>

namespace fabsim::advection {

Vec3d pushOut(const Vec3d& x, const BoundaryList& solids, const GridSpec& spec, double margin)
{
    Vec3d p = x;
    for (const auto& solid : solids) {
        const double d = solid->signedDistance(p);
        if (d >= margin) continue;
        // Central-difference normal; a few Newton-like steps handle curved surfaces.
        for (int iter = 0; iter < 3; ++iter) {
            const double di = solid->signedDistance(p);
            if (di >= margin) break;
            Vec3d g;
            const double h = 0.25 * spec.dx;
            for (int a = 0; a < 3; ++a) {
                Vec3d lo = p, hi = p;
                lo[a] -= h;
                hi[a] += h;
                g[a] = solid->signedDistance(hi) - solid->signedDistance(lo);
            }
            const Vec3d n = normalized(g);
            if (dot(n, n) == 0.0) break;
            p += n * (margin - di);
        }
    }
    // Reflect across the domain walls rather than clamping onto them: a clamp parks every
    // overshooting particle on the wall plane, where the normal velocity is zero, so walls
    // collect particles into zero-thickness sheets and the liquid loses volume (a 48^3 dam
    // break lost 23% in 3 s that way). Reflection keeps the particle density.
    const Vec3d lo = spec.origin, hi = spec.maxCorner();
    // Kept off the walls by more than the rounding of the particles' float storage (relative to
    // the origin, at most extent * 2^-24), so a stored position never lands outside the domain.
    const double eps = std::max(1e-6 * spec.dx, std::ldexp(maxComponent(hi - lo), -22));
    for (int a = 0; a < 3; ++a) {
        if (p[a] < lo[a]) p[a] = 2.0 * lo[a] - p[a];
        if (p[a] > hi[a]) p[a] = 2.0 * hi[a] - p[a];
        p[a] = std::clamp(p[a], lo[a] + eps, hi[a] - eps); // overshoots beyond a whole box
    }
    return p;
}

void moveParticles(Particles& particles, const MacGrid& grid, const BoundaryList& solids, double dt,
                   StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Advection);
    const GridSpec& spec = grid.spec();
    const double margin = 0.01 * spec.dx;
    // A velocity that is not finite (a diverged solve: absurd velocities, forces or steps) would
    // put NaN into the positions and every index taken from them: stop with a message instead.
    std::atomic<bool> diverged{false};
    parallelFor(0, particles.size(), [&](size_t p) {
        const Vec3d x0 = particles.position(p);
        const Vec3d mid = x0 + grid.sampleVelocity(x0) * (0.5 * dt);
        if (!std::isfinite(mid[0] + mid[1] + mid[2])) { // before it is sampled at
            diverged.store(true, std::memory_order_relaxed);
            return;
        }
        const Vec3d x1 = x0 + grid.sampleVelocity(mid) * dt;
        if (!std::isfinite(x1[0] + x1[1] + x1[2])) {
            diverged.store(true, std::memory_order_relaxed);
            return;
        }
        particles.setPosition(p, pushOut(x1, solids, spec, margin));
    }, 2048);
    if (diverged.load())
        throw InputError("", "the simulation diverged: the grid velocity is not finite after this step (dt = " +
                                 std::to_string(dt) + " s). Check the scene's velocities, forces (solver.gravity) and "
                                 "solver.cfl for values far from a real shot's, in m and m/s");
}

} // namespace fabsim::advection
