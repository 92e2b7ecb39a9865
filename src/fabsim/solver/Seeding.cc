/// @brief Seeding particles in shapes; deterministic at any thread count.
#include "fabsim/solver/Seeding.h"

#include <tbb/parallel_for.h>

namespace fabsim::seeding {

size_t seedShape(Particles& particles, const GridSpec& spec, const Shape& shape, const Vec3d& velocity,
                 const BoundaryList& solids, const Params& params)
{
    const Aabb bounds = shape.bounds().intersected({spec.origin, spec.maxCorner()});
    if (bounds.isEmpty()) return 0;
    Vec3i lo, hi;
    for (int a = 0; a < 3; ++a) {
        lo[a] = std::clamp(int(std::floor((bounds.min[a] - spec.origin[a]) / spec.dx)), 0, spec.resolution[a]);
        hi[a] = std::clamp(int(std::ceil((bounds.max[a] - spec.origin[a]) / spec.dx)), 0, spec.resolution[a]);
    }
    // Seed per z-layer in parallel, then concatenate in layer order for determinism.
    std::vector<std::vector<Vec3d>> layers(size_t(std::max(0, hi[2] - lo[2])));
    tbb::parallel_for(lo[2], hi[2], [&](int k) {
        std::vector<Vec3d>& out = layers[size_t(k - lo[2])];
        for (int j = lo[1]; j < hi[1]; ++j)
            for (int i = lo[0]; i < hi[0]; ++i)
                forEachSeedPoint(spec, {i, j, k}, params, [&](const Vec3d& x) {
                    if (!shape.isInside(x)) return;
                    for (const auto& solid : solids)
                        if (solid->signedDistance(x) <= 0.0) return;
                    out.push_back(x);
                });
    });
    size_t added = 0;
    for (const auto& layer : layers) added += layer.size();
    particles.reserve(particles.size() + added);
    for (const auto& layer : layers)
        for (const Vec3d& x : layer) particles.append(x, velocity);
    return added;
}

} // namespace fabsim::seeding
