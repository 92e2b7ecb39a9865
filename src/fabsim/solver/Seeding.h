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
///
/// The seeded volume is the shape's: a stratum whose slot (dx / s deep) the shape's surface
/// cuts is kept with the fraction of the slot inside, drawn once per column in the band (the
/// column's layers then start at the surface either way) and per point on faces that lie on a
/// wall or a solid. Keeping whole slots rounded a flat top to whole layers: up to dx / (2 s) of
/// depth, 1.2% of the piston test's tank at dx = 1/64 (bench/RESULTS.md, issue #7).
#pragma once

#include "fabsim/core/BoundaryField.h"
#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Particles.h"
#include "fabsim/core/Shape.h"
#include "fabsim/core/Strata.h"

#include <cstdint>

namespace fabsim::seeding {

struct Params {
    int particlesPerCell = 8;
    uint64_t seed = 1;
    double jitter = 1.0;      ///< 0 = stratum centres, 1 = anywhere in the stratum
    double surfaceBand = 5.0;   ///< voxels below the shape surface seeded in layers; 0 = off
    double surfaceJitter = 0.0; ///< tangential jitter kept inside the band, as a fraction of `jitter`
};

/// Append particles inside `shape` (and outside every `solid`) with velocity `velocity`, born at
/// `time` (s). Returns the number added.
size_t seedShape(Particles& particles, const GridSpec& spec, const Shape& shape, const Vec3d& velocity,
                 const BoundaryList& solids, const Params& params, double time);

/// Sample positions for cell `c` (the strata points `seedShape` uses), optionally without
/// jitter along `normal`.
template <typename Fn>
void forEachSeedPoint(const GridSpec& spec, const Vec3i& c, const Params& params, const Vec3d& normal, Fn&& fn)
{
    forEachStratumPoint(spec, c, params.particlesPerCell, params.seed, params.jitter, normal, fn);
}

template <typename Fn>
void forEachSeedPoint(const GridSpec& spec, const Vec3i& c, const Params& params, Fn&& fn)
{
    forEachStratumPoint(spec, c, params.particlesPerCell, params.seed, params.jitter, Vec3d(0.0), fn);
}

} // namespace fabsim::seeding
