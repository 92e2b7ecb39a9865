/// @brief Wave spectra, spreading functions, band-pass and tile windows (ocean-waves.md Sec. 3).
#include "fabsim/ocean/Spectrum.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Math.h"
#include "fabsim/ocean/WaveTrain.h"

#include <array>
#include <cmath>
#include <cstdio>

namespace fabsim::ocean {

namespace {

constexpr std::array<const char*, 4> kSpectrumNames = {"phillips", "pierson_moskowitz", "jonswap", "tma"};
constexpr std::array<const char*, 7> kSpreadingNames = {"uniform",    "cos2",       "positive_cos2", "cos2s",
                                                        "mitsuyasu", "hasselmann", "donelan_banner"};

template <size_t n>
std::string joined(const std::array<const char*, n>& names)
{
    std::string s;
    for (const char* name : names) s += (s.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    return s;
}

std::string number(double v)
{
    char text[64];
    std::snprintf(text, sizeof(text), "%g", v);
    return text;
}

bool isCos2sFamily(SpreadingKind kind)
{
    return kind == SpreadingKind::Cos2s || kind == SpreadingKind::Mitsuyasu || kind == SpreadingKind::Hasselmann;
}

/// The spreading without the swell factor; `s` is the cos-2s exponent for that family.
double cos2sExponent(const SpectrumParams& p, double ratio, double omegaP)
{
    switch (p.spreading) {
    case SpreadingKind::Mitsuyasu: { // [spec Sec. 3.2, Mitsuyasu 1975]
        const double sp = 11.5 * std::pow(omegaP * p.windSpeed / p.gravity, -2.5);
        return ratio <= 1.0 ? sp * std::pow(ratio, 5.0) : sp * std::pow(ratio, -2.5);
    }
    case SpreadingKind::Hasselmann: { // [spec Sec. 3.2, Hasselmann et al. 1980], threshold at omega_p as Horvath
        if (ratio <= 1.0) return 6.97 * std::pow(ratio, 4.06);
        const double mu = -2.33 - 1.45 * (p.windSpeed * omegaP / p.gravity - 1.17);
        return 9.77 * std::pow(ratio, mu);
    }
    default: return p.spreadingExponent;
    }
}

double baseSpreading(const SpectrumParams& p, double ratio, double theta, double omegaP, double extraS)
{
    switch (p.spreading) {
    case SpreadingKind::Uniform: return 1.0 / (2.0 * kPi);
    case SpreadingKind::Cos2: return std::cos(theta) * std::cos(theta) / kPi;
    case SpreadingKind::PositiveCos2:
        return std::abs(theta) < 0.5 * kPi ? 2.0 / kPi * std::cos(theta) * std::cos(theta) : 0.0;
    case SpreadingKind::DonelanBanner: {
        // [spec Sec. 3.2, Donelan, Hamilton & Hui 1985; Banner 1990]; the sech argument is clamped.
        double beta;
        if (ratio < 0.95) beta = 2.61 * std::pow(ratio, 1.3);
        else if (ratio < 1.6) beta = 2.28 * std::pow(ratio, -1.3);
        else beta = std::pow(10.0, -0.4 + 0.8393 * std::exp(-0.567 * std::log(ratio * ratio)));
        const double x = std::min(std::abs(beta * theta), 350.0);
        const double sech = 1.0 / std::cosh(x);
        return beta / (2.0 * std::tanh(beta * kPi)) * sech * sech;
    }
    default: { // the cos-2s family, with the swell added to s in closed form
        const double s = cos2sExponent(p, ratio, omegaP) + extraS;
        const double c = std::abs(std::cos(0.5 * theta));
        return c > 0.0 ? cos2sNormalisation(s) * std::pow(c, 2.0 * s) : 0.0;
    }
    }
}

} // namespace

SpectrumKind spectrumFromName(const std::string& name, const std::string& path)
{
    for (size_t i = 0; i < kSpectrumNames.size(); ++i)
        if (name == kSpectrumNames[i]) return SpectrumKind(i);
    throw InputError(path, "unknown spectrum \"" + name + "\"; use one of " + joined(kSpectrumNames));
}

SpreadingKind spreadingFromName(const std::string& name, const std::string& path)
{
    for (size_t i = 0; i < kSpreadingNames.size(); ++i)
        if (name == kSpreadingNames[i]) return SpreadingKind(i);
    throw InputError(path, "unknown spreading \"" + name + "\"; use one of " + joined(kSpreadingNames));
}

const char* spectrumName(SpectrumKind kind) { return kSpectrumNames[size_t(kind)]; }
const char* spreadingName(SpreadingKind kind) { return kSpreadingNames[size_t(kind)]; }

void validate(const SpectrumParams& p)
{
    const auto require = [](bool ok, const char* field, const std::string& fix) {
        if (!ok) throw InputError(field, fix);
    };
    require(p.gravity > 0.0, "gravity", "must be positive (9.81 m/s^2)");
    require(p.windSpeed > 0.0 && std::isfinite(p.windSpeed), "windSpeed",
            "must be a positive wind speed at 10 m in m/s (got " + number(p.windSpeed) + "), e.g. 10");
    require(p.fetch > 0.0, "fetch",
            "must be a positive distance in metres (got " + number(p.fetch) + "), e.g. 100000 for 100 km");
    require(p.gamma >= 1.0, "gamma", "the JONSWAP peak enhancement must be at least 1 (got " + number(p.gamma) + "), e.g. 3.3");
    require(p.spreadingExponent > 0.0, "spreadingExponent", "the cos-2s exponent s must be positive (got " + number(p.spreadingExponent) + ")");
    require(p.swell >= -1.0 && std::isfinite(p.swell), "swell", "must be at least -1 (got " + number(p.swell) + "): -1 is isotropic, 0 none, > 0 narrower");
    require(p.smallWaveLength >= 0.0, "smallWaveLength", "must be zero (no fade) or a positive length in m");
    require(p.tileSize > 0.0 && std::isfinite(p.tileSize), "tileSize", "must be a positive length in m (got " + number(p.tileSize) + ")");
    const int n = p.resolution;
    require(n >= 8 && n <= 4096 && (n & (n - 1)) == 0, "resolution",
            "must be a power of two from 8 to 4096 (got " + std::to_string(n) + "), e.g. 128 or 256");
    require(p.depth > 0.0, "depth", "must be positive in m (infinity for deep water)");
    require(p.spectrum != SpectrumKind::Tma || std::isfinite(p.depth), "depth",
            "the TMA spectrum is a finite-depth spectrum: give a depth in m, or use \"jonswap\" in deep water");
    require(p.loopPeriod >= 0.0 && std::isfinite(p.loopPeriod), "loopPeriod", "must be zero (no loop) or a period in s");
    if (p.loopPeriod > 0.0) {
        // Modes slower than 2 pi / T would freeze [spec Sec. 2.4]: the fundamental must not.
        const double slowest = 2.0 * kPi / dispersionOmega(2.0 * kPi / p.tileSize, p.depth, p.gravity);
        require(p.loopPeriod >= slowest, "loopPeriod",
                "a loop of " + number(p.loopPeriod) + " s would freeze the tile's longest waves; use at least " +
                    number(slowest) + " s for a " + number(p.tileSize) + " m tile (or a smaller tile)");
    }
    require(p.amplitudeScale >= 0.0 && std::isfinite(p.amplitudeScale), "amplitudeScale", "must be zero or positive (1: physical amplitudes)");
    require(p.minWavelength >= 0.0, "minWavelength", "must be zero (no cut) or a wavelength in m");
    require(p.maxWavelength > p.minWavelength, "maxWavelength",
            "must be longer than the shortest simulated wave (" + number(p.minWavelength) +
                " m: the ocean's band limit, band_limit.min_cells_per_wavelength x the voxel size); infinity keeps the "
                "longest waves");
    require(p.bandRampRatio > 1.0, "bandRampRatio", "must exceed 1 (2: the smooth edge spans one octave)");
    require(p.windowLow >= 0.0 && p.windowHigh > p.windowLow, "windowLow", "tile windows need 0 <= windowLow < windowHigh");
    require(p.depthLayers == 0 || (p.depthLayers >= 2 && p.depthLayers <= 64), "depthLayers",
            "must be 0 (as many as layerTolerance needs) or 2 to 64 layers (got " + std::to_string(p.depthLayers) + ")");
    require(p.layerTolerance > 0.0 && p.layerTolerance < 0.5, "layerTolerance", "must be in (0, 0.5), e.g. 0.01 for 1%");
}

double peakOmega(const SpectrumParams& p)
{
    const double g = p.gravity, u = p.windSpeed;
    switch (p.spectrum) {
    case SpectrumKind::Phillips: return dispersionOmega(std::sqrt(2.0 / 3.0) * g / (u * u), p.depth, g);
    case SpectrumKind::PiersonMoskowitz: return 0.855 * g / u;
    default: return 22.0 * std::cbrt(g * g / (u * p.fetch));
    }
}

double spectrumAlpha(const SpectrumParams& p)
{
    if (p.spectrum == SpectrumKind::Jonswap || p.spectrum == SpectrumKind::Tma)
        return 0.076 * std::pow(p.windSpeed * p.windSpeed / (p.fetch * p.gravity), 0.22);
    return kPhillipsAlpha;
}

double kitaigorodskiiFactor(double wh)
{
    if (wh <= 1.0) return 0.5 * wh * wh;
    if (wh < 2.0) return 1.0 - 0.5 * (2.0 - wh) * (2.0 - wh);
    return 1.0;
}

double frequencySpectrum(const SpectrumParams& p, double omega)
{
    if (p.spectrum == SpectrumKind::Phillips || !(omega > 0.0)) return 0.0;
    const double wp = peakOmega(p), g = p.gravity;
    const double r4 = std::pow(wp / omega, 4.0);
    double s = spectrumAlpha(p) * g * g / std::pow(omega, 5.0) * std::exp(-1.25 * r4); // PM form
    if (p.spectrum == SpectrumKind::PiersonMoskowitz) return s;
    const double sigma = omega <= wp ? 0.07 : 0.09;
    const double r = std::exp(-(omega - wp) * (omega - wp) / (2.0 * sigma * sigma * wp * wp));
    s *= std::pow(p.gamma, r);
    if (p.spectrum == SpectrumKind::Tma) s *= kitaigorodskiiFactor(omega * std::sqrt(p.depth / g));
    return s;
}

double cos2sNormalisation(double s)
{
    return std::exp(std::lgamma(s + 1.0) - std::lgamma(s + 0.5) - std::log(2.0 * std::sqrt(kPi)));
}

double spreading(const SpectrumParams& p, double omega, double theta)
{
    theta = std::remainder(theta, 2.0 * kPi); // (-pi, pi]
    const double wp = peakOmega(p);
    const double ratio = omega / wp;
    if (p.swell <= 0.0) {
        const double d = baseSpreading(p, ratio, theta, wp, 0.0);
        return (1.0 + p.swell) * d - p.swell / (2.0 * kPi); // Horvath eq. 40 as implemented [spec Sec. 3.2]
    }
    const double sXi = 16.0 * std::tanh(wp / omega) * p.swell * p.swell; // Horvath eq. 45
    if (isCos2sFamily(p.spreading)) return baseSpreading(p, ratio, theta, wp, sXi);
    // Other models: multiply by |cos(theta/2)|^{2 s_xi} and renormalise over the circle. The
    // product has a cusp at +-pi; the trapezoid rule in phi with theta = phi + sin(phi) (still
    // periodic, nodes crowded at +-pi) turns it into |phi -+ pi|^{6 s_xi + 2}, so the rule keeps
    // its fast convergence.
    const auto product = [&](double th) { return baseSpreading(p, ratio, th, wp, 0.0) * std::pow(std::abs(std::cos(0.5 * th)), 2.0 * sXi); };
    constexpr int kNodes = 256;
    double integral = 0.0;
    for (int i = 0; i < kNodes; ++i) {
        const double phi = -kPi + 2.0 * kPi * i / kNodes;
        integral += product(phi + std::sin(phi)) * (1.0 + std::cos(phi));
    }
    integral *= 2.0 * kPi / kNodes;
    return integral > 0.0 ? product(theta) / integral : 1.0 / (2.0 * kPi);
}

double directionalSpectrum(const SpectrumParams& p, double kx, double ky)
{
    const double k = std::hypot(kx, ky);
    if (!(k > 0.0)) return 0.0;
    const double theta = std::atan2(ky, kx) - p.windDirection * kPi / 180.0;
    const double omega = dispersionOmega(k, p.depth, p.gravity);
    double s;
    if (p.spectrum == SpectrumKind::Phillips) {
        // Omnidirectional alpha / (2 k^3): Phillips' alpha g^2 omega^-5 per d omega in deep water
        // (d omega / dk = g / (2 omega)), with Tessendorf's e^{-1/(kL)^2}, L = U^2 / g [spec Sec. 2.1].
        const double bigL = p.windSpeed * p.windSpeed / p.gravity;
        s = kPhillipsAlpha / (2.0 * k * k * k) * std::exp(-1.0 / (k * k * bigL * bigL));
    } else {
        s = frequencySpectrum(p, omega) * dispersionSlope(k, p.depth, p.gravity); // S(omega) d omega / dk
    }
    if (p.smallWaveLength > 0.0) s *= std::exp(-k * k * p.smallWaveLength * p.smallWaveLength);
    return s * spreading(p, omega, theta) / k; // d omega d theta = (d omega / dk) / k dkx dky [spec Sec. 3.3]
}

double bandFilter(const SpectrumParams& p, double k)
{
    const double kLow = std::isfinite(p.maxWavelength) ? 2.0 * kPi / p.maxWavelength : 0.0;
    const double kHigh = p.minWavelength > 0.0 ? 2.0 * kPi / p.minWavelength : std::numeric_limits<double>::infinity();
    double f;
    if (k < kLow || k > kHigh) f = 0.0;
    else if (p.bandFilter == BandFilter::Sharp) f = 1.0;
    else {
        // Raised cosine in ln k over bandRampRatio inside each edge [spec Sec. 2.7]: exactly 0 at
        // and beyond the edges, so no energy leaks past the cut.
        const double span = std::log(p.bandRampRatio);
        const auto ramp = [&](double x) { return x >= 1.0 ? 1.0 : 0.5 - 0.5 * std::cos(kPi * std::max(x, 0.0)); };
        f = 1.0;
        if (kLow > 0.0) f *= ramp(std::log(k / kLow) / span);
        if (std::isfinite(kHigh)) f *= ramp(std::log(kHigh / k) / span);
    }
    return p.band == OceanBand::Kept ? f : 1.0 - f;
}

double tileWindow(const SpectrumParams& p, double k)
{
    // Power crossfade over one octave centred at each window edge, in ln k [spec Sec. 2.8]:
    // the lower tile keeps 1 - w where the upper keeps w, so the powers sum to 1.
    const auto rise = [](double k, double centre) {
        if (!(centre > 0.0) || !std::isfinite(centre)) return 1.0;
        const double x = std::log2(k / centre) + 0.5;
        return x <= 0.0 ? 0.0 : x >= 1.0 ? 1.0 : 0.5 - 0.5 * std::cos(kPi * x);
    };
    const double low = p.windowLow > 0.0 ? rise(k, p.windowLow) : 1.0;
    const double high = std::isfinite(p.windowHigh) ? 1.0 - rise(k, p.windowHigh) : 1.0;
    return low * high;
}

} // namespace fabsim::ocean
