/// @brief Small linear waves [Lamb 1932, Secs. 227-228]: the first standing mode cos(k x) in a
/// closed tank one wavelength long, at a stated k d, cells per wavelength and amplitude in cells.
/// Prints the frequency error against omega^2 = g k tanh(k d) and the amplitude kept after the
/// run, so each suspect of issue #8 section 0 can be switched on and off from the command line.
///
///   fabsim_small_waves [--kd 1] [--cells 64] [--amp 0.3] [--periods 5] [--steps 100]
///                      [--scheme apic|flip|pic] [--vc 0|1] [--sep 0|1] [--density 0|1] [--walls 0|1]
///                      [--density-strength 0.2] [--dead-band 0] [--surface-band 0.1]
///                      [--R 2] [--r 0.5054] [--exact 0|1] [--curvature 0|1] [--jitter 1] [--flip-ratio 0.97] [--ppc 8]
///                      [--min-substeps 1] [--speed-memory 12] (with --steps 0: the solver's own
///                      CFL substeps per frame, and how many substeps its speed is remembered)
///                      [--trace 1] (prints t and the mode over a after every step or frame)
///   fabsim_small_waves --probe-flat 1    the flat-surface error over one cell of sub-cell positions
///   fabsim_small_waves --initial 1       the initial surface column by column
///   fabsim_small_waves --sheets 1|2      the surface's volume of thin sheets, seeded (1) or placed on
///                                        the strata (2: --ppc 4 is half density)
///   fabsim_small_waves --first-step 1|2  omega^2 seen by the first step (2: per face level, per
///                                        column, and with the air faces' velocities exact)
///   fabsim_small_waves --transfer 1|2|3  a quarter period in, the z faces' transferred w against
///                                        the particles' own (2: the exact field, transferred without C;
///                                        3: the exact field with its exact gradient as C)
/// A probe runs after every option is read, so the options around it set its case.
#include "StandingWave.h"
#include "fabsim/solver/Transfer.h"
#include "Usage.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace fabsim;

namespace {

struct Options {
    double kd = 1.0, cellsPerWavelength = 64, amplitudeCells = 0.3, periods = 5, stepsPerPeriod = 100;
    transfer::Scheme scheme = transfer::Scheme::Apic;
    bool volumeControl = true, separation = true, walls = true, density = false;
    double kernelRadius = 2.0, particleRadius = surface::Params{}.particleRadius;
    bool exact = true;
    bool curvature = true;
    double jitter = 1.0, flipRatio = 0.97;
    bool flipAffine = true;
    int particlesPerCell = 8;
    int minSubsteps = SimulationParams{}.minSubsteps; ///< per frame, with --steps 0 (the solver's CFL steps)
    int speedMemory = SimulationParams{}.cflSpeedMemory;
    double densityStrength = density::Params{}.strength, deadBand = density::Params{}.deadBand,
           surfaceDeadBand = density::Params{}.surfaceDeadBand;
};

/// The standing-wave case the options describe.
testscenes::StandingWaveCase toCase(const Options& o)
{
    testscenes::StandingWaveCase c;
    c.kd = o.kd;
    c.cellsPerWavelength = o.cellsPerWavelength;
    c.amplitudeCells = o.amplitudeCells;
    c.periods = o.periods;
    c.stepsPerPeriod = o.stepsPerPeriod;
    c.params.transfer.scheme = o.scheme;
    c.params.volumeControl = o.volumeControl;
    c.params.separation.enabled = o.separation;
    c.params.density.enabled = o.density;
    c.params.density.deadBand = o.deadBand;
    c.params.density.strength = o.densityStrength;
    c.params.density.surfaceDeadBand = o.surfaceDeadBand;
    c.params.pressure.separatingWalls = o.walls;
    c.params.surface.kernelRadius = o.kernelRadius;
    c.params.surface.particleRadius = o.particleRadius;
    c.params.surface.exactCrossings = o.exact;
    c.params.surface.curvatureCorrection = o.curvature;
    c.params.seeding.jitter = o.jitter;
    c.params.seeding.particlesPerCell = c.params.surface.particlesPerCell = o.particlesPerCell;
    c.params.transfer.flipRatio = o.flipRatio;
    c.params.transfer.flipAffine = o.flipAffine;
    c.params.minSubsteps = o.minSubsteps;
    c.params.cflSpeedMemory = o.speedMemory;
    return c;
}

/// The surface a flat layered block shows against its true top, as the top moves through a cell:
/// the static gain d(measured)/d(true) of the particle surface as the pressure solve sees it.
void probeFlat(const Options& o)
{
    const double dx = 1.0 / 16;
    std::printf("flat layered block, top moved through one cell in 20 steps (R %.2f, r %.4f, exact crossings %d):\n",
                o.kernelRadius, o.particleRadius, int(o.exact));
    for (int s = 0; s <= 20; ++s) {
        const double top = 0.5 + s * dx / 20;
        SimulationParams p;
        p.grid.resolution = {8, 2, 16};
        p.grid.dx = dx;
        p.surface.kernelRadius = o.kernelRadius;
        p.surface.particleRadius = o.particleRadius;
        p.surface.exactCrossings = o.exact;
        p.surface.curvatureCorrection = o.curvature;
        Simulation sim(p, {});
        sim.addLiquid(*makeBox({-1, -1, -1}, {2, 2, top}), Vec3d(0.0));
        sim.updateSurface();
        const double h = surface::surfaceHeightAbove(sim.grid(), {4.5 * dx, 1.5 * dx, 0.3}) + 0.3;
        // The continuous Zhu-Bridson zero on the same column, by bisection.
        Particles sorted = sim.particles();
        std::vector<uint32_t> cellStart;
        sorted.sortByCell(p.grid, cellStart);
        const auto f = [&](double z) {
            std::vector<float> phi;
            surface::sampleLiquidSdf(sorted, cellStart, p.grid, sim.params().surface, {Vec3d(4.5 * dx, 1.5 * dx, z)}, phi);
            return double(phi[0]);
        };
        double lo = top - dx, hi = top + dx;
        for (int it = 0; it < 50; ++it) (f(0.5 * (lo + hi)) < 0 ? lo : hi) = 0.5 * (lo + hi);
        std::printf("  top +%.2f cells: %zu particles, grid surface %+.4f cells, continuous zero %+.4f cells\n",
                    s / 20.0, sim.particles().size(), (h - top) / dx, (lo - top) / dx);
    }
}

/// omega^2 seen by the first step: the particles' vertical velocity after one step from rest,
/// against -a omega^2 dt cos(kx) sinh(kz)/sinh(kd) (least squares over all particles, and over
/// the particles within a cell of the surface).
void probeFirstStep(const Options& o, bool detail)
{
    testscenes::StandingWaveTank tank = testscenes::makeStandingWave(toCase(o));
    const double k = tank.k, d = tank.d, a = tank.a, dx = tank.dx;
    const double omega2 = 9.81 * k * std::tanh(k * d), dt = 2 * kPi / std::sqrt(omega2) / o.stepsPerPeriod;
    tank.sim.advance(dt);
    const Particles& particles = tank.sim.particles();
    double vf = 0, ff = 0, vfTop = 0, ffTop = 0;
    for (size_t i = 0; i < particles.size(); ++i) {
        const Vec3d& x = particles.position(i);
        const double f = -a * omega2 * dt * std::cos(k * x[0]) * std::sinh(k * x[2]) / std::sinh(k * d);
        const double v = particles.velocity(i)[2];
        vf += v * f, ff += f * f;
        if (x[2] > d - dx) vfTop += v * f, ffTop += f * f;
    }
    std::printf("first step: omega^2 ratio %.4f (all particles), %.4f (within a cell of the surface)\n", vf / ff, vfTop / ffTop);
    if (!detail) return;
    // The exact first step's velocity (its pressure is the mode's, p = rho g a cos(kx) cosh(kz) / cosh(kd)).
    const auto exactW = [&](double x, double z) { return -a * omega2 * dt * std::cos(k * x) * std::sinh(k * z) / std::sinh(k * d); };
    const auto exactU = [&](double x, double z) { return a * omega2 * dt * std::sin(k * x) * std::cosh(k * z) / std::sinh(k * d); };
    const MacGrid& grid = tank.sim.grid();
    const Array3<double>& w = grid.velocity()[2];
    const Array3<double>& u = grid.velocity()[0];
    const Array3<double>& phi = grid.liquidPhi();
    // The projection alone: the faces' share of the exact velocity, level by level.
    double interior = 0;
    for (int level = 1; level + 1 < w.size()[2]; ++level) {
        double wf = 0, ww = 0, uf = 0, uu = 0;
        for (int j = 0; j < w.size()[1]; ++j)
            for (int i = 0; i < w.size()[0]; ++i) {
                const double fw = exactW((i + 0.5) * dx, level * dx);
                wf += w(i, j, level) * fw, ww += fw * fw;
                if (i > 0 && i + 1 < u.size()[0]) {
                    const double fu = exactU(i * dx, (level + 0.5) * dx);
                    uf += u(i, j, level) * fu, uu += fu * fu;
                }
            }
        if (level == 1) interior = wf / ww;
        std::printf("  z faces at %2d cells (the surface at %.2f +- %.2f): w %.4f, u of the cells above %.4f of the exact\n", level,
                    d / dx, a / dx, wf / ww, uf / uu);
    }
    // The surface the ghost fluid sees (phi's linear zero between cell centres), column by column.
    for (int i = 0; i < phi.size()[0]; ++i) {
        const double x = (i + 0.5) * dx, exact = d + a * std::cos(k * x);
        for (int level = 0; level + 1 < phi.size()[2]; ++level) {
            const double below = phi(i, 0, level), above = phi(i, 0, level + 1);
            if (below >= 0 || above < 0) continue;
            const double h = (level + 0.5 + below / (below - above)) * dx;
            std::printf("  column %2d: surface %.4f cells, the ghost fluid's %+.4f cells from it\n", i, exact / dx, (h - exact) / dx);
            break;
        }
    }
    // The particles' share again with the faces above the exact surface set to the exact field
    // (times the projection's interior share): what the air faces' velocities cost the particles.
    MacGrid exactAir = grid;
    for (int axis = 0; axis < 3; axis += 2) {
        Array3<double>& f = exactAir.velocity()[axis];
        for (int level = 0; level < f.size()[2]; ++level)
            for (int j = 0; j < f.size()[1]; ++j)
                for (int i = 0; i < f.size()[0]; ++i) {
                    const double x = axis == 0 ? i * dx : (i + 0.5) * dx, z = axis == 2 ? level * dx : (level + 0.5) * dx;
                    if (z > d + a * std::cos(k * x)) f(i, j, level) = interior * (axis == 2 ? exactW(x, z) : exactU(x, z));
                }
    }
    Particles again = particles;
    transfer::gridToParticles(exactAir, again, tank.sim.params().transfer);
    double all = 0, allF = 0, top = 0, topF = 0;
    for (size_t i = 0; i < again.size(); ++i) {
        const Vec3d& x = again.position(i);
        const double f = exactW(x[0], x[2]), v = again.velocity(i)[2];
        all += v * f, allF += f * f;
        if (x[2] > d - dx) top += v * f, topF += f * f;
    }
    std::printf("  with the air faces exact (x %.4f): omega^2 ratio %.4f (all particles), %.4f (within a cell of the surface)\n",
                interior, all / allF, top / topF);
}

/// The particle-to-grid transfer's view of the particles' own velocity a quarter period in (the
/// velocity at its largest): the particles' w fitted to B cos(kx) sinh(kz) / sinh(kd), then the
/// z faces' transferred w against that fit, level by level (FLIP keeps the particles' velocity,
/// so a transfer that reads it low near the surface slows the wave).
void probeTransfer(const Options& o, int mode)
{
    testscenes::StandingWaveTank tank = testscenes::makeStandingWave(toCase(o));
    const double k = tank.k, d = tank.d, a = tank.a, dx = tank.dx;
    const double omega2 = 9.81 * k * std::tanh(k * d), dt = 2 * kPi / std::sqrt(omega2) / o.stepsPerPeriod;
    for (int s = 0; s < int(std::lround(o.stepsPerPeriod / 4)); ++s) tank.sim.advance(dt);
    Particles sorted = tank.sim.particles();
    const GridSpec& spec = tank.sim.params().grid;
    std::vector<uint32_t> cellStart;
    sorted.sortByCell(spec, cellStart);
    const auto shape = [&](double x, double z) { return std::cos(k * x) * std::sinh(k * z) / std::sinh(k * d); };
    double vf = 0, ff = 0;
    for (size_t i = 0; i < sorted.size(); ++i) {
        const Vec3d& x = sorted.position(i);
        vf += sorted.velocity(i)[2] * shape(x[0], x[2]), ff += shape(x[0], x[2]) * shape(x[0], x[2]);
    }
    const double B = vf / ff;
    double res = 0;
    for (size_t i = 0; i < sorted.size(); ++i) {
        const Vec3d& x = sorted.position(i);
        res += std::pow(sorted.velocity(i)[2] - B * shape(x[0], x[2]), 2);
    }
    std::printf("a quarter period in: particles' w = %.4g cos(kx) sinh(kz)/sinh(kd) (a omega = %.4g), rms residual %.3g\n", B,
                a * std::sqrt(omega2), std::sqrt(res / double(sorted.size())));
    // The particles' own fit cell level by level (their velocity's shape in depth).
    const int levels = spec.resolution[2];
    std::vector<double> lvf(levels, 0.0), lff(levels, 0.0), lres(levels, 0.0);
    std::vector<int> lcount(levels, 0);
    for (size_t i = 0; i < sorted.size(); ++i) {
        const Vec3d& x = sorted.position(i);
        const int l = std::clamp(int(x[2] / dx), 0, levels - 1);
        lvf[l] += sorted.velocity(i)[2] * shape(x[0], x[2]), lff[l] += shape(x[0], x[2]) * shape(x[0], x[2]);
        lres[l] += std::pow(sorted.velocity(i)[2] - B * shape(x[0], x[2]), 2);
        ++lcount[l];
    }
    for (int l = 0; l < levels; ++l)
        if (lcount[l] > 0)
            std::printf("  particles in cell level %2d: %5d, w fit %.4f of B, rms residual %.3g\n", l, lcount[l], lvf[l] / lff[l] / B,
                        std::sqrt(lres[l] / lcount[l]));
    MacGrid grid = tank.sim.grid();
    if (mode >= 2) { // the fitted exact field instead: as PIC (without C), or (3) with its exact gradient as C
        transfer::Params params = tank.sim.params().transfer;
        if (mode == 2) params.scheme = transfer::Scheme::Pic;
        for (size_t i = 0; i < sorted.size(); ++i) {
            const Vec3d& x = sorted.position(i);
            const double sx = std::sin(k * x[0]), cx = std::cos(k * x[0]);
            const double ch = std::cosh(k * x[2]) / std::sinh(k * d), sh = std::sinh(k * x[2]) / std::sinh(k * d);
            sorted.setVelocity(i, Vec3d(-B * sx * ch, 0.0, B * cx * sh));
            if (mode == 3 && sorted.hasAffine()) {
                Mat3d c; // d v_r / d x_q of u = -B sin(kx) C(z), w = B cos(kx) S(z)
                c.m[0][0] = -B * k * cx * ch;
                c.m[0][2] = -B * k * sx * sh;
                c.m[2][0] = -B * k * sx * sh;
                c.m[2][2] = B * k * cx * ch;
                sorted.setAffine(i, c);
            }
        }
        transfer::particlesToGrid(sorted, cellStart, grid, params);
    } else
    transfer::particlesToGrid(sorted, cellStart, grid, tank.sim.params().transfer);
    const Array3<double>& w = grid.velocity()[2];
    for (int level = 1; level + 1 < w.size()[2]; ++level) {
        double wf = 0, fsq = 0;
        int faces = 0;
        for (int j = 0; j < w.size()[1]; ++j)
            for (int i = 0; i < w.size()[0]; ++i) {
                if (!grid.valid()[2](i, j, level)) continue;
                const double f = B * shape((i + 0.5) * dx, level * dx);
                wf += w(i, j, level) * f, fsq += f * f, ++faces;
            }
        if (faces == 0) continue;
        std::printf("  z faces at %2d cells (surface %.2f): %3d transferred, w %.4f of the particles' fit\n", level, d / dx,
                    faces, wf / fsq);
    }
}

/// Sheets of thickness t (cells) across the tank's width, seeded: the volume the particle
/// surface encloses against the particles' own (N dx^3 / 8 and N dx^3 / ppc) and the seeded box's.
void probeSheets(const Options& o)
{
    const double dx = 1.0 / 16;
    for (double t : {0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 8.0})
        for (double offset : {0.0, 0.25}) {
            SimulationParams p;
            p.grid.resolution = {8, 8, 24};
            p.grid.dx = dx;
            p.surface.curvatureCorrection = o.curvature;
            // Simulation sets the surface's particles per cell to the seeding's, so --ppc 4 is a
            // liquid seeded at 4 whose surface's radii are set for 4, not an 8-per-cell liquid
            // spread to half density (that is --sheets 2).
            p.seeding.particlesPerCell = o.particlesPerCell;
            p.seeding.jitter = o.jitter;
            Simulation sim(p, {});
            const double z0 = 8 * dx + offset * dx;
            sim.addLiquid(*makeBox({-1, -1, z0}, {2, 2, z0 + t * dx}), Vec3d(0.0));
            sim.updateSurface();
            const double cells = double(sim.particles().size()) * dx * dx * dx; // the particles at one per cell
            const double volume = surface::liquidVolume(sim.grid()), box = 0.5 * 0.5 * t * dx;
            const int seeding = surface::Params{}.particlesPerCell; // the default seeding's 8
            std::printf("  sheet %.1f cells thick (offset %.2f): %zu particles, surface volume %.4f of N dx^3 / %d, %.4f of "
                        "N dx^3 / %d, %.4f of the box\n", t, offset, sim.particles().size(), volume / (cells / seeding), seeding,
                        volume / (cells / o.particlesPerCell), o.particlesPerCell, volume / box);
        }
}

/// Sheets of particles placed across the tank on the 2 x 2 x 2 strata of 8 per cell, every one
/// (--ppc 8) or one in two in a checkerboard (--ppc 4: a liquid spread to half the surface's
/// density, which seeding cannot make), 1, 2 and 4 cells thick on the centres' layer and a
/// quarter cell above it: the surface's volume against the particles' own (N dx^3 / 8).
void probePlacedSheets(const Options& o)
{
    const double dx = 1.0 / 16;
    GridSpec spec;
    spec.resolution = {8, 8, 24};
    spec.dx = dx;
    for (const int layers : {1, 2, 4})
        for (const double offset : {0.0, 0.25}) {
            Particles particles;
            particles.setOrigin(spec.origin);
            for (int k = 0; k < 2 * layers; ++k)
                for (int j = 0; j < 16; ++j)
                    for (int i = 0; i < 16; ++i)
                        if (o.particlesPerCell == 8 || (i + j + k) % 2 == 0)
                            particles.append({(i + 0.5) * 0.5 * dx, (j + 0.5) * 0.5 * dx, (8 + offset + (k + 0.5) * 0.5) * dx},
                                             Vec3d(0.0));
            std::vector<uint32_t> cellStart;
            particles.sortByCell(spec, cellStart);
            surface::Params params; // 8 per cell
            params.curvatureCorrection = o.curvature;
            MacGrid grid(spec);
            surface::buildLiquidSdf(particles, cellStart, grid, params);
            const double own = double(particles.size()) * dx * dx * dx / params.particlesPerCell;
            std::printf("  placed sheet %d cell(s) thick at %d per cell (offset %.2f): surface volume %.4f of the "
                        "particles' own\n", layers, o.particlesPerCell, offset, surface::liquidVolume(grid) / own);
        }
}

/// The initial surface column by column against d + a cos(kx).
void probeInitial(const Options& o)
{
    testscenes::StandingWaveTank tank = testscenes::makeStandingWave(toCase(o));
    const double k = tank.k, d = tank.d, a = tank.a, dx = tank.dx;
    tank.sim.updateSurface();
    for (int i = 0; i < tank.n; ++i) {
        const double x = (i + 0.5) * dx;
        double top = -1;
        for (const Vec3d& q : tank.sim.particles().positions())
            if (std::abs(q[0] - x) < 0.5 * dx && q[1] < dx) top = std::max(top, q[2]);
        const double h = surface::surfaceHeightAbove(tank.sim.grid(), {x, 0.5 * dx, d}) + d;
        std::printf("  column %2d: surface %+.4f cells from d + a cos(kx), top particle %+.4f cells below it\n", i,
                    (h - d - a * std::cos(k * x)) / dx, (d + a * std::cos(k * x) - top) / dx);
    }
}

} // namespace

int main(int argc, char** argv)
{
    const char* usage = "fabsim_small_waves: the first standing mode of a closed tank (issue #8 section 0).\n"
        "  --kd 1 --cells 64 --amp 0.3 (cells) --periods 5 --steps 100 (per period; 0 = the solver's CFL at 24 fps)\n"
        "  --scheme apic|flip|pic --flip-ratio 0.97 --vc 0|1 --sep 0|1 --walls 0|1 --ppc 8 --jitter 1\n"
        "  --R 2 --r 0.5054 --exact 0|1 (surface kernel radius, particle radius, exact crossings)\n"
        "  --density 0|1 --density-strength 0.2 --dead-band 0 --surface-band 0.1 (density projection; use with --vc 0)\n"
        "  --min-substeps 1 --speed-memory 12 (with --steps 0: substeps per frame at least, CFL speed memory in substeps)\n"
        "  --trace 1        print t and the mode / a after every step or frame\n"
        "  --probe-flat 1   flat-surface error over one cell of sub-cell positions\n"
        "  --initial 1      the initial surface column by column\n"
        "  --sheets 1|2     the surface's volume of thin sheets: seeded (1; --ppc seeds and sets the surface) or\n"
        "                   placed on the strata (2; --ppc 4 spreads an 8-per-cell liquid to half density)\n"
        "  --first-step 1   omega^2 seen by the first step (2: also per face level, per column of the surface, and\n"
        "                   the particles' share with the air faces' velocities exact)\n"
        "  --curvature 1    the particle surface's curvature correction (surface::Params::curvatureCorrection)\n"
        "  --transfer 1|2   a quarter period in, the z faces' transferred w against the particles' fit, level by level\n"
        "                   (2: the fitted field itself transferred without C; 3: with its exact gradient as C)\n"
        "  --flip-affine 1  FLIP's particles carry C for the transfers (transfer::Params::flipAffine)\n";
    if (const int code = bench::checkUsage(argc, argv, usage, {"--scheme"}); code >= 0) return code;
    Options o;
    bool trace = false;
    char probe = 0; // a probe instead of the run, after every option is read
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string key = argv[i];
        const char* v = argv[i + 1];
        if (key == "--kd") o.kd = std::atof(v);
        else if (key == "--cells") o.cellsPerWavelength = std::atof(v);
        else if (key == "--amp") o.amplitudeCells = std::atof(v);
        else if (key == "--periods") o.periods = std::atof(v);
        else if (key == "--steps") o.stepsPerPeriod = std::atof(v);
        else if (key == "--vc") o.volumeControl = std::atoi(v) != 0;
        else if (key == "--sep") o.separation = std::atoi(v) != 0;
        else if (key == "--density") o.density = std::atoi(v) != 0;
        else if (key == "--dead-band") o.deadBand = std::atof(v);
        else if (key == "--density-strength") o.densityStrength = std::atof(v);
        else if (key == "--surface-band") o.surfaceDeadBand = std::atof(v);
        else if (key == "--walls") o.walls = std::atoi(v) != 0;
        else if (key == "--R") o.kernelRadius = std::atof(v);
        else if (key == "--r") o.particleRadius = std::atof(v);
        else if (key == "--initial") probe = std::atoi(v) != 0 ? 'i' : probe;
        else if (key == "--first-step") probe = std::atoi(v) == 2 ? 'F' : std::atoi(v) != 0 ? 'f' : probe;
        else if (key == "--transfer") probe = std::atoi(v) == 3 ? 'U' : std::atoi(v) == 2 ? 'T' : std::atoi(v) != 0 ? 't' : probe;
        else if (key == "--sheets") probe = std::atoi(v) == 2 ? 'S' : std::atoi(v) != 0 ? 's' : probe;
        else if (key == "--probe-flat") probe = std::atoi(v) != 0 ? 'p' : probe;
        else if (key == "--exact") o.exact = std::atoi(v) != 0;
        else if (key == "--curvature") o.curvature = std::atoi(v) != 0;
        else if (key == "--jitter") o.jitter = std::atof(v);
        else if (key == "--ppc") o.particlesPerCell = std::atoi(v);
        else if (key == "--flip-ratio") o.flipRatio = std::atof(v);
        else if (key == "--flip-affine") o.flipAffine = std::atoi(v) != 0;
        else if (key == "--trace") trace = std::atoi(v) != 0;
        else if (key == "--min-substeps") o.minSubsteps = std::atoi(v);
        else if (key == "--speed-memory") o.speedMemory = std::atoi(v);
        else if (key == "--scheme")
            o.scheme = std::strcmp(v, "flip") == 0  ? transfer::Scheme::Flip
                       : std::strcmp(v, "pic") == 0 ? transfer::Scheme::Pic
                                                    : transfer::Scheme::Apic;
        else {
            std::fprintf(stderr, "fabsim_small_waves: unknown option %s\n%s", argv[i], usage);
            return 2;
        }
    }
    if (probe == 'i') probeInitial(o);
    if (probe == 'f' || probe == 'F') probeFirstStep(o, probe == 'F');
    if (probe == 'p') probeFlat(o);
    if (probe == 's') probeSheets(o);
    if (probe == 'S' && o.particlesPerCell != 8 && o.particlesPerCell != 4) {
        std::fprintf(stderr, "fabsim_small_waves: --sheets 2 takes --ppc 8 (every stratum) or 4 (one in two)\n");
        return 2;
    }
    if (probe == 'S') probePlacedSheets(o);
    if ((probe == 't' || probe == 'T' || probe == 'U') && !(o.stepsPerPeriod > 0)) {
        std::fprintf(stderr, "fabsim_small_waves: --transfer steps a quarter period at T / --steps; give --steps > 0\n");
        return 2;
    }
    if (probe == 't' || probe == 'T' || probe == 'U') probeTransfer(o, probe == 'U' ? 3 : probe == 'T' ? 2 : 1);
    if (probe) return 0;
    const testscenes::StandingWaveResult r = testscenes::runStandingWave(toCase(o));
    if (trace) { // the mode's time series, for plotting: t (s), mode / a
        const double a = o.amplitudeCells / o.cellsPerWavelength;
        for (size_t s = 0; s < r.times.size(); ++s) std::printf("%.5f %.5f\n", r.times[s], r.modes[s] / a);
    }
    if (r.crossings < 3) {
        std::fprintf(stderr, "fabsim_small_waves: %zu zero crossings, too few to fit a frequency; run more periods\n",
                     r.crossings);
        return 1;
    }
    // Against the third-order frequency as well: at a = 2 cells and 32 cells per wavelength k a = 0.39.
    const double ka = 2 * kPi * o.amplitudeCells / o.cellsPerWavelength;
    const double shift = testscenes::standingWaveNonlinearShift(ka, o.kd);
    std::printf("kd %.3f cells/lambda %.0f amp %.2f cells: omega %+.2f%%, amplitude kept %.3f (initial %.3f a); "
                "third order %+.2f%%, against it %+.2f%%\n", o.kd, o.cellsPerWavelength, o.amplitudeCells, 100 * r.omegaError,
                r.amplitudeKept, r.initialAmplitude, 100 * shift, 100 * ((1 + r.omegaError) / (1 + shift) - 1));
    return 0;
}
