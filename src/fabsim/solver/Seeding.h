/// @brief Jittered particle seeding inside a shape [Bridson 2008, Sec. 7.5].
///
/// Each cell is split into s x s x s strata (s^3 = particles per cell when it is a cube, else
/// independent uniform samples) and one point is drawn per stratum with a counter-based RNG
/// keyed by (seed, cell, sample), so the result is independent of the thread count.
///
/// Within `surfaceBand` voxels of the shape's surface the particles sit in layers parallel to
/// the surface, at distances (m + 1/2) dx / s below it, with tangential jitter scaled by
/// `surfaceJitter`. Random offsets there make
/// the particle-built surface bumpy by a few hundredths of a voxel, and the ghost-fluid pressure
/// turns every bump into flow. Measured on a 32^3 tank at rest after 2 s (bench/RESULTS.md):
/// jitter everywhere 1.1e-2 m/s; tangential jitter only 2.3e-3 m/s; layered band 6e-8 m/s.
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Shape.h"

#include <cstdint>

namespace fabsim::seeding {

struct Params {
    int particlesPerCell = 8;
    uint64_t seed = 1;
    double jitter = 1.0;      ///< 0 = stratum centres, 1 = anywhere in the stratum
    double surfaceBand = 5.0;   ///< voxels below the shape surface seeded in layers; 0 = off
    double surfaceJitter = 0.0; ///< tangential jitter kept inside the band, as a fraction of `jitter`
};

/// Append particles inside `shape` (and outside every `solid`) with velocity `velocity`.
/// Returns the number added.
size_t seedShape(Particles& particles, const GridSpec& spec, const Shape& shape, const Vec3d& velocity,
                 const BoundaryList& solids, const Params& params);

/// Sample positions for cell `c`, in the same order `seedShape` uses.
template <typename Fn>
void forEachSeedPoint(const GridSpec& spec, const Vec3i& c, const Params& params, Fn&& fn);

/// As above, with the jitter along `normal` (unit, or zero for none) removed.
template <typename Fn>
void forEachSeedPoint(const GridSpec& spec, const Vec3i& c, const Params& params, const Vec3d& normal, Fn&& fn);

} // namespace fabsim::seeding

#include "fabsim/core/Random.h"

namespace fabsim::seeding {

template <typename Fn>
void forEachSeedPoint(const GridSpec& spec, const Vec3i& c, const Params& params, Fn&& fn)
{
    forEachSeedPoint(spec, c, params, Vec3d(0.0), fn);
}

template <typename Fn>
void forEachSeedPoint(const GridSpec& spec, const Vec3i& c, const Params& params, const Vec3d& normal, Fn&& fn)
{
    const int ppc = params.particlesPerCell;
    const int s = int(std::lround(std::cbrt(double(ppc))));
    const bool stratified = s * s * s == ppc;
    const uint64_t key = uint64_t(c[0]) + uint64_t(spec.resolution[0]) * (uint64_t(c[1]) + uint64_t(spec.resolution[1]) * uint64_t(c[2]));
    const Vec3d corner = spec.node(c[0], c[1], c[2]);
    for (int n = 0; n < ppc; ++n) {
        Vec3d x, offset;
        for (int a = 0; a < 3; ++a) {
            const double u = uniform01(params.seed, key, uint64_t(n) * 3 + uint64_t(a));
            if (stratified) {
                const int cell = a == 0 ? n % s : a == 1 ? (n / s) % s : n / (s * s);
                x[a] = corner[a] + spec.dx * (cell + 0.5) / s;
                offset[a] = spec.dx * params.jitter * (u - 0.5) / s;
            } else {
                x[a] = corner[a] + spec.dx * u;
            }
        }
        fn(x + offset - normal * dot(offset, normal));
    }
}

} // namespace fabsim::seeding
