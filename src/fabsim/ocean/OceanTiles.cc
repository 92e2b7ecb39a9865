/// @brief Tile planning and the sum of ocean maps (ocean-waves.md Sec. 2.8).
#include "fabsim/ocean/OceanTiles.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Random.h"
#include "fabsim/ocean/SpectralOcean.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace fabsim::ocean {

OceanSum::OceanSum(std::vector<OceanMapPtr> parts) : mParts(std::move(parts)) {}

void OceanSum::evaluate(const Vec3d& label, double t, Vec3d& x, Mat3d* jacobian) const
{
    x = label;
    if (jacobian) *jacobian = Mat3d::identity();
    Vec3d xi;
    Mat3d ji;
    for (const OceanMapPtr& part : mParts) {
        part->evaluate(label, t, xi, jacobian ? &ji : nullptr);
        x += xi - label;
        if (!jacobian) continue;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) jacobian->m[r][c] += ji.m[r][c] - (r == c ? 1.0 : 0.0);
    }
}

Vec3d OceanSum::velocity(const Vec3d& label, double t) const
{
    Vec3d v(0.0);
    for (const OceanMapPtr& part : mParts) v += part->velocity(label, t);
    return v;
}

void OceanSum::velocityAndJacobian(const Vec3d& label, double t, Vec3d& v, Mat3d& g) const
{
    v = Vec3d(0.0);
    g = Mat3d();
    for (const OceanMapPtr& part : mParts) {
        Vec3d vi;
        Mat3d gi;
        part->velocityAndJacobian(label, t, vi, gi);
        v += vi;
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) g.m[r][c] += gi.m[r][c];
    }
}

Mat3d OceanSum::velocityJacobian(const Vec3d& label, double t) const
{
    Mat3d g;
    for (const OceanMapPtr& part : mParts) {
        const Mat3d gi = part->velocityJacobian(label, t);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) g.m[r][c] += gi.m[r][c];
    }
    return g;
}

double OceanSum::maxSpeed(double hMax) const
{
    double s = 0.0;
    for (const OceanMapPtr& part : mParts) s += part->maxSpeed(hMax);
    return s;
}

double OceanSum::displacementBound() const
{
    double s = 0.0;
    for (const OceanMapPtr& part : mParts) s += part->displacementBound();
    return s;
}

double OceanSum::slopeBound() const
{
    double s = 0.0;
    for (const OceanMapPtr& part : mParts) s += part->slopeBound();
    return s;
}

void OceanSum::boundsBetween(double low, double high, double& displacement, double& slope) const
{
    displacement = slope = 0.0;
    for (const OceanMapPtr& part : mParts) {
        double d, s;
        part->boundsBetween(low, high, d, s);
        displacement += d;
        slope += s;
    }
}

double OceanSum::maxWavenumber() const
{
    double k = 0.0;
    for (const OceanMapPtr& part : mParts) k = std::max(k, part->maxWavenumber());
    return k;
}

bool OceanSum::isStill() const
{
    for (const OceanMapPtr& part : mParts)
        if (!part->isStill()) return false;
    return true;
}

std::vector<SpectrumParams> planTiles(const SpectrumParams& base, const TileSettings& s)
{
    validate(base);
    if (!(s.largestExtent > 0.0)) throw InputError("tiles.largestExtent", "must be a positive length in m");
    if (!(s.shortestWavelength > 0.0)) throw InputError("tiles.shortestWavelength", "must be a positive length in m");
    if (s.lowestMode < 1) throw InputError("tiles.lowestMode", "must be at least 1 (4 to 8 gives 25 to 50 directions per ring)");
    if (!(s.highFraction > 0.0 && s.highFraction <= 1.0)) throw InputError("tiles.highFraction", "must be in (0, 1], e.g. 0.5");
    const int n = base.resolution;
    const double usable = s.highFraction * n / (2.0 * s.lowestMode); // k_hi / k_lo inside one tile
    const double ratio = s.ratio > 0.0 ? s.ratio : 0.93 * usable / 2.0;
    // Neighbouring bands must overlap by the crossfade's octave (usable / ratio >= 2), and
    // successive crossovers be an octave apart (ratio >= 2) so that a tile's two fades do not meet.
    if (!(usable / ratio >= 2.0) || !(ratio >= 2.0)) {
        // A ratio in [2, usable / 2] exists only when usable >= 4, i.e. N >= 8 lowestMode / highFraction.
        int needed = 1;
        while (needed < 8.0 * s.lowestMode / s.highFraction && needed < (1 << 20)) needed *= 2;
        char text[512];
        std::snprintf(text, sizeof text,
                      "tiles of %d cells cannot both overlap by an octave and keep their crossovers an octave apart (each "
                      "tile's usable band spans a ratio of %.3g, the tiles' ratio is %.3g); %s",
                      n, usable, ratio,
                      usable >= 4.0 ? ("give tiles.ratio between 2 and " + std::to_string(usable / 2.0)).c_str()
                                    : ("raise the resolution to " + std::to_string(needed) + " or more, lower tiles.lowest_mode (" +
                                       std::to_string(s.lowestMode) + "), or raise tiles.high_fraction").c_str());
        throw InputError(s.ratio > 0.0 ? "tiles.ratio" : "resolution", text);
    }
    const double kp = peakOmega(base) * peakOmega(base) / base.gravity; // deep-water peak wavenumber
    const double largest = std::max(s.largestExtent, 10.0 * 2.0 * kPi / kp);
    const double smallest = s.highFraction * n * s.shortestWavelength / 2.0; // f_hi pi N / L >= 2 pi / lambda_min
    const int count = largest <= smallest ? 1 : 1 + int(std::ceil(std::log(largest / smallest) / std::log(ratio)));
    std::vector<SpectrumParams> tiles(count, base);
    for (int i = 0; i < count; ++i) {
        SpectrumParams& t = tiles[i];
        t.tileSize = largest / std::pow(ratio, i);
        t.seed = hashMix(base.seed ^ (0x632be59bd9b4e019ull * uint64_t(i + 1))); // independent streams
        t.windowLow = 0.0;
        t.windowHigh = std::numeric_limits<double>::infinity();
    }
    // The smallest tile stops at the shortest wave: its power fades over the octave above it
    // (centred at sqrt 2 k_s), so no tile carries the waves shorter than the plan is for (the
    // last tile's lattice would otherwise reach its Nyquist, 2 f_hi^-1 times further: steep
    // short waves the view never asked for, which fold the surface).
    tiles.back().windowHigh = std::sqrt(2.0) * 2.0 * kPi / s.shortestWavelength;
    for (int i = 0; i + 1 < count; ++i) {
        // Crossover in the middle (in ln k) of the overlap of tile i's top and tile i+1's bottom.
        const double top = s.highFraction * kPi * n / tiles[i].tileSize;
        const double bottom = s.lowestMode * 2.0 * kPi / tiles[i + 1].tileSize;
        const double crossover = std::sqrt(top * bottom);
        tiles[i].windowHigh = crossover;
        tiles[i + 1].windowLow = crossover;
    }
    return tiles;
}

OceanMapPtr makeTiledOcean(const std::vector<SpectrumParams>& tiles)
{
    if (tiles.empty()) throw InputError("tiles", "need at least one tile");
    std::vector<OceanMapPtr> parts;
    for (const SpectrumParams& p : tiles) parts.push_back(std::make_shared<const SpectralOcean>(p));
    if (parts.size() == 1) return parts.front();
    return std::make_shared<const OceanSum>(std::move(parts));
}

} // namespace fabsim::ocean
