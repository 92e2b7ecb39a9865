/// @brief The dam break's liquid volume frame by frame (issue #7): the measure the stats report
/// (`liquid_volume`, the trilinear zero of the particle surface's distance at cell centres)
/// against the same particle surface sampled S^3 times per cell wherever the cell or a
/// neighbour holds the surface, which resolves sheets thinner than a cell (a cell-centred
/// distance cannot: a sheet one cell thick reads 0.87-1.17 of its particles' volume by where it
/// lies between the centres, `fabsim_small_waves --sheets 1`).
///
///   fabsim_volume_probe [--cells 32] [--seconds 3] [--supersample 4] [--controller 0] [--density 1] [--threads 2]
///                       [--density-strength 0.2] [--seed 1] (--supersample 0: the cell-centred measure only;
///                       --seed: the seeding's jitter, for a figure's spread over seeds)
#include "Usage.h"
#include "fabsim/solver/Simulation.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace fabsim;

namespace {

/// The simulation's particles sorted by cell, once per frame for both measures.
struct SortedParticles {
    Particles particles;
    std::vector<uint32_t> cellStart;
};

SortedParticles sortedParticles(const Simulation& sim)
{
    SortedParticles s{sim.particles(), {}};
    s.particles.sortByCell(sim.params().grid, s.cellStart);
    return s;
}

/// Whether the 27 cell centres around (i, j, k) (clamped at the walls) hold liquid and air.
void neighbourSigns(const Array3<double>& phi, int i, int j, int k, bool& anyIn, bool& anyOut)
{
    const Vec3i n = phi.size();
    anyIn = anyOut = false;
    for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di)
                (phi(std::clamp(i + di, 0, n[0] - 1), std::clamp(j + dj, 0, n[1] - 1), std::clamp(k + dk, 0, n[2] - 1)) < 0.0
                     ? anyIn
                     : anyOut) = true;
}

/// The volume (m^3) inside the particle surface: cells whose 3^3 neighbourhood of centres has
/// one sign are wholly in or out, the rest sampled at S^3 points (the fraction inside).
double sampledVolume(const Simulation& sim, const SortedParticles& sorted, int S)
{
    const GridSpec& spec = sim.params().grid;
    const Array3<double>& phi = sim.grid().liquidPhi();
    const Vec3i n = spec.resolution;
    double inside = 0.0;
    std::vector<Vec3d> points;
    std::vector<float> values;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                bool anyIn, anyOut;
                neighbourSigns(phi, i, j, k, anyIn, anyOut);
                if (!anyOut) {
                    inside += 1.0;
                    continue;
                }
                if (!anyIn) continue;
                points.clear();
                for (int c = 0; c < S; ++c)
                    for (int b = 0; b < S; ++b)
                        for (int a = 0; a < S; ++a)
                            points.push_back(spec.origin + Vec3d(i + (a + 0.5) / S, j + (b + 0.5) / S, k + (c + 0.5) / S) * spec.dx);
                surface::sampleLiquidSdf(sorted.particles, sorted.cellStart, spec, sim.params().surface, points, values);
                inside += double(std::count_if(values.begin(), values.end(), [](float v) { return v < 0.0f; })) / double(S * S * S);
            }
    return inside * spec.dx * spec.dx * spec.dx;
}

/// Where the particle surface's volume exceeds the particles' own (N dx^3 / particles per cell):
/// sum over cells of (liquid fraction - particles / per cell) dx^3, split into cells whose 3^3
/// neighbourhood of centres is all liquid (the bulk), cells next to the surface with at least
/// half the seeding's particles, and thinner ones (sheets, spray, a spreading band).
struct Excess {
    double bulk = 0, surfaceDense = 0, surfaceThin = 0; // m^3
};

Excess excessVolume(const Simulation& sim, const SortedParticles& sorted)
{
    const GridSpec& spec = sim.params().grid;
    const Array3<double>& phi = sim.grid().liquidPhi();
    const std::vector<uint32_t>& cellStart = sorted.cellStart;
    const Vec3i n = spec.resolution;
    const double ppc = sim.params().seeding.particlesPerCell, v = spec.dx * spec.dx * spec.dx;
    Excess e;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                const size_t c = phi.index(i, j, k);
                const double count = double(cellStart[c + 1] - cellStart[c]) / ppc;
                const double fraction = surface::liquidFraction(phi, {i, j, k}, spec.dx);
                if (count == 0.0 && fraction == 0.0) continue;
                bool anyIn, anyOut;
                neighbourSigns(phi, i, j, k, anyIn, anyOut);
                (!anyOut ? e.bulk : count >= 0.5 ? e.surfaceDense : e.surfaceThin) += (fraction - count) * v;
            }
    return e;
}

} // namespace

int main(int argc, char** argv)
{
    const char* usage = "fabsim_volume_probe: the dam break's volume, cell-centred and supersampled (issue #7).\n"
        "  --cells 32 --seconds 3 --supersample 4 (0: none) --controller 0|1 --density 0|1 --density-strength 0.2 --threads 2\n"
        "  --seed 1 (the seeding's jitter: the worst frame's spread over seeds)\n";
    if (const int code = bench::checkUsage(argc, argv, usage); code >= 0) return code;
    int cells = 32, S = 4, threads = 2, seed = int(SimulationParams{}.seeding.seed);
    double seconds = 3.0;
    bool controller = false, density = true;
    double strength = density::Params{}.strength;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i];
        const double v = std::atof(argv[i + 1]);
        if (key == "--cells") cells = int(v);
        else if (key == "--seconds") seconds = v;
        else if (key == "--supersample") S = int(v);
        else if (key == "--controller") controller = v != 0;
        else if (key == "--density") density = v != 0;
        else if (key == "--threads") threads = int(v);
        else if (key == "--density-strength") strength = v;
        else if (key == "--seed") seed = int(v);
        else {
            std::fprintf(stderr, "fabsim_volume_probe: unknown option %s\n%s", argv[i], usage);
            return 2;
        }
    }
    if (cells < 4 || S < 0 || seconds <= 0 || threads < 1 || seed < 0) {
        std::fprintf(stderr, "fabsim_volume_probe: --cells >= 4, --supersample >= 0, --seconds > 0, --threads >= 1, --seed >= 0\n%s",
                     usage);
        return 2;
    }
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, size_t(threads));
    SimulationParams p; // examples/dam_break.json: the unit cube, a 0.4 x 1 x 0.6 block
    p.grid.resolution = {cells, cells, cells};
    p.grid.dx = 1.0 / cells;
    p.volumeControl = controller;
    p.density.enabled = density;
    p.density.strength = strength;
    p.seeding.seed = uint64_t(seed);
    Simulation sim(p, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
    sim.updateSurface();
    const double cell0 = surface::liquidVolume(sim.grid()), sampled0 = S > 0 ? sampledVolume(sim, sortedParticles(sim), S) : 1.0;
    std::printf("frame  t (s)  cell-centred  supersampled %d^3  excess in: bulk / surface >= half / thinner (%% of frame 0)"
                "  (relative to frame 0: %.5f / %.5f m^3)\n", S, cell0, sampled0);
    double worstCell = 0, worstSampled = 0;
    const int frames = int(std::lround(seconds * p.frameRate));
    for (int f = 1; f <= frames; ++f) {
        sim.advanceFrame();
        sim.updateSurface();
        const SortedParticles sorted = sortedParticles(sim);
        const double c = surface::liquidVolume(sim.grid()) / cell0 - 1, s = S > 0 ? sampledVolume(sim, sorted, S) / sampled0 - 1 : 0.0;
        worstCell = std::max(worstCell, std::abs(c));
        worstSampled = std::max(worstSampled, std::abs(s));
        const Excess e = excessVolume(sim, sorted);
        std::printf("%5d %6.3f %+12.2f%% %+16.2f%%   %+6.2f%% %+6.2f%% %+6.2f%%\n", f, sim.time(), 100 * c, 100 * s,
                    100 * e.bulk / cell0, 100 * e.surfaceDense / cell0, 100 * e.surfaceThin / cell0);
    }
    std::printf("worst frame: cell-centred %.2f%%, supersampled %.2f%%\n", 100 * worstCell, 100 * worstSampled);
    return 0;
}
