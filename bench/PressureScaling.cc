/// @brief Pressure solve scaling on the dam break: CG iterations and seconds per solve with the
/// multigrid and the MIC(0) preconditioner, on the same matrix, interleaved (issue #9).
///
/// The dam break (unit cube, block 0.4 x 1 x 0.6, 8 particles per cell) is run for a number of
/// frames (or of fixed 1/240 s steps, for grids too large to run far), then the next step is
/// prepared up to the projection (transfer, gravity, particle surface, walls) and its Poisson
/// system solved `--rounds` times with each preconditioner in turn. One JSON line per
/// preconditioner: iterations, seconds per solve (min and median), setup seconds, the whole
/// projection stage (with its separating-wall re-solves), the residual checked against the
/// matrix, the largest difference to the other preconditioner's pressure, and peak memory.
#include "Usage.h"

#include "fabsim/solver/Extrapolation.h"
#include "fabsim/solver/Forces.h"
#include "fabsim/solver/Boundary.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/solver/Simulation.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <string>
#include <sys/resource.h>
#include <time.h>

using namespace fabsim;

namespace {

const char* kUsage =
    "usage: fabsim_pressure_scaling --resolution N [--threads 2] [--tolerance 1e-6] [--frames 6]\n"
    "                               [--steps 0] [--rounds 3] [--preconditioner both|multigrid|ic0]\n"
    "                               [--transfer apic|flip] [--multigrid SWEEPS:BAND,...]\n"
    "                               [--state particles|block]\n"
    "  Runs the dam break at N^3 for --frames frames, then --steps fixed steps of 1/240 s, and\n"
    "  solves the next step's pressure system --rounds times with each preconditioner (interleaved).\n"
    "  --state block skips the particles: the first step's system of the block at rest (liquid\n"
    "  distance of the box, zero velocity plus gravity), for grids whose particles do not fit.\n"
    "  Prints one JSON line per preconditioner. --multigrid lists V-cycle variants to compare\n"
    "  (Gauss-Seidel sweeps and extra interface-band sweeps per side; default: the library's).\n";

double seconds(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

/// CPU seconds of the whole process (all threads): steadier than wall time on a shared machine.
double cpuSeconds()
{
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double peakMiB()
{
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    return double(usage.ru_maxrss) / 1024.0;
}

struct Measured {
    std::vector<double> solve, solveCpu, setup, stage;
    pressure::SolveReport report;
    int stageIterations = 0;
    std::vector<double> x;
    int levels = 0;
};

} // namespace

int main(int argc, char** argv)
{
    if (const int code = bench::checkUsage(argc, argv, kUsage, {"--preconditioner", "--transfer", "--multigrid", "--state"}); code >= 0)
        return code;
    std::map<std::string, std::string> opt = {{"--resolution", ""}, {"--threads", "2"}, {"--tolerance", "1e-6"},
                                              {"--frames", "6"},    {"--steps", "0"},   {"--rounds", "3"},
                                              {"--preconditioner", "both"}, {"--transfer", "apic"},
                                              {"--multigrid", ""}, {"--state", "particles"}};
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!opt.count(argv[i])) {
            std::fprintf(stderr, "%s: unknown option %s\n%s", argv[0], argv[i], kUsage);
            return 2;
        }
        opt[argv[i]] = argv[i + 1];
    }
    if (opt["--resolution"].empty()) {
        std::fprintf(stderr, "%s: --resolution is required\n%s", argv[0], kUsage);
        return 2;
    }
    const int n = std::stoi(opt["--resolution"]);
    const int threads = std::stoi(opt["--threads"]);
    const int rounds = std::max(1, std::stoi(opt["--rounds"]));
    struct Variant {
        std::string name;
        pressure::PreconditionerKind kind;
        pressure::MultigridParams multigrid;
    };
    std::vector<Variant> kinds;
    if (opt["--preconditioner"] != "ic0") {
        const pressure::MultigridParams defaults;
        std::string list = opt["--multigrid"].empty()
                               ? std::to_string(defaults.sweeps) + ":" + std::to_string(defaults.boundarySweeps)
                               : opt["--multigrid"];
        for (size_t at = 0; at < list.size();) {
            const size_t comma = std::min(list.find(',', at), list.size());
            const std::string item = list.substr(at, comma - at);
            pressure::MultigridParams mg;
            if (std::sscanf(item.c_str(), "%d:%d", &mg.sweeps, &mg.boundarySweeps) != 2) {
                std::fprintf(stderr, "%s: --multigrid: expected SWEEPS:BAND, got \"%s\"\n%s", argv[0], item.c_str(), kUsage);
                return 2;
            }
            kinds.push_back({"multigrid", pressure::PreconditionerKind::Multigrid, mg});
            at = comma + 1;
        }
    }
    if (opt["--preconditioner"] != "multigrid") kinds.push_back({"ic0", pressure::PreconditionerKind::Ic0, {}});
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, size_t(threads));

    SimulationParams p;
    p.grid.resolution = {n, n, n};
    p.grid.dx = 1.0 / n;
    p.pressure.tolerance = std::stod(opt["--tolerance"]);
    p.transfer.scheme = opt["--transfer"] == "flip" ? transfer::Scheme::Flip : transfer::Scheme::Apic;
    const auto started = std::chrono::steady_clock::now();
    const double dt = 1.0 / 240.0;
    const auto block = makeBox({0, 0, 0}, {0.4, 1, 0.6});
    MacGrid prepared;
    double time = 0;
    size_t particleCount = 0;
    if (opt["--state"] == "block") {
        prepared.reset(p.grid);
        Array3<double>& phi = prepared.liquidPhi();
        parallelFor(0, phi.count(), [&](size_t c) {
            const Vec3i ijk = phi.coordinates(c);
            phi[c] = block->signedDistance(prepared.spec().cellCenter(ijk[0], ijk[1], ijk[2]));
        }, 4096);
        prepared.velocity()[2].fill(p.gravity[2] * dt); // at rest, then gravity on every face
        boundary::rasterize({}, prepared);
    } else {
        Simulation sim(p, {});
        sim.addLiquid(*block, Vec3d(0.0));
        for (int f = 0; f < std::stoi(opt["--frames"]); ++f) sim.advanceFrame();
        for (int s = 0; s < std::stoi(opt["--steps"]); ++s) sim.advance(dt);
        time = sim.time();
        particleCount = sim.particles().size();
        // The next step up to the projection, as Simulation::advance runs it (no solids here).
        std::vector<uint32_t> cellStart;
        Particles particles = sim.particles();
        particles.sortByCell(p.grid, cellStart);
        prepared = sim.grid();
        transfer::particlesToGrid(particles, cellStart, prepared, p.transfer);
        extrapolation::extrapolateVelocity(prepared, 2);
        prepared.transferredVelocity() = prepared.velocity();
        forces::applyGravity(prepared, p.gravity, dt);
        surface::buildLiquidSdf(particles, cellStart, prepared, p.surface);
        boundary::rasterize({}, prepared);
    }
    const double simulated = seconds(started);

    projection::PoissonSystem system;
    projection::buildSystem(prepared, p.pressure, system);
    const pressure::PoissonMatrix& A = system.matrix;
    std::vector<double> b(A.size(), 0.0);
    for (size_t c = 0; c < system.row.count(); ++c) {
        const int32_t r = system.row[c];
        if (r < 0) continue;
        const Vec3i ijk = system.row.coordinates(c);
        b[size_t(r)] = -projection::cellDivergence(prepared, ijk[0], ijk[1], ijk[2]) * p.grid.dx;
    }

    std::vector<Measured> measured(kinds.size());
    pressure::PcgSolver solver;
    for (int round = 0; round < rounds; ++round)
        for (size_t k = 0; k < kinds.size(); ++k) {
            Measured& m = measured[k];
            const pressure::SolverParams params{p.pressure.tolerance, p.pressure.maxIterations, kinds[k].kind};
            solver.multigrid().setParams(kinds[k].multigrid);
            auto t0 = std::chrono::steady_clock::now();
            solver.preconditioner(kinds[k].kind).setup(A);
            m.setup.push_back(seconds(t0));
            t0 = std::chrono::steady_clock::now();
            const double cpu0 = cpuSeconds();
            m.report = solver.solve(A, b, m.x, params);
            m.solveCpu.push_back(cpuSeconds() - cpu0);
            m.solve.push_back(seconds(t0));
            if (kinds[k].kind == pressure::PreconditionerKind::Multigrid)
                m.levels = solver.multigrid().levels();
            // The whole stage, separating-wall re-solves included, on a fresh copy (untimed).
            MacGrid g = prepared;
            projection::Params stage = p.pressure;
            stage.preconditioner = kinds[k].kind;
            projection::PoissonSystem scratch;
            pressure::PcgSolver stageSolver;
            stageSolver.multigrid().setParams(kinds[k].multigrid);
            t0 = std::chrono::steady_clock::now();
            m.stageIterations = projection::makeIncompressible(g, dt, stage, stageSolver, scratch).iterations;
            m.stage.push_back(seconds(t0));
        }

    std::vector<double> ax;
    const auto median = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v[v.size() / 2];
    };
    for (size_t k = 0; k < kinds.size(); ++k) {
        const Measured& m = measured[k];
        A.multiply(m.x, ax);
        double rMax = 0, bMax = 0, xMax = 0, diff = 0;
        for (size_t r = 0; r < A.size(); ++r) {
            rMax = std::max(rMax, std::abs(ax[r] - b[r]));
            bMax = std::max(bMax, std::abs(b[r]));
            xMax = std::max(xMax, std::abs(m.x[r]));
            if (k > 0) diff = std::max(diff, std::abs(m.x[r] - measured[0].x[r]));
        }
        nlohmann::json j;
        j["resolution"] = n;
        j["threads"] = threads;
        j["tolerance"] = p.pressure.tolerance;
        j["state"] = opt["--state"];
        j["time"] = time;
        j["particles"] = particleCount;
        j["preconditioner"] = kinds[k].name;
        j["unknowns"] = A.size();
        j["levels"] = m.levels;
        j["iterations"] = m.report.iterations;
        j["converged"] = m.report.converged;
        j["residual_checked"] = rMax / bMax;
        j["solve_seconds_min"] = *std::min_element(m.solve.begin(), m.solve.end());
        j["solve_seconds_median"] = median(m.solve);
        j["solve_cpu_seconds_median"] = median(m.solveCpu);
        j["setup_seconds_median"] = median(m.setup);
        j["setup_seconds_min"] = *std::min_element(m.setup.begin(), m.setup.end());
        j["stage_seconds_median"] = median(m.stage);
        j["stage_iterations"] = m.stageIterations;
        if (k > 0) j["max_difference_to_first_relative"] = diff / xMax;
        if (kinds[k].kind == pressure::PreconditionerKind::Multigrid)
            j["multigrid"] = {{"sweeps", kinds[k].multigrid.sweeps}, {"band_sweeps", kinds[k].multigrid.boundarySweeps}};
        j["simulated_seconds"] = simulated;
        j["peak_memory_mib"] = peakMiB();
        std::printf("%s\n", j.dump().c_str());
    }
    return 0;
}
