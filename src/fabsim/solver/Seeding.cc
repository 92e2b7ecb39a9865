/// @brief Seeding particles in shapes; deterministic at any thread count.
#include "fabsim/solver/Seeding.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace fabsim::seeding {

namespace {
/// The slot of the lattice of strata holding a point, from the point's lattice coordinates
/// ((x - origin) / spacing).
Vec3i slotOf(const Vec3d& latticeCoordinates)
{
    return {int(std::floor(latticeCoordinates[0])), int(std::floor(latticeCoordinates[1])), int(std::floor(latticeCoordinates[2]))};
}

/// Random-number key of a slot of the lattice of strata (its integer index on each axis).
uint64_t slotKey(const Vec3i& index)
{
    return hashMix(hashMix(uint64_t(int64_t(index[0]))) ^ uint64_t(int64_t(index[1]))) ^ uint64_t(int64_t(index[2]));
}
} // namespace

size_t seedShape(Particles& particles, const GridSpec& spec, const Shape& shape, const Vec3d& velocity,
                 const BoundaryList& solids, const Params& params, double time)
{
    const Aabb bounds = shape.bounds().intersected({spec.origin, spec.maxCorner()});
    if (bounds.isEmpty()) return 0;
    Vec3i lo, hi;
    spec.cellRange(bounds, lo, hi);
    const double layer = stratumSpacing(spec.dx, params.particlesPerCell);
    const Aabb domain{spec.origin, spec.maxCorner()};
    // Seed per z-layer in parallel, then concatenate in layer order for determinism.
    std::vector<std::vector<Vec3d>> layers(size_t(std::max(0, hi[2] - lo[2])));
    tbb::parallel_for(lo[2], hi[2], [&](int k) {
        std::vector<Vec3d>& out = layers[size_t(k - lo[2])];
        for (int j = lo[1]; j < hi[1]; ++j)
            for (int i = lo[0]; i < hi[0]; ++i) {
                const Vec3d centre = spec.cellCenter(i, j, k);
                const double d = shape.signedDistance(centre);
                if (d > spec.dx) continue; // no stratum centre can be inside
                bool nearSurface = d > -params.surfaceBand * spec.dx;
                const Vec3d normal = nearSurface ? shape.normal(centre, 0.5 * spec.dx) : Vec3d(0.0);
                if (nearSurface) {
                    // Only a free surface needs layers: where the nearest shape surface lies on a
                    // domain wall or inside a solid, a regular lattice only invites aliasing
                    // (lattice and jittered regions drift apart along their seam).
                    // The foot of a free surface over a cell next to a wall lies half a cell from
                    // it (at the cell's own x), so only feet within a quarter cell of a wall or a
                    // solid count as lying on it (half a cell took the wall columns out of the
                    // layers: their surface read 0.2 cells high, bench/RESULTS.md issue #8).
                    const Vec3d foot = centre - normal * d;
                    const Aabb inner{spec.origin + Vec3d(0.25 * spec.dx), spec.maxCorner() - Vec3d(0.25 * spec.dx)};
                    bool free = inner.contains(foot);
                    for (const auto& solid : solids) free = free && solid->signedDistance(foot) > 0.25 * spec.dx;
                    nearSurface = free;
                }
                seeding::Params local = params;
                if (nearSurface) local.jitter *= params.surfaceJitter;
                forEachSeedPoint(spec, {i, j, k}, local, normal, [&](Vec3d x) {
                    const double dist = shape.signedDistance(x);
                    if (nearSurface) {
                        // Layers at -(m + 1/2) h below the surface, h = dx / s, so the layers
                        // follow the surface instead of the grid's staircase.
                        const Vec3d n = shape.normal(x, 0.25 * spec.dx);
                        const double u = -dist / layer; // depth in layers
                        double m;
                        if (std::max({std::abs(n[0]), std::abs(n[1]), std::abs(n[2])}) > 0.999) {
                            // A face along the lattice: a column of strata holds a whole number of
                            // points where the shape holds a fraction of slots. The slot the
                            // surface cuts (rank 0, depth u in [-1/2, 1/2) layers) lies `inside`
                            // in the shape; it keeps its point with that probability, drawn once
                            // per column (keyed by the cut slot's lattice index, which every point
                            // of the column finds), and the points below move up a layer when it
                            // does not. So a column holds (depth / h) points on average: the seeded
                            // volume is the shape's (rounding a flat top to whole layers lost up to
                            // h / 2 of depth, 1.2% of the piston test's tank at dx = 1/64). The
                            // layers meet the strata below the band with a gap or an overlap of
                            // one layer's fraction per column.
                            if (u < -0.5) return;
                            const double rank = std::floor(u + 0.5);
                            const double inside = u - rank + 0.5;
                            const Vec3d cut = (x + n * (rank * layer) - spec.origin) / layer;
                            const uint64_t column = slotKey(slotOf(cut));
                            const bool keep = uniform01(params.seed, column, 0x5eedc01u) < inside;
                            if (rank == 0.0 && !keep) return;
                            m = keep ? rank : rank - 1.0;
                        } else {
                            // Tilted or curved: the points of one normal line do not share a
                            // column key, so the one-to-one map (depths [m h, (m + 1) h) to layer
                            // m) keeps them on separate layers; the rounding averages out over
                            // the face. A stratum point on the surface is layer 0, not lost.
                            if (dist > 1e-9 * spec.dx) return;
                            m = std::max(0.0, std::floor(u));
                        }
                        const Vec3d moved = x + n * (-(m + 0.5) * layer - dist);
                        // Moved down past the domain or into a solid (liquid shallower than the
                        // band): the stratum stays where it is.
                        bool blocked = !domain.contains(moved);
                        for (const auto& solid : solids) blocked = blocked || solid->signedDistance(moved) <= 0.0;
                        if (!blocked) x = moved;
                        if (shape.signedDistance(x) >= 0.0) return;
                    } else if (std::abs(dist) < layer) {
                        // A face on a wall or a solid: the stratum whose slot the surface cuts is
                        // kept with the slot's inside fraction, judged at the slot's centre (the
                        // point may be jittered), and a kept point outside the shape (in the solid
                        // the face lies on) moves into the slot's inside part. Whole strata to the
                        // slot centre: the 8-cell piston tank (face at 3.2 cells) seeded 0.47%
                        // more than its volume.
                        const Vec3i index = slotOf((x - spec.origin) / layer);
                        const Vec3d centre = spec.origin + (Vec3d(index[0], index[1], index[2]) + Vec3d(0.5)) * layer;
                        const double u = -shape.signedDistance(centre) / layer;
                        if (u < 0.5) {
                            const uint64_t key = slotKey(index);
                            if (!(uniform01(params.seed, key, 0x5eedc02u) < u + 0.5)) return;
                            if (dist >= 0.0) x += shape.normal(x, 0.25 * spec.dx) * (-0.5 * (u + 0.5) * layer - dist);
                            if (shape.signedDistance(x) >= 0.0) return;
                        } else if (dist >= 0.0) {
                            return;
                        }
                    } else if (dist >= 0.0) {
                        return;
                    }
                    for (const auto& solid : solids)
                        if (solid->signedDistance(x) <= 0.0) return;
                    out.push_back(x);
                });
            }
    });
    size_t added = 0;
    for (const auto& layer : layers) added += layer.size();
    particles.reserve(particles.size() + added);
    for (const auto& layer : layers)
        for (const Vec3d& x : layer) particles.append(x, velocity, Mat3d(), {time, -1});
    return added;
}

} // namespace fabsim::seeding
