/// @brief PIC / FLIP / APIC transfers on a MAC grid with quadratic B-splines [Jiang et al. 2015].
#include "fabsim/solver/Transfer.h"

#include "fabsim/core/Parallel.h"

namespace fabsim::transfer {

namespace {

constexpr int kSlabLayers = 3;

/// Scatter particles [begin, end) into the momentum/weight arrays of every axis.
void scatterRange(const Particles& particles, size_t begin, size_t end, const GridSpec& spec, bool apic,
                  FaceField& momentum, FaceField& weight)
{
    const double dx = spec.dx;
    const std::vector<Vec3d>& xs = particles.position();
    const std::vector<Vec3d>& vs = particles.velocity();
    for (size_t p = begin; p < end; ++p) {
        const Vec3d& xp = xs[p];
        for (int axis = 0; axis < 3; ++axis) {
            Array3<double>& mom = momentum[axis];
            Array3<double>& wsum = weight[axis];
            const Vec3i n = mom.size();
            const Vec3d g = faceGridCoord(spec, axis, xp);
            const QuadraticWeights wx(g[0]), wy(g[1]), wz(g[2]);
            const double vp = vs[p][axis];
            // APIC: the node receives v_a + C_a . (x_i - x_p), with x_i - x_p = dx (node - g).
            const Vec3d c = apic ? particles.affine()[p].row(axis) * dx : Vec3d(0.0);
            for (int c2 = 0; c2 < 3; ++c2) {
                const int k = wz.base + c2;
                if (k < 0 || k >= n[2]) continue;
                for (int c1 = 0; c1 < 3; ++c1) {
                    const int j = wy.base + c1;
                    if (j < 0 || j >= n[1]) continue;
                    const double wyz = wy.w[c1] * wz.w[c2];
                    const double ayz = c[1] * (j - g[1]) + c[2] * (k - g[2]);
                    for (int c0 = 0; c0 < 3; ++c0) {
                        const int i = wx.base + c0;
                        if (i < 0 || i >= n[0]) continue;
                        const double w = wx.w[c0] * wyz;
                        const size_t idx = mom.index(i, j, k);
                        mom[idx] += w * (vp + c[0] * (i - g[0]) + ayz);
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
    FaceField& weight = grid.transferWeight();
    for (int axis = 0; axis < 3; ++axis) {
        momentum[axis].fill(0.0);
        weight[axis].fill(0.0);
    }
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
        parallelFor(0, u.count(), [&](size_t n) {
            const bool has = w[n] > 1e-12;
            u[n] = has ? u[n] / w[n] : 0.0;
            valid[n] = has;
        }, 8192);
    }
}

namespace {

/// One axis of a clipped quadratic stencil: in-range weights renormalised, their mean node
/// position and variance (node units). For a full stencil mean = g and variance = 1/4.
struct AxisStencil {
    int base = 0, first = 0, last = -1;
    double w[3] = {0, 0, 0};
    double mean = 0, variance = 0;

    AxisStencil(double g, int n)
    {
        const QuadraticWeights q(g);
        base = q.base;
        double sum = 0;
        for (int c = 0; c < 3; ++c) {
            const int node = base + c;
            if (node < 0 || node >= n) continue;
            w[c] = q.w[c];
            sum += w[c];
            if (last < first) first = c;
            last = c;
        }
        if (sum <= 0) return;
        for (int c = first; c <= last; ++c) {
            w[c] /= sum;
            mean += w[c] * (base + c);
        }
        for (int c = first; c <= last; ++c) variance += w[c] * (base + c - mean) * (base + c - mean);
    }
    bool isComplete() const { return first == 0 && last == 2; }
};

} // namespace

void gridToParticles(const MacGrid& grid, Particles& particles, const Params& params, StageTimes* times)
{
    ScopedStageTimer timer(times, Stage::GridToParticles);
    const GridSpec& spec = grid.spec();
    const double dx = spec.dx;
    const bool apic = params.scheme == Scheme::Apic && particles.hasAffine();
    const bool flip = params.scheme == Scheme::Flip;
    const double r = params.flipRatio;
    std::vector<Vec3d>& xs = particles.position();
    std::vector<Vec3d>& vs = particles.velocity();
    parallelFor(0, particles.size(), [&](size_t p) {
        const Vec3d& xp = xs[p];
        Vec3d vNew, vOld;
        Mat3d c;
        for (int axis = 0; axis < 3; ++axis) {
            const Array3<double>& u = grid.velocity()[axis];
            const Array3<double>& u0 = grid.transferredVelocity()[axis];
            const Vec3i n = u.size();
            const Vec3d g = faceGridCoord(spec, axis, xp);
            // Stencils clipped by the domain are renormalised per axis, so constants stay
            // exact. Along a clipped axis the APIC gradient is dropped (PIC there): with one
            // or two nodes left, the gradient is a one-sided difference that P2G would then
            // apply 1.5 dx away, which feeds energy into the flow at walls until it blows up.
            const AxisStencil sx(g[0], n[0]), sy(g[1], n[1]), sz(g[2], n[2]);
            double sum = 0, sumOld = 0;
            Vec3d grad(0.0);
            for (int c2 = sz.first; c2 <= sz.last; ++c2) {
                const int k = sz.base + c2;
                for (int c1 = sy.first; c1 <= sy.last; ++c1) {
                    const int j = sy.base + c1;
                    const double wyz = sy.w[c1] * sz.w[c2];
                    for (int c0 = sx.first; c0 <= sx.last; ++c0) {
                        const int i = sx.base + c0;
                        const double w = sx.w[c0] * wyz;
                        const size_t idx = u.index(i, j, k);
                        const double ui = u[idx];
                        sum += w * ui;
                        if (flip) sumOld += w * u0[idx];
                        if (apic) grad += Vec3d(i - sx.mean, j - sy.mean, k - sz.mean) * (w * ui);
                    }
                }
            }
            vNew[axis] = sum;
            vOld[axis] = sumOld;
            if (apic) {
                const AxisStencil* s3[3] = {&sx, &sy, &sz};
                Vec3d row;
                for (int d = 0; d < 3; ++d)
                    row[d] = s3[d]->isComplete() ? grad[d] / (s3[d]->variance * dx) : 0.0;
                c.setRow(axis, row);
            }
        }
        if (flip) vs[p] = (vs[p] + vNew - vOld) * r + vNew * (1.0 - r);
        else vs[p] = vNew;
        if (apic) particles.affine()[p] = c;
    }, 2048);
}

} // namespace fabsim::transfer
