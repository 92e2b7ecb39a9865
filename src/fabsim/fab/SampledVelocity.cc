/// @brief Velocity volumes, particle rasterisation and nearest-neighbour extension [SS17 Sec. 4.4].
#include "fabsim/fab/SampledVelocity.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/fab/FrameCache.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <map>
#include <mutex>

namespace fabsim::fab {

void extendNearest(VectorSamples& s)
{
    const Array3<uint8_t>& known = s.known;
    const Vec3i n = known.size();
    constexpr size_t kNone = ~size_t(0);
    std::vector<size_t> source(known.count(), kNone), front, next;
    for (size_t m = 0; m < known.count(); ++m)
        if (known[m]) {
            source[m] = m;
            front.push_back(m);
        }
    if (front.empty()) throw InputError("", "the velocity field holds no data to extend");
    if (front.size() == known.count()) return;
    const auto distance2 = [&](size_t a, size_t b) {
        const Vec3i pa = known.coordinates(a), pb = known.coordinates(b);
        const Vec3i d = pa - pb;
        return double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2];
    };
    const Vec3<size_t> stride = known.strides();
    while (!front.empty()) {
        next.clear();
        for (size_t m : front) {
            const Vec3i p = known.coordinates(m);
            for (int a = 0; a < 3; ++a)
                for (int sign = -1; sign <= 1; sign += 2) {
                    const int q = p[a] + sign;
                    if (q < 0 || q >= n[a]) continue;
                    const size_t nb = sign < 0 ? m - stride[a] : m + stride[a];
                    if (known[nb]) continue;
                    if (source[nb] == kNone) next.push_back(nb);
                    if (source[nb] == kNone || distance2(nb, source[m]) < distance2(nb, source[nb])) source[nb] = source[m];
                }
        }
        // Nodes reached in this wave are final once all their same-wave candidates are seen.
        for (size_t m : next) s.known[m] = 2;
        front.swap(next);
    }
    // The 6-neighbour wavefront can hand a node a source up to ~1 cell farther than the nearest;
    // forward and backward raster passes over all 26 neighbours' sources repair most of that
    // (as in Danielsson's sequential vector distance transform).
    for (int pass = 0; pass < 4; ++pass) {
        const bool forward = pass % 2 == 0;
        for (size_t step = 0; step < known.count(); ++step) {
            const size_t m = forward ? step : known.count() - 1 - step;
            if (known[m] == 1) continue;
            const Vec3i p = known.coordinates(m);
            double best = distance2(m, source[m]);
            for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const Vec3i q = p + Vec3i(dx, dy, dz);
                        if (!known.inBounds(q[0], q[1], q[2])) continue;
                        const size_t candidate = source[known.index(q[0], q[1], q[2])];
                        const double d = distance2(m, candidate);
                        if (d < best) {
                            best = d;
                            source[m] = candidate;
                        }
                    }
        }
    }
    for (size_t m = 0; m < known.count(); ++m) {
        s.values[m] = s.values[source[m]];
        s.known[m] = 1;
    }
}

VectorSamples rasterizeVelocities(const std::vector<Vec3d>& positions, const std::vector<Vec3d>& velocities, double h,
                                  double padding, const std::string& source)
{
    if (positions.empty()) throw InputError(source, "no particles to take the material velocity from");
    if (positions.size() != velocities.size()) throw InternalError("rasterizeVelocities: positions and velocities differ in size");
    Aabb box;
    for (const Vec3d& x : positions) box = box.united({x, x});
    box = box.expanded(padding + h);
    VectorSamples s;
    s.h = h;
    s.origin = box.min;
    Vec3i n;
    for (int a = 0; a < 3; ++a) n[a] = int(std::ceil((box.max[a] - box.min[a]) / h)) + 1;
    if (double(n[0]) * n[1] * n[2] > 512.0 * 512 * 512)
        throw InputError(source, "the particles span more than 512^3 cells of the velocity grid; use a larger voxel_size");
    s.values.resize(n, Vec3d(0.0));
    s.known.resize(n, 0);
    Array3<double> weight(n, 0.0);
    for (size_t p = 0; p < positions.size(); ++p) {
        const Vec3d g = (positions[p] - s.origin) / h;
        const Vec3i base(int(std::floor(g[0])), int(std::floor(g[1])), int(std::floor(g[2])));
        const Vec3d f = g - Vec3d(base[0], base[1], base[2]);
        for (int c = 0; c < 8; ++c) {
            const Vec3i ijk = base + Vec3i(c & 1, (c >> 1) & 1, (c >> 2) & 1);
            const double w = ((c & 1) ? f[0] : 1 - f[0]) * ((c & 2) ? f[1] : 1 - f[1]) * ((c & 4) ? f[2] : 1 - f[2]);
            weight(ijk[0], ijk[1], ijk[2]) += w;
            s.values(ijk[0], ijk[1], ijk[2]) += velocities[p] * w;
        }
    }
    for (size_t m = 0; m < weight.count(); ++m)
        if (weight[m] > 1e-3) {
            s.values[m] = s.values[m] / weight[m];
            s.known[m] = 1;
        } else {
            s.values[m] = Vec3d(0.0);
        }
    extendNearest(s);
    return s;
}

namespace {

double maxMagnitude(const VectorSamples& s)
{
    return parallelMax<double>(0, s.values.count(), 0.0, [&](size_t m) { return length(s.values[m]); });
}

class SampledVelocity final : public MaterialVelocity {
public:
    explicit SampledVelocity(VectorSamples s) : mSamples(std::move(s)), mMax(maxMagnitude(mSamples)) {}
    Vec3d velocity(const Vec3d& x, double) const override { return mSamples.sample(x); }
    double maxSpeed(const Aabb&, double) const override { return mMax; }
    bool isSteady() const override { return true; }

private:
    VectorSamples mSamples;
    double mMax;
};

struct VelocityFrame {
    VectorSamples samples;
    double maxSpeed = 0.0;
};
using FramePtr = std::shared_ptr<const VelocityFrame>;

/// Frames are shared between threads through a mutex-guarded map; each thread keeps the pair it
/// used last (keyed by a per-sequence id), so the per-sample path takes no lock.
class VelocitySequence final : public MaterialVelocity {
public:
    VelocitySequence(VelocityFrameLoader loader, double start, double fps, int count)
        : mLoader(std::move(loader)), mStart(start), mFps(fps), mCount(count), mId(nextId())
    {
        std::lock_guard<std::mutex> lock(mMutex);
        frame(0);
    }

    Vec3d velocity(const Vec3d& x, double t) const override
    {
        const Pair& p = pair(t);
        const double s = blend(t, p.n);
        const Vec3d a = p.a->samples.sample(x);
        return s == 0.0 ? a : a + (p.b->samples.sample(x) - a) * s;
    }
    double maxSpeed(const Aabb&, double t) const override
    {
        const Pair& p = pair(t);
        return std::max(p.a->maxSpeed, p.b->maxSpeed);
    }

private:
    struct Pair {
        uint64_t owner = 0;
        int n = -1;
        FramePtr a, b;
    };

    static uint64_t nextId()
    {
        static std::atomic<uint64_t> id{1};
        return id++;
    }
    int interval(double t) const
    {
        const double u = (t - mStart) * mFps;
        if (mCount < 2 || u <= 0.0) return 0;
        return std::min(int(std::floor(u)), mCount - 2);
    }
    double blend(double t, int n) const
    {
        if (mCount < 2) return 0.0;
        return std::clamp((t - mStart) * mFps - n, 0.0, 1.0);
    }
    const Pair& pair(double t) const
    {
        thread_local std::array<Pair, 4> cache;
        thread_local size_t victim = 0;
        const int n = interval(t);
        for (const Pair& p : cache)
            if (p.owner == mId && p.n == n) return p;
        Pair fresh{mId, n, nullptr, nullptr};
        {
            std::lock_guard<std::mutex> lock(mMutex);
            fresh.a = frame(n);
            fresh.b = mCount < 2 ? fresh.a : frame(n + 1);
        }
        Pair& slot = cache[victim++ % cache.size()];
        slot = std::move(fresh);
        return slot;
    }
    FramePtr frame(int index) const // mMutex held
    {
        if (auto it = mFrames.find(index); it != mFrames.end()) return it->second;
        VectorSamples s = mLoader(index);
        if (std::find(s.known.data(), s.known.data() + s.known.count(), uint8_t(0)) != s.known.data() + s.known.count())
            extendNearest(s);
        auto f = std::make_shared<VelocityFrame>();
        f->maxSpeed = maxMagnitude(s);
        f->samples = std::move(s);
        detail::evictFarthest(mFrames, index, 4);
        mFrames.emplace(index, f);
        return f;
    }

    VelocityFrameLoader mLoader;
    double mStart, mFps;
    int mCount;
    uint64_t mId;
    mutable std::mutex mMutex;
    mutable std::map<int, FramePtr> mFrames;
};

} // namespace

MaterialVelocityPtr makeSampledVelocity(VectorSamples samples)
{
    if (std::find(samples.known.data(), samples.known.data() + samples.known.count(), uint8_t(0)) !=
        samples.known.data() + samples.known.count())
        extendNearest(samples);
    return std::make_shared<SampledVelocity>(std::move(samples));
}

MaterialVelocityPtr makeVelocitySequence(VelocityFrameLoader loader, double startTime, double fps, int frameCount)
{
    if (frameCount < 1 || !(fps > 0.0)) throw InternalError("makeVelocitySequence: frameCount >= 1 and fps > 0 required");
    return std::make_shared<VelocitySequence>(std::move(loader), startTime, fps, frameCount);
}

} // namespace fabsim::fab
