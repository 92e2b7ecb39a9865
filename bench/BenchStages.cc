/// @brief Google Benchmark per stage of the time step, on a 64^3 dam break a quarter second in
/// (front running, ~0.5 M particles). Each iteration works on a fresh copy of that state, so no
/// benchmark times a stage on its own previous output.
///
/// Bandwidth: `BM_Triad` measures the machine's streaming bandwidth (STREAM's a = b + s c, 24
/// bytes per element, arrays far larger than the caches). The transfers and the CG matrix product
/// report the bytes they must move at least (each particle's attributes and each grid array once;
/// each matrix row's coefficients, neighbour rows, x and y once) as `bytes_per_second`, so the
/// distance to the triad's figure is the distance to the memory limit.
#include "fabsim/core/Parallel.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/solver/Advection.h"
#include "fabsim/solver/Boundary.h"
#include "fabsim/solver/Extrapolation.h"
#include "fabsim/solver/Forces.h"
#include "fabsim/solver/Simulation.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

using namespace fabsim;

namespace {

/// The state right before a step: particles sorted, grid after the previous step.
struct DamBreak {
    Simulation sim;
    std::vector<uint32_t> cellStart;

    static SimulationParams params(int n)
    {
        SimulationParams p;
        p.grid.resolution = {n, n, n};
        p.grid.dx = 1.0 / n;
        return p;
    }
    explicit DamBreak(int n) : sim(params(n), {})
    {
        sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
        for (int f = 0; f < 6; ++f) sim.advanceFrame();
        sim.particles().sortByCell(sim.params().grid, cellStart);
    }
};

DamBreak& state()
{
    static DamBreak s(64);
    return s;
}

/// Grid prepared up to the projection (transfer, gravity, surface, boundaries), for stages after it.
MacGrid preparedGrid(const DamBreak& s, double dt)
{
    MacGrid g = s.sim.grid();
    transfer::particlesToGrid(s.sim.particles(), s.cellStart, g, s.sim.params().transfer);
    extrapolation::extrapolateVelocity(g, 2);
    g.transferredVelocity() = g.velocity();
    forces::applyGravity(g, s.sim.params().gravity, dt);
    surface::buildLiquidSdf(s.sim.particles(), s.cellStart, g, s.sim.params().surface);
    boundary::rasterize({}, g);
    return g;
}

void setThreads(benchmark::State& st, std::unique_ptr<tbb::global_control>& c)
{
    c = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(st.range(0)));
}

/// Bytes a particle's position, velocity and (APIC) C take: what the transfers must stream.
double particleBytes(const Particles& p)
{
    return double(p.size()) * double(2 * sizeof(Vec3f) + (p.hasAffine() ? sizeof(Mat3f) : 0));
}
/// Bytes of the three face arrays of one double field.
double faceFieldBytes(const GridSpec& spec)
{
    double faces = 0;
    for (int a = 0; a < 3; ++a) {
        const Vec3i n = spec.faceResolution(a);
        faces += double(n[0]) * n[1] * n[2];
    }
    return 8.0 * faces;
}

void BM_Triad(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    const size_t n = size_t(1) << 24; // 3 x 128 MiB
    std::vector<double> a(n, 0.0), b(n, 1.0), d(n, 2.0);
    const double scalar = 3.0;
    for (auto _ : st) {
        parallelFor(0, n, [&](size_t i) { a[i] = b[i] + scalar * d[i]; }, 1 << 16);
        benchmark::DoNotOptimize(a.data());
        benchmark::ClobberMemory();
    }
    st.SetBytesProcessed(int64_t(st.iterations()) * int64_t(24 * n));
}

void BM_ParticlesToGrid(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    MacGrid g = s.sim.grid();
    for (auto _ : st) transfer::particlesToGrid(s.sim.particles(), s.cellStart, g, s.sim.params().transfer);
    st.counters["particles/s"] = benchmark::Counter(double(s.sim.particles().size()), benchmark::Counter::kIsIterationInvariantRate);
    // Particles read once; velocity and weight written once per face; the cell ranges read once.
    const double bytes = particleBytes(s.sim.particles()) + 2.0 * faceFieldBytes(s.sim.params().grid) +
                         4.0 * double(s.cellStart.size());
    st.SetBytesProcessed(int64_t(double(st.iterations()) * bytes));
}

void BM_Sort(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    std::vector<uint32_t> cellStart;
    for (auto _ : st) {
        st.PauseTiming();
        Particles p = s.sim.particles(); // in the order the last sort left (the next step's is close to it)
        st.ResumeTiming();
        p.sortByCell(s.sim.params().grid, cellStart);
        benchmark::DoNotOptimize(cellStart.data());
    }
    st.counters["particles/s"] = benchmark::Counter(double(s.sim.particles().size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_PoissonMultiply(benchmark::State& st)
{
    // y = A x on the dam break's pressure system: the CG kernel that streams the matrix.
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    const MacGrid prepared = preparedGrid(s, 0.004);
    projection::PoissonSystem system;
    projection::buildSystem(prepared, s.sim.params().pressure, system);
    const pressure::PoissonMatrix& A = system.matrix;
    std::vector<double> x(A.size(), 1.0), y;
    for (auto _ : st) {
        A.multiply(x, y);
        benchmark::DoNotOptimize(y.data());
    }
    st.counters["unknowns"] = double(A.size());
    // Per row: diag 8, plus 24, plusRow 12, minusRow 12 bytes, x and y 8 each.
    st.SetBytesProcessed(int64_t(double(st.iterations()) * 72.0 * double(A.size())));
}

void BM_LiquidSurface(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    MacGrid g = s.sim.grid();
    surface::Params params = s.sim.params().surface;
    params.exactCrossings = st.range(1) != 0; // the exact-zero pass for cells next to the surface
    for (auto _ : st) surface::buildLiquidSdf(s.sim.particles(), s.cellStart, g, params);
}

void BM_Projection(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    const double dt = 0.004;
    const MacGrid prepared = preparedGrid(s, dt);
    projection::Params params = s.sim.params().pressure;
    params.tolerance = st.range(1) == 3 ? 1e-3 : 1e-6;
    pressure::PcgSolver solver;
    projection::PoissonSystem system;
    int iterations = 0;
    for (auto _ : st) {
        st.PauseTiming();
        MacGrid g = prepared;
        st.ResumeTiming();
        iterations = projection::makeIncompressible(g, dt, params, solver, system).iterations;
    }
    st.counters["cg_iterations"] = iterations;
    st.counters["unknowns"] = double(system.matrix.size());
}

/// Times stage(particles) on a fresh copy of the dam-break particles each iteration (untimed copy).
template <typename Stage>
void timeOnFreshParticles(benchmark::State& st, const Particles& original, Stage&& stage)
{
    Particles p = original;
    for (auto _ : st) {
        st.PauseTiming();
        p = original;
        st.ResumeTiming();
        stage(p);
    }
}

void BM_GridToParticles(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    const MacGrid g = s.sim.grid();
    timeOnFreshParticles(st, s.sim.particles(), [&](Particles& p) { transfer::gridToParticles(g, p, s.sim.params().transfer); });
    st.counters["particles/s"] =
        benchmark::Counter(double(s.sim.particles().size()), benchmark::Counter::kIsIterationInvariantRate);
    // Positions read, velocities (and C) written; u and the FLIP u* read once per face.
    const Particles& p = s.sim.particles();
    const double bytes = particleBytes(p) + double(p.size()) * double(sizeof(Vec3f) + (p.hasAffine() ? sizeof(Mat3f) : 0)) +
                         2.0 * faceFieldBytes(s.sim.params().grid);
    st.SetBytesProcessed(int64_t(double(st.iterations()) * bytes));
}

void BM_Advection(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    const MacGrid g = s.sim.grid();
    timeOnFreshParticles(st, s.sim.particles(), [&](Particles& p) { advection::moveParticles(p, g, {}, 0.004); });
}

void BM_Separation(benchmark::State& st)
{
    // The binning and the pushes of particle separation, as the step runs it (after advection).
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    const SimulationParams& p = s.sim.params();
    size_t moved = 0;
    timeOnFreshParticles(st, s.sim.particles(), [&](Particles& q) {
        moved = separation::separateParticles(q, p.grid, {}, p.seeding.particlesPerCell, p.separation);
    });
    st.counters["moved"] = double(moved);
    st.counters["particles/s"] =
        benchmark::Counter(double(s.sim.particles().size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SurfaceBand(benchmark::State& st)
{
    // The output band alone: the cells near the surface and the kernel at their dx / 2 voxels.
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    s.sim.updateSurface();
    size_t voxels = 0;
    for (auto _ : st) voxels = s.sim.outputSurface(2).voxels.size();
    st.counters["voxels"] = double(voxels);
}

void BM_Meshing(benchmark::State& st)
{
    std::unique_ptr<tbb::global_control> c;
    setThreads(st, c);
    DamBreak& s = state();
    s.sim.updateSurface();
    size_t polygons = 0;
    for (auto _ : st) {
        // What a frame's surface output costs: the band at dx / 2, its level set and its mesh.
        const Simulation::SurfaceBand band = s.sim.outputSurface(2);
        const io::SurfaceMesh mesh = io::writeBandLevelSets({}, band.voxelSize, band.origin, band.voxels,
                                                            {{"surface", &band.united}}, true);
        polygons = mesh.triangles.size() + mesh.quads.size();
    }
    st.counters["polygons"] = double(polygons);
}

} // namespace

BENCHMARK(BM_Triad)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ParticlesToGrid)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sort)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PoissonMultiply)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_LiquidSurface)->Args({1, 0})->Args({1, 1})->Args({2, 0})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Projection)->Args({1, 3})->Args({2, 3})->Args({1, 6})->Args({2, 6})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GridToParticles)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Advection)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Separation)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SurfaceBand)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_Meshing)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

BENCHMARK_MAIN();
