/// @brief The spectral ocean: coefficients, depth layers, FFTs per time, interpolation.
///
/// The only file with FFTW (STYLE.md): the planner is not thread-safe, so plans are made and
/// destroyed under one process-wide mutex; execution with fftw_execute_dft on other arrays of
/// the same alignment (fftw_alloc_complex) is thread-safe.
#include "fabsim/ocean/SpectralOcean.h"

#include "fabsim/ocean/EvaluationTimer.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Random.h"
#include "fabsim/ocean/DepthLayers.h"
#include "fabsim/ocean/WaveTrain.h"

#include <fftw3.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <utility>

namespace fabsim::ocean {

namespace {

using Complex = std::complex<double>;

std::mutex& plannerMutex()
{
    static std::mutex m;
    return m;
}

/// Fields per lattice node and layer, in transform pairs: the three displacement (velocity)
/// components, then d/dh of the vertical, then d/dh of the two horizontal ones.
constexpr int kFields = 6;
constexpr int kValueField[3] = {0, 1, 2};
constexpr int kDepthField[3] = {4, 5, 3};
/// Transformed times kept per group: as many as fit in kCacheBytes, from 4 to 12. A static or
/// moving window asks one new time per step (counted), but a material set update whose
/// candidates start in the air follows each through the flux sub-steps' midpoint rule, t + m
/// dt / 8 for m = 0..7 with the default 4, besides t + dt and t = 0 for displacements: ten
/// times in a cycle, which a least-recently-used cache of fewer recomputes on every call (a
/// cache of 3 once made the JONSWAP window 220 s per frame instead of a fraction of a second).
/// More costs memory and time: with 32 times of 5 MB, each of the first 32 steps allocated its
/// times afresh, zeroed and page-faulted in (a fifth of the tiled window's step), and held
/// 700 MB; once the cache is full the allocator reuses a dropped time's memory
/// (bench/RESULTS.md, issue #8).
constexpr size_t kCacheBytes = size_t(96) << 20;
constexpr size_t kMinCachedTimes = 4, kMaxCachedTimes = 12;
enum Group { kPosition = 0, kVelocity = 1 };

/// Catmull-Rom (Keys, a = -1/2) weights of the nodes at offsets -1..2 and their derivatives.
inline void cubicWeights(double t, double w[4], double d[4])
{
    const double t2 = t * t, t3 = t2 * t;
    w[0] = -0.5 * t3 + t2 - 0.5 * t;
    w[1] = 1.5 * t3 - 2.5 * t2 + 1.0;
    w[2] = -1.5 * t3 + 2.0 * t2 + 0.5 * t;
    w[3] = 0.5 * t3 - 0.5 * t2;
    d[0] = -1.5 * t2 + 2.0 * t - 0.5;
    d[1] = 4.5 * t2 - 5.0 * t;
    d[2] = -4.5 * t2 + 4.0 * t + 0.5;
    d[3] = 1.5 * t2 - t;
}

/// Interpolated fields of one layer at one horizontal point: values and d/dx0, d/dy0.
struct LayerSample {
    double v[kFields], dx[kFields], dy[kFields];
};

std::string number(double v)
{
    char text[64];
    std::snprintf(text, sizeof(text), "%.4g", v);
    return text;
}

} // namespace

double minimumSurfaceJacobian() { return 1.0 - 2.0 * kPi * kSteepnessLimit; }

struct SpectralOcean::Impl {
    SpectrumParams p;
    int n = 0;
    double length = 0, dk = 0, cell = 0;
    bool deep = true;
    std::vector<double> kx, ky, k, omega; // per mode, FFT storage order
    std::vector<Complex> h0;
    std::vector<int> partner;             // index of -k
    DepthLayers layers;
    std::vector<std::vector<double>> layerC, layerS; // depth factors per layer and mode
    double kMin = 0, kMax = 0, variance = 0;
    double minJacobian = 1, surfaceSpeed = 0, surfaceDisplacement = 0, surfaceSlope = 0;
    double sumSpeed = 0, sumDisplacement = 0, sumSlope = 0; // rigorous sums
    bool still = true;
    fftw_plan plan = nullptr;

    struct Entry {
        double t = 0;
        uint64_t lastUse = 0;
        std::shared_ptr<const std::vector<double>> data;
    };
    mutable std::mutex cacheMutex;
    mutable std::vector<Entry> cache[2]; ///< least recently used replaced first
    mutable uint64_t uses = 0;
    /// This ocean's identity in the threads' hints (an address could be reused by a later ocean).
    const uint64_t serial = nextSerial();

    static uint64_t nextSerial()
    {
        static std::atomic<uint64_t> counter{0};
        return ++counter;
    }

    ~Impl()
    {
        if (!plan) return;
        std::lock_guard<std::mutex> lock(plannerMutex());
        fftw_destroy_plan(plan);
    }

    void setUp(const SpectrumParams& params, std::vector<Complex> given);
    void checkSteepness() const;
    void measureSurface(bool check);
    void timePair(double t, std::vector<Complex>& h, std::vector<Complex>& g) const;
    /// Inverse 2D FFT of `spectrum` in place (unnormalised, FFTW backward): the rows by one
    /// FFTW_ESTIMATE plan of n length-n transforms, a transpose, the rows again, a transpose.
    /// Measured 5x faster than FFTW_ESTIMATE's own 2D plan at 256^2 (its column pass thrashes
    /// the cache), and deterministic, unlike FFTW_MEASURE plans, which may differ between runs.
    void transform(Complex* spectrum) const
    {
        fftw_complex* a = reinterpret_cast<fftw_complex*>(spectrum);
        for (int pass = 0; pass < 2; ++pass) {
            fftw_execute_dft(plan, a, a);
            transposeInPlace(spectrum);
        }
    }
    void transposeInPlace(Complex* a) const
    {
        constexpr int kBlock = 16;
        const int b = std::min(kBlock, n);
        for (int ib = 0; ib < n; ib += b)
            for (int jb = ib; jb < n; jb += b)
                for (int i = ib; i < ib + b; ++i)
                    for (int j = (ib == jb ? i + 1 : jb); j < jb + b; ++j) std::swap(a[size_t(i) * n + j], a[size_t(j) * n + i]);
    }
    std::shared_ptr<const std::vector<double>> compute(double t, int group) const;
    std::shared_ptr<const std::vector<double>> fields(double t, int group) const;
    /// The fields of (t, group) through this thread's hints, without the cache's lock.
    const double* fieldsFast(double t, int group) const;
    template <bool Derivatives>
    void sampleLayer(const double* layer, double x0, double y0, LayerSample& s) const;
    /// Fields at label l (value, d/dx0, d/dy0, d/dh of the three components).
    void sample(int group, const Vec3d& l, double t, bool derivatives, Vec3d& value, Mat3d* gradient) const;
};

void SpectralOcean::Impl::setUp(const SpectrumParams& params, std::vector<Complex> given)
{
    validate(params);
    p = params;
    n = p.resolution;
    length = p.tileSize;
    dk = 2.0 * kPi / length;
    cell = length / n;
    deep = !std::isfinite(p.depth);
    const size_t modes = size_t(n) * n;
    if (!given.empty() && given.size() != modes)
        throw InputError("coefficients", "need resolution^2 = " + std::to_string(modes) + " values, got " + std::to_string(given.size()));
    kx.resize(modes);
    ky.resize(modes);
    k.resize(modes);
    omega.resize(modes);
    h0.assign(modes, Complex(0.0));
    partner.resize(modes);
    const double omega0 = p.loopPeriod > 0.0 ? 2.0 * kPi / p.loopPeriod : 0.0;
    for (int m = 0; m < n; ++m)
        for (int i = 0; i < n; ++i) {
            const size_t idx = size_t(m) * n + i;
            const int sn = i < n / 2 ? i : i - n, sm = m < n / 2 ? m : m - n; // signed lattice index
            kx[idx] = sn * dk;
            ky[idx] = sm * dk;
            k[idx] = std::hypot(kx[idx], ky[idx]);
            partner[idx] = size_t((n - m) % n) * n + (n - i) % n;
            double w = dispersionOmega(k[idx], p.depth, p.gravity);
            if (omega0 > 0.0) w = std::round(w / omega0) * omega0; // [spec Sec. 2.4]; validate() keeps it >= omega0
            omega[idx] = w;
            // DC and the Nyquist row and column have no Hermitian partner [spec Sec. 0].
            if (idx == 0 || sn == -n / 2 || sm == -n / 2) continue;
            const double filter = bandFilter(p, k[idx]) * std::sqrt(tileWindow(p, k[idx]));
            if (!given.empty()) {
                h0[idx] = given[idx] * filter;
                continue;
            }
            // E|h0|^2 = S dk^2 / 2 [spec Sec. 2.2]: (xi_r + i xi_i) / 2 * sqrt(S) dk.
            const double amplitude = 0.5 * std::sqrt(directionalSpectrum(p, kx[idx], ky[idx])) * dk * p.amplitudeScale * filter;
            if (!(amplitude > 0.0)) continue;
            // Box-Muller on the counter hash of the signed wavenumber: h0(k) and h0(-k) are
            // independent draws (conjugates would make standing waves [spec Sec. 2.2]).
            const uint64_t key = (uint64_t(uint32_t(sn)) << 32) | uint32_t(sm);
            const double u1 = uniform01(p.seed, key, 0), u2 = uniform01(p.seed, key, 1);
            const double r = std::sqrt(-2.0 * std::log1p(-u1));
            h0[idx] = amplitude * Complex(r * std::cos(2.0 * kPi * u2), r * std::sin(2.0 * kPi * u2));
            variance += 4.0 * amplitude * amplitude; // E|h(k)|^2 = E|h0(k)|^2 + E|h0(-k)|^2 summed over k
        }
    if (!given.empty())
        for (size_t idx = 0; idx < modes; ++idx) variance += std::norm(h0[idx]) * 2.0;
    kMin = std::numeric_limits<double>::infinity();
    kMax = 0.0;
    for (size_t idx = 0; idx < modes; ++idx) {
        const double a = std::abs(h0[idx]);
        if (a == 0.0) continue;
        still = false;
        kMin = std::min(kMin, k[idx]);
        kMax = std::max(kMax, k[idx]);
        double c, s;
        depthFactors(k[idx], 0.0, p.depth, c, s);
        // |eta| <= sum over modes of |h(k)| <= 2 sum |h0|; likewise with C and omega.
        sumDisplacement += 2.0 * a * c;
        sumSpeed += 2.0 * a * c * omega[idx];
        sumSlope += 2.0 * a * c * k[idx];
    }
    if (still) kMin = kMax = dk;
    layers = chooseDepthLayers(kMin, kMax, p.depth, p.layerTolerance, p.depthLayers, p.depthInterpolation);
    layerC.assign(layers.h.size(), std::vector<double>(modes));
    layerS.assign(layers.h.size(), std::vector<double>(modes));
    for (size_t j = 0; j < layers.h.size(); ++j)
        for (size_t idx = 1; idx < modes; ++idx) depthFactors(k[idx], layers.h[j], p.depth, layerC[j][idx], layerS[j][idx]); // idx 0: k = 0, C = S = 0 (no mode; C would be infinite in finite depth)
    {
        std::lock_guard<std::mutex> lock(plannerMutex());
        fftw_complex* buffer = fftw_alloc_complex(modes);
        plan = fftw_plan_many_dft(1, &n, n, buffer, nullptr, 1, n, buffer, nullptr, 1, n, FFTW_BACKWARD, FFTW_ESTIMATE);
        fftw_free(buffer);
    }
    if (!p.allowBreaking) checkSteepness();
    measureSurface(!p.allowBreaking);
}

void SpectralOcean::Impl::checkSteepness() const
{
    // Each component alone must obey [SS17 eq. 2]: a / lambda = 2 |h0| k / (2 pi) < 0.069.
    double worst = 0.0;
    size_t at = 0;
    for (size_t idx = 0; idx < h0.size(); ++idx) {
        const double steepness = 2.0 * std::abs(h0[idx]) * k[idx] / (2.0 * kPi);
        if (steepness > worst) {
            worst = steepness;
            at = idx;
        }
    }
    if (worst < kSteepnessLimit) return;
    throw InputError("amplitudeScale",
                     "the component of wavelength " + number(2.0 * kPi / k[at]) + " m has a / lambda = " + number(worst) +
                         ", over the steepness limit " + number(kSteepnessLimit) + " [SS17 eq. 2]; lower amplitudeScale below " +
                         number(p.amplitudeScale * kSteepnessLimit / worst) + " (or the wind speed), or allow breaking");
}

void SpectralOcean::Impl::timePair(double t, std::vector<Complex>& h, std::vector<Complex>& g) const
{
    // Phases in double precision, reduced first (P9); with a loop t is reduced mod T so that
    // X(t + T) = X(t) to round-off.
    const double tt = p.loopPeriod > 0.0 ? std::fmod(t, p.loopPeriod) : t;
    h.resize(h0.size());
    g.resize(h0.size());
    for (size_t idx = 0; idx < h0.size(); ++idx) {
        const Complex a = h0[idx], b = std::conj(h0[partner[idx]]);
        if (a == Complex(0.0) && b == Complex(0.0)) {
            h[idx] = g[idx] = Complex(0.0);
            continue;
        }
        const double phase = std::fmod(omega[idx] * tt, 2.0 * kPi);
        const Complex e(std::cos(phase), -std::sin(phase)); // e^{-i omega t}
        h[idx] = a * e + b * std::conj(e);
        g[idx] = a * e - b * std::conj(e);
    }
}

void SpectralOcean::Impl::measureSurface(bool check)
{
    if (still) return;
    // The horizontal Jacobian of the surface (spec Sec. 2.3: dDx/dx = -kx^2/k ...), |D|, eta,
    // |V| and the slope at h = 0 over kBoundSamples times of a loop or a peak period.
    const double period = p.loopPeriod > 0.0 ? p.loopPeriod : 2.0 * kPi / std::max(peakOmega(p), dispersionOmega(kMin, p.depth, p.gravity));
    const size_t modes = h0.size();
    std::vector<double> c0(modes), s0(modes);
    for (size_t idx = 1; idx < modes; ++idx) depthFactors(k[idx], 0.0, p.depth, c0[idx], s0[idx]); // idx 0: k = 0, no mode
    std::vector<Complex> h, g;
    constexpr int kTransforms = 6;
    Complex* buffer = reinterpret_cast<Complex*>(fftw_alloc_complex(modes * kTransforms));
    double worstJ = 1.0, worstT = 0.0;
    const Complex i1(0.0, 1.0);
    for (int sample = 0; sample < kBoundSamples; ++sample) {
        const double t = period * sample / kBoundSamples;
        timePair(t, h, g);
        for (size_t idx = 0; idx < modes; ++idx) {
            const double kk = k[idx] > 0.0 ? k[idx] : 1.0, ux = kx[idx] / kk, uy = ky[idx] / kk;
            const Complex hc = h[idx] * c0[idx], hs = h[idx] * s0[idx], gw = g[idx] * omega[idx];
            Complex* b = buffer + idx;
            b[0] = Complex(-kx[idx] * ux, -ky[idx] * uy) * hc;              // Dxx + i Dyy
            b[modes] = -kx[idx] * uy * hc + i1 * hs;                          // Dxy + i eta
            b[2 * modes] = Complex(-uy, ux) * hc;                            // Dx + i Dy
            b[3 * modes] = Complex(ux, uy) * gw * c0[idx];                   // Vx + i Vy
            b[4 * modes] = -i1 * s0[idx] * gw + i1 * (i1 * kx[idx] * hs);    // Vz + i d eta/dx
            b[5 * modes] = i1 * ky[idx] * hs + i1 * (kk * hc);               // d eta/dy + i d eta/dh
        }
        for (int f = 0; f < kTransforms; ++f) transform(buffer + f * modes);
        for (size_t idx = 0; idx < modes; ++idx) {
            const Complex* b = buffer + idx;
            const double jxx = 1.0 + b[0].real(), jyy = 1.0 + b[0].imag(), jxy = b[modes].real();
            const double jMinus = 0.5 * (jxx + jyy) - std::sqrt(0.25 * (jxx - jyy) * (jxx - jyy) + jxy * jxy);
            if (jMinus < worstJ) {
                worstJ = jMinus;
                worstT = t;
            }
            surfaceDisplacement = std::max({surfaceDisplacement, std::abs(b[modes].imag()), std::abs(b[2 * modes])});
            const double vz = b[4 * modes].real();
            surfaceSpeed = std::max(surfaceSpeed, std::sqrt(std::norm(b[3 * modes]) + vz * vz));
            // Frobenius norm of d displacement / d label (dDx/dh = d eta/dx, spec Sec. 2.5).
            const double ex = b[4 * modes].imag(), ey = b[5 * modes].real(), eh = b[5 * modes].imag();
            const double dxx = b[0].real(), dyy = b[0].imag();
            surfaceSlope = std::max(surfaceSlope, std::sqrt(dxx * dxx + dyy * dyy + 2 * jxy * jxy + 2 * ex * ex + 2 * ey * ey + eh * eh));
        }
    }
    fftw_free(reinterpret_cast<fftw_complex*>(buffer));
    minJacobian = worstJ;
    if (check && worstJ < minimumSurfaceJacobian()) {
        // J- is about 1 - scale * (1 - J-(1)): the largest scale that keeps the criterion.
        const double scale = p.amplitudeScale * (1.0 - minimumSurfaceJacobian()) / (1.0 - worstJ);
        throw InputError("amplitudeScale", "the surface folds toward a cusp: its horizontal Jacobian J- falls to " + number(worstJ) +
                                               " at t = " + number(worstT) + " s, below " + number(minimumSurfaceJacobian()) +
                                               " (the Jacobian criterion for spectra, ocean-waves P8; one wave at a / lambda = 0.069 "
                                               "[SS17 eq. 2]); lower amplitudeScale to about " + number(scale) +
                                               " (or the wind speed, or cut short waves with minWavelength), or allow breaking");
    }
}

std::shared_ptr<const std::vector<double>> SpectralOcean::Impl::compute(double t, int group) const
{
    const size_t modes = h0.size(), nLayers = layers.h.size();
    auto out = std::make_shared<std::vector<double>>(nLayers * modes * kFields);
    std::vector<Complex> h, g;
    timePair(t, h, g);
    // Three complex transforms per layer, two real fields each; one task per transform.
    tbb::this_task_arena::isolate([&] {
        tbb::parallel_for(size_t(0), nLayers * 3, [&](size_t task) {
            const size_t j = task / 3;
            const int pair = int(task % 3);
            const std::vector<double>& cj = layerC[j];
            const std::vector<double>& sj = layerS[j];
            Complex* buffer = reinterpret_cast<Complex*>(fftw_alloc_complex(modes));
            for (size_t idx = 0; idx < modes; ++idx) {
                const double kk = k[idx] > 0.0 ? k[idx] : 1.0, ux = kx[idx] / kk, uy = ky[idx] / kk;
                const double c = cj[idx], s = sj[idx];
                Complex value;
                if (group == kPosition) {
                    const Complex a = h[idx];
                    if (pair == 0) value = c * a * Complex(-uy, ux);                 // Dx + i Dy: (i ux + i (i uy)) C h
                    else if (pair == 1) value = a * Complex(s, kk * c);             // eta + i d eta/dh
                    else value = kk * s * a * Complex(-uy, ux);                     // dDx/dh + i dDy/dh
                } else {
                    const Complex a = g[idx] * omega[idx];
                    if (pair == 0) value = c * a * Complex(ux, uy);                  // Vx + i Vy
                    else value = pair == 1 ? a * Complex(kk * c, -s)               // Vz + i dVz/dh
                                           : kk * s * a * Complex(ux, uy);         // dVx/dh + i dVy/dh
                }
                buffer[idx] = value;
            }
            transform(buffer);
            double* layer = out->data() + j * modes * kFields;
            for (size_t node = 0; node < modes; ++node) {
                layer[node * kFields + 2 * pair] = buffer[node].real();
                layer[node * kFields + 2 * pair + 1] = buffer[node].imag();
            }
            fftw_free(reinterpret_cast<fftw_complex*>(buffer));
        });
    });
    return out;
}

std::shared_ptr<const std::vector<double>> SpectralOcean::Impl::fields(double t, int group) const
{
    const ExactEvaluationTimer timer; // the wait and the FFTs: rare and long, not for the sample
    std::lock_guard<std::mutex> lock(cacheMutex);
    std::vector<Entry>& entries = cache[group];
    if (entries.empty()) {
        const size_t bytesPerTime = size_t(n) * size_t(n) * std::max<size_t>(1, layers.h.size()) * kFields * sizeof(double);
        entries.resize(std::clamp(kCacheBytes / std::max<size_t>(1, bytesPerTime), kMinCachedTimes, kMaxCachedTimes));
    }
    ++uses;
    Entry* oldest = &entries.front();
    for (Entry& e : entries) {
        if (e.data && e.t == t) {
            e.lastUse = uses;
            return e.data;
        }
        if (e.lastUse < oldest->lastUse) oldest = &e;
    }
    oldest->data = compute(t, group);
    oldest->t = t;
    oldest->lastUse = uses;
    return oldest->data;
}

const double* SpectralOcean::Impl::fieldsFast(double t, int group) const
{
    // A Newton inversion evaluates the map 4-6 times at one time, and a stage asks thousands of
    // points at the same time: each thread remembers the last few (ocean, group, time) it was
    // given, holding their fields alive, so that the lock and the shared count's atomic
    // operations are paid once per change of time rather than per evaluation (they were 12%
    // of the JONSWAP window's step at one thread). Eight slots: both groups of a four-tile
    // ocean at one time, or of one ocean at the few times a stage alternates between; more
    // parts than that take the lock on a miss as before. A hint can outlive its cache entry
    // (and its ocean) until the thread's next misses replace it: at most kHints field sets per
    // thread beyond the cache, none while the hinted times are still cached (the usual case).
    // A hit does not refresh the entry's place in the cache's LRU order.
    struct Hint {
        uint64_t owner = 0;
        int group = 0;
        double t = 0.0;
        std::shared_ptr<const std::vector<double>> data;
    };
    constexpr size_t kHints = 8;
    thread_local std::array<Hint, kHints> hints;
    thread_local size_t next = 0;
    for (const Hint& h : hints)
        if (h.owner == serial && h.group == group && h.t == t) return h.data->data();
    Hint& slot = hints[next];
    next = (next + 1) % kHints;
    slot.data = fields(t, group);
    slot.owner = serial;
    slot.group = group;
    slot.t = t;
    return slot.data->data();
}

template <bool Derivatives>
void SpectralOcean::Impl::sampleLayer(const double* layer, double x0, double y0, LayerSample& s) const
{
    // The hot loop of every ocean query (a Newton inversion is about eight of these): the
    // field count is a constant and the derivative rows a template choice, so the loops unroll,
    // and 1 / cell is applied once per field at the end (per row it cost 48 divisions a call).
    const double u = x0 / cell, v = y0 / cell;
    const double fu = std::floor(u), fv = std::floor(v);
    const long long iu = (long long)fu, iv = (long long)fv;
    double wx[4], dwx[4], wy[4], dwy[4];
    cubicWeights(u - fu, wx, dwx);
    cubicWeights(v - fv, wy, dwy);
    const long long mask = n - 1; // n is a power of two: periodic wrap by masking
    size_t column[4];
    for (int a = 0; a < 4; ++a) column[a] = size_t((iu - 1 + a) & mask);
    double value[kFields] = {}, ddx[kFields] = {}, ddy[kFields] = {};
    for (int b = 0; b < 4; ++b) {
        const double* row = layer + size_t((iv - 1 + b) & mask) * size_t(n) * kFields;
        double rowV[kFields] = {}, rowD[kFields] = {};
        for (int a = 0; a < 4; ++a) {
            const double* node = row + column[a] * kFields;
            for (int f = 0; f < kFields; ++f) {
                rowV[f] += wx[a] * node[f];
                if constexpr (Derivatives) rowD[f] += dwx[a] * node[f];
            }
        }
        for (int f = 0; f < kFields; ++f) {
            value[f] += wy[b] * rowV[f];
            if constexpr (Derivatives) {
                ddx[f] += wy[b] * rowD[f];
                ddy[f] += dwy[b] * rowV[f];
            }
        }
    }
    const double inverseCell = 1.0 / cell;
    for (int f = 0; f < kFields; ++f) {
        s.v[f] = value[f];
        s.dx[f] = Derivatives ? ddx[f] * inverseCell : 0.0;
        s.dy[f] = Derivatives ? ddy[f] * inverseCell : 0.0;
    }
}

void SpectralOcean::Impl::sample(int group, const Vec3d& l, double t, bool derivatives, Vec3d& value, Mat3d* gradient) const
{
    value = Vec3d(0.0);
    if (gradient) *gradient = Mat3d();
    if (still) return;
    const double* data = fieldsFast(t, group);
    const std::vector<double>& hs = layers.h;
    const size_t modes = h0.size(), last = hs.size() - 1;
    double h = l[2];
    // Below the deepest layer: the bed (finite depth), or the tail decaying as e^{kMin (h - h_last)}.
    double tail = 1.0;
    bool flat = false;
    if (h < hs[last]) {
        if (deep) tail = std::exp(kMin * (h - hs[last]));
        flat = true;
    }
    LayerSample upper, lower;
    size_t j = 0;
    if (flat) j = last - 1;
    else
        while (j + 1 < last && h < hs[j + 1]) ++j;
    const double* upperLayer = data + j * modes * kFields;
    const double* lowerLayer = upperLayer + modes * kFields;
    if (derivatives) {
        sampleLayer<true>(upperLayer, l[0], l[1], upper);
        sampleLayer<true>(lowerLayer, l[0], l[1], lower);
    } else {
        sampleLayer<false>(upperLayer, l[0], l[1], upper);
        sampleLayer<false>(lowerLayer, l[0], l[1], lower);
    }
    const double delta = hs[j] - hs[j + 1];
    if (flat) h = hs[last];
    // Above h = 0 (Newton's trial labels in the air) the fields continue to first order from
    // h = 0, C1 with the interpolant: a cubic extrapolated far outside its interval would blow
    // up, and e^{kh} above the surface amplifies short waves anyway (ocean-waves P9).
    const double above = std::max(h, 0.0);
    h -= above;
    const double u = (hs[j] - h) / delta; // 0 at the upper layer, 1 at the lower
    // Weights of (upper value, upper d/dh, lower value, lower d/dh) and their d/dh.
    double w[4], dw[4];
    if (p.depthInterpolation == DepthInterpolation::Linear) {
        w[0] = 1 - u, w[1] = 0, w[2] = u, w[3] = 0;
        dw[0] = 1 / delta, dw[1] = 0, dw[2] = -1 / delta, dw[3] = 0;
    } else {
        // Cubic Hermite in u, d/du = -delta d/dh [SS17 Sec. 5.2 with the analytic derivatives].
        w[0] = (1 + 2 * u) * (1 - u) * (1 - u), w[1] = -delta * u * (1 - u) * (1 - u);
        w[2] = u * u * (3 - 2 * u), w[3] = -delta * u * u * (u - 1);
        dw[0] = -(6 * u * u - 6 * u) / delta, dw[1] = (3 * u * u - 4 * u + 1);
        dw[2] = -(6 * u - 6 * u * u) / delta, dw[3] = (3 * u * u - 2 * u);
    }
    for (int r = 0; r < 3; ++r) {
        const int fv = kValueField[r], fh = kDepthField[r];
        const auto mix = [&](const double* a, const double* b, const double* weights) {
            return weights[0] * a[fv] + weights[1] * a[fh] + weights[2] * b[fv] + weights[3] * b[fh];
        };
        value[r] = tail * mix(upper.v, lower.v, w) + above * mix(upper.v, lower.v, dw);
        if (!gradient) continue;
        gradient->m[r][0] = tail * mix(upper.dx, lower.dx, w) + above * mix(upper.dx, lower.dx, dw);
        gradient->m[r][1] = tail * mix(upper.dy, lower.dy, w) + above * mix(upper.dy, lower.dy, dw);
        gradient->m[r][2] = flat ? (deep ? kMin * value[r] : 0.0) : mix(upper.v, lower.v, dw);
    }
}

SpectralOcean::SpectralOcean(const SpectrumParams& params) : mImpl(std::make_unique<Impl>()) { mImpl->setUp(params, {}); }

SpectralOcean::SpectralOcean(const SpectrumParams& params, std::vector<std::complex<double>> coefficients)
    : mImpl(std::make_unique<Impl>())
{
    if (coefficients.empty()) throw InputError("coefficients", "give resolution^2 coefficients (or use the spectrum constructor)");
    mImpl->setUp(params, std::move(coefficients));
}

SpectralOcean::~SpectralOcean() = default;

const SpectrumParams& SpectralOcean::params() const { return mImpl->p; }
int SpectralOcean::resolution() const { return mImpl->n; }
double SpectralOcean::tileSize() const { return mImpl->length; }
const std::vector<double>& SpectralOcean::layers() const { return mImpl->layers.h; }
double SpectralOcean::layerTolerance() const { return mImpl->layers.tolerance; }
double SpectralOcean::expectedVariance() const { return mImpl->variance; }
double SpectralOcean::minSurfaceJacobian() const { return mImpl->minJacobian; }
double SpectralOcean::minWavenumber() const { return mImpl->kMin; }
double SpectralOcean::maxWavenumber() const { return mImpl->kMax; }
bool SpectralOcean::isStill() const { return mImpl->still; }

std::vector<SpectralComponent> SpectralOcean::components() const
{
    std::vector<SpectralComponent> r;
    for (size_t idx = 0; idx < mImpl->h0.size(); ++idx)
        if (mImpl->h0[idx] != Complex(0.0)) r.push_back({mImpl->kx[idx], mImpl->ky[idx], mImpl->h0[idx], mImpl->omega[idx]});
    return r;
}

void SpectralOcean::prepare(double t) const
{
    if (mImpl->still) return;
    mImpl->fields(t, kPosition);
    mImpl->fields(t, kVelocity);
}

void SpectralOcean::evaluate(const Vec3d& label, double t, Vec3d& x, Mat3d* jacobian) const
{
    Vec3d d;
    mImpl->sample(kPosition, label, t, jacobian != nullptr, d, jacobian);
    x = label + d;
    if (jacobian)
        for (int a = 0; a < 3; ++a) jacobian->m[a][a] += 1.0;
}

Vec3d SpectralOcean::velocity(const Vec3d& label, double t) const
{
    Vec3d v;
    mImpl->sample(kVelocity, label, t, false, v, nullptr);
    return v;
}

void SpectralOcean::velocityAndJacobian(const Vec3d& label, double t, Vec3d& v, Mat3d& g) const
{
    // The value rows of the derivative evaluation are the plain evaluation's, term for term.
    mImpl->sample(kVelocity, label, t, true, v, &g);
}

Mat3d SpectralOcean::velocityJacobian(const Vec3d& label, double t) const
{
    Vec3d v;
    Mat3d g;
    mImpl->sample(kVelocity, label, t, true, v, &g);
    return g;
}

double SpectralOcean::maxSpeed(double hMax) const
{
    // Every component decays at least as fast as the longest one below the surface.
    double c, s, c0, s0;
    const double h = std::min(0.0, std::isfinite(mImpl->p.depth) ? std::max(hMax, -mImpl->p.depth) : hMax);
    depthFactors(mImpl->kMin, h, mImpl->p.depth, c, s);
    depthFactors(mImpl->kMin, 0.0, mImpl->p.depth, c0, s0);
    return std::min(mImpl->sumSpeed, kBoundSafety * mImpl->surfaceSpeed) * (c / c0);
}

double SpectralOcean::displacementBound() const { return std::min(mImpl->sumDisplacement, kBoundSafety * mImpl->surfaceDisplacement); }
double SpectralOcean::slopeBound() const { return std::min(mImpl->sumSlope, kBoundSafety * mImpl->surfaceSlope); }

} // namespace fabsim::ocean
