/// @brief Level-set sequences at substep times: the hybrid scheme of [SS17 Sec. 4.3].
#include "fabsim/fab/ShapeSequence.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/fab/FrameCache.h"

#include <chrono>
#include <cmath>
#include <sstream>

namespace fabsim::fab {

namespace {

/// A dense node grid being built: values at origin + h * (i, j, k), sampled like SampledSdf.
struct NodeGrid {
    Array3<float> values;
    Vec3d origin;
    double h = 0.0;

    Vec3d node(int i, int j, int k) const { return origin + Vec3d(i, j, k) * h; }
    double sample(const Vec3d& x) const { return SampledSdf::sample(values, origin, h, x); }
};

/// Node grid covering both frames' sample boxes at spacing h, on frame a's lattice.
NodeGrid coveringGrid(const SampledSdf& a, const SampledSdf& b, double h)
{
    const Aabb box = a.sampleBox().united(b.sampleBox());
    const Vec3d &lo = box.min, &hi = box.max;
    NodeGrid g;
    g.h = h;
    Vec3i n;
    for (int c = 0; c < 3; ++c) {
        const double first = std::floor((lo[c] - a.origin()[c]) / h + 1e-9);
        g.origin[c] = a.origin()[c] + first * h;
        n[c] = int(std::ceil((hi[c] - g.origin[c]) / h - 1e-9)) + 1;
    }
    g.values.resize(n);
    return g;
}

template <typename Fn>
void forEachNode(const Vec3i& n, Fn&& fn)
{
    parallelForLayers(n[2], [&](int k) {
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) fn(i, j, k);
    });
}

/// g <- frame a at g's nodes; direct reads where g's lattice is a's (every `stride`-th node).
void sampleFrame(const SampledSdf& a, NodeGrid& g)
{
    const double ratio = g.h / a.voxelSize();
    const int stride = int(std::lround(ratio));
    const bool aligned = std::abs(ratio - stride) < 1e-9;
    Vec3i offset;
    for (int c = 0; c < 3; ++c) offset[c] = int(std::lround((g.origin[c] - a.origin()[c]) / a.voxelSize()));
    const Array3<float>& av = a.values();
    forEachNode(g.values.size(), [&](int i, int j, int k) {
        const Vec3i ia = offset + Vec3i(i, j, k) * stride;
        g.values(i, j, k) = aligned && av.inBounds(ia[0], ia[1], ia[2]) ? av(ia[0], ia[1], ia[2])
                                                                         : float(a.signedDistance(g.node(i, j, k)));
    });
}

/// Narrow-band semi-Lagrangian advection of `g` by the interval velocity over tau (RK2
/// backtrace), in as many substeps as keep each within 1.5 voxels. Nodes at least `band` from
/// the surface keep their value: the surface cannot reach them within tau. Returns the number
/// of voxel updates.
size_t advect(NodeGrid& g, const SampledSdf& a, const SampledSdf& b, double dT, double speed, double tau, double band)
{
    const int substeps = std::max(1, int(std::ceil(speed * tau / (1.5 * g.h))));
    const double delta = tau / substeps;
    NodeGrid next = g;
    std::vector<size_t> updates(size_t(g.values.size()[2]), 0);
    for (int step = 0; step < substeps; ++step) {
        forEachNode(g.values.size(), [&](int i, int j, int k) {
            const float current = g.values(i, j, k);
            if (std::abs(current) >= band) {
                next.values(i, j, k) = current;
                return;
            }
            ++updates[size_t(k)];
            const Vec3d x = g.node(i, j, k);
            const Vec3d mid = x - levelSetVelocity(a, b, dT, x) * (0.5 * delta);
            next.values(i, j, k) = float(g.sample(x - levelSetVelocity(a, b, dT, mid) * delta));
        });
        std::swap(g.values, next.values);
    }
    size_t total = 0;
    for (size_t n : updates) total += n;
    return total;
}

class SequenceSnapshot final : public BoundaryField {
public:
    SequenceSnapshot(std::shared_ptr<const SampledSdf> sdf, std::shared_ptr<const SampledSdf> a,
                     std::shared_ptr<const SampledSdf> b, double dT, double speed)
        : mSdf(std::move(sdf)), mA(std::move(a)), mB(std::move(b)), mDt(dT), mSpeed(speed)
    {
    }
    double signedDistance(const Vec3d& x) const override { return mSdf->signedDistance(x); }
    Vec3d velocity(const Vec3d& x) const override { return levelSetVelocity(*mA, *mB, mDt, x); }
    Aabb bounds() const override { return mSdf->bounds(); }
    double maxSpeed(const Aabb&) const override { return mSpeed; }

private:
    std::shared_ptr<const SampledSdf> mSdf, mA, mB;
    double mDt, mSpeed;
};

/// The shape at t = t_n + s dT by the level-set interpolation of step 3 of the hybrid scheme,
/// evaluated per query point without building a grid (valid near the surface, where V is).
class InterpolatedSnapshot final : public BoundaryField {
public:
    InterpolatedSnapshot(std::shared_ptr<const SampledSdf> a, std::shared_ptr<const SampledSdf> b, double s, double dT,
                         double speed)
        : mA(std::move(a)), mB(std::move(b)), mS(s), mDt(dT), mSpeed(speed)
    {
    }
    double signedDistance(const Vec3d& x) const override
    {
        const Vec3d v = levelSetVelocity(*mA, *mB, mDt, x);
        const double tau = mS * mDt;
        return (1.0 - mS) * mA->signedDistance(x - v * tau) + mS * mB->signedDistance(x + v * (mDt - tau));
    }
    Vec3d velocity(const Vec3d& x) const override { return levelSetVelocity(*mA, *mB, mDt, x); }
    Aabb bounds() const override { return mA->bounds().united(mB->bounds()); }
    double maxSpeed(const Aabb&) const override { return mSpeed; }

private:
    std::shared_ptr<const SampledSdf> mA, mB;
    double mS, mDt, mSpeed;
};

} // namespace

Vec3d levelSetVelocity(const SampledSdf& a, const SampledSdf& b, double dT, const Vec3d& x)
{
    const double h = a.voxelSize();
    Vec3d grad;
    for (int c = 0; c < 3; ++c) {
        Vec3d lo = x, hi = x;
        lo[c] -= h;
        hi[c] += h;
        grad[c] = a.signedDistance(hi) + b.signedDistance(hi) - a.signedDistance(lo) - b.signedDistance(lo);
    }
    const double norm = length(grad);
    if (norm < 1e-12) return Vec3d(0.0);
    return grad * (-(b.signedDistance(x) - a.signedDistance(x)) / (dT * norm));
}

ShapeSequence::ShapeSequence(FrameLoader loader, ShapeSequenceSettings settings)
    : mLoader(std::move(loader)), mSettings(settings)
{
    if (mSettings.frameCount < 1 || !(mSettings.fps > 0.0) || mSettings.downsample < 1)
        throw InternalError("ShapeSequence: frameCount >= 1, fps > 0 and downsample >= 1 required");
    frame(0); // the first frame fixes the voxel size and fails early on bad input
}

std::shared_ptr<const SampledSdf> ShapeSequence::frame(int index) const
{
    // Called with mMutex held.
    if (auto it = mFrames.find(index); it != mFrames.end()) return it->second;
    std::shared_ptr<const SampledSdf> sdf = mLoader(index);
    if (!mFrames.empty()) {
        const double h0 = mFrames.begin()->second->voxelSize();
        if (std::abs(sdf->voxelSize() - h0) > 1e-6 * h0) {
            std::ostringstream s;
            s << "frame " << index << " has voxel size " << sdf->voxelSize() << " m but earlier frames " << h0
              << " m; export every frame of the sequence at the same voxel size";
            throw InputError(mSettings.source, s.str());
        }
    }
    detail::evictFarthest(mFrames, index, 3); // keep the frames nearest to the one asked for
    mFrames.emplace(index, sdf);
    return sdf;
}

double ShapeSequence::intervalMaxSpeed(int n, const SampledSdf& a, const SampledSdf& b) const
{
    if (auto it = mIntervalSpeed.find(n); it != mIntervalSpeed.end()) return it->second;
    // |V| = |phi_{n+1} - phi_n| * fps near either surface (farther out V is irrelevant and the
    // frames' values are clamped at their band).
    const double near = 2.0 * a.voxelSize();
    const auto maxOver = [&](const SampledSdf& grid) {
        const Array3<float>& v = grid.values();
        return parallelMax<double>(0, v.count(), 0.0, [&](size_t m) {
            const Vec3i ijk = v.coordinates(m);
            const Vec3d x = grid.origin() + Vec3d(ijk[0], ijk[1], ijk[2]) * grid.voxelSize();
            const double pa = a.signedDistance(x), pb = b.signedDistance(x);
            return std::min(std::abs(pa), std::abs(pb)) < near ? std::abs(pb - pa) : 0.0;
        });
    };
    const double speed = std::max(maxOver(a), maxOver(b)) * mSettings.fps * 1.05;
    mIntervalSpeed.emplace(n, speed);
    return speed;
}

ShapeSequence::Interval ShapeSequence::interval(double t) const
{
    std::lock_guard<std::mutex> lock(mMutex);
    const double u = (t - mSettings.startTime) * mSettings.fps;
    const int last = mSettings.frameCount - 1;
    Interval iv;
    if (last == 0 || u <= 0.0 || u >= double(last)) {
        iv.a = iv.b = frame(last == 0 || u <= 0.0 ? 0 : last);
        return iv;
    }
    const int n = std::min(int(std::floor(u)), last - 1);
    iv.a = frame(n);
    iv.b = frame(n + 1);
    iv.s = u - n;
    iv.maxSpeed = intervalMaxSpeed(n, *iv.a, *iv.b);
    return iv;
}

Vec3d ShapeSequence::velocity(const Vec3d& x, double t) const
{
    const Interval iv = interval(t);
    return iv.a == iv.b ? Vec3d(0.0) : levelSetVelocity(*iv.a, *iv.b, 1.0 / mSettings.fps, x);
}

std::shared_ptr<const SampledSdf> ShapeSequence::evaluate(double t, SubframeMethod method, SubframeStats* stats) const
{
    const auto start = std::chrono::steady_clock::now();
    const Interval iv = interval(t);
    if (iv.a == iv.b || iv.s == 0.0) return iv.a;
    const SampledSdf& a = *iv.a;
    const SampledSdf& b = *iv.b;
    const double dT = 1.0 / mSettings.fps, tau = iv.s * dT;
    const double h = a.voxelSize();
    SubframeStats local;

    // Values farther than `width` from the surface only need the right sign; the surface moves at
    // most maxSpeed tau, so only nodes within width + that (+ a voxel) are advected.
    const double width = mSettings.activeWidth > 0.0 ? mSettings.activeWidth : 4.0 * h;
    const double reach = width + iv.maxSpeed * tau;
    NodeGrid fine = coveringGrid(a, b, h);
    if (method == SubframeMethod::FullAdvection) {
        sampleFrame(a, fine);
        local.advected = advect(fine, a, b, dT, iv.maxSpeed, tau, reach + h);
    } else {
        // 1. Downsample phi_n and advect it: cheap, and its zero level is where the surface is at t.
        const double H = h * mSettings.downsample;
        NodeGrid coarse = coveringGrid(a, b, H);
        sampleFrame(a, coarse);
        local.advected = advect(coarse, a, b, dT, iv.maxSpeed, tau, reach + 2.0 * H);
        // 2. Upsample for the active set; 3. reinitialise it by interpolating the two frames along V.
        std::vector<size_t> activePerLayer(size_t(fine.values.size()[2]), 0);
        const Vec3i nc = coarse.values.size();
        forEachNode(fine.values.size(), [&](int i, int j, int k) {
            const Vec3d x = fine.node(i, j, k);
            // Far from the coarse surface the nearest coarse value is all that is needed.
            const Vec3d g = (x - coarse.origin) / H;
            const Vec3i near(std::clamp(int(std::lround(g[0])), 0, nc[0] - 1), std::clamp(int(std::lround(g[1])), 0, nc[1] - 1),
                             std::clamp(int(std::lround(g[2])), 0, nc[2] - 1));
            const float nearest = coarse.values(near[0], near[1], near[2]);
            if (std::abs(nearest) >= width + 1.8 * H) {
                fine.values(i, j, k) = nearest;
                return;
            }
            const double up = coarse.sample(x);
            if (std::abs(up) >= width) {
                fine.values(i, j, k) = float(up);
                return;
            }
            ++activePerLayer[size_t(k)];
            const Vec3d v = levelSetVelocity(a, b, dT, x);
            fine.values(i, j, k) = float((1.0 - iv.s) * a.signedDistance(x - v * tau) +
                                         iv.s * b.signedDistance(x + v * (dT - tau)));
        });
        for (size_t n : activePerLayer) local.active += n;
    }
    auto sdf = std::make_shared<SampledSdf>(std::move(fine.values), fine.origin, h);
    local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (stats) *stats = local;
    return sdf;
}

BoundaryPtr ShapeSequence::sampleAt(double t) const
{
    const Interval iv = interval(t);
    if (iv.a == iv.b || iv.s == 0.0) return at(t);
    return std::make_shared<InterpolatedSnapshot>(iv.a, iv.b, iv.s, 1.0 / mSettings.fps, iv.maxSpeed);
}

BoundaryPtr ShapeSequence::at(double t) const
{
    {
        std::lock_guard<std::mutex> lock(mMutex);
        for (const auto& [time, shape] : mRecent)
            if (time == t) return shape;
    }
    const Interval iv = interval(t);
    auto snapshot = std::make_shared<SequenceSnapshot>(evaluate(t, mSettings.method), iv.a, iv.b,
                                                       1.0 / mSettings.fps, iv.maxSpeed);
    std::lock_guard<std::mutex> lock(mMutex);
    if (mRecent.size() >= 4) mRecent.erase(mRecent.begin());
    mRecent.emplace_back(t, snapshot);
    return snapshot;
}

} // namespace fabsim::fab
