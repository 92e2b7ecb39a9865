/// @brief PIC / FLIP / APIC transfers on a MAC grid with quadratic B-splines [Jiang et al. 2015].
#include "fabsim/solver/Transfer.h"

#include "fabsim/core/CellBox.h"
#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"

#include <memory>

namespace fabsim::transfer {

namespace {

constexpr int kTileCells = 3; ///< particle-to-grid tiles (cells in y and z); the colouring needs >= 3
static_assert(kTileCells >= 3, "same-colour tiles must not share a node of the quadratic stencils");

/// One axis of a quadratic stencil clipped to [0, n): node indices clamped into range (with
/// zero weight where clamped, so loops need no bounds checks), weights as used by the transfer.
struct Stencil {
    int node[3];
    double w[3];
    double offset[3]; ///< node - g (scatter) or node - mean of kept nodes (gather), in cells
    double variance = 0.25;
    bool complete = true;
};

/// Scatter stencil: the kernel's own weights, out-of-range nodes dropped.
inline Stencil scatterStencil(double g, int n)
{
    const QuadraticWeights q(g);
    Stencil s;
    if (q.base >= 0 && q.base + 2 < n) { // the common case, away from the grid's ends
        for (int c = 0; c < 3; ++c) {
            s.node[c] = q.base + c;
            s.w[c] = q.w[c];
            s.offset[c] = (q.base + c) - g;
        }
        return s;
    }
    for (int c = 0; c < 3; ++c) {
        const int node = q.base + c;
        const bool inside = node >= 0 && node < n;
        s.node[c] = std::clamp(node, 0, n - 1);
        s.w[c] = inside ? q.w[c] : 0.0;
        s.offset[c] = node - g;
        s.complete = s.complete && inside;
    }
    return s;
}

/// The six one-axis stencils of a point: along each axis d, `centred[d]` for the two component
/// grids whose nodes sit at cell centres along d (coordinate g_d - 1/2, res_d nodes) and
/// `face[d]` for the grid of axis d (g_d, res_d + 1 nodes). The component grid of `axis` uses
/// face along `axis` and centred along the others, so nine stencils per particle need only six.
struct PointStencils {
    Stencil centred[3];
    Stencil face[3];
    const Stencil& along(int d, int axis) const { return d == axis ? face[d] : centred[d]; }
};

template <typename MakeStencil>
inline PointStencils pointStencils(const GridSpec& spec, const Vec3d& xp, MakeStencil&& make)
{
    PointStencils s;
    const Vec3d g = spec.worldToIndex(xp) - Vec3d(0.5);
    for (int d = 0; d < 3; ++d) {
        s.centred[d] = make(g[d], spec.resolution[d]);
        s.face[d] = make(g[d] + 0.5, spec.resolution[d] + 1); // as faceGridCoord, bit for bit
    }
    return s;
}

/// Scatter particles [begin, end) into the momentum/weight sums of every component grid.
template <bool kApic>
void scatterRange(const Particles& particles, size_t begin, size_t end, const GridSpec& spec, const Vec3i* sizes,
                  double* const* moms, double* const* ws)
{
    const double dx = spec.dx;
    for (size_t p = begin; p < end; ++p) {
        const Vec3d xp = particles.position(p);
        const Vec3d vp3 = particles.velocity(p);
        const Mat3d cp = kApic ? particles.affine(p) : Mat3d();
        const PointStencils stencils = pointStencils(spec, xp, scatterStencil);
        for (int axis = 0; axis < 3; ++axis) {
            const Vec3i n = sizes[axis];
            const Stencil& sx = stencils.along(0, axis);
            const Stencil& sy = stencils.along(1, axis);
            const Stencil& sz = stencils.along(2, axis);
            const double vp = vp3[axis];
            // APIC: the node receives v_a + C_a . (x_i - x_p), with x_i - x_p = dx (node - g).
            const Vec3d c = kApic ? cp.row(axis) * dx : Vec3d(0.0);
            const double ax[3] = {vp + c[0] * sx.offset[0], vp + c[0] * sx.offset[1], vp + c[0] * sx.offset[2]};
            for (int c2 = 0; c2 < 3; ++c2) {
                if (sz.w[c2] == 0.0) continue;
                for (int c1 = 0; c1 < 3; ++c1) {
                    const double wyz = sy.w[c1] * sz.w[c2];
                    if (wyz == 0.0) continue;
                    const double ayz = c[1] * sy.offset[c1] + c[2] * sz.offset[c2];
                    const size_t row = size_t(n[0]) * (size_t(sy.node[c1]) + size_t(n[1]) * size_t(sz.node[c2]));
                    double* mrow = moms[axis] + row;
                    double* wrow = ws[axis] + row;
                    if (sx.complete) {
                        // Three consecutive nodes (the stencil is not clipped): the same sums
                        // in the same order, without the per-node index loads.
                        double* __restrict m = mrow + sx.node[0];
                        double* __restrict wr = wrow + sx.node[0];
                        const double w0 = sx.w[0] * wyz, w1 = sx.w[1] * wyz, w2 = sx.w[2] * wyz;
                        m[0] += w0 * (ax[0] + ayz);
                        wr[0] += w0;
                        m[1] += w1 * (ax[1] + ayz);
                        wr[1] += w1;
                        m[2] += w2 * (ax[2] + ayz);
                        wr[2] += w2;
                        continue;
                    }
                    for (int c0 = 0; c0 < 3; ++c0) {
                        const double w = sx.w[c0] * wyz;
                        mrow[sx.node[c0]] += w * (ax[c0] + ayz);
                        wrow[sx.node[c0]] += w;
                    }
                }
            }
        }
    }
}

} // namespace

void particlesToGrid(const Particles& particles, const std::vector<uint32_t>& cellStart, MacGrid& grid,
                     const Params& params, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::ParticlesToGrid);
    const GridSpec& spec = grid.spec();
    const bool apic = carriesAffine(params) && particles.hasAffine();
    const int nx = spec.resolution[0], ny = spec.resolution[1], nz = spec.resolution[2];
    const size_t layerCells = size_t(nx) * ny;
    const int tilesY = (ny + kTileCells - 1) / kTileCells, tilesZ = (nz + kTileCells - 1) / kTileCells;
    // The faces a particle's stencil can reach: the particles' cells grown by two (a stencil
    // spans cells c - 1 .. c + 1, and faces c - 1 .. c + 2 along its own axis). Only they are
    // summed and divided; beyond them every face has no weight, u = 0 and no flag, as the whole
    // grid's pass gave them (a window in a large domain pays for its water's box here).
    const CellBox cells = particleBox(cellStart, spec.resolution, 2);
    // The weight sums live for this stage only: afterwards only whether a face was reached
    // counts (the grid's `weighted` mask), which spares a face field of doubles between steps.
    // Grid-sized, so that the scatter indexes them as the velocity, but zeroed (and read) in
    // the box only.
    std::unique_ptr<double[]> weight[3];
    Vec3i sizes[3];
    double* moms[3];
    double* ws[3];
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = grid.velocity()[axis];
        u.fill(0.0);
        if (!cells.covers(spec.resolution)) { // else the division below sets every face's flags
            grid.valid()[axis].fill(0);
            grid.weighted()[axis].fill(0);
        }
        sizes[axis] = u.size();
        moms[axis] = u.data();
        weight[axis].reset(new double[u.count()]); // uninitialised: zeroed below where read
        ws[axis] = weight[axis].get();
        const Vec3i lo = cells.faces(axis).lo, hi = cells.faces(axis).hi;
        parallelForLayers(lo[2], hi[2], [&](int k) {
            for (int j = lo[1]; j < hi[1]; ++j) {
                double* w = ws[axis] + u.index(lo[0], j, k);
                std::fill(w, w + (hi[0] - lo[0]), 0.0);
            }
        });
    }
    // Tiles of 3 x 3 cells in y and z, the full width in x, in four colours: tiles of one colour
    // are two tiles apart in y and in z, so their stencils never share a node. A tile's particles
    // are one contiguous range per z-layer (sorted z-slowest, then y). Z-slabs alone gave two
    // threads 1.7x at 64^3, with the dam break's liquid in a third of the slabs.
    for (int colour = 0; colour < 4; ++colour) {
        const int cy = colour & 1, cz = colour >> 1;
        const int countY = (tilesY - cy + 1) / 2, countZ = (tilesZ - cz + 1) / 2;
        tbb::parallel_for(tbb::blocked_range<int>(0, countY * countZ, 1), [&](const tbb::blocked_range<int>& r) {
            for (int t = r.begin(); t != r.end(); ++t) {
                const int ty = 2 * (t % countY) + cy, tz = 2 * (t / countY) + cz;
                const int j0 = ty * kTileCells, j1 = std::min(ny, j0 + kTileCells);
                const int k0 = tz * kTileCells, k1 = std::min(nz, k0 + kTileCells);
                for (int k = k0; k < k1; ++k) {
                    const size_t begin = cellStart[k * layerCells + size_t(j0) * nx];
                    const size_t end = cellStart[k * layerCells + size_t(j1) * nx];
                    if (begin == end) continue;
                    if (apic) scatterRange<true>(particles, begin, end, spec, sizes, moms, ws);
                    else scatterRange<false>(particles, begin, end, spec, sizes, moms, ws);
                }
            }
        });
    }
    for (int axis = 0; axis < 3; ++axis) {
        const Vec3i lo = cells.faces(axis).lo, hi = cells.faces(axis).hi;
        const Array3<double>& field = grid.velocity()[axis];
        parallelForLayers(lo[2], hi[2], [&](int k) {
            for (int j = lo[1]; j < hi[1]; ++j) {
                // Pointers in locals: through the arrays (or the closure's captures), every byte
                // stored to `valid` would make the compiler reload them (a char store may alias anything).
                const size_t row = field.index(lo[0], j, k);
                double* const u = moms[axis] + row;
                const double* const w = ws[axis] + row;
                uint8_t* const valid = grid.valid()[axis].data() + row;
                uint8_t* const weighted = grid.weighted()[axis].data() + row;
                for (int i = 0; i < hi[0] - lo[0]; ++i) {
                    const bool has = w[i] > 1e-12;
                    u[i] = has ? u[i] / w[i] : 0.0;
                    valid[i] = has;
                    weighted[i] = w[i] > 0.0;
                }
            }
        });
    }
}

namespace {

/// Gather stencil: a clipped stencil's in-range weights renormalised (a constant stays exact; a
/// full stencil reproduces it to about 1 ulp), offsets from the kept
/// nodes' mean, and their variance. A full stencil is the kernel's own: its weights sum to 1, its
/// mean is g and its variance 1/4 in exact arithmetic, so it skips the renormalisation (which
/// only moved the last bits, at a third of the transfer's time in the stencils).
inline Stencil gatherStencil(double g, int n)
{
    Stencil s = scatterStencil(g, n);
    if (s.complete) return s;
    const double sum = s.w[0] + s.w[1] + s.w[2];
    double mean = 0.0;
    for (int c = 0; c < 3; ++c) {
        s.w[c] /= sum;
        mean += s.w[c] * (s.offset[c] + g);
    }
    s.variance = 0.0;
    for (int c = 0; c < 3; ++c) {
        s.offset[c] += g - mean;
        s.variance += s.w[c] * s.offset[c] * s.offset[c];
    }
    return s;
}

/// Grid-to-particle for particles [begin, end): the scheme is a template argument so that the
/// per-node loop carries no scheme branches.
template <bool kApic, bool kFlip>
void gatherRange(const MacGrid& grid, Particles& particles, size_t begin, size_t end, double r)
{
    const GridSpec& spec = grid.spec();
    const double dx = spec.dx;
    for (size_t p = begin; p < end; ++p) {
        const Vec3d xp = particles.position(p);
        const PointStencils stencils = pointStencils(spec, xp, gatherStencil);
        Vec3d vNew, vOld;
        Mat3d c;
        for (int axis = 0; axis < 3; ++axis) {
            const double* u = grid.velocity()[axis].data();
            const double* u0 = kFlip ? grid.transferredVelocity()[axis].data() : nullptr;
            const Vec3i n = grid.velocity()[axis].size();
            const Stencil& sx = stencils.along(0, axis);
            const Stencil& sy = stencils.along(1, axis);
            const Stencil& sz = stencils.along(2, axis);
            const double wox[3] = {sx.w[0] * sx.offset[0], sx.w[1] * sx.offset[1], sx.w[2] * sx.offset[2]};
            double sum = 0, sumOld = 0, gx = 0, gy = 0, gz = 0;
            for (int c2 = 0; c2 < 3; ++c2) {
                for (int c1 = 0; c1 < 3; ++c1) {
                    const double wyz = sy.w[c1] * sz.w[c2];
                    if (wyz == 0.0) continue;
                    const size_t row = size_t(n[0]) * (size_t(sy.node[c1]) + size_t(n[1]) * size_t(sz.node[c2]));
                    const double a0 = u[row + size_t(sx.node[0])], a1 = u[row + size_t(sx.node[1])],
                                 a2 = u[row + size_t(sx.node[2])];
                    const double rowSum = sx.w[0] * a0 + sx.w[1] * a1 + sx.w[2] * a2;
                    sum += wyz * rowSum;
                    if constexpr (kFlip)
                        sumOld += wyz * (sx.w[0] * u0[row + size_t(sx.node[0])] + sx.w[1] * u0[row + size_t(sx.node[1])] +
                                         sx.w[2] * u0[row + size_t(sx.node[2])]);
                    if constexpr (kApic) {
                        gx += wyz * (wox[0] * a0 + wox[1] * a1 + wox[2] * a2);
                        gy += wyz * sy.offset[c1] * rowSum;
                        gz += wyz * sz.offset[c2] * rowSum;
                    }
                }
            }
            vNew[axis] = sum;
            vOld[axis] = sumOld;
            if constexpr (kApic) {
                // C_a = sum w u (x_i - x_p)^T D^-1 with D = variance dx^2 per axis [Jiang et al. 2015,
                // eq. 10]. Along a clipped axis the gradient is dropped (PIC there): with one or two
                // nodes left it is a one-sided difference that P2G would then apply 1.5 dx away,
                // which feeds energy into the flow at walls until it blows up.
                c.setRow(axis, Vec3d(sx.complete ? gx / (sx.variance * dx) : 0.0, sy.complete ? gy / (sy.variance * dx) : 0.0,
                                     sz.complete ? gz / (sz.variance * dx) : 0.0));
            }
        }
        particles.setVelocity(p, kFlip ? (particles.velocity(p) + vNew - vOld) * r + vNew * (1.0 - r) : vNew);
        if constexpr (kApic) particles.setAffine(p, c);
    }
}

} // namespace

void gridToParticles(const MacGrid& grid, Particles& particles, const Params& params, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::GridToParticles);
    const bool affine = carriesAffine(params) && particles.hasAffine();
    const bool flip = params.scheme == Scheme::Flip;
    const double r = params.flipRatio;
    if (flip && grid.transferredVelocity()[0].size() != grid.velocity()[0].size())
        throw InternalError("gridToParticles: FLIP needs the transferred velocity u* of this step");
    tbb::parallel_for(tbb::blocked_range<size_t>(0, particles.size(), 2048), [&](const tbb::blocked_range<size_t>& range) {
        if (affine && flip) gatherRange<true, true>(grid, particles, range.begin(), range.end(), r);
        else if (affine) gatherRange<true, false>(grid, particles, range.begin(), range.end(), r);
        else if (flip) gatherRange<false, true>(grid, particles, range.begin(), range.end(), r);
        else gatherRange<false, false>(grid, particles, range.begin(), range.end(), r);
    });
}

} // namespace fabsim::transfer
