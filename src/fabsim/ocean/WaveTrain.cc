/// @brief Stokes wave trains: the Lagrangian map, its derivatives and its inverse.
#include "fabsim/ocean/WaveTrain.h"

#include "fabsim/core/SinCos.h"

#include "fabsim/core/Error.h"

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

WaveTrain::WaveTrain(std::vector<StokesWave> waves, double depth, double gravity, bool allowBreaking)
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
        mAmplitudeSum += w.amplitude;
        mSteepnessSum += mK.back() * w.amplitude;
    }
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
            double c, s;
            depthFactors(first + m, l[2], c, s);
            visit(first + m, c, s, sines[m], cosines[m]);
        }
    }
}

void WaveTrain::evaluate(const Vec3d& l, double t, Vec3d& x, Mat3d* jacobian) const
{
    x = l;
    if (jacobian) *jacobian = Mat3d::identity();
    forEachWave(l, t, [&](size_t i, double c, double s, double sn, double cs) {
        const double k = mK[i], a = mWaves[i].amplitude;
        const Vec3d& n = mDir[i];
        const double horizontal = -a * c * sn;
        x[0] += horizontal * n[0];
        x[1] += horizontal * n[1];
        x[2] += a * s * cs;
        if (!jacobian) return;
        // d theta / d x0 = k n, dC / dh = k S, dS / dh = k C.
        Mat3d& j = *jacobian;
        for (int r = 0; r < 2; ++r) {
            for (int q = 0; q < 2; ++q) j.m[r][q] -= a * c * cs * k * n[r] * n[q];
            j.m[r][2] -= a * k * s * sn * n[r];
        }
        for (int q = 0; q < 2; ++q) j.m[2][q] -= a * s * sn * k * n[q];
        j.m[2][2] += a * k * c * cs;
    });
}

Vec3d WaveTrain::velocity(const Vec3d& l, double t) const
{
    Vec3d v(0.0);
    forEachWave(l, t, [&](size_t i, double c, double s, double sn, double cs) {
        const double aw = mWaves[i].amplitude * mOmega[i];
        const double horizontal = aw * c * cs;
        v[0] += horizontal * mDir[i][0];
        v[1] += horizontal * mDir[i][1];
        v[2] += aw * s * sn;
    });
    return v;
}

Mat3d WaveTrain::velocityJacobian(const Vec3d& l, double t) const
{
    Mat3d g;
    forEachWave(l, t, [&](size_t i, double c, double s, double sn, double cs) {
        const double k = mK[i], aw = mWaves[i].amplitude * mOmega[i];
        const Vec3d& n = mDir[i];
        // v = aw (C cos(theta) n, S sin(theta)).
        for (int r = 0; r < 2; ++r) {
            for (int q = 0; q < 2; ++q) g.m[r][q] -= aw * c * sn * k * n[r] * n[q];
            g.m[r][2] += aw * k * s * cs * n[r];
        }
        for (int q = 0; q < 2; ++q) g.m[2][q] += aw * s * cs * k * n[q];
        g.m[2][2] += aw * k * c * sn;
    });
    return g;
}

double WaveTrain::maxSpeed(double hMax) const
{
    double speed = 0.0;
    for (size_t i = 0; i < mWaves.size(); ++i) {
        double c, s;
        depthFactors(i, std::isfinite(mDepth) ? std::max(hMax, -mDepth) : hMax, c, s);
        speed += mWaves[i].amplitude * mOmega[i] * c; // C >= S, so |(C cos, S sin)| <= C
    }
    return speed;
}

} // namespace fabsim::ocean
