/// @brief Sub-frame FAB shapes [SS17 Sec. 4.3]: error and cost of the hybrid scheme (advect a
/// downsampled level set, upsample for the active voxels, reinitialise them by level-set
/// interpolation) against full-resolution semi-Lagrangian advection, for level-set sequences
/// of keyframed motions at 24 fps, evaluated at substep times between frames.
///
/// Error: largest and mean |phi - phi_exact| over points within one simulation cell of the
/// exact surface, in simulation cells (frames are sampled at dx / 2). Cost: seconds per
/// evaluation (frames preloaded, so no file reading is timed), 2 threads unless TBB is told otherwise.
#include "fabsim/fab/ShapeSequence.h"
#include "fabsim/io/Vdb.h"

#include <cstdio>
#include <filesystem>

using namespace fabsim;

namespace {

constexpr double kDx = 1.0 / 64, kFps = 24.0;

class Posed final : public Shape {
public:
    Posed(const MovingShape& s, double t) : mShape(s), mState(s.motion.at(t)) {}
    double signedDistance(const Vec3d& x) const override { return mShape.signedDistance(mState, x); }
    Aabb bounds() const override { return mShape.bounds(mState); }

private:
    const MovingShape& mShape;
    RigidState mState;
};

struct Error {
    double worst = 0, sum = 0;
    size_t count = 0;
};

void accumulate(Error& e, const Shape& got, const MovingShape& exact, double t)
{
    const Posed truth(exact, t);
    const Aabb box = truth.bounds().expanded(kDx);
    const double step = 0.5 * kDx;
    for (double z = box.min[2]; z <= box.max[2]; z += step)
        for (double y = box.min[1]; y <= box.max[1]; y += step)
            for (double x = box.min[0]; x <= box.max[0]; x += step) {
                const double d = truth.signedDistance({x, y, z});
                if (std::abs(d) >= kDx) continue;
                const double err = std::abs(got.signedDistance({x, y, z}) - d) / kDx;
                e.worst = std::max(e.worst, err);
                e.sum += err;
                ++e.count;
            }
}

void run(const char* name, const MovingShape& shape, double duration)
{
    const auto dir = std::filesystem::temp_directory_path() / "fabsim_subframe_bench";
    std::filesystem::create_directories(dir);
    const int frames = int(std::lround(duration * kFps)) + 1;
    std::vector<std::shared_ptr<const SampledSdf>> sdfs;
    for (int f = 0; f < frames; ++f) { // through real VDB files, as a user's sequence would come
        const Posed posed(shape, f / kFps);
        const auto file = dir / "frame.vdb";
        io::writeLevelSetVdb(file, posed, posed.bounds().expanded(4 * 0.5 * kDx), 0.5 * kDx);
        sdfs.push_back(io::loadLevelSetVdb(file, "", 6 * kDx));
    }
    const Vec3i n = sdfs[0]->values().size();
    std::printf("%s: %d frames of %dx%dx%d voxels (voxel dx/2, dx = 1/64 m)\n", name, frames, n[0], n[1], n[2]);
    struct Method {
        const char* label;
        fab::SubframeMethod method;
        int downsample;
    };
    for (const Method& m : {Method{"full-resolution advection", fab::SubframeMethod::FullAdvection, 1},
                            Method{"hybrid, downsample 2     ", fab::SubframeMethod::Hybrid, 2},
                            Method{"hybrid, downsample 4     ", fab::SubframeMethod::Hybrid, 4}}) {
        fab::ShapeSequenceSettings settings;
        settings.fps = kFps;
        settings.frameCount = frames;
        settings.method = m.method;
        settings.downsample = m.downsample;
        settings.activeWidth = 4 * kDx;
        const fab::ShapeSequence sequence([&](int i) { return sdfs[size_t(i)]; }, settings);
        Error error;
        double seconds = 0;
        size_t advected = 0, active = 0;
        int evaluations = 0;
        for (int f = 0; f + 1 < frames; ++f)
            for (double s : {0.25, 0.5, 0.75}) {
                const double t = (f + s) / kFps;
                fab::SubframeStats stats;
                const auto sdf = sequence.evaluate(t, m.method, &stats);
                seconds += stats.seconds;
                advected += stats.advected;
                active += stats.active;
                ++evaluations;
                accumulate(error, *sdf, shape, t);
            }
        std::printf("  %s: %7.1f ms per substep shape, %9zu voxels advected, %8zu interpolated; "
                    "surface error worst %.3f, mean %.4f cells\n",
                    m.label, 1e3 * seconds / evaluations, advected / size_t(evaluations), active / size_t(evaluations),
                    error.worst, error.sum / double(error.count));
    }
}

} // namespace

int main()
{
    run("accelerating sphere (r = 0.3 m, up to 1.7 m/s = 4.6 cells per frame)",
        {makeSphere({0.5, 0.5, 0.5}, 0.3),
         RigidMotion({Keyframe{0.0, {0, 0, 0}, Quat()}, Keyframe{0.25, {0.25, 0, 0}, Quat()},
                      Keyframe{0.5, {0.35, 0.4, 0.1}, Quat()}},
                     Vec3d(0.0))},
        0.5);
    run("spinning slab (0.6 x 0.3 x 0.3 m, 90 deg/s, corners 1.2 cells per frame)",
        {makeBox({0.2, 0.35, 0.35}, {0.8, 0.65, 0.65}),
         RigidMotion({Keyframe{0.0, {0, 0, 0}, Quat()}, Keyframe{0.5, {0, 0, 0}, Quat::fromAxisAngle({0, 0, 1}, 0.25 * kPi)}},
                     Vec3d(0.5, 0.5, 0.5))},
        0.5);
    return 0;
}
