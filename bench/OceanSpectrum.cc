/// @brief Spectral ocean figures for bench/RESULTS.md (issue #8 section 1): the depth-layer
/// error against the number of layers [SS17 Sec. 5.2; ocean-waves.md Sec. 2.6, O7], the time to
/// transform one time at several resolutions, and the per-point cost of evaluate, velocity and
/// the inverse map.
///
///   fabsim_ocean_spectrum [--spectrum jonswap] [--wind 10] [--fetch 100000] [--tile 256] [--points 100000]
#include "../tests/ocean/SpectralSupport.h"
#include "Usage.h"

#include "fabsim/ocean/SpectralOcean.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace fabsim;
using namespace fabsim::ocean;

namespace {

double seconds(std::chrono::steady_clock::time_point since)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// RMS over lattice nodes and depths in [-lambda_p / 2, 0] of |field - direct sum|, relative to
/// the RMS of the direct sum at the surface, for displacement and velocity.
void layerErrors(const SpectralOcean& ocean, const std::vector<SpectralComponent>& components, double depthRange, double& dispError,
                 double& velError)
{
    const int n = ocean.resolution();
    const double cell = ocean.tileSize() / n;
    double ed = 0, ev = 0, sd = 0, sv = 0;
    constexpr int kSamples = 300;
    for (int s = 0; s < kSamples; ++s) {
        const Vec3d l(cell * ((s * 7) % n), cell * ((s * 13 + 5) % n), -depthRange * std::fmod(0.6180339887 * s + 0.01, 1.0));
        const double t = 0.77 * s;
        const testing::DirectSample exact = testing::directSum(components, l, t, ocean.params().depth);
        const testing::DirectSample top = testing::directSum(components, {l[0], l[1], 0.0}, t, ocean.params().depth);
        const Vec3d dd = ocean.position(l, t) - l - exact.displacement, dv = ocean.velocity(l, t) - exact.velocity;
        ed += dot(dd, dd);
        ev += dot(dv, dv);
        sd += dot(top.displacement, top.displacement);
        sv += dot(top.velocity, top.velocity);
    }
    dispError = std::sqrt(ed / sd);
    velError = std::sqrt(ev / sv);
}

} // namespace

int main(int argc, char** argv)
{
    const char* usage = "fabsim_ocean_spectrum: spectral ocean figures (issue #8 section 1).\n"
                        "  --spectrum jonswap|pierson_moskowitz|phillips --wind 10 (m/s) --fetch 100000 (m) --tile 256 (m)\n"
                        "  --points 100000 (labels timed per call)\n"
                        "Prints the depth-layer error curve (N = 64 against direct sums), the time to transform one\n"
                        "time at N = 64, 128, 256, and the per-point cost of evaluate, velocity and label.\n";
    if (const int code = bench::checkUsage(argc, argv, usage, {"--spectrum"}); code >= 0) return code;
    SpectrumParams base;
    int points = 100000;
    try {
        for (int i = 1; i + 1 < argc; i += 2) {
            const std::string key = argv[i];
            const double v = std::atof(argv[i + 1]);
            if (key == "--spectrum") base.spectrum = spectrumFromName(argv[i + 1], "--spectrum");
            else if (key == "--wind") base.windSpeed = v;
            else if (key == "--fetch") base.fetch = v;
            else if (key == "--tile") base.tileSize = v;
            else if (key == "--points") points = int(v);
            else {
                std::fprintf(stderr, "fabsim_ocean_spectrum: unknown option %s\n%s", argv[i], usage);
                return 2;
            }
        }
        const double lambdaP = 2 * kPi * 9.81 / (peakOmega(base) * peakOmega(base));
        std::printf("%s, U = %.1f m/s, fetch %.0f m, tile %.0f m, lambda_p = %.1f m, deep water, Hasselmann spreading\n",
                    spectrumName(base.spectrum), base.windSpeed, base.fetch, base.tileSize, lambdaP);

        // 1. Layer error against the number of layers, N = 64, at lattice nodes (no horizontal
        // interpolation error), depths in [-lambda_p / 2, 0].
        SpectrumParams p = base;
        p.resolution = 64;
        const std::vector<SpectralComponent> components = SpectralOcean(p).components();
        std::printf("\nlayers | linear: displacement, velocity RMS error / RMS surface | Hermite: displacement, velocity\n");
        for (int count : {2, 3, 4, 6, 8, 12, 16}) {
            p.depthLayers = count;
            double dl, vl, dh, vh;
            p.depthInterpolation = DepthInterpolation::Linear;
            const SpectralOcean linear(p);
            layerErrors(linear, components, 0.5 * lambdaP, dl, vl);
            p.depthInterpolation = DepthInterpolation::Hermite;
            const SpectralOcean hermite(p);
            layerErrors(hermite, components, 0.5 * lambdaP, dh, vh);
            std::printf("%6d | %8.3f%% %8.3f%% (worst component %.2f%%) | %8.4f%% %8.4f%% (worst %.3f%%)\n", count, 100 * dl, 100 * vl,
                        100 * linear.layerTolerance(), 100 * dh, 100 * vh, 100 * hermite.layerTolerance());
        }
        p.depthLayers = 0;
        for (double tolerance : {0.03, 0.01, 0.001}) {
            p.layerTolerance = tolerance;
            p.depthInterpolation = DepthInterpolation::Linear;
            const SpectralOcean linear(p);
            p.depthInterpolation = DepthInterpolation::Hermite;
            const SpectralOcean hermite(p);
            std::printf("automatic, tolerance %.1f%%: %zu linear layers, %zu Hermite layers\n", 100 * tolerance, linear.layers().size(),
                        hermite.layers().size());
        }

        // 2. One time's transforms (position and velocity fields, all layers), per resolution.
        std::printf("\nN | layers | transform one time: %d threads, 1 thread (ms) | construction (ms)\n",
                    tbb::this_task_arena::max_concurrency());
        for (int n : {64, 128, 256}) {
            SpectrumParams q = base;
            q.resolution = n;
            const auto built = std::chrono::steady_clock::now();
            const SpectralOcean ocean(q);
            const double construction = seconds(built);
            double best = 1e300, bestOne = 1e300;
            for (int r = 0; r < 5; ++r) {
                auto start = std::chrono::steady_clock::now();
                ocean.prepare(10.0 + r);
                best = std::min(best, seconds(start));
                tbb::task_arena one(1);
                one.execute([&] {
                    start = std::chrono::steady_clock::now();
                    ocean.prepare(20.0 + r);
                    bestOne = std::min(bestOne, seconds(start));
                });
            }
            std::printf("%4d | %2zu | %8.1f %8.1f | %8.1f\n", n, ocean.layers().size(), 1e3 * best, 1e3 * bestOne, 1e3 * construction);
        }

        // 3. Per-point cost at a prepared time (N = 128): labels over the tile and depths.
        SpectrumParams q = base;
        q.resolution = 128;
        const SpectralOcean ocean(q);
        const double t = 3.0;
        ocean.prepare(t);
        std::vector<Vec3d> labels(points), xs(points);
        const auto scatter = [&](bool coherent) {
            // Scattered over the tile, or in grid order (x fastest) over a 20 m x 20 m x 5 m
            // block with 0.25 m spacing, the way a solver samples its cells.
            for (int i = 0; i < points; ++i) {
                if (coherent) labels[i] = Vec3d(0.25 * (i % 80), 0.25 * ((i / 80) % 80), -0.25 * (i / 6400));
                else labels[i] = Vec3d(q.tileSize * std::fmod(0.6180339887 * i, 1.0), q.tileSize * std::fmod(0.7548776662 * i, 1.0),
                                       -0.3 * lambdaP * std::fmod(0.5698402910 * i, 1.0));
                xs[i] = ocean.position(labels[i], t);
            }
        };
        double sink = 0;
        for (bool coherent : {false, true}) {
            scatter(coherent);
            std::printf("\nper point, N = 128, %d labels %s, 1 thread / %d threads (ns):\n", points,
                        coherent ? "in grid order (0.25 m spacing)" : "scattered over the tile", tbb::this_task_arena::max_concurrency());
            const auto timeCall = [&](const char* name, auto&& call) {
                double one = 0, all = 0;
                tbb::task_arena single(1);
                single.execute([&] {
                    const auto start = std::chrono::steady_clock::now();
                    for (int i = 0; i < points; ++i) sink += call(i);
                    one = seconds(start);
                });
                std::vector<double> out(points);
                const auto start = std::chrono::steady_clock::now();
                tbb::parallel_for(0, points, [&](int i) { out[i] = call(i); });
                all = seconds(start);
                for (double v : out) sink += v;
                std::printf("  %-34s %8.0f %8.0f\n", name, 1e9 * one / points, 1e9 * all / points);
            };
            timeCall("evaluate (position)", [&](int i) { return ocean.position(labels[i], t)[2]; });
            timeCall("evaluate (position and Jacobian)", [&](int i) {
                Vec3d x;
                Mat3d j;
                ocean.evaluate(labels[i], t, x, &j);
                return x[2] + j.m[2][2];
            });
            timeCall("velocity", [&](int i) { return ocean.velocity(labels[i], t)[2]; });
            timeCall("velocityJacobian", [&](int i) { return ocean.velocityJacobian(labels[i], t).m[2][2]; });
            std::atomic<int> iterations{0}, failed{0};
            timeCall("label (inverse map, Newton)", [&](int i) {
                const OceanMap::Inversion r = ocean.label(xs[i], t);
                iterations += r.iterations;
                failed += !r.converged;
                return r.label[2];
            });
            std::printf("  label: %.2f Newton iterations per point (both runs), %d not converged\n", double(iterations.load()) / (2 * points), failed.load());
        }
        if (sink == 12345.678) std::printf("\n"); // keep the calls
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fabsim_ocean_spectrum: %s\n", e.what());
        return 1;
    }
    return 0;
}
