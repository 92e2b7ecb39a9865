/// @brief Variational free-surface projection [Batty et al. 2007; Enright et al. 2003].
#include "fabsim/solver/Projection.h"

#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Extrapolation.h"

#include <algorithm>
#include <array>

namespace fabsim::projection {

namespace {

double openFlux(const MacGrid& grid, int axis, const Vec3i& f)
{
    const size_t face = grid.openFraction()[axis].index(f[0], f[1], f[2]);
    const double w = grid.openFraction()[axis][face];
    return w * grid.velocity()[axis][face] + (1.0 - w) * grid.boundaryVelocityAt(axis, f[0], f[1], f[2]);
}

double ghostTheta(double phiLiquid, double phiAir, double minTheta)
{
    return std::max(minTheta, phiLiquid / (phiLiquid - phiAir));
}

bool hasOpenFace(const MacGrid& grid, int i, int j, int k)
{
    for (int axis = 0; axis < 3; ++axis) {
        Vec3i hi(i, j, k);
        hi[axis] += 1;
        if (grid.openFraction()[axis](i, j, k) > 0.0 || grid.openFraction()[axis](hi[0], hi[1], hi[2]) > 0.0)
            return true;
    }
    return false;
}

} // namespace

double cellDivergence(const MacGrid& grid, int i, int j, int k)
{
    double div = 0;
    for (int axis = 0; axis < 3; ++axis) {
        Vec3i lo(i, j, k), hi(i, j, k);
        hi[axis] += 1;
        div += openFlux(grid, axis, hi) - openFlux(grid, axis, lo);
    }
    return div / grid.voxelSize();
}

double maxLiquidDivergence(const MacGrid& grid, const PoissonSystem* system)
{
    const bool released = system && system->released.count() == grid.spec().cellCount();
    const CellBox region = grid.boundaryRegion().inner(grid.spec().resolution); // no unknown beyond it (buildSystem)
    return parallelMax<double>(0, grid.spec().cellCount(), 0.0, [&](size_t c) {
        const Vec3i ijk = grid.liquidPhi().coordinates(c);
        if (grid.liquidPhi()[c] >= 0.0 || !region.contains(ijk[0], ijk[1], ijk[2]) ||
            !hasOpenFace(grid, ijk[0], ijk[1], ijk[2]))
            return 0.0;
        if (released && system->released[c]) return 0.0;
        return std::abs(cellDivergence(grid, ijk[0], ijk[1], ijk[2]));
    });
}

void buildSystem(const MacGrid& grid, const Params& params, PoissonSystem& system)
{
    const Vec3i res = grid.spec().resolution;
    const Array3<double>& phi = grid.liquidPhi();
    Array3<int32_t>& row = system.row;
    pressure::PoissonMatrix& A = system.matrix;

    // Natural ordering (x fastest): liquid cells with at least one open face, marked and
    // counted per z-layer in parallel, then numbered from the layers' prefix sums. Only the
    // inner cells of the boundary's region can be unknowns (MacGrid::boundaryRegion): their
    // faces and their neighbours' faces hold current data. Past them the liquid is a FAB's:
    // cells it closes, or cells a moving FAB held at t (the liquid union) but not at t + dt,
    // with no particle within Simulation::boundaryReach; such a cell next to an unknown holds
    // p = 0, as a released one does (over the whole grid these cells entered the solve,
    // bench/RESULTS.md, issue #9).
    row.resize(res, -1);
    const bool anyReleased = system.released.count() == row.count();
    const CellBox region = grid.boundaryRegion().inner(res);
    std::vector<int32_t> layerStart(size_t(res[2]) + 1, 0);
    // Per layer, the unknowns' first i and j and one past their last.
    std::vector<std::array<int32_t, 4>> layerBox(size_t(res[2]), {res[0], res[1], 0, 0});
    parallelForLayers(region.lo[2], region.hi[2], [&](int k) {
        int32_t count = 0;
        std::array<int32_t, 4>& box = layerBox[size_t(k)];
        for (int j = region.lo[1]; j < region.hi[1]; ++j) {
            const size_t line = row.index(0, j, k);
            for (int i = region.lo[0]; i < region.hi[0]; ++i) {
                const size_t c = line + size_t(i);
                const bool unknown = phi[c] < 0.0 && !(anyReleased && system.released[c]) && hasOpenFace(grid, i, j, k);
                row[c] = unknown ? 0 : -1;
                count += unknown;
                if (unknown)
                    box = {std::min(box[0], i), std::min(box[1], j), std::max(box[2], i + 1), std::max(box[3], j + 1)};
            }
        }
        layerStart[size_t(k) + 1] = count;
    });
    for (int k = 0; k < res[2]; ++k) layerStart[size_t(k) + 1] += layerStart[size_t(k)];
    const int32_t unknowns = layerStart.back();
    system.box = CellBox();
    for (int k = 0; k < res[2]; ++k) {
        if (layerStart[size_t(k) + 1] == layerStart[size_t(k)]) continue;
        const std::array<int32_t, 4>& box = layerBox[size_t(k)];
        system.box.include({box[0], box[1], k}, {box[2], box[3], k + 1});
    }
    const Vec3i lo = system.box.lo, hi = system.box.hi;
    // Numbered in natural order within the box (the same order as over the whole grid).
    parallelForLayers(lo[2], hi[2], [&](int k) {
        int32_t next = layerStart[size_t(k)];
        for (int j = lo[1]; j < hi[1]; ++j) {
            int32_t* line = row.data() + row.index(0, j, k);
            for (int i = lo[0]; i < hi[0]; ++i)
                if (line[i] >= 0) line[i] = next++;
        }
    });
    A.resize(size_t(unknowns));
    // The geometry a geometric preconditioner coarsens: from the grid's first cell to the
    // unknowns' last on each axis, instead of the whole grid, whose dense per-level lattices a
    // window in a large domain paid for (bench/RESULTS.md, issue #9). The low side is not
    // trimmed: a box starting at cell o would shift the 2^3 aggregates and red-black colours of
    // every level l where o / 2^l is odd, and a flat box can take more than 8 levels.
    A.resolution = {std::max(1, hi[0]), std::max(1, hi[1]), std::max(1, hi[2])};
    parallelForLayers(lo[2], hi[2], [&](int k) {
        for (int j = lo[1]; j < hi[1]; ++j)
            for (int i = lo[0]; i < hi[0]; ++i) {
                const int32_t r = row(i, j, k);
                if (r < 0) continue;
                A.cell[size_t(r)] = int32_t((k * A.resolution[1] + j) * A.resolution[0] + i);
                double diag = 0;
                for (int axis = 0; axis < 3; ++axis)
                    for (int side = 0; side < 2; ++side) {
                        Vec3i f(i, j, k), n(i, j, k);
                        if (side == 1) f[axis] += 1;
                        n[axis] += side == 1 ? 1 : -1;
                        const double w = grid.openFraction()[axis](f[0], f[1], f[2]);
                        if (w == 0.0) continue; // closed face (solid, FAB or domain wall)
                        const int32_t nr = row(n[0], n[1], n[2]);
                        if (nr >= 0) {
                            diag += w;
                            if (side == 1) {
                                A.plus[r][axis] = -w;
                                A.plusRow[r][axis] = nr;
                            } else {
                                A.minusRow[r][axis] = nr;
                            }
                        } else if (phi(n[0], n[1], n[2]) >= 0.0) {
                            diag += w / ghostTheta(phi(i, j, k), phi(n[0], n[1], n[2]), params.minTheta);
                        } else {
                            // Liquid across an open face and no unknown: released, or past the
                            // region's inner cells (an inner one would have this open face). p = 0
                            // at its centre.
                            diag += w;
                        }
                    }
                A.diag[r] = diag;
            }
    });
    // Preconditioner blocks: equal ranges of z-layers, independent of the thread count.
    const int blocks = std::clamp(res[2] / 16, 1, 8);
    // A block starts at the first unknown at or after its first layer: numbered in natural
    // order, that is the layer's first number (`unknowns` when none follows).
    A.blockStart.assign(size_t(blocks) + 1, unknowns);
    for (int blk = 0; blk < blocks; ++blk) A.blockStart[size_t(blk)] = layerStart[size_t(res[2] * blk / blocks)];
}

void faceGradient(const MacGrid& grid, const PoissonSystem& system, const std::vector<double>& q,
                  double minTheta, int axis, Array3<double>& minusGradient, Array3<uint8_t>& projected)
{
    const GridSpec& spec = grid.spec();
    const Vec3i res = spec.resolution;
    const Array3<double>& phi = grid.liquidPhi();
    const Array3<int32_t>& row = system.row;
    const Array3<float>& open = grid.openFraction()[axis];
    const Vec3i n = spec.faceResolution(axis);
    minusGradient.resize(n, 0.0);
    projected.resize(n, 0);
    const size_t below = row.strides()[axis]; // cell index of the face's lower cell = upper - below
    // Only faces with an unknown on a side are set: those of the unknowns' box (along the axis
    // one more), the rest stay zero.
    const Vec3i boxLo = system.box.faces(axis).lo, boxHi = system.box.faces(axis).hi;
    parallelForLayers(boxLo[2], boxHi[2], [&](int k) {
        for (int j = boxLo[1]; j < boxHi[1]; ++j) {
            // A row at a time: faces on the domain's walls stay zero, the others read their
            // upper cell (i, j, k) and lower cell through pointers.
            if ((axis == 1 && (j == 0 || j == res[1])) || (axis == 2 && (k == 0 || k == res[2]))) continue;
            const size_t cellRow = row.index(0, j, k);
            const int32_t* rows = row.data() + cellRow;
            const float* openRow = open.data() + open.index(0, j, k);
            // Pointers in locals: a byte stored to `projected` would make the compiler reload
            // the arrays' own per face.
            const double* const phiData = phi.data();
            const double* const qData = q.data();
            double* const gradientRow = minusGradient.data() + minusGradient.index(0, j, k);
            uint8_t* const projectedRow = projected.data() + projected.index(0, j, k);
            const int first = std::max(boxLo[0], axis == 0 ? 1 : 0);
            const int last = std::min(boxHi[0] - 1, axis == 0 ? res[0] - 1 : n[0] - 1);
            for (int i = first; i <= last; ++i) {
                const size_t hi = cellRow + size_t(i), lo = hi - below; // the face's upper cell is (i, j, k)
                const int32_t rl = rows[ptrdiff_t(i) - ptrdiff_t(below)], rh = rows[i];
                if ((rl < 0 && rh < 0) || openRow[i] == 0.0f) continue;
                const double phiL = phiData[lo], phiH = phiData[hi];
                double ql = rl >= 0 ? qData[size_t(rl)] : 0.0;
                double qh = rh >= 0 ? qData[size_t(rh)] : 0.0;
                // Ghost value from the interface at theta, where q = 0.
                if (rl >= 0 && rh < 0 && phiH >= 0.0) qh = ql * (1.0 - 1.0 / ghostTheta(phiL, phiH, minTheta));
                if (rh >= 0 && rl < 0 && phiL >= 0.0) ql = qh * (1.0 - 1.0 / ghostTheta(phiH, phiL, minTheta));
                gradientRow[i] = -(qh - ql);
                projectedRow[i] = 1;
            }
        }
    });
}

void faceGradient(const MacGrid& grid, const PoissonSystem& system, const std::vector<double>& q,
                  double minTheta, FaceField& minusGradient, FaceMask& projected)
{
    for (int axis = 0; axis < 3; ++axis)
        faceGradient(grid, system, q, minTheta, axis, minusGradient[axis], projected[axis]);
}

pressure::SolveReport makeIncompressible(MacGrid& grid, double dt, const Params& params,
                                         pressure::PcgSolver& solver, PoissonSystem& system, double targetDivergence,
                                         StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::Projection);
    const GridSpec& spec = grid.spec();
    const Vec3i res = spec.resolution;
    system.released.resize(res, 0);
    system.released.fill(0);
    std::vector<double> b, p, previousP;
    Array3<int32_t> previousRow;
    pressure::SolveReport report;
    for (int round = 0;; ++round) {
        buildSystem(grid, params, system);
        // A solve after cells were let go starts from the last round's pressure (the let-go
        // cells leave the system, the rest keep their value): in the 64^3 dam break 81 of 134
        // steps solved twice, the second time from zero (CG 8.8 -> 6.0 iterations per step).
        const bool warm = round > 0;
        if (warm) {
            p.assign(system.matrix.size(), 0.0);
            parallelFor(0, system.row.count(), [&](size_t c) {
                const int32_t r = system.row[c], old = previousRow[c];
                if (r >= 0 && old >= 0) p[size_t(r)] = previousP[size_t(old)];
            }, 8192);
        }
        // Right-hand side b = -div(u*) with boundary fluxes [Batty et al. 2007, eq. 8].
        b.assign(system.matrix.size(), 0.0);
        const CellBox& box = system.box;
        parallelForLayers(box.lo[2], box.hi[2], [&](int k) {
            for (int j = box.lo[1]; j < box.hi[1]; ++j)
                for (int i = box.lo[0]; i < box.hi[0]; ++i) {
                    const int32_t r = system.row(i, j, k);
                    if (r >= 0) b[size_t(r)] = (targetDivergence - cellDivergence(grid, i, j, k)) * spec.dx;
                }
        });
        const pressure::SolveReport solve =
            solver.solve(system.matrix, b, p, {params.tolerance, params.maxIterations, params.preconditioner, warm});
        report.iterations += solve.iterations;
        report.residual = solve.residual;
        report.converged = solve.converged;
        report.unknowns = solve.unknowns;
        if (!params.separatingWalls || round == params.separationRounds) break;
        // Let go of wall cells the wall would pull (p < 0), then solve again without them.
        const size_t released = parallelSum<size_t>(0, system.row.count(), [&](size_t c) -> size_t {
            const int32_t r = system.row[c];
            if (r < 0 || p[size_t(r)] >= 0.0) return 0;
            const Vec3i ijk = system.row.coordinates(c);
            bool wall = false;
            for (int axis = 0; axis < 3 && !wall; ++axis)
                for (int side = 0; side < 2 && !wall; ++side) {
                    Vec3i f = ijk;
                    if (side == 1) f[axis] += 1;
                    wall = grid.openFraction()[axis](f[0], f[1], f[2]) < 1.0 && !grid.prescribed()[axis](f[0], f[1], f[2]);
                }
            if (!wall) return 0;
            system.released[c] = 1;
            return 1;
        }, 4096);
        if (released == 0) break;
        // Kept for the next round's guess: buildSystem and the guess rewrite row and p whole.
        std::swap(previousRow, system.row);
        std::swap(previousP, p);
    }

    const double toPascal = params.density * spec.dx / dt;
    Array3<double>& pressureField = grid.pressure();
    parallelFor(0, pressureField.count(), [&](size_t c) {
        const int32_t r = system.row[c];
        pressureField[c] = r >= 0 ? p[size_t(r)] * toPascal : 0.0;
    }, 8192);

    // One axis at a time (the axes do not couple here): the increment and its masks are live
    // for one axis only, a third of a face field instead of all three (the projection's
    // temporaries were the step's peak of memory at 128^3, bench/RESULTS.md issue #9).
    Array3<double> increment;
    Array3<uint8_t> reached;
    for (int axis = 0; axis < 3; ++axis) {
        faceGradient(grid, system, p, params.minTheta, axis, increment, reached);
        Array3<double>& u = grid.velocity()[axis];
        Array3<uint8_t>& valid = grid.valid()[axis];
        const Array3<float>& open = grid.openFraction()[axis];
        const Array3<uint8_t>& weighted = grid.weighted()[axis];
        // Faces just outside the liquid that particles still reach keep their transferred
        // velocity plus the pressure increment of the nearest projected faces. Replacing them
        // by extrapolated velocities instead would smear the particles' momentum (and APIC's
        // angular momentum) at every free surface; keeping u* alone would keep gravity's
        // increment that the pressure cancels in the liquid (a tank at rest would not be).
        // The increment is a pressure gradient, smooth across the surface, so the first ring
        // is extrapolated linearly (under a wave it grows like e^{kz}; a constant would lag).
        extrapolation::extrapolate(increment, reached, 2, &weighted, true);
        const Vec3i nf = u.size();
        parallelForLayers(nf[2], [&](int k) {
            for (int j = 0; j < nf[1]; ++j) {
                // A row at a time, without branches (the loops vectorise): the domain walls
                // across the row's axis close the whole row, along x its two ends.
                const size_t line = u.index(0, j, k);
                const bool rowWall = (axis == 1 && (j == 0 || j == res[1])) || (axis == 2 && (k == 0 || k == res[2]));
                double* __restrict ur = u.data() + line;
                const double* __restrict inc = increment.data() + line;
                const uint8_t* __restrict re = reached.data() + line;
                const uint8_t* __restrict we = weighted.data() + line;
                const float* __restrict op = open.data() + line;
                uint8_t* __restrict va = valid.data() + line;
                const int nx = nf[0];
                // A row no liquid reaches and no particle weighted (air away from the water, or
                // deep in a FAB) keeps u and has no valid face: one OR over its two masks instead
                // of the update's five arrays.
                uint8_t any = 0;
                for (int i = 0; i < nx; ++i) any |= re[i] | we[i];
                if (!any) {
                    std::fill(va, va + nx, uint8_t(0));
                    continue;
                }
                for (int i = 0; i < nx; ++i) ur[i] += re[i] ? inc[i] : 0.0;
                // Weighted faces beyond the reach of the liquid (spray) keep u*: ballistic.
                for (int i = 0; i < nx; ++i) va[i] = uint8_t(!rowWall && op[i] != 0.0f && (re[i] || we[i]));
                if (axis == 0) va[0] = va[nx - 1] = 0;
            }
        });
    }
    return report;
}

} // namespace fabsim::projection
