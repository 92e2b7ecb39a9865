/// @brief PIC / FLIP / APIC transfers on a MAC grid with quadratic B-splines [Jiang et al. 2015].
#include "fabsim/solver/Transfer.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"

namespace fabsim::transfer {

namespace {

constexpr int kSlabLayers = 3;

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

/// Scatter particles [begin, end) into the momentum/weight arrays of every axis.
void scatterRange(const Particles& particles, size_t begin, size_t end, const GridSpec& spec, bool apic,
                  FaceField& momentum, FaceField& weight)
{
    const double dx = spec.dx;
    for (size_t p = begin; p < end; ++p) {
        const Vec3d xp = particles.position(p);
        const Vec3d vp3 = particles.velocity(p);
        const Mat3d cp = apic ? particles.affine(p) : Mat3d();
        for (int axis = 0; axis < 3; ++axis) {
            double* mom = momentum[axis].data();
            double* wsum = weight[axis].data();
            const Vec3i n = momentum[axis].size();
            const Vec3d g = faceGridCoord(spec, axis, xp);
            const Stencil sx = scatterStencil(g[0], n[0]), sy = scatterStencil(g[1], n[1]), sz = scatterStencil(g[2], n[2]);
            const double vp = vp3[axis];
            // APIC: the node receives v_a + C_a . (x_i - x_p), with x_i - x_p = dx (node - g).
            const Vec3d c = cp.row(axis) * dx;
            const double ax[3] = {vp + c[0] * sx.offset[0], vp + c[0] * sx.offset[1], vp + c[0] * sx.offset[2]};
            for (int c2 = 0; c2 < 3; ++c2) {
                if (sz.w[c2] == 0.0) continue;
                for (int c1 = 0; c1 < 3; ++c1) {
                    const double wyz = sy.w[c1] * sz.w[c2];
                    if (wyz == 0.0) continue;
                    const double ayz = c[1] * sy.offset[c1] + c[2] * sz.offset[c2];
                    const size_t row = size_t(n[0]) * (size_t(sy.node[c1]) + size_t(n[1]) * size_t(sz.node[c2]));
                    for (int c0 = 0; c0 < 3; ++c0) {
                        const double w = sx.w[c0] * wyz;
                        const size_t idx = row + size_t(sx.node[c0]);
                        mom[idx] += w * (ax[c0] + ayz);
                        wsum[idx] += w;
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
    FaceField& momentum = grid.velocity();
    // The weight sums live for this stage only: afterwards only whether a face was reached
    // counts (the grid's `weighted` mask), which spares a face field of doubles between steps.
    FaceField weight;
    weight.resize(spec, 0.0);
    for (int axis = 0; axis < 3; ++axis) momentum[axis].fill(0.0);
    const bool apic = params.scheme == Scheme::Apic && particles.hasAffine();
    const int nz = spec.resolution[2];
    const size_t layerCells = size_t(spec.resolution[0]) * spec.resolution[1];
    const int slabs = (nz + kSlabLayers - 1) / kSlabLayers;
    for (int colour = 0; colour < 2; ++colour) {
        const int count = (slabs - colour + 1) / 2;
        tbb::parallel_for(tbb::blocked_range<int>(0, count, 1), [&](const tbb::blocked_range<int>& r) {
            for (int s = r.begin(); s != r.end(); ++s) {
                const int slab = 2 * s + colour;
                const int k0 = slab * kSlabLayers, k1 = std::min(nz, k0 + kSlabLayers);
                scatterRange(particles, cellStart[k0 * layerCells], cellStart[k1 * layerCells], spec, apic,
                             momentum, weight);
            }
        });
    }
    for (int axis = 0; axis < 3; ++axis) {
        Array3<double>& u = momentum[axis];
        const Array3<double>& w = weight[axis];
        Array3<uint8_t>& valid = grid.valid()[axis];
        Array3<uint8_t>& weighted = grid.weighted()[axis];
        parallelFor(0, u.count(), [&](size_t n) {
            const bool has = w[n] > 1e-12;
            u[n] = has ? u[n] / w[n] : 0.0;
            valid[n] = has;
            weighted[n] = w[n] > 0.0;
        }, 8192);
    }
}

namespace {

/// Gather stencil: in-range weights renormalised (constants stay exact), offsets from the kept
/// nodes' mean, and their variance (for a full stencil mean = g and variance = 1/4).
inline Stencil gatherStencil(double g, int n)
{
    Stencil s = scatterStencil(g, n);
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

} // namespace

void gridToParticles(const MacGrid& grid, Particles& particles, const Params& params, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::GridToParticles);
    const GridSpec& spec = grid.spec();
    const double dx = spec.dx;
    const bool apic = params.scheme == Scheme::Apic && particles.hasAffine();
    const bool flip = params.scheme == Scheme::Flip;
    const double r = params.flipRatio;
    if (flip && grid.transferredVelocity()[0].size() != grid.velocity()[0].size())
        throw InternalError("gridToParticles: FLIP needs the transferred velocity u* of this step");
    parallelFor(0, particles.size(), [&](size_t p) {
        const Vec3d xp = particles.position(p);
        Vec3d vNew, vOld;
        Mat3d c;
        for (int axis = 0; axis < 3; ++axis) {
            const double* u = grid.velocity()[axis].data();
            const double* u0 = grid.transferredVelocity()[axis].data();
            const Vec3i n = grid.velocity()[axis].size();
            const Vec3d g = faceGridCoord(spec, axis, xp);
            const Stencil sx = gatherStencil(g[0], n[0]), sy = gatherStencil(g[1], n[1]), sz = gatherStencil(g[2], n[2]);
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
                    if (flip)
                        sumOld += wyz * (sx.w[0] * u0[row + size_t(sx.node[0])] + sx.w[1] * u0[row + size_t(sx.node[1])] +
                                         sx.w[2] * u0[row + size_t(sx.node[2])]);
                    if (apic) {
                        gx += wyz * (sx.w[0] * sx.offset[0] * a0 + sx.w[1] * sx.offset[1] * a1 + sx.w[2] * sx.offset[2] * a2);
                        gy += wyz * sy.offset[c1] * rowSum;
                        gz += wyz * sz.offset[c2] * rowSum;
                    }
                }
            }
            vNew[axis] = sum;
            vOld[axis] = sumOld;
            if (apic) {
                // C_a = sum w u (x_i - x_p)^T D^-1 with D = variance dx^2 per axis [Jiang et al. 2015,
                // eq. 10]. Along a clipped axis the gradient is dropped (PIC there): with one or two
                // nodes left it is a one-sided difference that P2G would then apply 1.5 dx away,
                // which feeds energy into the flow at walls until it blows up.
                c.setRow(axis, Vec3d(sx.complete ? gx / (sx.variance * dx) : 0.0, sy.complete ? gy / (sy.variance * dx) : 0.0,
                                     sz.complete ? gz / (sz.variance * dx) : 0.0));
            }
        }
        particles.setVelocity(p, flip ? (particles.velocity(p) + vNew - vOld) * r + vNew * (1.0 - r) : vNew);
        if (apic) particles.setAffine(p, c);
    }, 2048);
}

} // namespace fabsim::transfer
