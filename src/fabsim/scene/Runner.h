/// @brief Running a scene to disk: frames, previews, stats.jsonl, probes.csv, summary.json.
///
/// Output layout under the output folder (frame numbers zero-padded to 4 digits; frame 0 + the
/// scene's output.frame_offset is the initial state):
///   scene.resolved.json              the scene with all defaults filled in
///   particles/particles.NNNN.vdb     VDB points, attributes P and v   (and .ply if asked)
///   surface/surface.NNNN.vdb         level set "surface"; surface.NNNN.obj its mesh
///   preview/preview.NNNN.png         shaded preview
///   stats.jsonl                      one JSON object per frame
///   probes.csv                       frame,time,probe,x,y,z,height,reference_height
///   summary.json                     totals and per-stage timings
///   checkpoint/checkpoint.NNNN.fabck the state at a frame, to resume from (the newest two kept)
/// Every file is written under a temporary name, synced and renamed; the files of a frame are
/// renamed together once all are written, and stats.jsonl gets the frame's line after that, so
/// it lists exactly the complete frames. summary.json is written at the end of every run,
/// also when it stops on request or on an error, with the reason. With output.checkpoint_every
/// = N > 0 a checkpoint follows every N-th frame, the last frame of the run and a stop on request.
#pragma once

#include "fabsim/scene/Scene.h"

#include <array>
#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

namespace fabsim::scene {

struct Progress {
    int frame = 0;                 ///< frame being computed, as numbered in file names
    int firstFrame = 0, lastFrame = 0; ///< the first and last frame this run computes
    int frames = 0;                ///< frames this run computes (lastFrame - firstFrame + 1)
    double frameFraction = 0.0;    ///< how far into the current frame
    int substep = 0;
    size_t particles = 0;
    double elapsedSeconds = 0.0;
    double etaSeconds = -1.0;      ///< < 0 while unknown
};

struct RunOptions {
    std::filesystem::path outputDir;
    int frames = -1;                               ///< overrides the scene's frame count when >= 0
    /// First and last frame to write, as numbered in file names (simulation frame +
    /// output.frame_offset; unset: all). Frames before `startFrame` are simulated from t = 0 (or
    /// from a checkpoint, with `resume`) but not written. `endFrame` and `frames` exclude each other.
    std::optional<int> startFrame, endFrame;
    /// Continue the run in `outputDir` from its newest usable checkpoint (Checkpoint.h; before
    /// `startFrame` when that is given): the frames after it are computed again and replace the
    /// earlier run's, stats.jsonl and probes.csv continue from the checkpoint's copies. Throws
    /// InputError when there is none, or when the scene differs from the checkpoint's.
    bool resume = false;
    /// Non-fatal news of the run (a corrupted checkpoint skipped for an earlier one).
    std::function<void(const std::string&)> onWarning;
    std::function<void(const Progress&)> onProgress; ///< called after each substep
    const std::atomic<bool>* stopRequested = nullptr; ///< checked between frames
    /// Checked after every substep and file: the frame in progress is discarded and the run ends.
    const std::atomic<bool>* abortRequested = nullptr;
    /// Why the abort was requested, for summary.json (called after the run; empty or unset: "a
    /// second request (Ctrl-C)"), e.g. the exception a Python progress callback raised.
    std::function<std::string()> abortReason;
    /// An output folder with files in it is refused (InputError) unless this is set; then the
    /// earlier run's outputs are removed first (scene/OutputFolder.h).
    bool overwrite = false;
};

/// Wall-clock seconds of one frame's outputs, by part (stats.jsonl `output_seconds`).
struct OutputTimes {
    static constexpr std::array<const char*, 5> kNames{"particles", "surface", "obj", "fabs", "preview"};
    std::array<double, kNames.size()> seconds{};
    OutputTimes& operator+=(const OutputTimes& o)
    {
        for (size_t n = 0; n < seconds.size(); ++n) seconds[n] += o.seconds[n];
        return *this;
    }
    nlohmann::json json() const;
};

struct RunSummary {
    int framesWritten = 0;   ///< the last complete simulation frame (frame 0 is t = 0)
    int lastFrame = 0;       ///< the same as numbered in file names (+ output.frame_offset)
    int resumedFrom = -1;    ///< the checkpoint's frame (file numbering) when resumed, else -1
    bool interrupted = false; ///< stopped on request (stopRequested or abortRequested)
    /// "complete", "interrupted" (after a whole frame), "aborted" (frame in progress discarded)
    /// or "error"; summary.json holds it with `reason`.
    std::string status = "complete";
    std::string reason;
    double wallSeconds = 0.0;
    long substeps = 0;
    size_t particles = 0;
    double initialVolume = 0, finalVolume = 0;
    /// |height - reference_height| over the probes that have a reference, every frame (m).
    double probeErrorRms = 0.0, probeErrorMax = 0.0;
    long probeSamples = 0;
    StageTimes times;
    /// CPU seconds the ocean evaluations took (all threads; ocean/EvaluationTimer.h) and the
    /// workers they ran on: `oceanSeconds / threads` is summary.json's `stage_seconds.ocean`,
    /// a part of the steps' time (mostly the FAB stages), not a stage of its own.
    double oceanSeconds = 0.0;
    int threads = 1;
    /// Taking and writing the frames' outputs, by part, on both threads (summary.json `output_seconds`).
    OutputTimes outputTimes;
    /// Time the simulation waited for the output thread (`output_wait_seconds`): the outputs'
    /// cost on the critical path, beyond taking their snapshots.
    double outputWaitSeconds = 0.0;
    int checkpoints = 0;             ///< checkpoints written by this run
    double checkpointSeconds = 0.0;  ///< writing them (wall clock, fsync included)
    uint64_t checkpointBytes = 0;    ///< size of the last one
    std::filesystem::path outputDir;
};

/// One line of stats.jsonl: the frame's particle count, liquid volume (m^3, `volume`), solver
/// figures, per-FAB sourced and sunk volumes, and timings (`wallSeconds`, `report.times`; with
/// `oceanSeconds` >= 0, `stage_seconds.ocean`: the ocean evaluations' CPU seconds per worker,
/// part of the FAB stages).
nlohmann::json frameStats(int frame, const Simulation& sim, const FrameReport& report, double volume, double wallSeconds,
                          double oceanSeconds = -1.0);

/// The files of one frame (those the scene's `output` asks for) in `outputDir`, named with
/// `frame` (file numbering), moved into place together as `runScene` writes them. Creates the
/// sub-folders; overwrites the frame's earlier files. Throws IoError.
/// @note Call `sim.updateSurface()` first (after `advanceFrame` or `advance`).
void writeFrameOutputs(const Scene& scene, const Simulation& sim, const std::filesystem::path& outputDir, int frame);

/// Throws InputError before writing anything when the output folder is not usable, and rethrows
/// errors of the run after writing summary.json with status "error" and the message.
RunSummary runScene(const Scene& scene, const RunOptions& options);

} // namespace fabsim::scene
