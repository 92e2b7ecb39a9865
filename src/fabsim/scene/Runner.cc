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
#include "fabsim/scene/OutputFolder.h"

#include <chrono>
#include <cstdio>
#include <sstream>

namespace fabsim::scene {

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
class LineLog {
public:
    explicit LineLog(fs::path path, std::string header = "") : mPath(std::move(path)), mText(std::move(header)) {}
    void append(const std::string& line)
    {
        mText += line;
        mText += '\n';
    }
    void flush() const
    {
        io::writeFileAtomically(mPath, [&](std::ostream& out) { out << mText; });
    }

private:
    fs::path mPath;
    std::string mText;
};

/// A frozen FAB shape as a plain Shape, for writing it as a level set.
class FrozenShape final : public Shape {
public:
    explicit FrozenShape(fab::BoundaryPtr b) : mB(std::move(b)) {}
    double signedDistance(const Vec3d& x) const override { return mB->signedDistance(x); }
    Aabb bounds() const override { return mB->bounds(); }

private:
    fab::BoundaryPtr mB;
};

/// Every FAB's shape at the frame's time, within the domain, one grid per FAB (named after it),
/// at dx / 2: readable back as a `level_set_sequence` (grid = the FAB's name).
void writeFabShapes(const Simulation& sim, const fs::path& path, io::UpAxis up)
{
    const GridSpec& spec = sim.params().grid;
    const Aabb domain = Aabb{spec.origin, spec.maxCorner()}.expanded(2 * spec.dx);
    std::vector<FrozenShape> frozen;
    for (const fab::Fab& f : sim.fabs()) frozen.emplace_back(f.shape->at(sim.time()));
    std::vector<io::NamedShape> shapes;
    for (size_t f = 0; f < frozen.size(); ++f) {
        const Aabb box = frozen[f].bounds().expanded(3 * spec.dx).intersected(domain);
        if (!box.isEmpty()) shapes.push_back({sim.fabs()[f].name, &frozen[f], box});
    }
    io::writeLevelSetsVdb(path, shapes, 0.5 * spec.dx, up); // the voxel FAB meshes are sampled at, too
}

/// Per-frame particle attribute arrays, kept between frames so that writing does not allocate.
struct ParticleScratch {
    std::vector<float> age, speed, vorticity;
};

/// Thrown out of a frame when abortRequested is set; the frame's staged files are removed.
struct RunAborted {};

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

void writeParticles(const OutputSettings& out, const Simulation& sim, const fs::path& dir, int frame,
                    ParticleScratch& scratch, FrameWriter& writer)
{
    if (!out.particlesVdb && !out.particlesPly) return;
    const Particles& p = sim.particles();
    io::ParticleAttributes attributes{p.position(), p.velocity()};
    if (out.particleAttributes) {
        const size_t n = p.size();
        scratch.age.resize(n);
        scratch.speed.resize(n);
        const double t = sim.time();
        parallelFor(0, n, [&](size_t i) {
            scratch.age[i] = float(t - p.birthTime()[i]);
            scratch.speed[i] = float(length(p.velocity()[i]));
        }, 4096);
        sim.particleVorticity(scratch.vorticity);
        attributes.id = p.id();
        attributes.age = scratch.age;
        attributes.fab = p.sourceFab();
        attributes.speed = scratch.speed;
        attributes.vorticity = scratch.vorticity;
    }
    const io::OutputFrames frames = io::outputFrames(out.upAxis);
    if (out.particlesVdb)
        io::writeParticlesVdb(writer.stage(dir / "particles" / frameName("particles", frame, ".vdb")), attributes,
                              sim.params().grid.dx, frames.vdb);
    writer.checkAbort();
    if (out.particlesPly)
        io::writeParticlesPly(writer.stage(dir / "particles" / frameName("particles", frame, ".ply")), attributes, frames.ply);
    writer.checkAbort();
}

void writeFrameFiles(const Scene& scene, const Simulation& sim, const fs::path& dir, int frame, ParticleScratch& scratch,
                     FrameWriter& writer)
{
    const OutputSettings& out = scene.output;
    const io::OutputFrames frames = io::outputFrames(out.upAxis);
    writeParticles(out, sim, dir, frame, scratch, writer);
    if (out.surfaceVdb || out.surfaceObj) {
        // The solver's own particle surface (not a second reconstruction), at dx / refinement.
        const Simulation::SurfaceBand band = sim.outputSurface(out.surfaceRefinement);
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
        if (out.surfaceObj)
            io::writeObj(writer.stage(dir / "surface" / frameName("surface", frame, ".obj")), mesh.vertices, mesh.triangles,
                         mesh.quads, out.objNormals ? mesh.normals : kNoNormals, frames.obj);
        writer.checkAbort();
    }
    if (out.fabsVdb && !sim.fabs().empty())
        writeFabShapes(sim, writer.stage(dir / "fabs" / frameName("fabs", frame, ".vdb")), frames.vdb);
    writer.checkAbort();
    if (out.preview) {
        const io::Image image =
            io::renderPreview(sim.grid().spec(), sim.grid().liquidPhi(), sim.solidsAt(sim.time()), out.previewSettings);
        io::writePng(writer.stage(dir / "preview" / frameName("preview", frame, ".png")), image);
    }
    writer.checkAbort();
}

/// All files of one frame, moved into place together once every one is written.
void writeFrame(const Scene& scene, const Simulation& sim, const fs::path& dir, int frame, ParticleScratch& scratch,
                const std::atomic<bool>* abortRequested)
{
    FrameWriter writer{{}, abortRequested};
    try {
        writeFrameFiles(scene, sim, dir, frame, scratch, writer);
    } catch (const IoError& e) {
        throw IoError(writer.batch.withTargetNames(e.what()));
    }
    writer.batch.commit();
}

nlohmann::json stageSeconds(const StageTimes& times)
{
    nlohmann::json stages = nlohmann::json::object();
    for (size_t s = 0; s < times.seconds.size(); ++s) stages[std::string(kStageNames[s])] = times.seconds[s];
    return stages;
}

nlohmann::json frameStats(int frame, const Simulation& sim, const FrameReport& r, double volume, double wall)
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
    j["stage_seconds"] = stageSeconds(r.times);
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

/// Probe height minus reference height, over every probe with a reference and every frame.
struct ProbeErrors {
    double sumSquares = 0.0, max = 0.0;
    long samples = 0;
};

std::string formatProbeRows(int frame, const Simulation& sim, const std::vector<Probe>& probes, ProbeErrors& errors)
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
            if (std::isfinite(h)) {
                const double e = std::abs(h - reference);
                errors.sumSquares += e * e;
                errors.max = std::max(errors.max, e);
                ++errors.samples;
            }
        }
        rows += '\n';
    }
    if (!rows.empty()) rows.pop_back();
    return rows;
}

/// The frame loop: frame 0, then each frame until the end or a stop request.
void runFrames(const Scene& scene, const RunOptions& options, RunSummary& summary, int& lastFrame)
{
    const fs::path& dir = options.outputDir;
    for (const char* sub : {"particles", "surface", "preview"}) io::ensureDirectory(dir / sub);
    if (scene.output.fabsVdb && !scene.fabs.empty()) io::ensureDirectory(dir / "fabs");
    io::writeFileAtomically(dir / "scene.resolved.json", [&](std::ostream& out) { out << scene.resolved.dump(2) << '\n'; });

    const Clock::time_point start = Clock::now();
    Simulation sim = makeSimulation(scene);
    const int frames = options.frames >= 0 ? options.frames : scene.frames;
    LineLog stats(dir / "stats.jsonl");
    LineLog probes(dir / "probes.csv", "frame,time,probe,x,y,z,height,reference_height\n");
    ProbeErrors probeErrors;
    const auto stopped = [&] { return options.stopRequested && options.stopRequested->load(); };
    const auto aborted = [&] { return options.abortRequested && options.abortRequested->load(); };
    const auto finish = [&] {
        summary.particles = sim.particles().size();
        summary.wallSeconds = std::chrono::duration<double>(Clock::now() - start).count();
        summary.probeSamples = probeErrors.samples;
        summary.probeErrorMax = probeErrors.max;
        summary.probeErrorRms = probeErrors.samples ? std::sqrt(probeErrors.sumSquares / double(probeErrors.samples)) : 0.0;
    };

    sim.updateSurface();
    summary.initialVolume = sim.simulatedVolume();
    summary.finalVolume = summary.initialVolume;
    ParticleScratch scratch;
    lastFrame = 0;
    writeFrame(scene, sim, dir, 0, scratch, options.abortRequested);
    stats.append(frameStats(0, sim, FrameReport{}, summary.initialVolume, 0.0).dump());
    stats.flush();
    if (!scene.probes.empty()) {
        probes.append(formatProbeRows(0, sim, scene.probes, probeErrors));
        probes.flush();
    }

    for (int frame = 1; frame <= frames; ++frame) {
        if (stopped() || aborted()) {
            summary.interrupted = true;
            break;
        }
        lastFrame = frame;
        const Clock::time_point frameStart = Clock::now();
        int substep = 0;
        const FrameReport report = sim.advanceFrame([&](const StepReport&, double fraction) {
            ++substep;
            if (aborted()) throw RunAborted{};
            if (!options.onProgress) return;
            Progress p;
            p.frame = frame;
            p.frames = frames;
            p.frameFraction = fraction;
            p.particles = sim.particles().size();
            p.elapsedSeconds = std::chrono::duration<double>(Clock::now() - start).count();
            const double done = (frame - 1) + fraction;
            p.etaSeconds = done > 0.05 ? p.elapsedSeconds * (frames - done) / done : -1.0;
            p.substep = substep;
            options.onProgress(p);
        });
        // The step left the liquid phi of its start; outputs show the end of the frame.
        sim.updateSurface();
        const double volume = sim.simulatedVolume();
        writeFrame(scene, sim, dir, frame, scratch, options.abortRequested);
        const double wall = std::chrono::duration<double>(Clock::now() - frameStart).count();
        stats.append(frameStats(frame, sim, report, volume, wall).dump());
        stats.flush();
        if (!scene.probes.empty()) {
            probes.append(formatProbeRows(frame, sim, scene.probes, probeErrors));
            probes.flush();
        }
        summary.framesWritten = frame;
        summary.substeps += report.substeps;
        summary.times += report.times;
        summary.finalVolume = volume;
        finish();
    }
    finish();
}

void writeSummary(const fs::path& dir, const RunSummary& summary)
{
    nlohmann::json j;
    j["status"] = summary.status;
    j["reason"] = summary.reason;
    j["frames_written"] = summary.framesWritten;
    j["interrupted"] = summary.interrupted;
    j["wall_seconds"] = summary.wallSeconds;
    j["substeps"] = summary.substeps;
    j["particles"] = summary.particles;
    j["initial_liquid_volume"] = summary.initialVolume;
    j["final_liquid_volume"] = summary.finalVolume;
    j["stage_seconds"] = stageSeconds(summary.times);
    if (summary.probeSamples > 0)
        j["probe_error"] = {{"rms", summary.probeErrorRms}, {"max", summary.probeErrorMax}, {"samples", summary.probeSamples}};
    io::writeFileAtomically(dir / "summary.json", [&](std::ostream& out) { out << j.dump(2) << '\n'; });
}

} // namespace

RunSummary runScene(const Scene& scene, const RunOptions& options)
{
    prepareOutputFolder(options.outputDir, options.overwrite);
    RunSummary summary;
    summary.outputDir = options.outputDir;
    int lastFrame = 0;
    try {
        runFrames(scene, options, summary, lastFrame);
        if (options.abortRequested && options.abortRequested->load()) {
            summary.status = "aborted";
            summary.reason = "stopped at once on a second request (Ctrl-C); frames 0 to " +
                             std::to_string(summary.framesWritten) + " are complete";
        } else if (summary.interrupted) {
            summary.status = "interrupted";
            summary.reason = "stopped on request (Ctrl-C or SIGTERM) after frame " + std::to_string(summary.framesWritten);
        }
    } catch (const RunAborted&) {
        summary.interrupted = true;
        summary.status = "aborted";
        summary.reason = "stopped at once on a second request (Ctrl-C): frame " + std::to_string(lastFrame) +
                         " was discarded, frames 0 to " + std::to_string(summary.framesWritten) + " are complete";
    } catch (const std::exception& e) {
        summary.status = "error";
        summary.reason = std::string(e.what()) + " (during frame " + std::to_string(lastFrame) + "; frames before it are complete)";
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
