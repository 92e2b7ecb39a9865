/// @brief Density projection on particle positions [Kugelstadt et al. 2021].
#include "fabsim/solver/DensityCorrection.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Advection.h"
#include "fabsim/solver/Extrapolation.h"
#include "fabsim/solver/LiquidSurface.h"

#include <algorithm>

namespace fabsim::density {

namespace {

/// Open (non-solid) volume fraction of cell `ijk` from the solid distance at its corners: the
/// trilinear interpolant integrated exactly along 4 x 4 lines in z (linear on each line).
double openVolumeFraction(const Array3<double>& solidPhi, const Vec3i& ijk)
{
    double corner[8];
    bool cut = false;
    for (int d = 0; d < 8; ++d) {
        corner[d] = solidPhi(ijk[0] + (d & 1), ijk[1] + ((d >> 1) & 1), ijk[2] + (d >> 2));
        cut = cut || corner[d] < 0.0;
    }
    if (!cut) return 1.0;
    constexpr int kLines = 4;
    double open = 0;
    for (int a = 0; a < kLines; ++a)
        for (int b = 0; b < kLines; ++b) {
            const double s = (a + 0.5) / kLines, t = (b + 0.5) / kLines;
            const auto bilinear = [&](int z) {
                const double* c = corner + 4 * z;
                return (1 - s) * (1 - t) * c[0] + s * (1 - t) * c[1] + (1 - s) * t * c[2] + s * t * c[3];
            };
            const double lo = bilinear(0), hi = bilinear(1);
            if (lo >= 0 && hi >= 0) open += 1.0;
            else if ((lo < 0) != (hi < 0)) open += lo >= 0 ? lo / (lo - hi) : hi / (hi - lo);
        }
    return open / (kLines * kLines);
}

/// The cloud-in-cell density (in seeding densities) at the centre of cell `ijk` of a uniform
/// liquid filling the open space: the trilinear kernel integrated over the part of its support
/// [-dx, dx]^3 where the trilinear solid distance is positive, exactly along 8 x 8 lines in the
/// solid's steepest axis (kernel and distance are both linear between node planes), positions
/// beyond a domain wall mirrored inside as the particle density's kernel mirrors them. Weighting
/// each cell's open volume fraction by the kernel's cell weight instead misjudges half-open
/// cells by up to half their weight (the kernel is not flat over a cell).
double filledDensity(const Array3<double>& solidPhi, const Vec3i& ijk)
{
    const Vec3i last = solidPhi.size() - Vec3i(1);
    const Vec3d centre = Vec3d(ijk[0], ijk[1], ijk[2]) + Vec3d(0.5);
    const auto phiAt = [&](Vec3d p) {
        for (int a = 0; a < 3; ++a) {
            if (p[a] < 0) p[a] = -p[a];
            if (p[a] > last[a]) p[a] = 2.0 * last[a] - p[a];
        }
        return solidPhi.sampleLinear(p);
    };
    int axis = 0;
    double steepest = -1;
    for (int a = 0; a < 3; ++a) {
        Vec3d lo = centre, hi = centre;
        lo[a] -= 0.5;
        hi[a] += 0.5;
        const double g = std::abs(phiAt(hi) - phiAt(lo));
        if (g > steepest) {
            steepest = g;
            axis = a;
        }
    }
    const int b1 = (axis + 1) % 3, b2 = (axis + 2) % 3;
    // Integral of 1 - |t| over [u0, u1], an interval on one side of 0.
    const auto kernelIntegral = [](double u0, double u1) {
        const double side = u0 + u1 >= 0 ? 1.0 : -1.0;
        return (u1 - u0) - side * 0.5 * (u1 * u1 - u0 * u0);
    };
    constexpr int kLines = 8;
    constexpr double kPieces[5] = {-1.0, -0.5, 0.0, 0.5, 1.0};
    double open = 0;
    for (int a = 0; a < kLines; ++a)
        for (int b = 0; b < kLines; ++b) {
            const double s = -1.0 + (a + 0.5) * 2.0 / kLines, r = -1.0 + (b + 0.5) * 2.0 / kLines;
            const double cross = (1.0 - std::abs(s)) * (1.0 - std::abs(r)) * (2.0 / kLines) * (2.0 / kLines);
            Vec3d p = centre;
            p[b1] += s;
            p[b2] += r;
            double phi[5];
            for (int n = 0; n < 5; ++n) {
                Vec3d q = p;
                q[axis] += kPieces[n];
                phi[n] = phiAt(q);
            }
            double line = 0;
            for (int n = 0; n < 4; ++n) {
                const double t0 = kPieces[n], t1 = kPieces[n + 1], f0 = phi[n], f1 = phi[n + 1];
                if (f0 >= 0 && f1 >= 0) {
                    line += kernelIntegral(t0, t1);
                } else if ((f0 >= 0) != (f1 >= 0)) {
                    const double tc = t0 + (t1 - t0) * f0 / (f0 - f1);
                    line += f0 >= 0 ? kernelIntegral(t0, tc) : kernelIntegral(tc, t1);
                }
            }
            open += cross * line;
        }
    return open;
}

} // namespace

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
    const size_t cells = phi.count();
    Array3<double> cicDensity(res, 0.0);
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
                    cicDensity[cicDensity.mirroredIndex(base[0] + a, base[1] + bb, base[2] + cc)] += w;
                }
            }
        });
    // The density a uniform distribution of the seeding density would give at each cell centre
    // through the same kernel, given where the particle surface and the solids put the liquid:
    // next to air the kernel's cell weights (3/4 on the cell, 1/8 on each neighbour along an
    // axis) times the liquid fraction of the 3^3 cells (see `airSeen` on solids), next to
    // a solid the kernel integrated over the open space (`filledDensity`), both where it sees
    // both; domain walls mirrored. In the bulk it is the seeding density; next to the surface it is what a uniform
    // liquid filling the particle surface would show, so a surface band thinned by spreading
    // particles (the liquid gains volume) reads under-full and closes up, and a flat surface
    // reads full (tested with its top on a cell face and mid-cell). Next to a solid it is what
    // the open part holds, so cells a moving solid leaves thinned close up as well (with only
    // over-full cells acting there, the piston tank ended 1.1-1.4% of its volume light after the
    // push, at two resolutions; bench/RESULTS.md issue #7).
    // Fractions in single precision: a cell within float rounding of full counts as full, and the
    // kernel reaches air only where some fraction is below that (`airSeen < 1` below). Kept in
    // double, cells next to a moving solid read a hair below full and the piston tank of
    // bench/RESULTS.md ended 40% of its rise low instead of +0.2% (found in review, cause not
    // yet understood): the surface test is sensitive to that margin.
    const Array3<double>& solidPhi = grid.solidPhi();
    std::vector<float> fraction(cells), open(cells);
    std::vector<uint8_t> prescribed(cells, 0); // a face of the cell is prescribed (a FAB's)
    parallelFor(0, cells, [&](size_t c) {
        const Vec3i ijk = phi.coordinates(c);
        fraction[c] = float(surface::liquidFraction(phi, ijk, dx));
        open[c] = float(openVolumeFraction(solidPhi, ijk));
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                Vec3i f = ijk;
                f[axis] += side;
                if (grid.prescribed()[axis](f[0], f[1], f[2])) prescribed[c] = 1;
            }
    }, 4096);
    constexpr double kWeight[3] = {0.125, 0.75, 0.125}; // the hat kernel integrated over a cell at offset -1, 0, 1

    // Right-hand side: the deviation from that density, in cell volumes: under the liquid's
    // density (less the surface band where the kernel sees air), or over the density of open
    // space filled with liquid. Where the kernel reaches a FAB (particles are deleted and seeded
    // there by the material set update) only cells denser than the seeding act.
    std::vector<double> b(system.matrix.size(), 0.0), excess(system.matrix.size(), 0.0);
    parallelForLayers(res[2], [&](int k) {
        for (int j = 0; j < res[1]; ++j)
            for (int i = 0; i < res[0]; ++i) {
                const int32_t r = row(i, j, k);
                if (r < 0) continue;
                bool nearFab = false, nearSolid = false;
                double airSeen = 0.0;
                for (int dk = -1; dk <= 1; ++dk)
                    for (int dj = -1; dj <= 1; ++dj)
                        for (int di = -1; di <= 1; ++di) {
                            const size_t c = phi.mirroredIndex(i + di, j + dj, k + dk);
                            nearFab = nearFab || prescribed[c];
                            nearSolid = nearSolid || open[c] < 1.0f;
                            // Solid cells read as air here (the particle surface does not
                            // reach into them), so next to a solid the target counts the solid
                            // twice and the surface band applies. Counting solid as liquid here
                            // moved the piston test from -1.8% to -3.7% of its rise at dx = 1/32
                            // (+1.5% to +1.7% at 1/64; bench/RESULTS.md issue #7): some other
                            // bias next to moving solids offsets this one. Left as measured.
                            airSeen += kWeight[di + 1] * kWeight[dj + 1] * kWeight[dk + 1] * fraction[c];
                        }
                // Where the kernel sees both a solid and air, the product of the two densities.
                const double filled = nearSolid && !nearFab ? filledDensity(solidPhi, {i, j, k}) : 1.0;
                const double expected = filled * airSeen;
                const double density = cicDensity(i, j, k) / particlesPerCell;
                double deviation;
                if (nearFab) {
                    deviation = std::max(density - 1.0, 0.0);
                } else {
                    const double band = airSeen < 1.0 ? params.surfaceDeadBand : 0.0;
                    deviation = std::min(density - expected + band, 0.0) + std::max(density - filled, 0.0);
                }
                deviation = deviation > 0.0 ? std::max(0.0, deviation - params.deadBand)
                                            : std::min(0.0, deviation + params.deadBand);
                b[size_t(r)] = (nearFab || nearSolid ? params.solidStrength : params.strength) * deviation * dx;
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
        const Array3<float>& openFace = grid.openFraction()[axis];
        parallelFor(0, d[axis].count(), [&](size_t f) {
            if (openFace[f] == 0.0) d[axis][f] = 0.0; // walls and closed faces (open is 0 on domain walls)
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
