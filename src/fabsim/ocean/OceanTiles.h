/// @brief Multi-tile spectra [SS17 Sec. 7.3, Fig. 14]: tiles of N x N cells chosen from the
/// largest visible extent and the shortest wavelength, with power windows that sum to one so
/// that no frequency counts twice; and the sum of ocean maps that combines them.
///
/// Rules (ocean-waves.md Sec. 2.8): the largest tile L_0 >= max(extent, 10 lambda_p); tile i
/// carries k in [m_lo dk_i, f_hi pi N / L_i] (m_lo lattice rings for enough directions, f_hi of
/// the Nyquist for enough samples per wavelength); successive tiles shrink by a non-integer
/// ratio r (no common period) small enough that neighbouring bands overlap by more than an
/// octave; tile i's amplitudes are multiplied by sqrt(W_i(k)), W_i a raised cosine in ln k over
/// one octave at each crossover, sum_i W_i = 1; independent random streams per tile. Maps are
/// summed in label space before anything nonlinear (inversion, Jacobian).
#pragma once

#include "fabsim/ocean/OceanMap.h"
#include "fabsim/ocean/Spectrum.h"

#include <vector>

namespace fabsim::ocean {

/// X(l, t) = l + sum_i (X_i(l, t) - l): displacements, velocities and their derivatives add.
class OceanSum final : public OceanMap {
public:
    explicit OceanSum(std::vector<OceanMapPtr> parts);
    size_t size() const { return mParts.size(); }
    const OceanMap& part(size_t i) const { return *mParts[i]; }

    void evaluate(const Vec3d& label, double t, Vec3d& x, Mat3d* jacobian) const override;
    Vec3d velocity(const Vec3d& label, double t) const override;
    Mat3d velocityJacobian(const Vec3d& label, double t) const override;
    void velocityAndJacobian(const Vec3d& label, double t, Vec3d& v, Mat3d& g) const override;
    double maxSpeed(double hMax) const override;
    double displacementBound() const override;
    double slopeBound() const override;
    void boundsBetween(double low, double high, double& displacement, double& slope) const override;
    bool isStill() const override;
    double maxWavenumber() const override;

private:
    std::vector<OceanMapPtr> mParts;
};

struct TileSettings {
    double largestExtent = 1000.0;  ///< m: the widest view (or simulated region) the ocean must cover without repeating
    double shortestWavelength = 1.0; ///< m: the smallest wave to carry (e.g. kMinCellsPerWavelength * dx)
    int lowestMode = 4;              ///< m_lo: a tile's lowest carried k is m_lo dk (except the largest tile's)
    double highFraction = 0.5;       ///< f_hi: a tile's highest carried k is f_hi times its Nyquist
    double ratio = 0.0;              ///< L_i / L_{i+1}; 0: automatic (0.93 x half the usable band ratio, non-integer)
};

/// The tiles: copies of `base` with their tileSize, seed and windowLow/windowHigh set (the
/// base's resolution, band-pass and loop period are shared). The smallest tile's power fades
/// over the octave above 2 pi / shortestWavelength. Throws InputError for settings
/// that cannot overlap (resolution too small for one octave of crossfade).
std::vector<SpectrumParams> planTiles(const SpectrumParams& base, const TileSettings& settings);

/// The planned tiles as one map (an OceanSum of SpectralOceans; one tile: that tile).
OceanMapPtr makeTiledOcean(const std::vector<SpectrumParams>& tiles);

} // namespace fabsim::ocean
