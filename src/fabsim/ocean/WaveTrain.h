/// @brief Stokes waves as a Lagrangian map [SS17 Sec. 5.1, eqs. 1-4], in any horizontal
/// direction and phase, in deep or finite water, superposed.
///
/// Conventions (docs/ocean.md, ../shared/reference/ocean-waves.md Sec. 0): z up, still water at
/// z = 0, label l = (x0, y0, h) with h <= 0 the rest depth, phase theta = k (khat . x0) - omega t
/// + phase, so a wave travels along +khat. A label moves to
///     X(l, t) = x0 - sum_i a_i C_i(h) sin(theta_i) khat_i,   Z(l, t) = h + sum_i a_i S_i(h) cos(theta_i),
/// with C = cosh(k(h + d)) / sinh(k d) and S = sinh(k(h + d)) / sinh(k d) over a bed at depth d
/// (both e^{k h} in deep water): eq. (4) of [SS17] with the finite-depth orbits of linear
/// theory [Dean & Dalrymple, Sec. 4]. Above the still surface (h > 0: the air, where Newton's
/// trial labels and a FAB's distance go) C and S continue to first order from h = 0
/// (ocean-waves P9; Phase). omega^2 = g k tanh(k d). The map's time derivative is the
/// material velocity; its inverse (OceanMap::label) gives the label of an Eulerian point, so
/// velocities can be sampled at grid points. Immutable and thread-safe.
#pragma once

#include "fabsim/ocean/OceanMap.h"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace fabsim::ocean {

/// omega(k) for gravity waves over depth d (infinite: deep water), rad/s [ocean-waves Sec. 1.1].
double dispersionOmega(double k, double depth, double g);
/// d omega / d k, with sech^2 evaluated as 1 - tanh^2 so that nothing overflows.
double dispersionSlope(double k, double depth, double g);

/// One wave of the train.
struct StokesWave {
    Vec3d direction{1.0, 0.0, 0.0}; ///< horizontal travel direction (normalised, z ignored)
    double amplitude = 0.0;          ///< a (m): crest height above the label level
    double wavelength = 1.0;         ///< lambda (m)
    double phase = 0.0;              ///< rad, added to k (khat . x0) - omega t
};

/// The steepest a / lambda that [SS17 eq. 2] allows (Michell's limit with a margin).
constexpr double kSteepnessLimit = 0.069;

/// How the waves of a train add up.
/// - `Linear`: the maps' displacements summed, [SS17 eq. 4] as it stands. One wave keeps
///   the volume of its material (det dX/dl is constant in time, ocean-waves Sec. 1.4); several
///   do only to first order: det dX/dl - 1 holds the cross terms -sum_{i<j} k_i a_i k_j a_j
///   (C_i C_j (1 + mu^2) cos th_i cos th_j + 2 mu S_i S_j sin th_i sin th_j), mu = khat_i .
///   khat_j, which change in time (ocean-waves Sec. 2.5).
/// - `VolumeCorrected`: Z also holds dZ = the integral of those terms from the bed (or h = -inf)
///   up to h, so that the column below every label keeps its volume to second order (det
///   dX/dl is constant in time but for O((k a)^3) terms). The simulated water is
///   incompressible: in a window it follows this map, not the linear sum (bench/RESULTS.md,
///   issue #8, "the deep window's error"). Over a bed one wave's own term varies too, as
///   -(k a)^2 cos 2 th / (2 sinh^2(k d)), and is corrected the same way.
enum class Superposition : uint8_t { Linear, VolumeCorrected };

class WaveTrain final : public OceanMap {
public:
    /// `depth` = infinity for deep water. Throws InputError ("waves[i]") when a / lambda
    /// reaches kSteepnessLimit, unless `allowBreaking` (breaking waves exceed it on purpose).
    WaveTrain(std::vector<StokesWave> waves, double depth = std::numeric_limits<double>::infinity(),
              double gravity = 9.81, bool allowBreaking = false, Superposition superposition = Superposition::Linear);

    size_t size() const { return mWaves.size(); }
    double depth() const { return mDepth; }
    double omega(size_t i) const { return mOmega[i]; }
    double wavenumber(size_t i) const { return mK[i]; }
    const StokesWave& wave(size_t i) const { return mWaves[i]; }
    /// Sum of the amplitudes: no point of the surface is further than this from z = 0.
    double amplitudeSum() const { return mAmplitudeSum; }

    void evaluate(const Vec3d& label, double t, Vec3d& x, Mat3d* jacobian) const override;
    Vec3d velocity(const Vec3d& label, double t) const override;
    Mat3d velocityJacobian(const Vec3d& label, double t) const override;
    double maxSpeed(double hMax) const override;
    double displacementBound() const override { return mDisplacementSum + mCorrectionBound; }
    double slopeBound() const override { return mSteepnessSum; }
    /// Each wave's a C(h) and k a C(h) (C >= S bounds both parts of its displacement and the
    /// norm of its Jacobian's part), with the corrections' bounds at h: h = min(high, 0), or,
    /// where low lies under the bed, its mirror above the bed if that is higher (C falls with
    /// depth down to the bed and grows again under it, evenly). Infinite where low lies farther
    /// under the bed than the bed lies deep.
    void boundsBetween(double low, double high, double& displacement, double& slope) const override;
    bool isStill() const override { return mWaves.empty(); }
    double maxWavenumber() const override { return mK.empty() ? 0.0 : *std::max_element(mK.begin(), mK.end()); }

private:
    /// C_i(h) and S_i(h), stable for any k d (and deep water).
    void depthFactors(size_t i, double h, double& c, double& s) const;
    /// visit(i, Phase) for every wave i at label l, time t.
    template <typename Visit>
    void forEachWave(const Vec3d& l, double t, Visit&& visit) const;

    /// One pair of waves' volume correction (VolumeCorrected): dZ = p IC cos th_i cos th_j +
    /// q IS sin th_i sin th_j, with IC and IS the integrals of C_i C_j and S_i S_j from the bed.
    struct Pair {
        uint32_t i, j;
        double p, q;        ///< k_i a_i k_j a_j (1 + mu^2) and k_i a_i k_j a_j 2 mu
        bool sameFrequency; ///< omega_i = omega_j: cos(th_i - th_j) is constant, only cos(th_i + th_j) is corrected
    };
    /// One wave's own correction over a bed (VolumeCorrected): dZ = sigma (h + d) cos 2 th.
    struct Self {
        uint32_t i;
        double sigma; ///< (k a)^2 / (2 sinh^2(k d))
    };
    bool corrected() const { return !mPairs.empty() || !mSelf.empty(); }
    /// Per wave at one label and time: C, S, sin th, cos th (the pairs read them all), and
    /// cb, sb = C and S at min(h, 0). Above the still surface the map continues to first order
    /// from h = 0 (ocean-waves P9: e^{kh} there amplifies short waves and folds the map a
    /// fraction of a wavelength up): C = C(0) + h k S(0), S = S(0) + h k C(0), so dC / dh =
    /// k sb and dS / dh = k cb at every h; under the surface c = cb and s = sb.
    struct Phase {
        double c, s, cb, sb, sn, cs;
    };
    /// Wave i's C, S, cb and sb at h (not sn and cs).
    void continued(size_t i, double h, Phase& f) const;
    /// IC and IS of waves i and j at h <= 0 (from a's and b's cb and sb there), stable for any
    /// k d, and equal wavenumbers.
    void pairIntegrals(size_t i, size_t j, double h, const Phase& a, const Phase& b, double& ic, double& is) const;
    /// Bounds of a pair's |dZ| (lift: |p| IC + |q| IS) and |d dZ / dh| (rate: |p| C C + |q| S S)
    /// at h <= 0 (pairIntegrals' domain), where both are largest over the labels below it.
    void pairBounds(const Pair& pair, double h, double& lift, double& rate) const;
    /// The same from the pair's depth factors at h <= 0 (a and b: its waves' phases, whose cb
    /// and sb are read).
    void pairBounds(const Pair& pair, double h, const Phase& a, const Phase& b, double& lift, double& rate) const;
    /// Adds the corrections' dZ (and d dZ / dl) to x (and the jacobian's last row), their
    /// d dZ / dt (and its gradient) to v (and g), at label l with the waves' phases there.
    void addPairs(const Vec3d& l, const Phase* phases, Vec3d* x, Mat3d* jacobian, Vec3d* v, Mat3d* g) const;
    /// The phases of every wave at (l, t), into `out` (size() entries).
    void phases(const Vec3d& l, double t, Phase* out) const;
    /// add(i, C, S, sin, cos) for every wave at (l, t), then, with the corrections,
    /// pairs(phases of all waves).
    template <typename Add, typename Pairs>
    void accumulate(const Vec3d& l, double t, Add&& add, Pairs&& pairs) const;

    std::vector<StokesWave> mWaves;
    std::vector<Pair> mPairs; ///< empty for Linear and single waves
    std::vector<Self> mSelf;  ///< empty for Linear and deep water
    std::vector<double> mK, mOmega;
    std::vector<double> mBedReflection, mInverseDenominator; ///< e^{-2kd} and 1 / (1 - e^{-2kd})
    std::vector<Vec3d> mDir;
    double mDepth, mAmplitudeSum = 0.0;
    double mDisplacementSum = 0.0; ///< sum of a C(0): a finite depth's horizontal excursion is a coth(k d)
    double mSteepnessSum = 0.0; ///< sum of k a C(0), and the volume correction's slope bound
    double mCorrectionBound = 0.0; ///< bound of |dZ| over the water
};

} // namespace fabsim::ocean
