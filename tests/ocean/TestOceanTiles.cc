/// @brief Oracles for multi-tile spectra (../shared/reference/ocean-waves.md Sec. 5, O13):
/// the power windows sum to one, the tiles together carry the spectrum's power once, and
/// independent tiles do not correlate.
#include "fabsim/core/Error.h"
#include "fabsim/ocean/OceanTiles.h"
#include "fabsim/ocean/SpectralOcean.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace fabsim;
using namespace fabsim::ocean;

namespace {

SpectrumParams tileBase()
{
    SpectrumParams p;
    p.resolution = 128;
    return p;
}

/// The polar integral of S(k) F(k)^2 over k in [k0, k1].
double bandIntegral(const SpectrumParams& p, double k0, double k1)
{
    double sum = 0.0;
    const int nk = 1500, nt = 128;
    for (int i = 0; i < nk; ++i) {
        const double k = std::exp(std::log(k0) + std::log(k1 / k0) * (i + 0.5) / nk);
        const double f = bandFilter(p, k);
        for (int j = 0; j < nt; ++j) {
            const double th = -kPi + 2 * kPi * (j + 0.5) / nt;
            sum += directionalSpectrum(p, k * std::cos(th), k * std::sin(th)) * f * f * k * k * std::log(k1 / k0) / nk * 2 * kPi / nt;
        }
    }
    return sum;
}

} // namespace

TEST(OceanTiles, PlanCoversTheExtentAndTheShortestWave)
{
    TileSettings s;
    s.largestExtent = 2000.0;
    s.shortestWavelength = 0.5;
    const std::vector<SpectrumParams> tiles = planTiles(tileBase(), s);
    ASSERT_GE(tiles.size(), 3u);
    EXPECT_GE(tiles.front().tileSize, s.largestExtent);
    // The smallest tile carries the shortest wave within f_hi of its Nyquist.
    EXPECT_GE(s.highFraction * kPi * 128 / tiles.back().tileSize, 2 * kPi / s.shortestWavelength * (1 - 1e-12));
    for (size_t i = 0; i + 1 < tiles.size(); ++i) {
        const double ratio = tiles[i].tileSize / tiles[i + 1].tileSize;
        EXPECT_GT(std::abs(ratio - std::round(ratio)), 0.05) << "commensurate tiles repeat together";
        EXPECT_NE(tiles[i].seed, tiles[i + 1].seed);
    }
    SpectrumParams coarse = tileBase();
    coarse.resolution = 64;
    EXPECT_THROW(planTiles(coarse, s), InputError);
}

TEST(OceanTiles, PowerWindowsSumToOne)
{
    // O13: sum_i W_i(k) = 1 on the covered band (up to the shortest wave), each W_i vanishes
    // outside its tile's band, and nothing is carried beyond the octave above the shortest wave.
    TileSettings s;
    s.largestExtent = 2000.0;
    s.shortestWavelength = 0.5;
    const std::vector<SpectrumParams> tiles = planTiles(tileBase(), s);
    const double k0 = 2 * kPi / tiles.front().tileSize, k1 = 2 * kPi / s.shortestWavelength;
    for (const double k : {2.0 * k1 * (1 + 1e-9), kPi * 128 / tiles.back().tileSize}) {
        double beyond = 0.0;
        for (const SpectrumParams& t : tiles) beyond += tileWindow(t, k);
        EXPECT_EQ(beyond, 0.0) << k;
    }
    for (int i = 0; i <= 2000; ++i) {
        const double k = k0 * std::pow(k1 / k0, i / 2000.0);
        double sum = 0.0;
        for (const SpectrumParams& t : tiles) {
            const double w = tileWindow(t, k);
            sum += w;
            if (w > 0.0) {
                EXPECT_LE(k, kPi * 128 / t.tileSize * (1 + 1e-12)); // below the tile's Nyquist
                if (t.windowLow > 0) {
                    EXPECT_GE(k, 4 * 2 * kPi / t.tileSize * (1 - 1e-12)); // above m_lo dk
                }
            }
        }
        EXPECT_NEAR(sum, 1.0, 1e-12) << k;
    }
}

TEST(OceanTiles, TilesTogetherCarryTheSpectrumPowerOnce)
{
    // O13: the tiles' lattice power adds up to the integral of S over the covered band (within
    // the lattice quadrature error, 3%), where amplitude crossfades would lose up to half; the
    // summed map's mean square height over realisations matches within 3 sigma; tiles do not
    // correlate.
    TileSettings s;
    s.largestExtent = 600.0;
    s.shortestWavelength = 1.0;
    SpectrumParams base = tileBase();
    base.minWavelength = s.shortestWavelength;
    const std::vector<SpectrumParams> tiles = planTiles(base, s);
    ASSERT_GE(tiles.size(), 2u);
    double lattice = 0.0;
    for (const SpectrumParams& t : tiles) lattice += SpectralOcean(t).expectedVariance();
    const double k0 = 2 * kPi / tiles.front().tileSize, k1 = 2 * kPi / s.shortestWavelength;
    const double exact = bandIntegral(base, k0, k1);
    EXPECT_NEAR(lattice, exact, 0.03 * exact);
    std::printf("%zu tiles (%.1f m ... %.2f m): lattice power / band integral = %.4f\n", tiles.size(), tiles.front().tileSize,
                tiles.back().tileSize, lattice / exact);

    const int realisations = 24, points = 400;
    std::vector<double> means;
    double cross = 0.0, crossNorm = 0.0;
    for (int r = 0; r < realisations; ++r) {
        SpectrumParams b = base;
        b.seed = 500 + r;
        const std::vector<SpectrumParams> ts = planTiles(b, s);
        const OceanMapPtr sum = makeTiledOcean(ts);
        const OceanSum& parts = dynamic_cast<const OceanSum&>(*sum);
        double m = 0.0;
        for (int i = 0; i < points; ++i) {
            const Vec3d l(ts.front().tileSize * std::fmod(0.618034 * i, 1.0), ts.front().tileSize * std::fmod(0.754878 * i, 1.0), 0.0);
            const double eta = sum->position(l, 1.0)[2];
            m += eta * eta / points;
            const double e0 = parts.part(0).position(l, 1.0)[2], e1 = parts.part(1).position(l, 1.0)[2];
            cross += e0 * e1;
            crossNorm += std::sqrt(e0 * e0 * e1 * e1);
        }
        means.push_back(m);
    }
    double mean = 0.0, var = 0.0;
    for (double m : means) mean += m / realisations;
    for (double m : means) var += (m - mean) * (m - mean) / (realisations - 1);
    EXPECT_NEAR(mean, lattice, 3 * std::sqrt(var / realisations)) << mean << " vs " << lattice;
    std::printf("summed tiles: mean eta^2 / lattice power = %.4f +- %.4f (1 sigma, %d realisations), tile cross-correlation %.4f\n",
                mean / lattice, std::sqrt(var / realisations) / lattice, realisations, cross / crossNorm);
    EXPECT_LT(std::abs(cross) / crossNorm, 0.1);
}

TEST(OceanTiles, VelocityAndJacobianInOneCallAreTheSeparateCallsBitForBit)
{
    // The inverse lattice's velocity nodes and the wave material's surface cells ask both at a
    // label in one call (a spectrum evaluates its fields once for both): the same bits as the
    // two calls, in the water, below the deepest layer and above the surface (h > 0).
    SpectrumParams a = tileBase(), b = tileBase();
    a.resolution = 32;
    b.resolution = 32;
    b.tileSize = 37.0;
    b.seed = 5;
    b.depth = 12.0;
    const auto first = std::make_shared<const SpectralOcean>(a), second = std::make_shared<const SpectralOcean>(b);
    const OceanSum sum({first, second});
    for (const OceanMap* map : {static_cast<const OceanMap*>(first.get()), static_cast<const OceanMap*>(&sum)})
        for (int n = 0; n < 200; ++n) {
            const Vec3d l(0.37 * n, 1.3 - 0.11 * n, -60.0 + 0.31 * n); // h from -60 m (below the layers) to +2 m
            const double t = 0.05 * n;
            Vec3d v;
            Mat3d g;
            map->velocityAndJacobian(l, t, v, g);
            const Vec3d v1 = map->velocity(l, t);
            const Mat3d g1 = map->velocityJacobian(l, t);
            for (int i = 0; i < 3; ++i) {
                EXPECT_EQ(v[i], v1[i]) << n;
                for (int j = 0; j < 3; ++j) EXPECT_EQ(g.m[i][j], g1.m[i][j]) << n;
            }
        }
}
