/// @brief Birth/death thresholds on particles per cell.
#include "fabsim/solver/Reseeding.h"

#include "fabsim/core/Parallel.h"

namespace fabsim::reseeding {

Report adjustParticleCount(Particles& particles, const MacGrid& grid, const seeding::Params& seed, uint64_t step,
                           double time, const Params& params, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Reseeding);
    Report report;
    if (!params.enabled) return report;
    const GridSpec& spec = grid.spec();
    const int ppc = seed.particlesPerCell;
    const int maxCount = int(std::ceil(params.deathThreshold * ppc));
    const int minCount = int(std::floor(params.birthThreshold * ppc));
    const Array3<double>& phi = grid.liquidPhi();

    std::vector<uint32_t> count(spec.cellCount(), 0);
    std::vector<uint8_t> remove(particles.size(), 0);
    const Particles::PositionView xs = particles.positions();
    for (size_t p = 0; p < xs.size(); ++p) {
        const Vec3i c = spec.cellOf(xs[p]);
        const size_t idx = phi.index(c[0], c[1], c[2]);
        if (++count[idx] > uint32_t(maxCount)) remove[p] = 1;
    }
    report.removed = particles.removeFlagged(remove);

    // New particles in sparse interior cells; the seed mixes in the step so refills differ.
    seeding::Params refill = seed;
    refill.seed = seed.seed ^ (0x5bd1e995ull * (step + 1));
    for (size_t idx = 0; idx < count.size(); ++idx) {
        if (count[idx] >= uint32_t(minCount) || phi[idx] >= -0.5 * spec.dx) continue;
        const Vec3i c = phi.coordinates(idx);
        const int missing = ppc - int(count[idx]);
        int n = 0;
        seeding::forEachSeedPoint(spec, c, refill, [&](const Vec3d& x) {
            if (n++ >= missing) return;
            particles.append(x, grid.sampleVelocity(x), Mat3d(), {time, -1});
            ++report.added;
        });
    }
    return report;
}

} // namespace fabsim::reseeding
