/// @brief Local particle separation in over-full cells.
#include "fabsim/solver/Separation.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/core/Random.h"
#include "fabsim/solver/Advection.h"

namespace fabsim::separation {

size_t separateParticles(Particles& particles, const GridSpec& spec, const BoundaryList& solids, int particlesPerCell,
                         const Params& params, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Separation);
    if (!params.enabled || particles.empty()) return 0;
    const Vec3i res = spec.resolution;
    const size_t cells = spec.cellCount();
    const Particles::PositionView xs = particles.positions();

    // Only over-full cells are pushed, and a push reads the 27 cells around, so only the
    // particles of those cells are binned: a counting pass over all particles, then the few
    // that matter placed in particle order (the sums then run in one order at any thread count).
    std::vector<uint32_t> cellOf(xs.size()), count(cells, 0);
    parallelFor(0, xs.size(), [&](size_t p) {
        const Vec3i c = spec.cellOf(xs[p]);
        cellOf[p] = uint32_t(c[0] + res[0] * (c[1] + res[1] * c[2]));
    }, 8192);
    for (uint32_t c : cellOf) ++count[c];
    const uint32_t limit = uint32_t(params.threshold * particlesPerCell);
    const Array3<uint8_t> shape(res); // for index <-> (i, j, k) only
    std::vector<uint32_t> heavy;
    for (size_t c = 0; c < cells; ++c)
        if (count[c] > limit) heavy.push_back(uint32_t(c));
    if (heavy.empty()) return 0;
    const auto forEachNeighbour = [&](uint32_t c, auto&& fn) {
        const Vec3i ijk = shape.coordinates(c);
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    const int ni = ijk[0] + di, nj = ijk[1] + dj, nk = ijk[2] + dk;
                    if (ni < 0 || nj < 0 || nk < 0 || ni >= res[0] || nj >= res[1] || nk >= res[2]) continue;
                    fn(size_t(ni) + size_t(res[0]) * (size_t(nj) + size_t(res[1]) * nk));
                }
    };
    std::vector<uint8_t> read(cells, 0);
    for (uint32_t c : heavy) forEachNeighbour(c, [&](size_t n) { read[n] = 1; });
    std::vector<uint32_t> start(cells + 1, 0);
    for (size_t c = 0; c < cells; ++c) start[c + 1] = start[c] + (read[c] ? count[c] : 0);
    std::vector<uint32_t> order(start[cells]);
    {
        std::vector<uint32_t> next(start.begin(), start.end() - 1);
        for (size_t p = 0; p < xs.size(); ++p)
            if (read[cellOf[p]]) order[next[cellOf[p]]++] = uint32_t(p);
    }
    // The pushed particles: the heavy cells' ranges, one after the other.
    std::vector<uint32_t> first(heavy.size() + 1, 0);
    for (size_t h = 0; h < heavy.size(); ++h) first[h + 1] = first[h] + count[heavy[h]];

    const double s = spec.dx / std::cbrt(double(particlesPerCell));
    const double s2 = s * s;
    std::vector<Vec3d> moved(first.back(), Vec3d(0.0));
    tbb::parallel_for(size_t(0), heavy.size(), [&](size_t h) {
        const uint32_t c = heavy[h];
        for (uint32_t a = start[c]; a < start[c + 1]; ++a) {
            const uint32_t p = order[a];
            Vec3d push(0.0);
            forEachNeighbour(c, [&](size_t nc) {
                for (uint32_t b = start[nc]; b < start[nc + 1]; ++b) {
                    const uint32_t q = order[b];
                    if (q == p) continue;
                    Vec3d d = xs[p] - xs[q];
                    double r2 = dot(d, d);
                    if (r2 >= s2) continue;
                    if (r2 < 1e-24 * s2) { // coincident: a direction fixed by the pair
                        d = Vec3d(uniform01(p, q, 0) - 0.5, uniform01(p, q, 1) - 0.5, uniform01(p, q, 2) - 0.5);
                        if (p < q) d = -d;
                        r2 = dot(d, d);
                        d *= 1e-6 * s / std::sqrt(r2);
                        r2 = dot(d, d);
                    }
                    const double r = std::sqrt(r2);
                    push += d * (0.5 * (s - r) / r);
                }
            });
            // Bound the move so one pass never reorders the neighbourhood.
            const double len = length(push) * params.strength;
            moved[first[h] + (a - start[c])] = len > 0.5 * s ? push * (0.5 * s / length(push)) : push * params.strength;
        }
    });
    const double margin = 0.01 * spec.dx;
    return parallelSum<size_t>(0, heavy.size(), [&](size_t h) -> size_t {
        const uint32_t c = heavy[h];
        size_t n = 0;
        for (uint32_t a = start[c]; a < start[c + 1]; ++a) {
            const Vec3d& m = moved[first[h] + (a - start[c])];
            if (m[0] == 0.0 && m[1] == 0.0 && m[2] == 0.0) continue;
            const uint32_t p = order[a];
            particles.setPosition(p, advection::pushOut(particles.position(p) + m, solids, spec, margin));
            ++n;
        }
        return n;
    }, 16);
}

} // namespace fabsim::separation
