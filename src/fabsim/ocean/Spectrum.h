/// @brief Empirical ocean wave spectra and directional spreading [H15 Secs. 5-6], as variance
/// densities over the wavenumber plane, with the band-pass and tile power windows that select
/// which wavenumbers an ocean carries [SS17 Secs. 6.2, 7.3].
///
/// Reference: ../shared/reference/ocean-waves.md (the project's spec) Sec. 3 for the formulas,
/// Sec. 2.1 for Phillips, Sec. 2.7 for the band-pass, Sec. 2.8 for the tile windows. Symbols:
/// U wind speed at 10 m (m/s), F fetch (m, not km: pitfall P11), g gravity (m/s^2), omega angular
/// frequency (rad/s), k wavenumber (rad/m), theta direction from the wind (rad, wrapped to
/// (-pi, pi]), d depth (m, infinity for deep water). S(omega) is the one-sided frequency variance
/// spectrum (m^2 s), D(omega, theta) the spreading with integral 1 over the full circle, and
///     S(kx, ky) = S(omega(k)) D(omega, theta) (d omega / d k) / k              [spec Sec. 3.3]
/// the directional wavenumber variance spectrum (m^4): its integral over the plane is the
/// surface variance m0 = Hs^2 / 16. Pure functions, thread-safe.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

namespace fabsim::ocean {

/// The frequency spectrum: Phillips [T01] (here with the physical constant of the Phillips
/// equilibrium range, spec Sec. 2.1), Pierson-Moskowitz, JONSWAP, TMA (JONSWAP times the
/// Kitaigorodskii finite-depth factor).
enum class SpectrumKind { Phillips, PiersonMoskowitz, Jonswap, Tma };
/// Directional spreading [spec Sec. 3.2]: uniform; Tessendorf's |khat . what|^2 (both ways);
/// cos^2 toward the wind only; cos-2s with a fixed s; Mitsuyasu, Hasselmann (cos-2s with s(omega));
/// Donelan-Banner (sech^2).
enum class SpreadingKind { Uniform, Cos2, PositiveCos2, Cos2s, Mitsuyasu, Hasselmann, DonelanBanner };
/// Band-pass edge: a hard cut, or a raised cosine in ln k over `bandRampRatio` inside the band.
enum class BandFilter { Sharp, Smooth };
/// Which part of the band-passed ocean a map carries: the kept band F, or the removed
/// remainder 1 - F of the same realisation (re-applied as displacement to output surfaces).
enum class OceanBand { Kept, Removed };
/// Between depth layers: linear [SS17 Sec. 5.2], or cubic Hermite using the analytic d/dh.
enum class DepthInterpolation { Linear, Hermite };

/// Minimum cells per wavelength a simulated wave should have (the default band-pass edge of a
/// windowed ocean, issue #8 section 0: the solver's frequency error is about 1-3% at 32 cells
/// per wavelength and grows below 16). A scene sets minWavelength = kMinCellsPerWavelength * dx.
constexpr double kMinCellsPerWavelength = 16.0;
/// Phillips' equilibrium-range constant (the alpha of Pierson-Moskowitz).
constexpr double kPhillipsAlpha = 8.1e-3;

/// Everything that defines a spectral ocean tile. Defaults: a 10 m/s wind blowing along +x over
/// 100 km of fetch in deep water, JONSWAP with Hasselmann spreading, a 256 m tile at 128^2.
struct SpectrumParams {
    SpectrumKind spectrum = SpectrumKind::Jonswap;
    SpreadingKind spreading = SpreadingKind::Hasselmann;
    double windSpeed = 10.0;       ///< U at 10 m, m/s (> 0)
    double fetch = 100e3;          ///< m (> 0); JONSWAP and TMA only
    double windDirection = 0.0;    ///< degrees counter-clockwise from +x: the direction waves travel
    double gamma = 3.3;            ///< JONSWAP peak enhancement (>= 1; 1 gives Pierson-Moskowitz)
    double spreadingExponent = 10; ///< s of SpreadingKind::Cos2s (> 0)
    double swell = 0.0;            ///< Horvath's xi in [-1, inf): > 0 narrows toward the wind, < 0 widens to uniform
    double smallWaveLength = 0.0;  ///< l of the exp(-k^2 l^2) short-wave fade, m (0: none)
    double tileSize = 256.0;       ///< L, m: the tile is periodic over L x L
    int resolution = 128;          ///< N: N x N lattice, a power of two >= 8
    uint64_t seed = 1;             ///< the realisation (SplitMix64 counter hash per wavenumber)
    double depth = std::numeric_limits<double>::infinity(); ///< d, m (TMA needs a finite one)
    double loopPeriod = 0.0;       ///< T, s: omega quantised to multiples of 2 pi / T (0: no loop)
    double amplitudeScale = 1.0;   ///< multiplies every amplitude (variance by its square)
    double minWavelength = 0.0;    ///< band-pass: shortest wavelength kept, m (0: up to the lattice Nyquist)
    double maxWavelength = std::numeric_limits<double>::infinity(); ///< band-pass: longest kept, m
    BandFilter bandFilter = BandFilter::Smooth;
    double bandRampRatio = 2.0;    ///< smooth filter: the ramp spans this ratio of k inside each edge (> 1)
    OceanBand band = OceanBand::Kept;
    /// Tile power window (set by planTiles): wavenumbers below `windowLow` and above
    /// `windowHigh` (rad/m) fade out over one octave centred there, power weights summing to 1
    /// across tiles [spec Sec. 2.8].
    double windowLow = 0.0;
    double windowHigh = std::numeric_limits<double>::infinity();
    int depthLayers = 0;           ///< number of depth layers (0: as few as `layerTolerance` needs)
    double layerTolerance = 0.01;  ///< depth layers: worst error of any component / its surface amplitude
    /// Hermite by default: 7 layers for 1% where linear needs 18 (bench/RESULTS.md, issue #8).
    DepthInterpolation depthInterpolation = DepthInterpolation::Hermite;
    double gravity = 9.81;
    bool allowBreaking = false;    ///< skip the steepness and Jacobian limits (breaking waves)
};

/// The spectrum's name in scene files: "phillips", "pierson_moskowitz", "jonswap", "tma".
/// Throws InputError(path) naming the accepted names.
SpectrumKind spectrumFromName(const std::string& name, const std::string& path = "spectrum");
/// "uniform", "cos2", "positive_cos2", "cos2s", "mitsuyasu", "hasselmann", "donelan_banner".
SpreadingKind spreadingFromName(const std::string& name, const std::string& path = "spreading");
const char* spectrumName(SpectrumKind kind);
const char* spreadingName(SpreadingKind kind);

/// Throws InputError with the field name and the fix when a parameter is out of range
/// (non-positive wind, negative fetch, N not a power of two, TMA in deep water, ...).
void validate(const SpectrumParams& p);

/// Peak angular frequency omega_p (rad/s) [spec Sec. 3.1]: PM 0.855 g/U; JONSWAP and TMA
/// 22 (g^2/(U F))^{1/3} (with the cube root the printed Horvath formula omits); Phillips the
/// peak k_p = sqrt(2/3) g / U^2 of its k^-3 e^{-1/(kL)^2} form [spec Sec. 2.1].
double peakOmega(const SpectrumParams& p);
/// JONSWAP's alpha = 0.076 (U^2/(F g))^0.22; PM's 8.1e-3.
double spectrumAlpha(const SpectrumParams& p);
/// S(omega), m^2 s (not defined for Phillips, which is a wavenumber spectrum: 0).
double frequencySpectrum(const SpectrumParams& p, double omega);
/// Kitaigorodskii's depth factor Phi(omega_h), omega_h = omega sqrt(d/g) [spec Sec. 3.1].
double kitaigorodskiiFactor(double omegaH);
/// D(omega, theta), 1/rad, integral 1 over (-pi, pi] [spec Sec. 3.2], with the swell factor.
double spreading(const SpectrumParams& p, double omega, double theta);
/// Q(s) of the cos-2s family, by lgamma so that large s do not overflow.
double cos2sNormalisation(double s);
/// S(kx, ky), m^4, before band-pass and tile windows. 0 at k = 0.
double directionalSpectrum(const SpectrumParams& p, double kx, double ky);
/// Amplitude filter of the band-pass at wavenumber k: F(k) for the kept band, 1 - F(k) for
/// the removed one (the two maps sum to the unfiltered realisation).
double bandFilter(const SpectrumParams& p, double k);
/// Power weight of the tile window at k (the amplitude is multiplied by its square root).
double tileWindow(const SpectrumParams& p, double k);

} // namespace fabsim::ocean
