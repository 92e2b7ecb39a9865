/// @brief A static window in a Stokes swell [SS17 Sec. 6.1, Figs. 9c, 12]: the ocean outside the
/// window is a wave FAB, the window's water is simulated; probes in the window interior compare
/// the simulated surface with the procedural one. Shared by the ocean tests and the validation
/// program bench/WaveWindow.cc.
///
/// Slab two cells wide, two wavelengths long (x in [0, 2 lambda]) over a bed at depth d. In label
/// space the window is x0 in [lambda / 2, 3 lambda / 2], h <= 0; the FAB is the rest of the water.
/// Both are deformed by the wave map, and the window's water starts on the procedural surface
/// with procedural velocities.
#pragma once

#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"
#include "fabsim/solver/Simulation.h"

#include <cmath>
#include <complex>
#include <vector>

namespace fabsim::testscenes {

struct WaveWindowCase {
    double cellsPerWavelength = 32;
    double steepness = 0.03;          ///< a / lambda
    double kd = kPi;                  ///< k d (bed depth)
    double periods = 5;
    bool surfaceOnlyVelocity = false; ///< a Fig. 9b mistake: the surface's velocity at every depth (no e^{kh})
    bool heightField = false;         ///< a Fig. 9b mistake: a height-field FAB with the surface's vertical velocity
    transfer::Scheme scheme = transfer::Scheme::Apic;
    bool flipAffine = transfer::Params{}.flipAffine; ///< FLIP only: its particles carry C
    double windowSpeed = 0.0;         ///< m/s along +x: the window is carried across the swell (label space)
    std::vector<ocean::StokesWave> extraWaves; ///< more waves superposed on the first (other directions)
    bool threeD = false;              ///< a square window in a 2 x 2 wavelength domain instead of a slab
    double windowWavelengths = 1.0;   ///< the slab window's length in wavelengths (the domain is half a wavelength longer each side)
    double cfl = 1.0;                 ///< the solver's CFL number (cells per substep)
    uint64_t seed = 1;                ///< the seeding's jitter seed (seeding::Params::seed)
    fab::Damping damping;             ///< the FAB's damping of the window's water near its walls (off by default)
    bool inverseLattice = true;       ///< the FAB's labels from the ocean's inverse lattice, as scenes do (false: Newton everywhere)
    bool curvatureCorrection = surface::Params{}.curvatureCorrection; ///< the particle surface's (surface::Params)
};

struct WaveWindowResult {
    double rmsError = 0;     ///< RMS over interior probes and frames of (simulated - procedural), over a
    double maxError = 0;     ///< over a
    double meanError = 0;    ///< mean of (simulated - procedural) over a: a level offset
    double rmsHeight = 0;    ///< RMS of the procedural surface at the probes (about its mean), over a
    double amplitudeRatio = 0; ///< last period's first harmonic at the middle probe, simulated / procedural
    double phaseDrift = 0;   ///< last period's lag of the simulated surface behind the procedural, in periods
    /// The simulated wave's phase speed / the procedural one - 1, from how the last period's
    /// phase lag grows along the slab's probes (a progressive wave entering at the window's
    /// upwind seam in phase: lag(x) = -k eps / (1 + eps) (x - seam)); 0 in 3D.
    double phaseSpeedError = 0;
    /// The error's first harmonic over the last period along the slab's probes, fitted as a wave
    /// travelling with the swell plus one travelling against it at the swell's k, amplitudes
    /// over a (a partly reflected wave shows as `againstError`); 0 in 3D or with a moving
    /// window. Over the probes' half wavelength an error of another shape (a phase speed error
    /// growing along x) splits between the two, and the frames of the "last period" span 1.04
    /// periods at 24 fps, which mixes the parts by about 4%: a diagnostic, not an exact split.
    double withError = 0, againstError = 0;
    double countChange = 0;  ///< simulated particles at the end / at the start - 1
    int substeps = 0;
    size_t temporaryParticles = 0; ///< FAB seeding candidates followed, summed over the run
    StageTimes times; ///< summed over the run
};

inline WaveWindowResult runWaveWindow(const WaveWindowCase& c)
{
    const double lambda = 1.0, k = 2 * kPi / lambda, d = c.kd / k, a = c.steepness * lambda;
    const double dx = lambda / c.cellsPerWavelength;
    std::vector<ocean::StokesWave> waves{{{1, 0, 0}, a, lambda, 0.0}};
    waves.insert(waves.end(), c.extraWaves.begin(), c.extraWaves.end());
    auto train = std::make_shared<const ocean::WaveTrain>(waves, d);
    SimulationParams p;
    const double top = 3 * a + 4 * dx;
    const double omega = train->omega(0), period = 2 * kPi / omega;
    const double travel = std::abs(c.windowSpeed) * c.periods * period; // the domain holds the window's path
    const int ny = c.threeD ? int(std::lround(2 * lambda / dx)) : 2;
    const double length = c.threeD ? lambda : c.windowWavelengths * lambda; // of the window along x
    p.grid.resolution = {int(std::lround((length + lambda + travel) / dx)), ny, int(std::ceil((d + top) / dx))};
    p.grid.dx = dx;
    p.grid.origin = {0.0, 0.0, -d};
    p.transfer.scheme = c.scheme;
    p.transfer.flipAffine = c.flipAffine;
    p.cfl = c.cfl;
    p.seeding.seed = c.seed;
    p.surface.curvatureCorrection = c.curvatureCorrection;
    // Label space: the water is h <= 0; the window x0 in [lambda/2, 3 lambda/2] (the bed is the domain floor).
    const double start = c.windowSpeed >= 0 ? 0.5 * lambda : 0.5 * lambda + travel;
    const ShapePtr water = makeHalfSpace({0, 0, 0}, {0, 0, 1});
    const ShapePtr box = c.threeD ? makeBox({start, 0.5 * lambda, -10}, {start + lambda, 1.5 * lambda, 10})
                                  : makeBox({start, -10, -10}, {start + length, 10, 10});
    const ShapePtr window = makeIntersection({water, box});
    const ShapePtr ocean = makeDifference(water, box);
    fab::Fab fab;
    fab.name = "swell";
    const double keyTime = 1e3; // longer than any run: the window moves at a constant speed from t = 0
    const RigidMotion windowMotion({Keyframe{0.0, {}, {}}, Keyframe{keyTime, {c.windowSpeed * keyTime, 0, 0}, {}}}, Vec3d(0.0));
    // The lattice as the scene makes it (scene/OceanReader.cc): over the domain and 2 dx around.
    const Aabb domain{p.grid.origin, p.grid.maxCorner()};
    const ocean::InverseCachePtr inverse =
        c.inverseLattice ? std::make_shared<const ocean::InverseCache>(train, domain.expanded(2 * dx), ocean::inverseLatticeSpacing(*train, dx))
                         : nullptr;
    fab.shape = ocean::makeWaveFabShape(train, {ocean, windowMotion}, inverse);
    if (c.heightField) fab.shape = ocean::makeHeightFieldFabShape(train, ocean);
    fab.material = ocean::makeWaveMaterial(train, c.surfaceOnlyVelocity ? ocean::MaterialDepth::SurfaceOnly : ocean::MaterialDepth::Orbital, inverse);
    if (c.heightField) fab.material = nullptr; // the shape's (surface) velocity
    fab.damping = c.damping;
    Simulation sim(p, {}, {fab});
    sim.addLiquid(ocean::DeformedShape(train, window, 0.0), *ocean::makeWaveMaterial(train)); // exact, as scenes seed
    const size_t startCount = sim.particles().size();

    const int frames = int(std::lround(c.periods * period * p.frameRate));
    // Interior probes: the middle half of the window, away from the seams by lambda / 4 (they
    // ride with a moving window).
    std::vector<Vec3d> probes; // (x, y) of each probe at t = 0
    const double probeStep = c.threeD ? lambda / 8 : lambda / 16;
    for (double x = 0.25 * lambda; x <= length - 0.25 * lambda + 1e-9; x += probeStep) {
        if (!c.threeD) probes.push_back({start + x, dx, 0.0});
        else
            for (double y = 0.75 * lambda; y <= 1.25 * lambda + 1e-9; y += probeStep) probes.push_back({start + x, y, 0.0});
    }
    double heightSum = 0, heightSum2 = 0;
    double sum2 = 0, worst = 0, sum = 0;
    size_t samples = 0;
    std::vector<double> times, simulated, procedural; // the middle probe, for the phase
    std::vector<std::vector<double>> probeSimulated(probes.size()), probeProcedural(probes.size());
    WaveWindowResult r;
    for (int f = 1; f <= frames; ++f) {
        const FrameReport frame = sim.advanceFrame();
        r.substeps += frame.substeps;
        r.temporaryParticles += frame.temporaryParticles;
        r.times += frame.times;
        sim.updateSurface();
        const double t = sim.time();
        for (size_t q = 0; q < probes.size(); ++q) {
            const double x = probes[q][0] + c.windowSpeed * t, y = probes[q][1];
            const double eta = surface::surfaceHeightAbove(sim.grid(), {x, y, -0.5 * d}) - 0.5 * d;
            const double reference = train->surfaceHeight(x, y, t);
            heightSum += reference / a;
            heightSum2 += (reference / a) * (reference / a);
            const double e = (eta - reference) / a;
            sum2 += e * e;
            sum += e;
            worst = std::max(worst, std::abs(e));
            ++samples;
            probeSimulated[q].push_back(eta);
            probeProcedural[q].push_back(reference);
            if (q == probes.size() / 2) {
                times.push_back(t);
                simulated.push_back(eta);
                procedural.push_back(reference);
            }
        }
    }
    r.rmsError = std::sqrt(sum2 / double(samples));
    r.maxError = worst;
    r.meanError = sum / double(samples);
    r.rmsHeight = std::sqrt(std::max(0.0, heightSum2 / double(samples) - std::pow(heightSum / double(samples), 2)));
    // The first harmonic over the last period, sum of s(t) e^{i omega t}, and the samples in it;
    // the phase there is the lag that best aligns two series (least squares of sin/cos
    // projections at omega).
    using Complex = std::complex<double>;
    int lastPeriod = 0;
    for (const double t : times) lastPeriod += t >= times.back() - period;
    const auto harmonicOf = [&](const std::vector<double>& s) {
        Complex sum = 0;
        for (size_t i = 0; i < times.size(); ++i)
            if (times[i] >= times.back() - period) sum += s[i] * Complex(std::cos(omega * times[i]), std::sin(omega * times[i]));
        return sum;
    };
    double amplitude[2] = {0, 0};
    const auto phaseOf = [&](const std::vector<double>& s, double& harmonic) {
        const Complex h = harmonicOf(s);
        harmonic = std::hypot(h.real(), h.imag());
        return std::atan2(h.imag(), h.real());
    };
    double lag = phaseOf(simulated, amplitude[0]) - phaseOf(procedural, amplitude[1]);
    r.amplitudeRatio = amplitude[0] / amplitude[1];
    while (lag > kPi) lag -= 2 * kPi;
    while (lag < -kPi) lag += 2 * kPi;
    r.phaseDrift = lag / (2 * kPi);
    if (!c.threeD && c.windowSpeed == 0.0 && probes.size() > 2) {
        // Least-squares slope of each probe's lag along x, unwrapped probe to probe (they are in
        // x order, lambda / 16 apart, so neighbours differ by far less than pi).
        double sx = 0, sy = 0, sxx = 0, sxy = 0, ignored, previous = 0;
        for (size_t q = 0; q < probes.size(); ++q) {
            double l = phaseOf(probeSimulated[q], ignored) - phaseOf(probeProcedural[q], ignored);
            if (q > 0) {
                while (l > previous + kPi) l -= 2 * kPi;
                while (l < previous - kPi) l += 2 * kPi;
            }
            previous = l;
            const double x = probes[q][0];
            sx += x, sy += l, sxx += x * x, sxy += x * l;
        }
        const double n = double(probes.size());
        const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        r.phaseSpeedError = -slope / (k + slope);
        // The error e_q(t) = Re(E_q e^{-i omega t}) over the last period at each probe, and
        // E(x) = A e^{i k x} + B e^{-i k x} by least squares (a 2 x 2 complex normal system):
        // A travels with the swell (+x), B against it.
        std::vector<Complex> E(probes.size());
        for (size_t q = 0; q < probes.size(); ++q)
            E[q] = 2.0 * (harmonicOf(probeSimulated[q]) - harmonicOf(probeProcedural[q])) / double(lastPeriod);
        Complex m11 = 0, m12 = 0, m22 = 0, r1 = 0, r2 = 0;
        for (size_t q = 0; q < probes.size(); ++q) {
            const Complex f = std::exp(Complex(0, k * probes[q][0])), g = std::conj(f);
            m11 += std::conj(f) * f, m12 += std::conj(f) * g, m22 += std::conj(g) * g;
            r1 += std::conj(f) * E[q], r2 += std::conj(g) * E[q];
        }
        const Complex det = m11 * m22 - m12 * std::conj(m12);
        r.withError = std::abs((m22 * r1 - m12 * r2) / det) / a;
        r.againstError = std::abs((m11 * r2 - std::conj(m12) * r1) / det) / a;
    }
    r.countChange = double(sim.particles().size()) / double(startCount) - 1.0;
    return r;
}

} // namespace fabsim::testscenes
