/// @brief A FAB shape given as one level set per animation frame, at any substep time [SS17 Sec. 4.3].
///
/// Frame n holds phi_n at time t_n = startTime + n / fps. Between frames the shape velocity is
/// the finite-difference normal velocity of the two level sets,
///     V(x) = -(phi_{n+1}(x) - phi_n(x)) * fps * N(x),   N = grad(phi_n + phi_{n+1}) / |.|,
/// the velocity that moves phi_n's zero level onto phi_{n+1}'s (level sets only see the normal
/// component; the tangential part of a rigid motion is invisible to them).
///
/// The shape at a substep time t = t_n + s / fps comes from the paper's hybrid scheme:
///  1. downsample phi_n by `downsample` and advect it by V over s / fps (semi-Lagrangian, RK2);
///  2. upsample the result: the fine voxels within `activeWidth` of its zero level are active;
///  3. reinitialise the active voxels by level-set interpolation between the two frames along V,
///         phi(x, t) = (1 - s) phi_n(x - s dT V(x)) + s phi_{n+1}(x + (1 - s) dT V(x)),  dT = 1 / fps,
///     which is exact for a translation and keeps the frames' own resolution of detail.
/// `SubframeMethod::FullAdvection` advects phi_n at full resolution instead (the reference the
/// benchmark compares against). Both advect a narrow band only (the nodes the surface can reach
/// within the substep, plus the active width), as a VDB would. Outside [first, last] frame the
/// shape holds still.
///
/// Frames are loaded on demand through a `FrameLoader` (only two or three stay in memory) and
/// must all have the same voxel size. Units: metres, seconds. Thread-safe; `at` caches the
/// last few substep shapes, because one time step asks for the same times several times.
#pragma once

#include "fabsim/core/Shape.h"
#include "fabsim/fab/FabShape.h"

#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace fabsim::fab {

enum class SubframeMethod {
    Hybrid,        ///< SS17 Sec. 4.3: coarse advection for the active set, interpolation for values
    FullAdvection, ///< semi-Lagrangian advection of the whole frame at full resolution
};

struct ShapeSequenceSettings {
    double startTime = 0.0; ///< s, time of the sequence's first frame
    double fps = 24.0;
    int frameCount = 1;
    SubframeMethod method = SubframeMethod::Hybrid;
    int downsample = 2;       ///< hybrid: coarse voxel = downsample x frame voxel
    double activeWidth = 0.0; ///< m; voxels within this of the surface get interpolated values
    std::string source;       ///< names the sequence in error messages (its JSON path)
};

/// What one substep shape cost (for the benchmark and the run statistics).
struct SubframeStats {
    size_t advected = 0; ///< voxels advected (coarse ones for the hybrid scheme)
    size_t active = 0;   ///< fine voxels reinitialised by interpolation
    double seconds = 0.0;
};

/// Frame `index` (0-based within the sequence) as a sampled signed distance. Throws InputError.
using FrameLoader = std::function<std::shared_ptr<const SampledSdf>(int index)>;

class ShapeSequence final : public FabShape {
public:
    ShapeSequence(FrameLoader loader, ShapeSequenceSettings settings);

    BoundaryPtr at(double t) const override;
    /// Step 3 of the scheme alone, per query point (no grid is built).
    BoundaryPtr sampleAt(double t) const override;
    Vec3d velocity(const Vec3d& x, double t) const override;
    bool isStatic() const override { return mSettings.frameCount < 2; }

    /// The shape at t by `method`, uncached.
    std::shared_ptr<const SampledSdf> evaluate(double t, SubframeMethod method, SubframeStats* stats = nullptr) const;

private:
    struct Interval {
        std::shared_ptr<const SampledSdf> a, b; ///< phi_n, phi_{n+1} (b == a when holding still)
        double s = 0.0;                         ///< position in the interval, 0..1
        double maxSpeed = 0.0;
    };
    Interval interval(double t) const;
    std::shared_ptr<const SampledSdf> frame(int index) const;
    double intervalMaxSpeed(int n, const SampledSdf& a, const SampledSdf& b) const;

    FrameLoader mLoader;
    ShapeSequenceSettings mSettings;
    mutable std::mutex mMutex;
    mutable std::map<int, std::shared_ptr<const SampledSdf>> mFrames; ///< a few loaded frames
    mutable std::map<int, double> mIntervalSpeed;                     ///< per interval n -> n + 1
    mutable std::vector<std::pair<double, BoundaryPtr>> mRecent;      ///< last substep shapes
};

/// The finite-difference normal velocity between two level sets dT apart (see above).
Vec3d levelSetVelocity(const SampledSdf& a, const SampledSdf& b, double dT, const Vec3d& x);

} // namespace fabsim::fab
