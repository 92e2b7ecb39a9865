/// @brief Scene benchmark: dam break at N^3, 8 particles per cell. Reports particle-steps per
/// second, seconds per step by stage, CG iterations and peak memory as one JSON line.
///
/// Usage: fabsim_scene_bench N THREADS TOLERANCE [WARMUP_FRAMES] [MEASURED_FRAMES] [multigrid|ic0]
/// Run each configuration in its own process (bench/run_scene_bench.sh) so peak memory is its own.
#include "fabsim/solver/Simulation.h"

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/resource.h>

using namespace fabsim;

int main(int argc, char** argv)
{
    if (argc < 4) {
        std::fprintf(stderr, "usage: %s N THREADS TOLERANCE [WARMUP_FRAMES] [MEASURED_FRAMES] [multigrid|ic0]\n", argv[0]);
        return 64;
    }
    const int n = std::atoi(argv[1]);
    const int threads = std::atoi(argv[2]);
    const double tolerance = std::atof(argv[3]);
    const int warmup = argc > 4 ? std::atoi(argv[4]) : 6;
    const int measured = argc > 5 ? std::atoi(argv[5]) : 6;
    tbb::global_control control(tbb::global_control::max_allowed_parallelism, size_t(threads));
    SimulationParams p;
    p.grid.resolution = {n, n, n};
    p.grid.dx = 1.0 / n;
    p.pressure.tolerance = tolerance;
    if (argc > 6) {
        const std::string kind = argv[6];
        if (kind != "multigrid" && kind != "ic0") {
            std::fprintf(stderr, "%s: preconditioner must be multigrid or ic0, got \"%s\"\n", argv[0], argv[6]);
            return 64;
        }
        p.pressure.preconditioner = kind == "ic0" ? pressure::PreconditionerKind::Ic0 : pressure::PreconditionerKind::Multigrid;
    }
    Simulation sim(p, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
    for (int f = 0; f < warmup; ++f) sim.advanceFrame();
    long steps = 0, iterations = 0;
    StageTimes times;
    const auto start = std::chrono::steady_clock::now();
    for (int f = 0; f < measured; ++f) {
        const FrameReport r = sim.advanceFrame();
        steps += r.substeps;
        iterations += r.pressureIterations;
        times += r.times;
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    nlohmann::json j;
    j["resolution"] = n;
    j["threads"] = threads;
    j["cg_tolerance"] = tolerance;
    j["preconditioner"] = p.pressure.preconditioner == pressure::PreconditionerKind::Ic0 ? "ic0" : "multigrid";
    j["particles"] = sim.particles().size();
    j["steps"] = steps;
    j["seconds_per_step"] = wall / double(steps);
    j["particle_steps_per_second"] = double(sim.particles().size()) * double(steps) / wall;
    j["cg_iterations_per_step"] = double(iterations) / double(steps);
    j["peak_memory_mib"] = double(usage.ru_maxrss) / 1024.0;
    nlohmann::json stages;
    for (size_t s = 0; s < times.seconds.size(); ++s) stages[std::string(kStageNames[s])] = times.seconds[s] / double(steps);
    j["stage_seconds_per_step"] = stages;
    std::printf("%s\n", j.dump().c_str());
    return 0;
}
