/// @brief Density projection on particle positions [Kugelstadt et al. 2021].
#include "fabsim/solver/DensityCorrection.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Advection.h"
#include "fabsim/solver/Extrapolation.h"
#include "fabsim/solver/LiquidSurface.h"

#include <algorithm>

namespace fabsim::density {

Report correctPositions(Particles& particles, const std::vector<uint32_t>& cellStart, const MacGrid& grid,
                        const projection::PoissonSystem& system, pressure::PcgSolver& solver,
                        const BoundaryList& solids, int particlesPerCell, double minTheta, const Params& params,
                        StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Density);
    Report report;
    if (!params.enabled || particles.empty() || system.matrix.size() == 0) return report;
    const GridSpec& spec = grid.spec();
    const Vec3i res = spec.resolution;
    const double dx = spec.dx;
    const Array3<int32_t>& row = system.row;
    const Array3<double>& phi = grid.liquidPhi();

    // Particle density at the cell centres with the trilinear (cloud-in-cell) kernel, walls
    // mirrored: exactly 1 for any lattice of spacing dx / s, however it is shifted or layered,
    // where a per-cell count would flip between neighbours whenever a layer crosses a face.
    // Each particle adds its weights to the 8 centres around it; a centre beyond a wall is its
    // mirror image inside (the mirrored particle is as far from the inside centre). A particle
    // of layer k writes layers k - 1 .. k + 1, so layers three apart run in parallel, in three
    // passes: deterministic, and 8 weights per particle instead of 27 cells per centre.
    const Particles::PositionView xs = particles.positions();
    const auto mirror = [](int c, int n) { return c < 0 ? -1 - c : (c >= n ? 2 * n - 1 - c : c); };
    const size_t cells = phi.count();
    std::vector<double> cicDensity(cells, 0.0);
    for (int pass = 0; pass < 3; ++pass)
        parallelForLayers((res[2] - pass + 2) / 3, [&](int m) {
            const int k = pass + 3 * m;
            const size_t begin = size_t(res[0]) * res[1] * k, end = begin + size_t(res[0]) * res[1];
            for (uint32_t p = cellStart[begin]; p < cellStart[end]; ++p) {
                const Vec3d g = (xs[p] - spec.origin) / dx - Vec3d(0.5);
                // Clamped into [-1, n - 1], as the sort clamps a particle outside the domain into
                // the edge cell: it then writes only its own layer and the two beside it.
                Vec3i base;
                for (int a = 0; a < 3; ++a) base[a] = std::clamp(int(std::floor(g[a])), -1, res[a] - 1);
                const Vec3d f(std::clamp(g[0] - base[0], 0.0, 1.0), std::clamp(g[1] - base[1], 0.0, 1.0),
                              std::clamp(g[2] - base[2], 0.0, 1.0));
                for (int c = 0; c < 8; ++c) {
                    const int a = c & 1, bb = (c >> 1) & 1, cc = c >> 2;
                    const double w = (a ? f[0] : 1.0 - f[0]) * (bb ? f[1] : 1.0 - f[1]) * (cc ? f[2] : 1.0 - f[2]);
                    const int ci = mirror(base[0] + a, res[0]), cj = mirror(base[1] + bb, res[1]),
                              ck = mirror(base[2] + cc, res[2]);
                    cicDensity[size_t(ci) + size_t(res[0]) * (size_t(cj) + size_t(res[1]) * ck)] += w;
                }
            }
        });
    // The density a uniform distribution of the seeding density would give at each cell centre
    // through the same kernel, given where the particle surface puts the liquid: the kernel's
    // cell weights (3/4 on the cell, 1/8 on each neighbour along an axis) times the liquid
    // fraction of the 3^3 cells, walls mirrored. In the bulk it is the seeding density; next to
    // the surface it is what a uniform liquid filling the particle surface would show, so a
    // surface band thinned by spreading particles (the liquid gains volume) reads under-full and
    // closes up, and a flat surface reads full (tested with its top on a cell face and
    // mid-cell; at other heights the seeding's surface layers meet the strata 5 cells down with a
    // density step of 6-12%, which the projection evens out in the first steps).
    // Fractions in single precision: a cell within float rounding of full counts as full, and the
    // kernel reaches air only where some fraction is below that (`expected < 1` below). Kept in
    // double, cells next to a moving solid read a hair below full and the piston tank of
    // bench/RESULTS.md ended 40% of its rise low instead of +0.2% (found in review, cause not
    // yet understood): the surface test is sensitive to that margin.
    std::vector<float> fraction(cells);
    std::vector<uint8_t> blocked(cells, 0); // a face other than a domain wall closed, partly closed or prescribed
    parallelFor(0, cells, [&](size_t c) {
        const Vec3i ijk = phi.coordinates(c);
        fraction[c] = float(surface::liquidFraction(phi, ijk, dx));
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                Vec3i f = ijk;
                f[axis] += side;
                if (f[axis] == 0 || f[axis] == res[axis]) continue;
                if (grid.openFraction()[axis](f[0], f[1], f[2]) != 1.0 || grid.prescribed()[axis](f[0], f[1], f[2]))
                    blocked[c] = 1;
            }
    }, 4096);
    const auto index = [&](int i, int j, int k) {
        return size_t(mirror(i, res[0])) + size_t(res[0]) * (size_t(mirror(j, res[1])) + size_t(res[1]) * mirror(k, res[2]));
    };
    constexpr double kWeight[3] = {0.125, 0.75, 0.125}; // the hat kernel integrated over a cell at offset -1, 0, 1

    // Right-hand side: the excess over that density, in cell volumes. Where the kernel reaches a
    // solid or a FAB (particles are not mirrored there) only over-full cells act, against the
    // seeding density.
    std::vector<double> b(system.matrix.size(), 0.0), excess(system.matrix.size(), 0.0);
    parallelForLayers(res[2], [&](int k) {
        for (int j = 0; j < res[1]; ++j)
            for (int i = 0; i < res[0]; ++i) {
                const int32_t r = row(i, j, k);
                if (r < 0) continue;
                bool nearSolid = false;
                double expected = 0.0;
                for (int dk = -1; dk <= 1; ++dk)
                    for (int dj = -1; dj <= 1; ++dj)
                        for (int di = -1; di <= 1; ++di) {
                            const size_t c = index(i + di, j + dj, k + dk);
                            nearSolid = nearSolid || blocked[c];
                            expected += kWeight[di + 1] * kWeight[dj + 1] * kWeight[dk + 1] * fraction[c];
                        }
                const double density = cicDensity[size_t(i) + size_t(res[0]) * (size_t(j) + size_t(res[1]) * k)];
                const double overFull = std::max(density / particlesPerCell - 1.0, 0.0);
                const double band = expected < 1.0 ? params.surfaceDeadBand : 0.0;
                double deviation = nearSolid ? overFull : std::min(density / particlesPerCell - expected + band, 0.0) + overFull;
                deviation = deviation > 0.0 ? std::max(0.0, deviation - params.deadBand)
                                            : std::min(0.0, deviation + params.deadBand);
                b[size_t(r)] = (nearSolid ? params.solidStrength : params.strength) * deviation * dx;
                excess[size_t(r)] = deviation;
            }
    });
    for (double e : excess) report.maxDeviation = std::max(report.maxDeviation, std::abs(e));
    if (report.maxDeviation == 0.0) return report;

    std::vector<double> q;
    report.solve = solver.solve(system.matrix, b, q, {params.tolerance, params.maxIterations});

    // d = -grad q on the faces next to the liquid (ghost values at the surface, zero through
    // closed faces), carried two layers into the air for the particles of partly filled cells.
    FaceField d;
    FaceMask known;
    projection::faceGradient(grid, system, q, minTheta, d, known);
    for (int axis = 0; axis < 3; ++axis) {
        extrapolation::extrapolate(d[axis], known[axis], 2, nullptr, false);
        const Array3<double>& open = grid.openFraction()[axis];
        parallelFor(0, d[axis].count(), [&](size_t f) {
            if (open[f] == 0.0) d[axis][f] = 0.0; // walls and closed faces (open is 0 on domain walls)
        }, 8192);
    }

    const double cap = params.maxDisplacement * dx;
    const double margin = 0.01 * dx;
    std::vector<double> moved(particles.size(), 0.0);
    parallelFor(0, particles.size(), [&](size_t p) {
        const Vec3d x = particles.position(p);
        Vec3d move = MacGrid::sample(spec, d, x);
        const double len = length(move);
        if (len == 0.0) return;
        if (len > cap) move *= cap / len;
        particles.setPosition(p, advection::pushOut(x + move, solids, spec, margin));
        moved[p] = std::min(len, cap);
    }, 2048);
    report.maxDisplacement = parallelMax<double>(0, moved.size(), 0.0, [&](size_t p) { return moved[p]; });
    return report;
}

} // namespace fabsim::density
