/// @brief Density projection on particle positions [Kugelstadt et al. 2021].
#include "fabsim/solver/DensityCorrection.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Advection.h"
#include "fabsim/solver/Extrapolation.h"
#include "fabsim/solver/LiquidSurface.h"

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
    const Particles::PositionView xs = particles.positions();
    const Vec3d lo = spec.origin, hi = spec.maxCorner();
    const auto mirror = [](int c, int n, double& x, double a, double b) {
        if (c < 0) {
            x = 2.0 * a - x;
            return -1 - c;
        }
        if (c >= n) {
            x = 2.0 * b - x;
            return 2 * n - 1 - c;
        }
        return c;
    };
    // The density a uniform distribution of the seeding density would give at each cell centre
    // through the same kernel, given where the particle surface puts the liquid: the kernel's
    // cell weights (3/4 on the cell, 1/8 on each neighbour along an axis) times the liquid
    // fraction of the 3^3 cells, walls mirrored. In the bulk it is the seeding density; next to
    // the surface it is what a uniform liquid filling the particle surface would show, so a
    // surface band thinned by spreading particles (the liquid gains volume) reads under-full and
    // closes up, and a flat surface at any height reads full (tested).
    const size_t cells = phi.count();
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
        double unused = 0;
        const int ci = mirror(i, res[0], unused, 0, 0), cj = mirror(j, res[1], unused, 0, 0),
                  ck = mirror(k, res[2], unused, 0, 0);
        return size_t(ci) + size_t(res[0]) * (size_t(cj) + size_t(res[1]) * ck);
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
                const Vec3d xc = spec.cellCenter(i, j, k);
                double density = 0.0;
                for (int dk = -1; dk <= 1; ++dk)
                    for (int dj = -1; dj <= 1; ++dj)
                        for (int di = -1; di <= 1; ++di) {
                            double fx = 0, fy = 0, fz = 0;
                            const int ci = mirror(i + di, res[0], fx, 0, 0), cj = mirror(j + dj, res[1], fy, 0, 0),
                                      ck = mirror(k + dk, res[2], fz, 0, 0);
                            const bool mirrored = ci != i + di || cj != j + dj || ck != k + dk;
                            const size_t c = size_t(ci) + size_t(res[0]) * (size_t(cj) + size_t(res[1]) * ck);
                            for (uint32_t p = cellStart[c]; p < cellStart[c + 1]; ++p) {
                                Vec3d xp = xs[p];
                                if (mirrored) {
                                    mirror(i + di, res[0], xp[0], lo[0], hi[0]);
                                    mirror(j + dj, res[1], xp[1], lo[1], hi[1]);
                                    mirror(k + dk, res[2], xp[2], lo[2], hi[2]);
                                }
                                const Vec3d t = (xp - xc) / dx;
                                const double w = std::max(0.0, 1.0 - std::abs(t[0])) * std::max(0.0, 1.0 - std::abs(t[1])) *
                                                 std::max(0.0, 1.0 - std::abs(t[2]));
                                density += w;
                            }
                        }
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
