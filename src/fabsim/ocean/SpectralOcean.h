/// @brief A spectral (Tessendorf) ocean as a Lagrangian map [SS17 Secs. 5.2, 6.2; T01], by FFT on
/// a periodic N x N tile, with depth layers, band-pass and looping.
///
/// Method (../shared/reference/ocean-waves.md Sec. 2): random coefficients h0(k) on the lattice
/// k = 2 pi (n, m) / L, n, m in [-N/2, N/2) (DC and Nyquist row and column zero), with
/// E|h0(k)|^2 = S(k) dk^2 / 2 (Sec. 2.2, so that the mean of eta^2 is sum S dk^2, the variance
/// spectrum's integral: pitfall P4); the travelling pair
///     h(k, t) = h0(k) e^{-i omega t} + conj(h0(-k)) e^{i omega t},
///     g(k, t) = h0(k) e^{-i omega t} - conj(h0(-k)) e^{i omega t}
/// (Mobley's sign, so energy at k travels along +k: P3) and the label fields at depth h (Sec. 2.5)
///     X = x0 + sum (i khat) C h e^{ik.x0},   Z = h + sum S h e^{ik.x0},
///     V = sum omega khat C g e^{ik.x0},     Vz = sum (-i omega) S g e^{ik.x0},
/// C, S = the depth factors of DepthLayers.h (e^{kh} in deep water). A single line
/// h0(k1) = a / 2 is exactly the Gerstner wave of WaveTrain. The d/dh fields are spectral too
/// (dC/dh = k S, dS/dh = k C). Each field is transformed by an unnormalised inverse FFT
/// (FFTW backward, P1) at every depth layer, two real fields per complex transform.
///
/// Between lattice nodes the fields are interpolated by Catmull-Rom bicubic convolution (C1,
/// third order: at most 0.9% of a component's amplitude at 8 nodes per wavelength and 0.1% at 16,
/// measured in TestSpectralOcean); between layers linearly [SS17 Sec. 5.2] or by cubic Hermite.
/// Position, Jacobian, velocity and velocity Jacobian are the interpolant and its exact
/// derivatives, so Newton inversion (OceanMap::label) converges to round-off and the Jacobian
/// equals finite differences of the position.
///
/// Threading: immutable after construction except for a cache of transformed fields, keyed by
/// time (4 to 12 times, as many as fit in 96 MB, the least recently used replaced first;
/// position and velocity fields separately), filled under a mutex on first use; the FFTs of
/// one time run in parallel (TBB, isolated so that a waiting thread never picks up a caller's
/// task), each one by one thread with an FFTW_ESTIMATE plan,
/// so results are identical at any thread count. Random numbers: SplitMix64 of (seed, n, m)
/// (core/Random.h), the same on every machine; normals by Box-Muller through libm.
#pragma once

#include "fabsim/ocean/OceanMap.h"
#include "fabsim/ocean/Spectrum.h"

#include <complex>
#include <memory>
#include <vector>

namespace fabsim::ocean {

/// One lattice mode with a non-zero coefficient: it adds 2 Re(h0 e^{i(k.x0 - omega t)}) to eta at
/// the surface (amplitude 2 |h0|, travelling along +k).
struct SpectralComponent {
    double kx = 0, ky = 0;    ///< rad/m
    std::complex<double> h0;  ///< m
    double omega = 0;         ///< rad/s (quantised when looping)
};

/// The bounds reported by maxSpeed, displacementBound and slopeBound are measured, not
/// rigorous: the largest value on the lattice at the surface over kBoundSamples times (a loop
/// period, else a peak period) times kBoundSafety, capped by the rigorous sum over components.
/// The rigorous sums grow with the number of modes and would make the CFL step needlessly small.
constexpr int kBoundSamples = 8;
constexpr double kBoundSafety = 1.5;
/// The Jacobian criterion for spectra (ocean-waves P8): the smallest eigenvalue J- of the
/// horizontal Jacobian of the surface must stay above 1 - 2 pi * kSteepnessLimit (0.566, the
/// value of one Gerstner wave at a / lambda = 0.069, [SS17 eq. 2]).
double minimumSurfaceJacobian();

class SpectralOcean final : public OceanMap {
public:
    /// The spectrum's realisation. Throws InputError naming the parameter and the fix for bad
    /// parameters (validate()), for a component steeper than a / lambda = 0.069 or a surface
    /// whose J- falls below minimumSurfaceJacobian() (unless allowBreaking).
    explicit SpectralOcean(const SpectrumParams& params);
    /// Given coefficients h0 in FFT storage order (index m N + n, n >= N/2 storing n - N): the
    /// spectrum fields of `params` are ignored, the lattice, depth, loop, band, layers are used.
    SpectralOcean(const SpectrumParams& params, std::vector<std::complex<double>> coefficients);
    ~SpectralOcean() override;
    SpectralOcean(const SpectralOcean&) = delete;
    SpectralOcean& operator=(const SpectralOcean&) = delete;

    const SpectrumParams& params() const;
    int resolution() const;
    double tileSize() const;
    /// Depths of the transformed layers (m, descending from 0) and the tolerance they achieve.
    const std::vector<double>& layers() const;
    double layerTolerance() const;
    /// Expected mean of eta^2 at the surface: the lattice sum of S(k) F(k)^2 W(k) dk^2.
    double expectedVariance() const;
    /// The smallest J- of the surface over the construction's sample times.
    double minSurfaceJacobian() const;
    /// Smallest and largest |k| carried (rad/m).
    double minWavenumber() const;
    double maxWavenumber() const override;
    std::vector<SpectralComponent> components() const;
    /// Transform the fields of time t now (the first call at t does it anyway): for timing.
    void prepare(double t) const;

    void evaluate(const Vec3d& label, double t, Vec3d& x, Mat3d* jacobian) const override;
    Vec3d velocity(const Vec3d& label, double t) const override;
    Mat3d velocityJacobian(const Vec3d& label, double t) const override;
    void velocityAndJacobian(const Vec3d& label, double t, Vec3d& v, Mat3d& g) const override;
    double maxSpeed(double hMax) const override;
    double displacementBound() const override;
    double slopeBound() const override;
    bool isStill() const override;

    struct Impl;

private:
    std::unique_ptr<Impl> mImpl;
};

} // namespace fabsim::ocean
