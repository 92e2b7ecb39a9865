/// @brief Stokes wave trains: the Lagrangian map, its derivatives and its inverse.
#include "fabsim/ocean/WaveTrain.h"

#include "fabsim/core/SinCos.h"

#include "fabsim/core/Error.h"

#include <array>
#include <cmath>
#include <cstdio>

namespace fabsim::ocean {

double dispersionOmega(double k, double depth, double g)
{
    return std::sqrt(g * k * (std::isfinite(depth) ? std::tanh(k * depth) : 1.0));
}

double dispersionSlope(double k, double depth, double g)
{
    const double omega = dispersionOmega(k, depth, g);
    if (!std::isfinite(depth)) return g / (2.0 * omega);
    const double th = std::tanh(k * depth);
    return g * (th + k * depth * (1.0 - th * th)) / (2.0 * omega); // [ocean-waves Sec. 1.1]
}

WaveTrain::WaveTrain(std::vector<StokesWave> waves, double depth, double gravity, bool allowBreaking,
                     Superposition superposition)
    : mWaves(std::move(waves)), mDepth(depth)
{
    if (!(depth > 0.0)) throw InputError("depth", "must be positive (infinity for deep water)");
    for (size_t i = 0; i < mWaves.size(); ++i) {
        const StokesWave& w = mWaves[i];
        const std::string where = "waves[" + std::to_string(i) + "]";
        if (!(w.wavelength > 0.0)) throw InputError(where + ".wavelength", "must be positive");
        if (!(w.amplitude >= 0.0)) throw InputError(where + ".amplitude", "must be zero or positive");
        Vec3d d(w.direction[0], w.direction[1], 0.0);
        if (length(d) == 0.0) throw InputError(where + ".direction", "needs a horizontal component");
        const double steepness = w.amplitude / w.wavelength;
        if (steepness >= kSteepnessLimit && !allowBreaking) {
            char message[256];
            std::snprintf(message, sizeof(message),
                          "a / lambda = %.4f / %.4f = %.4f reaches the steepness limit %.3f [SS17 eq. 2]; lower "
                          "the amplitude below %.4f m or lengthen the wave (or allow breaking)",
                          w.amplitude, w.wavelength, steepness, kSteepnessLimit, kSteepnessLimit * w.wavelength);
            throw InputError(where + ".amplitude", message);
        }
        mDir.push_back(normalized(d));
        mK.push_back(2.0 * kPi / w.wavelength);
        mOmega.push_back(dispersionOmega(mK.back(), depth, gravity));
        mBedReflection.push_back(std::isfinite(depth) ? std::exp(-2.0 * mK.back() * depth) : 0.0);
        mInverseDenominator.push_back(std::isfinite(depth) ? -1.0 / std::expm1(-2.0 * mK.back() * depth) : 1.0);
        // The horizontal displacement's factor at the surface, C(0) = coth(k d) (1 in deep water):
        // a wave moves a label by up to a C(0), and its Jacobian's part has norm up to k a C(0).
        double c0, s0;
        depthFactors(mK.size() - 1, 0.0, c0, s0);
        mAmplitudeSum += w.amplitude;
        mDisplacementSum += w.amplitude * c0;
        mSteepnessSum += mK.back() * w.amplitude * c0;
    }
    if (superposition != Superposition::VolumeCorrected) return;
    for (uint32_t i = 0; i < mWaves.size(); ++i)
        for (uint32_t j = i + 1; j < mWaves.size(); ++j) {
            const double both = mK[i] * mWaves[i].amplitude * mK[j] * mWaves[j].amplitude;
            const double mu = dot(mDir[i], mDir[j]);
            // Of cos th_i cos th_j and sin th_i sin th_j, the difference frequency
            // cos(th_i - th_j) is constant in time for two waves of one frequency: only their
            // sum frequency is corrected then (two collinear halves of one wave are that wave).
            const bool sameFrequency = std::abs(mOmega[i] - mOmega[j]) <= 1e-12 * std::max(mOmega[i], mOmega[j]);
            if (both > 0.0) mPairs.push_back({i, j, both * (1.0 + mu * mu), both * 2.0 * mu, sameFrequency});
        }
    // Over a bed one wave alone changes its volume too: its det dX/dl - 1 is
    // -(k a)^2 (C^2 cos^2 th + S^2 sin^2 th), whose part -(k a)^2 (C^2 - S^2) / 2 cos 2 th varies
    // in time (C^2 - S^2 = 1 / sinh^2(k d); 0 in deep water). Its correction is
    // sigma (h + d) cos 2 th, sigma = (k a)^2 / (2 sinh^2(k d)).
    double slope = 0.0; // bound of |d dZ / dl| over the water, part of the slope bound
    if (std::isfinite(mDepth))
        for (uint32_t i = 0; i < mWaves.size(); ++i) {
            const double cosech = 2.0 * std::exp(-mK[i] * mDepth) * mInverseDenominator[i];
            const double ka = mK[i] * mWaves[i].amplitude, sigma = 0.5 * ka * ka * cosech * cosech;
            if (sigma > 0.0) {
                mSelf.push_back({i, sigma});
                mCorrectionBound += sigma * mDepth;
                slope += sigma * (2.0 * mDepth * mK[i] + 1.0);
            }
        }
    // The bounds over the water (h <= 0, where IC, IS, C C and S S are largest at h = 0).
    for (const Pair& pair : mPairs) {
        double lift, rate;
        pairBounds(pair, 0.0, lift, rate);
        mCorrectionBound += lift;
        slope += lift * (mK[pair.i] + mK[pair.j]) + rate;
    }
    mSteepnessSum += slope;
}

void WaveTrain::boundsBetween(double low, double high, double& displacement, double& slope) const
{
    // Every term grows with the label's height over the bed (and with h in deep water); under the
    // bed the first-order terms are even about it (C and S cosh and sinh of k (h + d)) and the
    // corrections vanish (addPairs): the bound is the terms' at whichever end of
    // [low, min(high, 0)] lies farther from the bed, mirrored above it.
    double h = std::min(high, 0.0);
    if (std::isfinite(mDepth) && low < -mDepth) {
        if (!(low >= -2.0 * mDepth)) { // farther under the bed than it is deep: no bound
            displacement = slope = std::numeric_limits<double>::infinity();
            return;
        }
        h = std::max(h, -2.0 * mDepth - low);
    }
    displacement = slope = 0.0;
    // Each wave's factors once, for its own terms and its pairs' (a call per tile of a band: on
    // the stack for up to 16 waves).
    std::array<Phase, 16> few{};
    std::vector<Phase> many(mWaves.size() > few.size() ? mWaves.size() : 0);
    Phase* factors = many.empty() ? few.data() : many.data();
    for (size_t i = 0; i < mWaves.size(); ++i) {
        continued(i, h, factors[i]);
        displacement += mWaves[i].amplitude * factors[i].c;
        slope += mK[i] * mWaves[i].amplitude * factors[i].c;
    }
    for (const Self& self : mSelf) {
        displacement += self.sigma * mDepth;
        slope += self.sigma * (2.0 * mDepth * mK[self.i] + 1.0);
    }
    for (const Pair& pair : mPairs) {
        double lift, rate;
        pairBounds(pair, h, factors[pair.i], factors[pair.j], lift, rate);
        displacement += lift;
        slope += lift * (mK[pair.i] + mK[pair.j]) + rate;
    }
}

void WaveTrain::pairBounds(const Pair& pair, double h, double& lift, double& rate) const
{
    Phase a{}, b{};
    continued(pair.i, h, a);
    continued(pair.j, h, b);
    pairBounds(pair, h, a, b, lift, rate);
}

void WaveTrain::pairBounds(const Pair& pair, double h, const Phase& a, const Phase& b, double& lift, double& rate) const
{
    double ic, is;
    pairIntegrals(pair.i, pair.j, h, a, b, ic, is);
    lift = std::abs(pair.p) * ic + std::abs(pair.q) * is; // also bounds the one-frequency part
    rate = std::abs(pair.p) * a.cb * b.cb + std::abs(pair.q) * a.sb * b.sb;
}

void WaveTrain::pairIntegrals(size_t i, size_t j, double h, const Phase& a, const Phase& b, double& ic, double& is) const
{
    const double ki = mK[i], kj = mK[j];
    if (!std::isfinite(mDepth)) { // C = S = e^{kh}: the integrals from -inf are e^{(ki + kj) h} / (ki + kj)
        ic = is = a.cb * b.cb / (ki + kj);
        return;
    }
    if (std::abs(ki - kj) > 1e-7 * std::max(ki, kj)) {
        // d(C_i S_j)/dh = kj C_i C_j + ki S_i S_j and d(S_i C_j)/dh = ki C_i C_j + kj S_i S_j,
        // both 0 at the bed: IC and IS from them, from the stable depth factors.
        const double cs = a.cb * b.sb, sc = a.sb * b.cb;
        ic = (kj * cs - ki * sc) / (kj * kj - ki * ki);
        is = (ki * cs - kj * sc) / (ki * ki - kj * kj);
        return;
    }
    // Equal wavenumbers: the integrals of cosh^2 and sinh^2 of k (h + d), over sinh^2(k d).
    const double u = std::max(h + mDepth, 0.0);
    const double cosech = 2.0 * std::exp(-ki * mDepth) * mInverseDenominator[i]; // 1 / sinh(k d)
    const double linear = u * cosech * cosech, product = a.cb * a.sb / ki;
    ic = 0.5 * (product + linear);
    is = 0.5 * (product - linear);
}

void WaveTrain::addPairs(const Vec3d& l, const Phase* ph, Vec3d* x, Mat3d* jacobian, Vec3d* v, Mat3d* g) const
{
    if (l[2] < -mDepth) return; // below the bed: no water, nothing to correct
    const double u = l[2] + mDepth; // the height over the bed (finite depth only)
    for (const Self& self : mSelf) {
        const size_t i = self.i;
        const Phase& a = ph[i];
        const double cos2 = a.cs * a.cs - a.sn * a.sn, sin2 = 2.0 * a.sn * a.cs;
        const double k = mK[i], w = mOmega[i], sigma = self.sigma;
        const Vec3d& n = mDir[i];
        if (x) (*x)[2] += sigma * u * cos2;
        if (jacobian) {
            for (int q = 0; q < 2; ++q) jacobian->m[2][q] -= 2.0 * sigma * u * sin2 * k * n[q];
            jacobian->m[2][2] += sigma * cos2;
        }
        if (v) (*v)[2] += 2.0 * sigma * u * w * sin2;
        if (g) {
            for (int q = 0; q < 2; ++q) g->m[2][q] += 4.0 * sigma * u * w * cos2 * k * n[q];
            g->m[2][2] += 2.0 * sigma * w * sin2;
        }
    }
    for (const Pair& pair : mPairs) {
        const size_t i = pair.i, j = pair.j;
        const Phase& a = ph[i];
        const Phase& b = ph[j];
        // Above h = 0 the integrals continue linearly, at their rates there (C C and S S).
        const double below = std::min(l[2], 0.0), above = l[2] - below;
        double ic, is;
        pairIntegrals(i, j, below, a, b, ic, is);
        if (above > 0.0) {
            ic += above * a.cb * b.cb;
            is += above * a.sb * b.sb;
        }
        // dZ = pc cc + qs ss (and d dZ / dh = pC cc + qS ss); for one frequency, only the part
        // in cos(th_i + th_j) = cc - ss: half of pc - qs on cc and minus that on ss.
        double pc = pair.p * ic, qs = pair.q * is, pC = pair.p * a.cb * b.cb, qS = pair.q * a.sb * b.sb;
        if (pair.sameFrequency) {
            pc = 0.5 * (pc - qs);
            qs = -pc;
            pC = 0.5 * (pC - qS);
            qS = -pC;
        }
        const double cc = a.cs * b.cs, ss = a.sn * b.sn, sc = a.sn * b.cs, cs = a.cs * b.sn;
        const double dz = pc * cc + qs * ss;
        // d dZ / d theta_i and d theta_j; theta = k (khat . x0) - omega t + phase.
        const double di = -pc * sc + qs * cs, dj = -pc * cs + qs * sc;
        const Vec3d& ni = mDir[i];
        const Vec3d& nj = mDir[j];
        const double ki = mK[i], kj = mK[j], wi = mOmega[i], wj = mOmega[j];
        if (x) (*x)[2] += dz;
        if (jacobian) {
            for (int q = 0; q < 2; ++q) jacobian->m[2][q] += di * ki * ni[q] + dj * kj * nj[q];
            jacobian->m[2][2] += pC * cc + qS * ss;
        }
        if (v) (*v)[2] -= wi * di + wj * dj;
        if (g) {
            const double dij = pc * ss + qs * cc; // d^2 dZ / d theta_i d theta_j (d^2 / d theta_i^2 is -dz)
            const double wI = wi * dz - wj * dij, wJ = wj * dz - wi * dij;
            for (int q = 0; q < 2; ++q) g->m[2][q] += wI * ki * ni[q] + wJ * kj * nj[q];
            g->m[2][2] -= wi * (-pC * sc + qS * cs) + wj * (-pC * cs + qS * sc);
        }
    }
}

void WaveTrain::phases(const Vec3d& l, double t, Phase* out) const
{
    forEachWave(l, t, [&](size_t i, const Phase& f) { out[i] = f; });
}

template <typename Add, typename Pairs>
void WaveTrain::accumulate(const Vec3d& l, double t, Add&& add, Pairs&& pairs) const
{
    if (!corrected()) return forEachWave(l, t, add);
    // The pairs read every wave's phase: all of them first (on the stack for small trains).
    constexpr size_t kOnStack = 16;
    Phase onStack[kOnStack];
    thread_local std::vector<Phase> many;
    if (mWaves.size() > kOnStack) many.resize(mWaves.size());
    Phase* ph = mWaves.size() > kOnStack ? many.data() : onStack;
    phases(l, t, ph);
    for (size_t i = 0; i < mWaves.size(); ++i) add(i, ph[i]);
    pairs(static_cast<const Phase*>(ph));
}

void WaveTrain::continued(size_t i, double h, Phase& f) const
{
    const double below = std::min(h, 0.0), above = h - below;
    depthFactors(i, below, f.cb, f.sb);
    f.c = f.cb + above * mK[i] * f.sb;
    f.s = f.sb + above * mK[i] * f.cb;
}

void WaveTrain::depthFactors(size_t i, double h, double& c, double& s) const
{
    // cosh(k(h+d)) / sinh(kd) = (e^{kh} + e^{-kh} e^{-2kd}) / (1 - e^{-2kd}), and sinh with a
    // minus: no overflow for large k d, and e^{kh} exactly in deep water. One exp per call; the
    // depth terms are the wave's constants.
    const double e = std::exp(mK[i] * h);
    if (!std::isfinite(mDepth)) {
        c = s = e;
        return;
    }
    const double reflected = e > 1e-300 ? mBedReflection[i] / e : std::exp(-mK[i] * (h + 2.0 * mDepth));
    c = (e + reflected) * mInverseDenominator[i];
    s = (e - reflected) * mInverseDenominator[i];
}

template <typename Visit>
void WaveTrain::forEachWave(const Vec3d& l, double t, Visit&& visit) const
{
    // The phases of up to kChunk waves at a time, their sin and cos in one batch, which
    // vectorises (core/SinCos.h).
    constexpr size_t kChunk = 8;
    for (size_t first = 0; first < mWaves.size(); first += kChunk) {
        const size_t count = std::min(kChunk, mWaves.size() - first);
        double theta[kChunk], sines[kChunk], cosines[kChunk];
        for (size_t m = 0; m < count; ++m) {
            const size_t i = first + m;
            theta[m] = mK[i] * (mDir[i][0] * l[0] + mDir[i][1] * l[1]) - mOmega[i] * t + mWaves[i].phase;
        }
        sinCos(theta, sines, cosines, count);
        for (size_t m = 0; m < count; ++m) {
            Phase f;
            continued(first + m, l[2], f);
            f.sn = sines[m];
            f.cs = cosines[m];
            visit(first + m, f);
        }
    }
}

void WaveTrain::evaluate(const Vec3d& l, double t, Vec3d& x, Mat3d* jacobian) const
{
    x = l;
    if (jacobian) *jacobian = Mat3d::identity();
    const auto add = [&](size_t i, const Phase& f) {
        const double k = mK[i], a = mWaves[i].amplitude, c = f.c, s = f.s, sn = f.sn, cs = f.cs;
        const Vec3d& n = mDir[i];
        const double horizontal = -a * c * sn;
        x[0] += horizontal * n[0];
        x[1] += horizontal * n[1];
        x[2] += a * s * cs;
        if (!jacobian) return;
        // d theta / d x0 = k n, dC / dh = k S, dS / dh = k C (at min(h, 0): Phase).
        Mat3d& j = *jacobian;
        for (int r = 0; r < 2; ++r) {
            for (int q = 0; q < 2; ++q) j.m[r][q] -= a * c * cs * k * n[r] * n[q];
            j.m[r][2] -= a * k * f.sb * sn * n[r];
        }
        for (int q = 0; q < 2; ++q) j.m[2][q] -= a * s * sn * k * n[q];
        j.m[2][2] += a * k * f.cb * cs;
    };
    accumulate(l, t, add, [&](const Phase* ph) { addPairs(l, ph, &x, jacobian, nullptr, nullptr); });
}

Vec3d WaveTrain::velocity(const Vec3d& l, double t) const
{
    Vec3d v(0.0);
    const auto add = [&](size_t i, const Phase& f) {
        const double aw = mWaves[i].amplitude * mOmega[i];
        const double horizontal = aw * f.c * f.cs;
        v[0] += horizontal * mDir[i][0];
        v[1] += horizontal * mDir[i][1];
        v[2] += aw * f.s * f.sn;
    };
    accumulate(l, t, add, [&](const Phase* ph) { addPairs(l, ph, nullptr, nullptr, &v, nullptr); });
    return v;
}

Mat3d WaveTrain::velocityJacobian(const Vec3d& l, double t) const
{
    Mat3d g;
    const auto add = [&](size_t i, const Phase& f) {
        const double k = mK[i], aw = mWaves[i].amplitude * mOmega[i], c = f.c, s = f.s, sn = f.sn, cs = f.cs;
        const Vec3d& n = mDir[i];
        // v = aw (C cos(theta) n, S sin(theta)); dC / dh = k S, dS / dh = k C at min(h, 0).
        for (int r = 0; r < 2; ++r) {
            for (int q = 0; q < 2; ++q) g.m[r][q] -= aw * c * sn * k * n[r] * n[q];
            g.m[r][2] += aw * k * f.sb * cs * n[r];
        }
        for (int q = 0; q < 2; ++q) g.m[2][q] += aw * s * cs * k * n[q];
        g.m[2][2] += aw * k * f.cb * sn;
    };
    accumulate(l, t, add, [&](const Phase* ph) { addPairs(l, ph, nullptr, nullptr, nullptr, &g); });
    return g;
}

double WaveTrain::maxSpeed(double hMax) const
{
    // The material's labels lie in the water (h <= 0; WaveFab.cc clamps them).
    double speed = 0.0;
    const double h = std::min(0.0, std::isfinite(mDepth) ? std::max(hMax, -mDepth) : hMax);
    for (size_t i = 0; i < mWaves.size(); ++i) {
        double c, s;
        depthFactors(i, h, c, s);
        speed += mWaves[i].amplitude * mOmega[i] * c; // C >= S, so |(C cos, S sin)| <= C
    }
    // The pairs' vertical velocity, |omega_i dZ_i + omega_j dZ_j| with |dZ_i| <= |p| IC + |q| IS.
    for (const Pair& pair : mPairs) {
        double lift, rate;
        pairBounds(pair, h, lift, rate);
        speed += (mOmega[pair.i] + mOmega[pair.j]) * lift;
    }
    for (const Self& self : mSelf) speed += 2.0 * self.sigma * std::max(h + mDepth, 0.0) * mOmega[self.i];
    return speed;
}

} // namespace fabsim::ocean
