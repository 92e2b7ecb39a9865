/// @brief A static window in a Stokes swell [SS17 Sec. 6.1, Figs. 9c, 12; issue #8 Sec. 3]: the
/// ocean outside is a wave FAB, the window's water is simulated and must follow the procedural
/// surface; the Fig. 9b mistakes (the surface velocity at every depth, a height-field FAB with the
/// surface's own velocity) must be much worse.
#include "WaveWindow.h"

#include <gtest/gtest.h>

#include <cstdio>

using namespace fabsim;

namespace {

testscenes::WaveWindowResult window(double cells, bool surfaceOnly = false, double speed = 0.0, double periods = 5,
                                    bool heightField = false)
{
    testscenes::WaveWindowCase c;
    c.heightField = heightField;
    c.cellsPerWavelength = cells;
    c.surfaceOnlyVelocity = surfaceOnly;
    c.windowSpeed = speed;
    c.periods = periods;
    const testscenes::WaveWindowResult r = testscenes::runWaveWindow(c);
    std::printf("  %2.0f cells / wavelength%s, window %.1f m/s, %.0f periods: RMS %.2f%% a, max %.2f%% a, mean %+.2f%% a, phase drift %+.2f%% of a period, "
                "first harmonic %.3f, particles %+.2f%%\n",
                cells, surfaceOnly ? " (surface-only velocity)" : heightField ? " (height-field FAB)" : "", speed, periods, 100 * r.rmsError, 100 * r.maxError,
                100 * r.meanError, 100 * r.phaseDrift, r.amplitudeRatio, 100 * r.countChange);
    return r;
}

} // namespace

TEST(WaveWindow, SwellWindowFollowsTheProceduralSurface)
{
    // a / lambda = 0.03, k d = pi, 5 periods, window one wavelength long.
    const testscenes::WaveWindowResult coarse = window(16), fine = window(32);
    EXPECT_LT(std::abs(fine.phaseDrift), 0.02);  // issue #8: under 2% of a period
    EXPECT_LT(std::abs(fine.countChange), 0.02); // issue #8: within 2%
    EXPECT_LT(fine.rmsError, 0.6 * coarse.rmsError);
    EXPECT_LT(std::abs(fine.phaseDrift), std::abs(coarse.phaseDrift));
    // Undamped, the RMS target (3% of a at 32 cells) is missed: 4.2% (bench/RESULTS.md);
    // the damped window below meets it.
    // Fig. 9b, each at least 3x worse: the surface velocity carried to every depth (no e^{kh}),
    // and a height-field FAB moving with the surface's vertical velocity (its shape velocity).
    const testscenes::WaveWindowResult noDecay = window(32, true);
    EXPECT_GT(noDecay.rmsError, 3.0 * fine.rmsError);
    const testscenes::WaveWindowResult heightField = window(32, false, 0.0, 5, true);
    EXPECT_GT(heightField.rmsError, 3.0 * fine.rmsError);
}

TEST(WaveWindow, DampingNearTheWallsAbsorbsTheErrorTheWallsReflect)
{
    // The window's walls prescribe the material's normal velocity, so to an error wave inside the
    // window they are rigid: it reflects and stays. Damping toward the material velocity within
    // lambda / 4 of the walls [SS17 Sec. 3] absorbs it: 32 cells, 5 periods, seed 1
    // (bench/RESULTS.md). Undamped, the part of the error's first harmonic travelling against the
    // swell was 11% of a while the walls took the material velocity at t + dt; with its mean
    // over the step (FabBoundary) it is 5.5%, next to 6.7% travelling with the swell.
    testscenes::WaveWindowCase c;
    const testscenes::WaveWindowResult plain = testscenes::runWaveWindow(c);
    c.damping.width = 0.25;     // lambda / 4: the probes start there
    c.damping.strength = 16.0;  // 1/s at the walls, about 2 omega
    const testscenes::WaveWindowResult damped = testscenes::runWaveWindow(c);
    std::printf("  undamped: RMS %.2f%% a, drift %+.2f%%, error's first harmonic %.2f%% a with the swell, %.2f%% a against it\n"
                "  damped:   RMS %.2f%% a, drift %+.2f%%, error's first harmonic %.2f%% a with the swell, %.2f%% a against it\n",
                100 * plain.rmsError, 100 * plain.phaseDrift, 100 * plain.withError, 100 * plain.againstError, 100 * damped.rmsError,
                100 * damped.phaseDrift, 100 * damped.withError, 100 * damped.againstError);
    EXPECT_LT(damped.againstError, 0.5 * plain.againstError); // 5.46% -> 1.91% of a
    // 4.22% -> 2.46% of a (0.58x); seeds 2 and 3 read 3.83% -> 2.28% and 3.67% -> 2.59%.
    EXPECT_LT(damped.rmsError, 0.7 * plain.rmsError);
    EXPECT_LT(damped.rmsError, 0.03); // issue #8: 3% of a at 32 cells per wavelength
    EXPECT_LT(std::abs(damped.phaseDrift), 0.005);
    EXPECT_LT(std::abs(damped.countChange), 0.02);
}

TEST(WaveWindow, WindowCarriedAcrossTheSwellMatchesLikeAStaticOne)
{
    // Issue #8: a window moving across the swell at 2 m/s within 1.5x of the static window's
    // error. The window is keyframed in label space, so material crosses its FAB and the
    // material set update exchanges water at both seams [SS17 Fig. 3d]. Three periods (CI time).
    // The water it takes in is seeded from the ocean's labels (FabShape::leavingMaterial), in
    // strata along the surface; seeded on a lattice carried from t = 0, which a wavy surface
    // cuts at any height, the seam it moves into left a dent of 0.4 dx and the moving window
    // read 6.26% against the static one's 3.01% (bench/RESULTS.md).
    const testscenes::WaveWindowResult still = window(32, false, 0.0, 3), moving = window(32, false, 2.0, 3);
    EXPECT_LT(moving.rmsError, 1.5 * still.rmsError);
    EXPECT_LT(moving.rmsError, 0.025); // 1.8% of a: the window's own figure, so that it cannot grow 2.5x unseen
    EXPECT_LT(std::abs(moving.phaseDrift), 0.02);
    EXPECT_LT(std::abs(moving.countChange), 0.02);
}

TEST(WaveWindow, ProgressiveWavesTravelAtTheirPhaseSpeedAndConverge)
{
    // Issue #8 section 0, progressive waves: a slab window four wavelengths long between
    // wave-FAB ends (the upwind FAB drives the wave in, the downwind one takes it out), a = 1
    // cell, 5 periods; the phase speed from how the last period's phase lag grows along the
    // window (WaveWindowResult::phaseSpeedError). At k d = pi and k d = 1, 32 and 64 cells per
    // wavelength (the figures, with the 128-cell ones and other amplitudes, in bench/RESULTS.md).
    for (const double kd : {kPi, 1.0}) {
        double error[2];
        for (int level = 0; level < 2; ++level) {
            testscenes::WaveWindowCase c;
            c.cellsPerWavelength = 32 << level;
            c.steepness = 1.0 / c.cellsPerWavelength;
            c.kd = kd;
            c.windowWavelengths = 4;
            const testscenes::WaveWindowResult r = testscenes::runWaveWindow(c);
            error[level] = r.phaseSpeedError;
            std::printf("  progressive wave, k d %.2f, %.0f cells / wavelength, a = 1 cell: phase speed %+.2f%%, RMS %.2f%% a, "
                        "first harmonic %.3f\n", kd, c.cellsPerWavelength, 100 * r.phaseSpeedError, 100 * r.rmsError, r.amplitudeRatio);
        }
        // Within 1% at both resolutions (the bound, met at 32 cells since the particle
        // surface's curvature correction: -0.77% and +0.11%, from -1.3% and -0.6%). At k d = pi
        // the error falls with dx; at k d = 1 the 32-cell figure already lies within the
        // measure's resolution of zero, so both must stay within 0.3% instead.
        EXPECT_LT(std::abs(error[0]), 0.01) << kd;
        EXPECT_LT(std::abs(error[1]), 0.01) << kd;
        if (kd > 2.0) EXPECT_LT(std::abs(error[1]), 0.7 * std::abs(error[0])) << kd;
        else EXPECT_LT(std::max(std::abs(error[0]), std::abs(error[1])), 0.003) << kd;
        // FLIP at 32 cells, its particles carrying C (transfer::Params::flipAffine): -0.99% at
        // k d = pi (at the bound) and -0.24% at k d = 1; the classic transfer read -1.81% and -1.45%.
        testscenes::WaveWindowCase flip;
        flip.cellsPerWavelength = 32;
        flip.steepness = 1.0 / 32;
        flip.kd = kd;
        flip.windowWavelengths = 4;
        flip.scheme = transfer::Scheme::Flip;
        const testscenes::WaveWindowResult r = testscenes::runWaveWindow(flip);
        std::printf("  progressive wave, FLIP, k d %.2f, 32 cells / wavelength: phase speed %+.2f%%\n", kd, 100 * r.phaseSpeedError);
        EXPECT_LT(std::abs(r.phaseSpeedError), 0.01) << "FLIP, k d " << kd;
    }
}
