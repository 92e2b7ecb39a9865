/// @brief `fabsim run SCENE --out DIR`: progress bar, clean Ctrl-C, summary.
///
/// The first Ctrl-C (SIGINT) or SIGTERM finishes and writes the frame in progress, then stops;
/// a second one discards the frame in progress at the next substep or file and stops (its
/// files are staged and removed, summary.json says why); a third ends the process at once.
/// SIGXFSZ is ignored, so a file-size limit (ulimit -f) is a write error like a full disk.
#include "Commands.h"

#include "fabsim/scene/Runner.h"

#include <tbb/global_control.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <unistd.h>

namespace fabsim::cli {

namespace {

std::atomic<bool> gStop{false}, gAbort{false};
std::atomic<int> gSignals{0};

extern "C" void onSignal(int sig)
{
    const int count = ++gSignals;
    if (count == 1) gStop = true;
    else if (count == 2) gAbort = true;
    else {
        std::signal(sig, SIG_DFL);
        std::raise(sig);
    }
}

std::string clock(double seconds)
{
    if (seconds < 0) return "--:--";
    const long s = long(seconds + 0.5);
    char buf[32];
    if (s >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
    else std::snprintf(buf, sizeof buf, "%02ld:%02ld", s / 60, s % 60);
    return buf;
}

void drawProgress(const scene::Progress& p, bool tty)
{
    const double done = p.frames > 0 ? ((p.frame - p.firstFrame) + p.frameFraction) / p.frames : 1.0;
    constexpr int kWidth = 28;
    const int filled = int(done * kWidth);
    std::string bar(size_t(filled), '#');
    bar.resize(kWidth, '.');
    char line[256];
    std::snprintf(line, sizeof line, "[%s] frame %d/%d  substep %d  %zu particles  elapsed %s  ETA %s%s", bar.c_str(),
                  p.frame, p.lastFrame, p.substep, p.particles, clock(p.elapsedSeconds).c_str(), clock(p.etaSeconds).c_str(),
                  gAbort.load() ? "  (stopping now)" : gStop.load() ? "  (stopping after this frame; Ctrl-C again: now)" : "");
    if (tty) std::fprintf(stderr, "\r%s\033[K", line);
    else if (p.frameFraction >= 1.0 - 1e-9) std::fprintf(stderr, "%s\n", line);
}

} // namespace

int runCommand(const RunArgs& args)
{
    std::unique_ptr<tbb::global_control> threads;
    if (args.threads > 0)
        threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(args.threads));
    scene::Scene s = loadAndCheckScene(args.scene, args.check, args.frames, false);
    const int offset = s.output.frameOffset;
    if (args.endFrame >= offset && args.frames < 0) {
        // The resolved scene reproduces the run, so it shows the frame count actually run.
        s.frames = args.endFrame - offset;
        s.resolved["time"]["frames"] = s.frames;
    }
    const GridSpec& g = s.params.grid;
    if (!args.quiet)
        std::fprintf(stderr, "fabsim: %s: %d x %d x %d cells (dx %.4g m), frames %d to %d at %g fps, %d thread(s)\n",
                     args.scene.c_str(), g.resolution[0], g.resolution[1], g.resolution[2], g.dx,
                     args.startFrame >= 0 ? args.startFrame : offset, offset + s.frames, s.params.frameRate, args.threads > 0 ? args.threads : int(tbb::global_control::active_value(
                                                                               tbb::global_control::max_allowed_parallelism)));
    if (!args.quiet)
        for (const scene::OceanDefinition& o : s.oceans.list) {
            if (const std::string tiles = scene::describeTiles(o); !tiles.empty())
                std::fprintf(stderr, "fabsim: ocean \"%s\": %s (spectrum.tiles)\n", o.name.c_str(), tiles.c_str());
            if (o.inverse)
                std::fprintf(stderr, "fabsim: ocean \"%s\": FAB labels interpolated from an inverse lattice of %.4g m "
                                     "(inverse_lattice; \"enabled\": false inverts at every point)\n",
                             o.name.c_str(), o.inverse->spacing());
        }
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGXFSZ, SIG_IGN);
    scene::RunOptions options;
    options.outputDir = args.out;
    options.frames = args.frames;
    options.stopRequested = &gStop;
    options.abortRequested = &gAbort;
    options.overwrite = args.overwrite;
    options.resume = args.resume;
    if (args.startFrame >= 0) options.startFrame = args.startFrame;
    if (args.endFrame >= 0) options.endFrame = args.endFrame;
    options.onWarning = [](const std::string& w) { std::fprintf(stderr, "fabsim: warning: %s\n", w.c_str()); };
    const bool tty = ::isatty(STDERR_FILENO);
    if (!args.quiet) options.onProgress = [tty](const scene::Progress& p) { drawProgress(p, tty); };
    const scene::RunSummary r = scene::runScene(s, options);
    if (!args.quiet && tty) std::fprintf(stderr, "\n");
    const double steps = std::max(1.0, double(r.substeps));
    const double volumeChange = r.initialVolume > 0 ? 100.0 * (r.finalVolume / r.initialVolume - 1.0) : 0.0;
    std::printf("fabsim: %s %d frame(s) in %.1f s (%ld substeps, %.3f s/substep), %zu particles, liquid volume %+.2f%%\n",
                r.status == "aborted" ? "stopped at once (frame in progress discarded) after"
                : r.interrupted       ? "interrupted after"
                                      : "simulated", r.framesWritten, r.wallSeconds, r.substeps,
                r.times.total() / steps, r.particles, volumeChange);
    if (r.oceanSeconds > 0.0) {
        const double ocean = r.oceanSeconds / std::max(1, r.threads), stages = r.times.total();
        std::printf("  ocean:    %.1f s per worker evaluating the ocean, %.0f%% of the simulation stages' %.1f s "
                    "(stage_seconds.ocean)\n", ocean, stages > 0 ? 100.0 * ocean / stages : 0.0, stages);
    }
    const std::string d = r.outputDir.string();
    const scene::OutputSettings& out = s.output;
    if (r.resumedFrom >= 0) std::printf("  resumed:  from the checkpoint of frame %d\n", r.resumedFrom);
    std::string files;
    const auto add = [&](bool on, const char* file) {
        if (on) files += (files.empty() ? "" : ", ") + d + "/" + file;
    };
    add(out.particlesVdb, "particles/particles.####.vdb");
    add(out.particlesPly, "particles/particles.####.ply");
    add(out.surfaceVdb, "surface/surface.####.vdb");
    add(out.surfaceObj, "surface/surface.####.obj");
    if (!files.empty()) std::printf("  frames:   %s\n", files.c_str());
    if (out.fabsVdb && !s.fabs.empty()) std::printf("  FABs:     %s/fabs/fabs.####.vdb (one level set per FAB)\n", d.c_str());
    if (out.preview) std::printf("  previews: %s/preview/preview.####.png\n", d.c_str());
    const io::OutputFrames fileFrames = io::outputFrames(out.upAxis);
    std::printf("  up axis:  %s (%s): VDB %s-up, PLY %s-up, OBJ %s-up\n", std::string(io::upAxisName(out.upAxis)).c_str(),
                out.upAxis == io::UpAxis::Z ? "Blender" : "Houdini, Maya",
                std::string(io::upAxisName(fileFrames.vdb)).c_str(), std::string(io::upAxisName(fileFrames.ply)).c_str(),
                std::string(io::upAxisName(fileFrames.obj)).c_str());
    if (out.checkpointEvery > 0)
        std::printf("  checkpoints: %s/checkpoint/ (every %d frame(s) and at the end; `--resume` continues from the last)\n",
                    d.c_str(), out.checkpointEvery);
    std::printf("  stats:    %s/stats.jsonl, %s/summary.json%s\n", d.c_str(), d.c_str(),
                s.probes.empty() ? "" : (", " + d + "/probes.csv").c_str());
    if (r.probeSamples > 0)
        std::printf("  probes vs procedural surface: RMS %.3g m, max %.3g m over %ld samples\n", r.probeErrorRms,
                    r.probeErrorMax, r.probeSamples);
    return r.interrupted ? 130 : 0;
}

} // namespace fabsim::cli
