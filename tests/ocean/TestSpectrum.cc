/// @brief Oracles for the spectra and spreading functions (../shared/reference/ocean-waves.md
/// Sec. 5: O5 analytic m0, O6 normalisation, JONSWAP/PM and TMA continuity), the depth layers'
/// error bounds (Sec. 2.6), and the input errors of bad parameters.
#include "fabsim/core/Error.h"
#include "fabsim/core/Math.h"
#include "fabsim/ocean/DepthLayers.h"
#include "fabsim/ocean/SpectralOcean.h"
#include "fabsim/ocean/Spectrum.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace fabsim;
using namespace fabsim::ocean;

namespace {

double integrateSpreading(const SpectrumParams& p, double omega)
{
    // Trapezoid rule in phi with theta = phi + sin(phi): periodic, nodes crowded at +-pi where
    // |cos(theta/2)|^{2s} has a cusp; the kinks of positive cos^2 converge as 1/n^2.
    constexpr int kNodes = 4000;
    double sum = 0.0;
    for (int i = 0; i < kNodes; ++i) {
        const double phi = -kPi + 2 * kPi * i / kNodes;
        sum += spreading(p, omega, phi + std::sin(phi)) * (1 + std::cos(phi));
    }
    return sum * 2 * kPi / kNodes;
}

/// The variance integral of S(omega) by the midpoint rule in ln(omega).
double frequencyIntegral(const SpectrumParams& p, double omegaMax = 0.0)
{
    const double wp = peakOmega(p);
    double sum = 0.0;
    constexpr int kNodes = 40000;
    const double lo = std::log(0.2 * wp), hi = std::log(omegaMax > 0.0 ? omegaMax : 200 * wp);
    for (int i = 0; i < kNodes; ++i) {
        const double w = std::exp(lo + (hi - lo) * (i + 0.5) / kNodes);
        sum += frequencySpectrum(p, w) * w * (hi - lo) / kNodes;
    }
    return sum;
}

std::string errorPath(const SpectrumParams& p)
{
    try {
        validate(p);
    } catch (const InputError& e) {
        return e.path();
    }
    return "";
}

} // namespace

TEST(Spectrum, SpreadingFunctionsIntegrateToOne)
{
    // O6: every model, at frequencies from 0.3 to 10 omega_p, with and without swell.
    SpectrumParams p;
    const double wp = peakOmega(p);
    for (SpreadingKind kind : {SpreadingKind::Uniform, SpreadingKind::Cos2, SpreadingKind::PositiveCos2, SpreadingKind::Cos2s,
                               SpreadingKind::Mitsuyasu, SpreadingKind::Hasselmann, SpreadingKind::DonelanBanner})
        for (double swell : {0.0, 0.6, -0.5})
            for (double ratio : {0.3, 0.9, 1.0, 1.3, 2.5, 10.0}) {
                p.spreading = kind;
                p.swell = swell;
                EXPECT_NEAR(integrateSpreading(p, ratio * wp), 1.0, 1e-6) << spreadingName(kind) << " swell " << swell << " ratio " << ratio;
            }
    p.spreading = SpreadingKind::Cos2s;
    p.swell = 0.0;
    for (double s : {0.5, 3.0, 30.0, 300.0}) {
        p.spreadingExponent = s;
        EXPECT_NEAR(integrateSpreading(p, wp), 1.0, 1e-9) << s;
    }
}

TEST(Spectrum, SpreadingPeaksDownwindAndSwellNarrowsIt)
{
    SpectrumParams p;
    // theta is measured from the wind (spec Sec. 3.2); directionalSpectrum turns the lattice
    // angle by the wind direction.
    const double wp = peakOmega(p), k = wp * wp / 9.81;
    EXPECT_GT(spreading(p, wp, 0.0), spreading(p, wp, 0.5));
    EXPECT_GT(spreading(p, wp, 0.5), spreading(p, wp, kPi));
    const double plain = spreading(p, wp, 0.0);
    p.swell = 1.0;
    EXPECT_GT(spreading(p, wp, 0.0), 1.5 * plain);
    p.windDirection = 40.0;
    const double wind = 40.0 * kPi / 180.0;
    EXPECT_GT(directionalSpectrum(p, k * std::cos(wind), k * std::sin(wind)), 10 * directionalSpectrum(p, k, 0.0));
}

TEST(Spectrum, JonswapWithGammaOneIsPiersonMoskowitzAndTmaFactorIsContinuous)
{
    SpectrumParams p;
    p.gamma = 1.0;
    const double wp = peakOmega(p), alpha = spectrumAlpha(p);
    for (double w : {0.5 * wp, wp, 1.7 * wp, 4 * wp}) {
        const double pm = alpha * 9.81 * 9.81 / std::pow(w, 5) * std::exp(-1.25 * std::pow(wp / w, 4));
        EXPECT_NEAR(frequencySpectrum(p, w), pm, 1e-14 * pm);
    }
    for (double edge : {1.0, 2.0}) EXPECT_NEAR(kitaigorodskiiFactor(edge - 1e-9), kitaigorodskiiFactor(edge + 1e-9), 1e-8);
    EXPECT_DOUBLE_EQ(kitaigorodskiiFactor(1.0), 0.5);
}

TEST(Spectrum, PiersonMoskowitzVarianceIsTheClosedForm)
{
    // O5 analytic: PM m0 = alpha g^2 / (5 omega_p^4); at U = 10 m/s Hs = 4 sqrt(m0) ~ 2.1 m.
    SpectrumParams p;
    p.spectrum = SpectrumKind::PiersonMoskowitz;
    const double wp = peakOmega(p), m0 = kPhillipsAlpha * 9.81 * 9.81 / (5 * std::pow(wp, 4));
    EXPECT_NEAR(frequencyIntegral(p), m0, 1e-4 * m0);
    EXPECT_NEAR(4 * std::sqrt(m0), 2.15, 0.1);
    // JONSWAP at U = 10 m/s, F = 100 km: omega_p = 1.008 rad/s, Hs = 2.14 m [spec Sec. 3.1].
    SpectrumParams j;
    EXPECT_NEAR(peakOmega(j), 1.008, 0.002);
    EXPECT_NEAR(4 * std::sqrt(frequencyIntegral(j)), 2.14, 0.03);
}

TEST(Spectrum, LatticeVarianceMatchesTheSpectrumIntegral)
{
    // O5: the lattice sum of S dk^2 is within 0.5% of the integral of S(omega) over the same
    // band (a sharp cut inside the lattice's Nyquist circle) at N = 256: PM at L = 5 lambda_p,
    // JONSWAP (its peak is narrower: sigma = 0.07) at L = 8 lambda_p.
    for (SpectrumKind kind : {SpectrumKind::PiersonMoskowitz, SpectrumKind::Jonswap}) {
        SpectrumParams p;
        p.spectrum = kind;
        p.resolution = 256;
        const double kp = peakOmega(p) * peakOmega(p) / 9.81;
        p.tileSize = (kind == SpectrumKind::Jonswap ? 8 : 5) * 2 * kPi / kp;
        const double kb = 0.9 * kPi * p.resolution / p.tileSize;
        p.minWavelength = 2 * kPi / kb;
        p.bandFilter = BandFilter::Sharp;
        const SpectralOcean ocean(p);
        const double m0 = frequencyIntegral(p, std::sqrt(9.81 * kb));
        EXPECT_NEAR(ocean.expectedVariance(), m0, 0.005 * m0) << spectrumName(kind);
        std::printf("%s: lattice variance / integral = %.5f\n", spectrumName(kind), ocean.expectedVariance() / m0);
    }
}

TEST(Spectrum, DirectionalSpectrumIntegratesToTheFrequencyVariance)
{
    // S(kx, ky) = S(omega) D (d omega / dk) / k: its polar integral equals the 1D integral,
    // in finite depth too (TMA), where d omega / dk is the finite-depth one.
    SpectrumParams p;
    p.spectrum = SpectrumKind::Tma;
    p.depth = 12.0;
    const double wp = peakOmega(p);
    double sum = 0.0;
    const int nk = 3000, nt = 256;
    const double k0 = std::log(0.02 * wp * wp / 9.81), k1 = std::log(400 * wp * wp / 9.81);
    for (int i = 0; i < nk; ++i) {
        const double k = std::exp(k0 + (k1 - k0) * (i + 0.5) / nk);
        for (int j = 0; j < nt; ++j) {
            const double th = -kPi + 2 * kPi * (j + 0.5) / nt;
            sum += directionalSpectrum(p, k * std::cos(th), k * std::sin(th)) * k * k * (k1 - k0) / nk * 2 * kPi / nt;
        }
    }
    const double m0 = frequencyIntegral(p);
    EXPECT_NEAR(sum, m0, 2e-3 * m0);
}

TEST(Spectrum, BadParametersNameTheFieldAndTheFix)
{
    SpectrumParams p;
    EXPECT_EQ(errorPath(p), "");
    auto bad = [&](auto change, const char* field) {
        SpectrumParams q = p;
        change(q);
        EXPECT_EQ(errorPath(q), field);
    };
    bad([](SpectrumParams& q) { q.fetch = -5.0; }, "fetch");
    bad([](SpectrumParams& q) { q.resolution = 100; }, "resolution");
    bad([](SpectrumParams& q) { q.windSpeed = 0.0; }, "windSpeed");
    bad([](SpectrumParams& q) { q.gamma = 0.5; }, "gamma");
    bad([](SpectrumParams& q) { q.spectrum = SpectrumKind::Tma; }, "depth");
    bad([](SpectrumParams& q) { q.maxWavelength = 1.0, q.minWavelength = 2.0; }, "maxWavelength");
    bad([](SpectrumParams& q) { q.depthLayers = 1; }, "depthLayers");
    bad([](SpectrumParams& q) { q.loopPeriod = 3.0; }, "loopPeriod");
    bad([](SpectrumParams& q) { q.swell = -2.0; }, "swell");
    try {
        spectrumFromName("jonswop");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_EQ(e.path(), "spectrum");
        EXPECT_NE(std::string(e.what()).find("\"jonswap\""), std::string::npos) << e.what();
    }
    EXPECT_EQ(spectrumFromName("tma"), SpectrumKind::Tma);
    EXPECT_EQ(spreadingFromName("donelan_banner"), SpreadingKind::DonelanBanner);
    EXPECT_THROW(spreadingFromName("cos3"), InputError);
}

TEST(DepthLayers, ChosenLayersMeetTheToleranceForEveryWavenumber)
{
    // Spec Sec. 2.6: the worst relative error of any component in the band is within the
    // tolerance (checked at wavenumbers between the ones the layer choice sampled); Hermite
    // needs fewer layers than linear; the top layer of linear at 1% is about 0.28 / k_max deep.
    const double kMin = 0.01, kMax = 3.0;
    for (double depth : {std::numeric_limits<double>::infinity(), 40.0}) {
        size_t linearCount = 0;
        for (DepthInterpolation interpolation : {DepthInterpolation::Linear, DepthInterpolation::Hermite}) {
            const DepthLayers layers = chooseDepthLayers(kMin, kMax, depth, 0.01, 0, interpolation);
            double worst = 0.0;
            for (int i = 0; i <= 500; ++i) worst = std::max(worst, layerError(layers.h, kMin * std::pow(kMax / kMin, i / 500.0), depth, interpolation));
            EXPECT_LT(worst, 0.0105) << int(interpolation) << " " << layers.h.size();
            if (interpolation == DepthInterpolation::Linear) {
                linearCount = layers.h.size();
                if (!std::isfinite(depth)) {
                    EXPECT_NEAR(-layers.h[1] * kMax, 0.28, 0.1);
                }
            } else {
                EXPECT_LT(layers.h.size(), linearCount);
            }
        }
    }
    // A fixed count: the achieved tolerance is reported and met.
    const DepthLayers four = chooseDepthLayers(kMin, kMax, std::numeric_limits<double>::infinity(), 0.01, 4, DepthInterpolation::Linear);
    EXPECT_LE(four.h.size(), 4u);
    EXPECT_GT(four.tolerance, 0.01);
    EXPECT_LT(layerError(four.h, 0.3, std::numeric_limits<double>::infinity(), DepthInterpolation::Linear), four.tolerance * 1.05);
}
