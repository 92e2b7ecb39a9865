/// @brief Frame loop with atomic per-frame outputs.
#include "fabsim/scene/Runner.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/io/AtomicFile.h"
#include "fabsim/io/MeshIo.h"
#include "fabsim/io/Ply.h"
#include "fabsim/io/Png.h"
#include "fabsim/io/Preview.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/ocean/EvaluationTimer.h"
#include "fabsim/scene/Checkpoint.h"
#include "fabsim/scene/OutputFolder.h"
#include "fabsim/scene/OutputThread.h"

#include <tbb/global_control.h>

#include <chrono>
#include <optional>
#include <cstdio>
#include <sstream>

namespace fabsim::scene {

nlohmann::json OutputTimes::json() const
{
    nlohmann::json j = nlohmann::json::object();
    for (size_t n = 0; n < seconds.size(); ++n) j[kNames[n]] = seconds[n];
    return j;
}

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;

std::string frameName(const std::string& stem, int frame, const std::string& ext)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, ".%04d", frame);
    return stem + buf + ext;
}

/// Text files rewritten whole each frame (they are small), so they are never half-written.
void writeLog(const fs::path& path, const std::string& text)
{
    io::writeFileAtomically(path, [&](std::ostream& out) { out << text; });
}

/// A frozen FAB shape as a plain Shape, for writing it as a level set. Its samples are the
/// outputs', not the step's: they do not count in `stage_seconds.ocean`.
class FrozenShape final : public Shape {
public:
    explicit FrozenShape(fab::BoundaryPtr b) : mB(std::move(b)) {}
    double signedDistance(const Vec3d& x) const override
    {
        const ocean::UncountedScope outputs;
        return mB->signedDistance(x);
    }
    Aabb bounds() const override { return mB->bounds(); }

private:
    fab::BoundaryPtr mB;
};

/// Thrown out of a frame when abortRequested is set; the frame's staged files are removed.
struct RunAborted {};

/// Times one part of a frame's outputs into OutputTimes.
class OutputTimer {
public:
    OutputTimer(OutputTimes& times, size_t part) : mTimes(times), mPart(part), mStart(Clock::now()) {}
    ~OutputTimer() { mTimes.seconds[mPart] += std::chrono::duration<double>(Clock::now() - mStart).count(); }

private:
    OutputTimes& mTimes;
    size_t mPart;
    Clock::time_point mStart;
};

/// Where a frame's files go: staged in a batch, and a check for an abort after each file.
struct FrameWriter {
    io::FileBatch batch;
    const std::atomic<bool>* abortRequested = nullptr;

    fs::path stage(const fs::path& target) { return batch.stage(target); }
    void checkAbort() const
    {
        if (abortRequested && abortRequested->load()) throw RunAborted{};
    }
};

/// What one frame's files are made of, taken from the simulation on its thread so that they can
/// be written on the output thread while the next frame simulates. A run keeps two (one being
/// written, one being filled) and reuses their arrays, so taking one does not allocate.
struct FrameSnapshot {
    int number = 0; ///< the frame's number in file names
    std::vector<Vec3d> position, velocity;
    std::vector<int64_t> id;
    std::vector<int32_t> fab;
    std::vector<float> age, speed, vorticity;
    bool hasBand = false;
    Simulation::SurfaceBand band;
    /// Every FAB's shape at the frame's time, with its name and where to sample it (within the
    /// domain), for fabs/fabs.NNNN.vdb at dx / 2: readable back as a `level_set_sequence`.
    std::vector<FrozenShape> fabShapes;
    std::vector<std::string> fabNames;
    std::vector<Aabb> fabBoxes;
    double fabVoxel = 0.0;
    /// The preview's inputs: the liquid phi the pressure solve saw, the FAB material (for its
    /// tint; null without FABs) and the solids at the frame's time.
    GridSpec spec;
    Array3<double> liquidPhi;
    ShapePtr previewFabMaterial;
    BoundaryList solids;
    OutputTimes times; ///< taking the snapshot (on the simulation thread) and writing it
};

/// Copy what the scene's outputs need from `sim` (call `sim.updateSurface()` first).
void takeSnapshot(const Scene& scene, const Simulation& sim, int number, FrameSnapshot& snap)
{
    const OutputSettings& out = scene.output;
    snap.number = number;
    snap.times = {};
    if (out.particlesVdb || out.particlesPly) {
        OutputTimer timer(snap.times, 0);
        const Particles& p = sim.particles();
        snap.position.resize(p.size());
        snap.velocity.resize(p.size());
        parallelFor(0, p.size(), [&](size_t i) {
            snap.position[i] = p.position(i);
            snap.velocity[i] = p.velocity(i);
        }, 4096);
        if (out.particleAttributes) {
            const size_t n = p.size();
            snap.id.assign(p.id().begin(), p.id().end());
            snap.fab.assign(p.sourceFab().begin(), p.sourceFab().end());
            snap.age.resize(n);
            snap.speed.resize(n);
            const double t = sim.time();
            parallelFor(0, n, [&](size_t i) {
                snap.age[i] = float(t - p.birthTime()[i]);
                snap.speed[i] = float(length(p.velocity(i)));
            }, 4096);
            sim.particleVorticity(snap.vorticity);
        }
    }
    snap.hasBand = out.surfaceVdb || out.surfaceObj;
    if (snap.hasBand) {
        // The solver's own particle surface (not a second reconstruction), at dx / refinement.
        OutputTimer timer(snap.times, 1);
        snap.band = sim.outputSurface(out.surfaceRefinement, out.surfaceDetail.get());
    }
    snap.fabShapes.clear();
    snap.fabNames.clear();
    snap.fabBoxes.clear();
    const GridSpec& spec = sim.params().grid;
    if (out.fabsVdb && !sim.fabs().empty()) {
        OutputTimer timer(snap.times, 3);
        const Aabb domain = Aabb{spec.origin, spec.maxCorner()}.expanded(2 * spec.dx);
        for (const fab::Fab& f : sim.fabs()) {
            FrozenShape shape(f.shape->outputAt(sim.time()));
            const Aabb box = shape.bounds().expanded(3 * spec.dx).intersected(domain);
            if (box.isEmpty()) continue;
            snap.fabShapes.push_back(std::move(shape));
            snap.fabNames.push_back(f.name);
            snap.fabBoxes.push_back(box);
        }
        snap.fabVoxel = 0.5 * spec.dx; // the voxel FAB meshes are sampled at, too
    }
    if (out.preview) {
        OutputTimer timer(snap.times, 4);
        snap.spec = spec;
        snap.liquidPhi = sim.grid().liquidPhi();
        std::vector<ShapePtr> fabShapes;
        for (const fab::Fab& f : sim.fabs()) fabShapes.push_back(std::make_shared<FrozenShape>(f.shape->outputAt(sim.time())));
        snap.previewFabMaterial = fabShapes.empty() ? nullptr : makeUnion(fabShapes);
        snap.solids = sim.solidsAt(sim.time());
    }
}

/// Write a snapshot's files under the batch's temporary names (the caller commits them).
void writeSnapshot(const Scene& scene, FrameSnapshot& snap, const fs::path& dir, FrameWriter& writer)
{
    const OutputSettings& out = scene.output;
    const io::OutputFrames frames = io::outputFrames(out.upAxis);
    const int frame = snap.number;
    if (out.particlesVdb || out.particlesPly) {
        OutputTimer timer(snap.times, 0);
        io::ParticleAttributes attributes{snap.position, snap.velocity};
        if (out.particleAttributes) {
            attributes.id = snap.id;
            attributes.age = snap.age;
            attributes.fab = snap.fab;
            attributes.speed = snap.speed;
            attributes.vorticity = snap.vorticity;
        }
        if (out.particlesVdb)
            io::writeParticlesVdb(writer.stage(dir / "particles" / frameName("particles", frame, ".vdb")), attributes,
                                  scene.params.grid.dx, frames.vdb);
        writer.checkAbort();
        if (out.particlesPly)
            io::writeParticlesPly(writer.stage(dir / "particles" / frameName("particles", frame, ".ply")), attributes,
                                  frames.ply);
        writer.checkAbort();
    }
    if (snap.hasBand) {
        std::optional<OutputTimer> timer(std::in_place, snap.times, 1);
        const Simulation::SurfaceBand& band = snap.band;
        std::vector<io::BandGrid> grids;
        if (band.simulated.empty()) {
            grids.push_back({"surface", &band.united});
        } else {
            grids.push_back({"surface", out.surfaceUnitesFabs ? &band.united : &band.simulated});
            grids.push_back({"simulated", &band.simulated});
            grids.push_back({"fab_material", &band.fab});
        }
        std::vector<io::BandVectorGrid> vectors;
        if (out.surfaceVelocity) vectors.push_back({"vel", &band.velocity});
        const io::SurfaceMesh mesh = io::writeBandLevelSets(
            out.surfaceVdb ? writer.stage(dir / "surface" / frameName("surface", frame, ".vdb")) : fs::path(), band.voxelSize,
            band.origin, band.voxels, grids, out.surfaceObj, vectors, frames.vdb);
        static const std::vector<Vec3d> kNoNormals;
        writer.checkAbort();
        timer.emplace(snap.times, 2);
        if (out.surfaceObj)
            io::writeObj(writer.stage(dir / "surface" / frameName("surface", frame, ".obj")), mesh.vertices, mesh.triangles,
                         mesh.quads, out.objNormals ? mesh.normals : kNoNormals, frames.obj);
        writer.checkAbort();
    }
    if (out.fabsVdb && !scene.fabs.empty()) {
        OutputTimer timer(snap.times, 3);
        std::vector<io::NamedShape> shapes;
        for (size_t f = 0; f < snap.fabShapes.size(); ++f) shapes.push_back({snap.fabNames[f], &snap.fabShapes[f], snap.fabBoxes[f]});
        io::writeLevelSetsVdb(writer.stage(dir / "fabs" / frameName("fabs", frame, ".vdb")), shapes, snap.fabVoxel, frames.vdb);
    }
    writer.checkAbort();
    if (out.preview) {
        OutputTimer timer(snap.times, 4);
        // The solver's own liquid phi (FAB material united in), the FAB shapes for the tint.
        const io::CellCentredSdf liquid(snap.spec, snap.liquidPhi);
        const io::PreviewContent content{snap.spec, &liquid, snap.previewFabMaterial.get(), snap.solids};
        const io::Image image = io::renderPreview(content, out.previewSettings);
        io::writePng(writer.stage(dir / "preview" / frameName("preview", frame, ".png")), image);
    }
    writer.checkAbort();
}

void makeFrameFolders(const Scene& scene, const fs::path& dir)
{
    for (const char* sub : {"particles", "surface", "preview"}) io::ensureDirectory(dir / sub);
    if (scene.output.fabsVdb && !scene.fabs.empty()) io::ensureDirectory(dir / "fabs");
}

/// All files of a snapshot, moved into place together once every one is written. With
/// `abortRequested`, a request between files discards the frame (RunAborted).
void writeFrame(const Scene& scene, FrameSnapshot& snap, const fs::path& dir, const std::atomic<bool>* abortRequested)
{
    FrameWriter writer{{}, abortRequested};
    try {
        writeSnapshot(scene, snap, dir, writer);
    } catch (const IoError& e) {
        throw IoError(writer.batch.withTargetNames(e.what()));
    }
    writer.batch.commit();
}

nlohmann::json stageSeconds(const StageTimes& times, double oceanSeconds)
{
    nlohmann::json stages = nlohmann::json::object();
    for (size_t s = 0; s < times.seconds.size(); ++s) stages[std::string(kStageNames[s])] = times.seconds[s];
    if (oceanSeconds >= 0.0) stages["ocean"] = oceanSeconds;
    return stages;
}

/// Workers of the parallel loops (the CLI's --threads sets the limit).
int workerThreads()
{
    return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

} // namespace

nlohmann::json frameStats(int frame, const Simulation& sim, const FrameReport& r, double volume, double wall,
                          double oceanSeconds)
{
    const double particleVolume = std::pow(sim.params().grid.dx, 3) / sim.params().seeding.particlesPerCell;
    nlohmann::json j;
    j["frame"] = frame;
    j["time"] = sim.time();
    j["particles"] = sim.particles().size();
    j["liquid_volume"] = volume;
    j["substeps"] = r.substeps;
    j["pressure_iterations"] = r.pressureIterations;
    j["pressure_iterations_max"] = r.maxPressureIterations;
    j["pressure_residual_max"] = r.maxPressureResidual;
    j["pressure_converged"] = r.pressureConverged;
    j["max_speed"] = r.maxSpeed;
    j["max_cfl"] = r.maxCfl;
    j["seeded"] = r.seeded;
    j["deleted"] = r.deleted;
    j["wall_seconds"] = wall;
    j["stage_seconds"] = stageSeconds(r.times, oceanSeconds);
    if (!sim.fabs().empty()) {
        nlohmann::json fabs = nlohmann::json::array();
        for (size_t f = 0; f < sim.fabs().size(); ++f) {
            const fab::FabCounts c = f < r.fabCounts.size() ? r.fabCounts[f] : fab::FabCounts{};
            fabs.push_back({{"name", sim.fabs()[f].name},
                            {"seeded", c.seeded},
                            {"deleted", c.deleted},
                            {"sourced_volume", double(c.seeded) * particleVolume},
                            {"sunk_volume", double(c.deleted) * particleVolume}});
        }
        j["fabs"] = fabs;
        j["fab_temporary_particles"] = r.temporaryParticles;
    }
    return j;
}

namespace {

/// |height - reference_height| over the rows of probes.csv that have both, read from the log's
/// text as it grows (so a resumed run counts the rows its checkpoint restored).
struct ProbeErrors {
    double sumSquares = 0.0, max = 0.0;
    long samples = 0;
    size_t parsed = 0; ///< bytes of the log read so far

    void update(const std::string& csv)
    {
        if (parsed == 0) parsed = std::min(csv.find('\n') + 1, csv.size()); // the header
        while (parsed < csv.size()) {
            const size_t end = csv.find('\n', parsed);
            const std::string row = csv.substr(parsed, end == std::string::npos ? std::string::npos : end - parsed);
            parsed = end == std::string::npos ? csv.size() : end + 1;
            const size_t reference = row.rfind(','), height = row.rfind(',', reference - 1);
            if (height == std::string::npos || reference == height + 1 || reference + 1 >= row.size()) continue;
            const double e = std::abs(std::stod(row.substr(height + 1, reference - height - 1)) - std::stod(row.substr(reference + 1)));
            sumSquares += e * e;
            max = std::max(max, e);
            ++samples;
        }
    }
};

std::string formatProbeRows(int frame, const Simulation& sim, const std::vector<Probe>& probes)
{
    std::string rows;
    char buf[256];
    for (const Probe& probe : probes) {
        const double h = surface::surfaceHeightAbove(sim.grid(), probe.position);
        std::snprintf(buf, sizeof buf, "%d,%.6f,%s,%.6g,%.6g,%.6g,", frame, sim.time(), probe.name.c_str(),
                      probe.position[0], probe.position[1], probe.position[2]);
        rows += buf;
        if (std::isfinite(h)) {
            std::snprintf(buf, sizeof buf, "%.6g", h);
            rows += buf;
        }
        rows += ',';
        if (probe.reference) { // the procedural surface above the probe, the same convention as `height`
            const double reference =
                probe.reference->surfaceHeight(probe.position[0], probe.position[1], sim.time()) - probe.position[2];
            std::snprintf(buf, sizeof buf, "%.6g", reference);
            rows += buf;
        }
        rows += '\n';
    }
    if (!rows.empty()) rows.pop_back();
    return rows;
}

/// Which frames a run computes and writes, as simulation frames (0: t = 0).
struct FramePlan {
    int offset = 0;       ///< file number of simulation frame 0 (output.frame_offset)
    int firstWritten = 0; ///< frames before it are simulated but not written
    int last = 0;
    bool startGiven = false;
};

FramePlan planFrames(const Scene& scene, const RunOptions& options)
{
    FramePlan plan;
    plan.offset = scene.output.frameOffset;
    const std::string first = std::to_string(plan.offset);
    plan.last = options.frames >= 0 ? options.frames : scene.frames;
    if (options.endFrame) {
        const int end = *options.endFrame;
        if (options.frames >= 0)
            throw InputError("--end-frame", "give --frames (how many frames) or --end-frame (the number of the last "
                                            "frame), not both");
        if (end < plan.offset)
            throw InputError("--end-frame", std::to_string(end) + " comes before the shot's first frame " + first +
                                                " (output.frame_offset); give --end-frame " + first + " or later");
        plan.last = end - plan.offset;
    }
    if (options.startFrame) {
        const int start = *options.startFrame;
        if (start < plan.offset)
            throw InputError("--start-frame", std::to_string(start) + " comes before the shot's first frame " + first +
                                                  " (output.frame_offset); give --start-frame " + first + " or later");
        if (start - plan.offset > plan.last)
            throw InputError("--start-frame", std::to_string(start) + " is after the last frame, " +
                                                  std::to_string(plan.offset + plan.last) +
                                                  "; give a start at or before it, or a later --end-frame");
        plan.firstWritten = start - plan.offset;
        plan.startGiven = true;
    }
    return plan;
}

/// The newest checkpoint `plan` can continue from: before its first written frame when a start
/// was given, not after its last frame. Unreadable ones are skipped (with a warning) for an
/// earlier one; none, or a changed scene, is an InputError.
Checkpoint findCheckpoint(const fs::path& dir, const Scene& scene, const nlohmann::json& hashed, const FramePlan& plan,
                          const RunOptions& options)
{
    const auto found = listCheckpoints(dir);
    const std::string every = std::to_string(scene.output.checkpointEvery);
    if (found.empty())
        throw InputError("--resume", (dir / "checkpoint").string() + " holds no checkpoint " +
                                         (scene.output.checkpointEvery == 0
                                              ? "(the scene's output.checkpoint_every is 0, so none are written)"
                                              : "(one is written every " + every +
                                                    " frame(s) (output.checkpoint_every) and when a run ends or is stopped)") +
                                         "; run again without --resume, with --overwrite to start over");
    std::string skipped;
    for (const auto& [number, path] : found) {
        const int frame = number - plan.offset;
        if (frame > plan.last || (plan.startGiven && frame >= plan.firstWritten)) continue;
        Checkpoint c;
        try {
            c = readCheckpoint(path);
        } catch (const InputError& e) {
            if (options.onWarning) options.onWarning(std::string(e.what()) + "; trying an earlier checkpoint");
            skipped += std::string(skipped.empty() ? "" : "; ") + e.what();
            continue;
        }
        if (const std::string added = describeAddedKeys(c.scene, hashed); c.sceneHash != sceneHash(hashed) && !added.empty())
            throw InputError("--resume", path.string() + " was written by an earlier fabsim, whose scenes had no " + added +
                                             ": settings this version adds, which may change the result; finish the run "
                                             "with the fabsim that started it, or start again with --overwrite");
        if (c.sceneHash != sceneHash(hashed))
            throw InputError("--resume", "the scene differs from the one " + path.string() + " was written with: " +
                                             describeSceneChange(c.scene, hashed) +
                                             "; resume with the scene as it was (OUT/scene.resolved.json holds it), or "
                                             "start again with --overwrite");
        if (c.outputFrame != number || c.frame != frame)
            throw InputError(path.string(), "holds frame " + std::to_string(c.outputFrame) + ", not the " +
                                                std::to_string(number) + " of its name; remove it, or start again with --overwrite");
        return c;
    }
    std::string frames;
    for (const auto& [number, path] : found) frames += (frames.empty() ? "" : ", ") + std::to_string(number);
    if (!skipped.empty()) throw InputError("--resume", "no checkpoint could be read: " + skipped);
    if (plan.startGiven)
        throw InputError("--start-frame", "the checkpoints in " + (dir / "checkpoint").string() + " are at frame(s) " + frames +
                                              ", none before --start-frame " +
                                              std::to_string(plan.offset + plan.firstWritten) +
                                              "; give a later --start-frame, or run without --resume to simulate from the start");
    throw InputError("--end-frame", "the checkpoints in " + (dir / "checkpoint").string() + " are at frame(s) " + frames +
                                        ", all after the last frame " + std::to_string(plan.offset + plan.last) +
                                        "; give a later --end-frame (or --frames)");
}

/// Write the (encoded) checkpoint of a frame, keep the newest two, and count its cost in the summary.
void saveCheckpoint(const fs::path& dir, int number, const std::string& bytes, RunSummary& summary)
{
    const Clock::time_point start = Clock::now();
    const fs::path file = checkpointPath(dir, number);
    writeCheckpointBytes(file, bytes);
    const auto found = listCheckpoints(dir);
    std::error_code ec;
    for (size_t c = 2; c < found.size(); ++c) fs::remove(found[c].second, ec);
    summary.checkpointSeconds += std::chrono::duration<double>(Clock::now() - start).count();
    ++summary.checkpoints;
    summary.checkpointBytes = fs::file_size(file, ec);
}

/// The state the frame loop starts from: the checkpoint's (its logs rewritten, later files
/// removed), or t = 0 with frame 0 written when the plan starts there. Returns its frame.
int startRun(const Scene& scene, const RunOptions& options, const FramePlan& plan, std::optional<Checkpoint>& resumed,
             Simulation& sim, RunTotals& totals, FrameSnapshot& snap, RunSummary& summary)
{
    const fs::path& dir = options.outputDir;
    const bool withProbes = !scene.probes.empty();
    if (resumed) {
        Checkpoint& c = *resumed;
        summary.resumedFrom = c.outputFrame;
        sim.restore(c.state, std::move(c.particles));
        totals = std::move(c.totals);
        // The frames after the checkpoint (removed by runScene) are computed again; the logs
        // continue from its copies.
        writeLog(dir / "stats.jsonl", totals.stats);
        if (withProbes) writeLog(dir / "probes.csv", totals.probes);
        return c.frame;
    }
    totals.probes = "frame,time,probe,x,y,z,height,reference_height\n";
    sim.updateSurface();
    totals.initialVolume = totals.finalVolume = sim.simulatedVolume();
    if (plan.firstWritten > 0) return 0;
    takeSnapshot(scene, sim, plan.offset, snap);
    writeFrame(scene, snap, dir, options.abortRequested);
    summary.outputTimes += snap.times;
    totals.stats += frameStats(plan.offset, sim, FrameReport{}, totals.initialVolume, 0.0, 0.0).dump() + '\n';
    writeLog(dir / "stats.jsonl", totals.stats);
    if (withProbes) {
        totals.probes += formatProbeRows(plan.offset, sim, scene.probes) + '\n';
        writeLog(dir / "probes.csv", totals.probes);
    }
    return 0;
}

/// The frame loop: frame 0 (or the checkpoint's frame), then each frame until the end or a
/// stop request; frames before the plan's first are simulated, not written.
void runFrames(const Scene& scene, const RunOptions& options, const FramePlan& plan, std::optional<Checkpoint> resumed,
               RunSummary& summary, int& lastFrame)
{
    const fs::path& dir = options.outputDir;
    makeFrameFolders(scene, dir);
    io::writeFileAtomically(dir / "scene.resolved.json", [&](std::ostream& out) { out << scene.resolved.dump(2) << '\n'; });

    const Clock::time_point start = Clock::now();
    const nlohmann::json hashed = checkpointScene(scene);
    Simulation sim = makeSimulation(scene);
    RunTotals totals;
    const bool withProbes = !scene.probes.empty();
    ProbeErrors probeErrors;
    const auto stopped = [&] { return options.stopRequested && options.stopRequested->load(); };
    const auto aborted = [&] { return options.abortRequested && options.abortRequested->load(); };
    const auto finish = [&] {
        summary.particles = sim.particles().size();
        summary.substeps = totals.substeps;
        summary.times = totals.times;
        summary.threads = workerThreads();
        summary.initialVolume = totals.initialVolume;
        summary.finalVolume = totals.finalVolume;
        summary.wallSeconds = std::chrono::duration<double>(Clock::now() - start).count();
        probeErrors.update(totals.probes);
        summary.probeSamples = probeErrors.samples;
        summary.probeErrorMax = probeErrors.max;
        summary.probeErrorRms = probeErrors.samples ? std::sqrt(probeErrors.sumSquares / double(probeErrors.samples)) : 0.0;
    };
    // Frame N's files are written on the output thread while frame N + 1 simulates, from one of
    // two snapshots (OutputThread.h); declared before the thread, so that they outlive its job.
    std::array<FrameSnapshot, 2> snapshots;
    OutputThread output(scene.output.writeInBackground);
    int failedFrame = -1; // the frame whose job failed, set by the job before it throws
    const auto handOver = [&](std::function<void()> job) {
        try {
            if (job) output.submit(std::move(job));
            else output.wait();
        } catch (...) {
            lastFrame = failedFrame; // the error is the written frame's, not the simulated one's
            throw;
        }
    };
    const int first = startRun(scene, options, plan, resumed, sim, totals, snapshots[0], summary);
    summary.framesWritten = lastFrame = first;
    summary.lastFrame = plan.offset + first;
    finish();

    const int every = scene.output.checkpointEvery;
    int checkpointed = first;
    for (int frame = first + 1; frame <= plan.last; ++frame) {
        if (stopped() || aborted()) {
            summary.interrupted = true;
            // A stop that came after the last frame's checkpoint decision still gets its checkpoint.
            if (!aborted() && every > 0 && checkpointed != frame - 1) {
                handOver(nullptr);
                saveCheckpoint(dir, plan.offset + frame - 1,
                               encodeCheckpoint(sim, frame - 1, plan.offset + frame - 1, hashed, totals), summary);
            }
            break;
        }
        const int number = plan.offset + frame;
        lastFrame = frame;
        const Clock::time_point frameStart = Clock::now();
        const double oceanBefore = ocean::evaluationSeconds();
        int substep = 0;
        FrameReport report = sim.advanceFrame([&](const StepReport&, double fraction) {
            ++substep;
            if (aborted()) throw RunAborted{};
            if (!options.onProgress) return;
            Progress p;
            p.frame = number;
            p.firstFrame = plan.offset + first + 1;
            p.lastFrame = plan.offset + plan.last;
            p.frames = plan.last - first;
            p.frameFraction = fraction;
            p.particles = sim.particles().size();
            p.elapsedSeconds = std::chrono::duration<double>(Clock::now() - start).count();
            const double done = (frame - first - 1) + fraction;
            p.etaSeconds = done > 0.05 ? p.elapsedSeconds * (p.frames - done) / done : -1.0;
            p.substep = substep;
            options.onProgress(p);
        });
        if (aborted()) throw RunAborted{}; // asked during the frame's last substep: discard it
        // The step left the liquid phi of its start; outputs show the end of the frame. The next
        // frame's first step starts from this surface instead of building its own, so its
        // stages (the sort, the surface, a FAB's ghosts and bands) and its ocean evaluations
        // count as the frame's.
        StageTimes shared;
        sim.updateSurface(&shared);
        report.times += shared;
        const double oceanSeconds = ocean::evaluationSeconds() - oceanBefore;
        summary.oceanSeconds += oceanSeconds;
        const double volume = sim.simulatedVolume();
        totals.substeps += report.substeps;
        totals.times += report.times;
        totals.finalVolume = volume;
        const bool written = frame >= plan.firstWritten;
        // In the background the other snapshot may still be being written.
        FrameSnapshot& snap = snapshots[scene.output.writeInBackground ? frame % 2 : 0];
        if (written) {
            takeSnapshot(scene, sim, number, snap);
            const double wall = std::chrono::duration<double>(Clock::now() - frameStart).count();
            totals.stats += frameStats(number, sim, report, volume, wall, oceanSeconds / workerThreads()).dump() + '\n';
            if (withProbes) totals.probes += formatProbeRows(number, sim, scene.probes) + '\n';
        }
        std::string checkpoint;
        if (every > 0 && (frame % every == 0 || frame == plan.last || stopped())) {
            checkpoint = encodeCheckpoint(sim, frame, number, hashed, totals);
            checkpointed = frame;
        }
        // On the output thread: the frame's files, then its checkpoint, then its log lines (once
        // stats.jsonl lists a frame, the work left before the next frame is a few small files).
        // A second Ctrl-C does not cut it short: the frame is simulated, and one frame's writing
        // is bounded; the frame being simulated is the one discarded.
        handOver([&, frame, number, written, checkpoint = std::move(checkpoint),
                  stats = written ? totals.stats : std::string(), probes = written && withProbes ? totals.probes : std::string()] {
            try {
                if (written) {
                    writeFrame(scene, snap, dir, nullptr);
                    summary.outputTimes += snap.times;
                    // The band and phi are sized by the frame's surface (the splash's is several
                    // times the calm one's): free them rather than hold them until the snapshot's
                    // next use. The particle arrays keep their capacity for the next frame.
                    snap.band = {};
                    snap.liquidPhi = {};
                }
                const auto writeLogs = [&] {
                    if (!written) return;
                    writeLog(dir / "stats.jsonl", stats);
                    if (withProbes) writeLog(dir / "probes.csv", probes);
                };
                try {
                    if (!checkpoint.empty()) saveCheckpoint(dir, number, checkpoint, summary);
                } catch (const std::exception&) {
                    writeLogs(); // the frame's files are complete; only its checkpoint failed
                    summary.framesWritten = frame;
                    summary.lastFrame = number;
                    throw;
                }
                writeLogs();
                summary.framesWritten = frame;
                summary.lastFrame = number;
            } catch (...) {
                failedFrame = frame;
                throw;
            }
        });
        finish();
    }
    handOver(nullptr);
    summary.outputWaitSeconds = output.waitedSeconds();
    finish();
}

void writeSummary(const fs::path& dir, const RunSummary& summary)
{
    nlohmann::json j;
    j["status"] = summary.status;
    j["reason"] = summary.reason;
    j["frames_written"] = summary.framesWritten;
    j["last_frame"] = summary.lastFrame;
    j["resumed_from"] = summary.resumedFrom >= 0 ? nlohmann::json(summary.resumedFrom) : nlohmann::json();
    j["interrupted"] = summary.interrupted;
    j["wall_seconds"] = summary.wallSeconds;
    j["substeps"] = summary.substeps;
    j["particles"] = summary.particles;
    j["initial_liquid_volume"] = summary.initialVolume;
    j["final_liquid_volume"] = summary.finalVolume;
    j["stage_seconds"] = stageSeconds(summary.times, summary.oceanSeconds / std::max(1, summary.threads));
    j["output_seconds"] = summary.outputTimes.json();
    j["output_wait_seconds"] = summary.outputWaitSeconds;
    j["checkpoints"] = {{"written", summary.checkpoints},
                        {"seconds", summary.checkpointSeconds},
                        {"last_bytes", summary.checkpointBytes}};
    if (summary.probeSamples > 0)
        j["probe_error"] = {{"rms", summary.probeErrorRms}, {"max", summary.probeErrorMax}, {"samples", summary.probeSamples}};
    io::writeFileAtomically(dir / "summary.json", [&](std::ostream& out) { out << j.dump(2) << '\n'; });
}

} // namespace

void writeFrameOutputs(const Scene& scene, const Simulation& sim, const fs::path& outputDir, int frame)
{
    makeFrameFolders(scene, outputDir);
    FrameSnapshot snap;
    takeSnapshot(scene, sim, frame, snap);
    writeFrame(scene, snap, outputDir, nullptr);
}

RunSummary runScene(const Scene& scene, const RunOptions& options)
{
    const FramePlan plan = planFrames(scene, options);
    prepareOutputFolder(options.outputDir, options.overwrite, options.resume);
    // Before anything is written: a resume that cannot start leaves the folder as it was.
    std::optional<Checkpoint> resumed;
    if (options.resume) {
        resumed = findCheckpoint(options.outputDir, scene, checkpointScene(scene), plan, options);
        // The frames after the checkpoint are removed and computed again up to the plan's last:
        // frames written past it would be removed and not computed again.
        const std::optional<long> written = lastFrameWritten(options.outputDir);
        if (const long last = plan.offset + plan.last; written && *written > last) {
            const std::string dropped = *written == last + 1
                                            ? "frame " + std::to_string(*written) + " without computing it"
                                            : "frames " + std::to_string(last + 1) + " to " + std::to_string(*written) +
                                                  " without computing them";
            throw InputError("--end-frame", options.outputDir.string() + " holds frames up to " + std::to_string(*written) +
                                                ", past this run's last frame " + std::to_string(last) +
                                                "; resuming would delete " + dropped + " again. Give --end-frame " +
                                                std::to_string(*written) + " or later (or --frames that reach it) to "
                                                "continue the run, or copy the folder first and remove the frames you "
                                                "do not want");
        }
        // All or none, and before the run's summary is written: a resume refused here leaves the
        // folder as it was.
        removeOutputsAfter(options.outputDir, resumed->outputFrame);
    }
    RunSummary summary;
    summary.outputDir = options.outputDir;
    summary.lastFrame = plan.offset;
    int lastFrame = 0;
    const auto number = [&](int frame) { return std::to_string(plan.offset + frame); };
    const auto abortCause = [&] {
        const std::string why = options.abortReason ? options.abortReason() : std::string();
        return why.empty() ? std::string("a second request (Ctrl-C)") : why;
    };
    try {
        runFrames(scene, options, plan, std::move(resumed), summary, lastFrame);
        if (options.abortRequested && options.abortRequested->load()) {
            summary.status = "aborted";
            summary.reason = "stopped at once on " + abortCause() + "; frames up to " + number(summary.framesWritten) +
                             " are complete";
        } else if (summary.interrupted) {
            summary.status = "interrupted";
            summary.reason = "stopped on request (Ctrl-C or SIGTERM) after frame " + number(summary.framesWritten);
        }
    } catch (const RunAborted&) {
        summary.interrupted = true;
        summary.status = "aborted";
        summary.reason = "stopped at once on " + abortCause() + ": frame " + number(lastFrame) +
                         " was discarded, frames up to " + number(summary.framesWritten) + " are complete";
    } catch (const std::exception& e) {
        summary.status = "error";
        summary.reason = std::string(e.what()) + " (during frame " + number(lastFrame) + "; frames before it are complete)";
        try {
            writeSummary(options.outputDir, summary);
        } catch (const std::exception&) {
            // The run's own error is the one to report; a full disk may refuse the summary too.
        }
        throw;
    }
    writeSummary(options.outputDir, summary);
    return summary;
}

} // namespace fabsim::scene
