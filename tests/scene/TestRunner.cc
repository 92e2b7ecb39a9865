/// @brief Running scenes: outputs exist and are complete, runs are reproducible, every example
/// scene runs two coarse frames.
#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"
#include "fabsim/io/MeshIo.h"
#include "fabsim/io/Ply.h"
#include "fabsim/io/Png.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/scene/Runner.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <map>
#include <tuple>

#include "TestFiles.h"

using namespace fabsim;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& name) { return testfiles::absentDir("test_" + name); }

std::vector<nlohmann::json> readStats(const fs::path& file)
{
    std::vector<nlohmann::json> rows;
    std::ifstream in(file);
    std::string line;
    while (std::getline(in, line)) rows.push_back(nlohmann::json::parse(line));
    return rows;
}

/// Run `s` for `frames` frames into a fresh folder and return its stats rows without the timings.
std::vector<nlohmann::json> statsOfRun(const scene::Scene& s, const std::string& name, int frames)
{
    const fs::path dir = freshDir(name);
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = frames;
    scene::runScene(s, options);
    std::vector<nlohmann::json> rows = readStats(dir / "stats.jsonl");
    for (nlohmann::json& row : rows) {
        row.erase("wall_seconds");
        row.erase("stage_seconds");
    }
    return rows;
}

/// Coarsen an example so two frames run in seconds: at most `cells` along the longest axis.
scene::Scene coarse(const fs::path& file, int cells)
{
    std::ifstream in(file);
    nlohmann::json j = nlohmann::json::parse(in);
    nlohmann::json& domain = j["domain"];
    domain.erase("voxel_size");
    domain["resolution"] = cells;
    // The smoke tests run oceans at resolutions they are not meant for: keep their waves anyway.
    if (j.contains("oceans"))
        for (nlohmann::json& ocean : j["oceans"]) ocean["band_limit"] = {{"enabled", false}, {"keep_unresolved", true}};
    j["output"]["preview"]["width"] = 160;
    j["output"]["preview"]["height"] = 90;
    return scene::parseScene(j, file.parent_path());
}

/// Outputs off except the FAB level sets when `fabs`.
scene::OutputSettings outputsOff(bool fabs = false)
{
    scene::OutputSettings o;
    o.particlesVdb = o.particlesPly = o.surfaceVdb = o.surfaceObj = o.preview = false;
    o.fabsVdb = fabs;
    return o;
}

} // namespace

TEST(Runner, SameSceneTwiceOnOneThreadGivesIdenticalStats)
{
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/dam_break.json", 16);
    s.output = outputsOff();
    std::vector<std::vector<nlohmann::json>> runs;
    for (int r = 0; r < 2; ++r) runs.push_back(statsOfRun(s, "determinism" + std::to_string(r), 4));
    ASSERT_EQ(runs[0].size(), 5u);
    ASSERT_EQ(runs[1].size(), 5u);
    for (size_t f = 0; f < runs[0].size(); ++f) EXPECT_EQ(runs[0][f].dump(), runs[1][f].dump()) << "frame " << f;
}

TEST(Runner, OneAndTwoThreadsGiveBitIdenticalStats)
{
    // Reductions are deterministic, P2G's slab colouring and the preconditioner's blocks depend
    // on the grid only, and FAB candidates are kept in cell order: the thread count does not
    // change a single bit of the results (checked on a free-surface scene, a FAB scene, and two
    // ocean windows: their FABs' inverse lattices fill tiles in whatever order threads reach them,
    // and the moving one seeds).
    for (const char* example : {"examples/dam_break.json", "examples/fab_source_sink.json", "examples/moving_window_swell.json",
                                "examples/deep_water_jonswap_window.json"}) {
        scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / example, 20);
        s.output = outputsOff();
        std::vector<std::vector<nlohmann::json>> runs;
        for (int threads : {1, 2}) {
            const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
            runs.push_back(statsOfRun(s, "threads" + std::to_string(threads), 6));
        }
        ASSERT_EQ(runs[0].size(), runs[1].size()) << example;
        for (size_t f = 0; f < runs[0].size(); ++f)
            EXPECT_EQ(runs[0][f].dump(), runs[1][f].dump()) << example << ", frame " << f;
    }
}

TEST(Runner, WritingAnOceanWindowsFabsDoesNotChangeItsSimulation)
{
    // The output thread samples the FAB shapes of a frame while the next frame simulates; with
    // the inverse lattice those samples must not change the cache the stages read (they take the
    // lattice the cache held when the frame was snapshot, and never make one).
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/deep_water_jonswap_window.json", 20);
    s.output = outputsOff();
    const std::vector<nlohmann::json> quiet = statsOfRun(s, "ocean_outputs_off", 4);
    s.output = outputsOff(true);
    const std::vector<nlohmann::json> written = statsOfRun(s, "ocean_outputs_fabs", 4);
    ASSERT_EQ(quiet.size(), written.size());
    for (size_t f = 0; f < quiet.size(); ++f) EXPECT_EQ(quiet[f].dump(), written[f].dump()) << "frame " << f;
}

TEST(Runner, EveryExampleSceneRunsTwoCoarseFramesWithCompleteOutputs)
{
    int examples = 0;
    for (const auto& entry : fs::recursive_directory_iterator(fs::path(FABSIM_SOURCE_DIR) / "examples")) {
        if (entry.path().extension() != ".json") continue;
        ++examples;
        SCOPED_TRACE(entry.path().string());
        const scene::Scene s = coarse(entry.path(), 24);
        const fs::path dir = freshDir("example_" + entry.path().parent_path().filename().string() + "_" + entry.path().stem().string());
        scene::RunOptions options;
        options.outputDir = dir;
        options.frames = 2;
        const scene::RunSummary summary = scene::runScene(s, options);
        EXPECT_EQ(summary.framesWritten, 2);
        EXPECT_TRUE(fs::exists(dir / "scene.resolved.json"));
        EXPECT_TRUE(fs::exists(dir / "summary.json"));
        EXPECT_EQ(readStats(dir / "stats.jsonl").size(), 3u);
        // Probes with a procedural reference: every row of frames 0-2 counts in summary.json.
        size_t referenced = 0;
        for (const scene::Probe& p : s.probes) referenced += p.reference != nullptr;
        if (referenced > 0) {
            std::ifstream in(dir / "summary.json");
            const nlohmann::json summaryJson = nlohmann::json::parse(in);
            ASSERT_TRUE(summaryJson.contains("probe_error"));
            EXPECT_EQ(summaryJson["probe_error"]["samples"].get<long>(), long(3 * referenced));
            EXPECT_GT(summaryJson["probe_error"]["rms"].get<double>(), 0.0);
            EXPECT_LE(summaryJson["probe_error"]["rms"].get<double>(), summaryJson["probe_error"]["max"].get<double>());
        }
        // stage_seconds.ocean: the ocean's evaluation during the steps, per worker: within the
        // run's wall time (the workers evaluate at most in parallel); 0 without an ocean.
        {
            std::ifstream in(dir / "summary.json");
            const nlohmann::json summaryJson = nlohmann::json::parse(in);
            const nlohmann::json& stages = summaryJson["stage_seconds"];
            ASSERT_TRUE(stages.contains("ocean"));
            const double ocean = stages["ocean"].get<double>();
            if (s.oceans.list.empty()) {
                EXPECT_EQ(ocean, 0.0);
            } else {
                EXPECT_GT(ocean, 0.0);
                EXPECT_LT(ocean, summaryJson["wall_seconds"].get<double>());
            }
        }
        for (const char* f : {"particles/particles.0002.vdb", "surface/surface.0002.vdb", "surface/surface.0002.obj",
                              "preview/preview.0002.png"})
            EXPECT_TRUE(fs::exists(dir / f)) << f;
        if (!s.fabs.empty()) { // each FAB's shape reads back as a level set named after it
            for (const fab::Fab& f : s.fabs)
                EXPECT_NO_THROW(io::loadLevelSetVdb(dir / "fabs/fabs.0002.vdb", f.name)) << f.name;
        }
        // The preview shows something besides sky and container: some pixels are water-blue or
        // FAB-green. At least 0.2% of the 160 x 90 image (29 pixels): the camera frames the whole
        // domain, so the liquid of the examples with large domains is small, but never a speck.
        const io::Image img = io::readPng(dir / "preview/preview.0002.png");
        int water = 0;
        for (size_t p = 0; p + 2 < img.rgb.size(); p += 3)
            water += img.rgb[p + 2] > img.rgb[p] + 60 || img.rgb[p + 1] > img.rgb[p] + 60;
        EXPECT_GT(water, img.width * img.height / 500);
        for (const auto& e : fs::recursive_directory_iterator(dir))
            EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left a temporary " << e.path();
    }
    EXPECT_GE(examples, 11); // the examples folder and examples/fig9b_failure_modes
}

TEST(Runner, FabShapesWrittenPerFrameReadBackAsALevelSetSequence)
{
    // fabs/fabs.NNNN.vdb of a run is a level_set_sequence: between frames it agrees with the
    // keyframed FAB within half a cell.
    scene::Scene keyed = scene::loadSceneFile(fs::path(FABSIM_SOURCE_DIR) / "examples/lake_moving_window.json");
    keyed.output = outputsOff(true);
    const fs::path dir = freshDir("fab_roundtrip");
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = 3;
    scene::runScene(keyed, options);

    nlohmann::json j = keyed.resolved;
    j["fabs"][0].erase("motion");
    j["fabs"][0]["shape"] = {{"type", "level_set_sequence"}, {"files", "fabs/fabs.####.vdb"}, {"first_frame", 0},
                             {"last_frame", 3}, {"fps", 24}, {"grid", "lake"}};
    const scene::Scene sequence = scene::parseScene(j, dir);
    const GridSpec& spec = keyed.params.grid;
    const double dx = spec.dx;
    double worst = 0.0;
    for (double t : {0.3 / 24, 1.5 / 24, 2.8 / 24}) {
        const auto exact = keyed.fabs[0].shape->at(t), read = sequence.fabs[0].shape->at(t);
        for (double z = 0.25 * dx; z < 1.0; z += 0.25 * dx)
            for (double y = 0.25 * dx; y < 1.5; y += 0.25 * dx)
                for (double x = 0.25 * dx; x < 2.5; x += 0.25 * dx) {
                    const double d = exact->signedDistance({x, y, z});
                    if (std::abs(d) < dx) worst = std::max(worst, std::abs(read->signedDistance({x, y, z}) - d));
                }
    }
    std::printf("FAB shapes written per frame, read back as a sequence: worst %.3f cells between frames\n", worst / dx);
    EXPECT_LT(worst, 0.5 * dx);
}

namespace {

/// Particles of one VDB frame keyed by id: position, velocity (as written), fab, age.
struct WrittenParticle {
    Vec3d x, v;
    int fab = -1;
    double age = 0.0;
};

std::map<int64_t, WrittenParticle> readParticlesById(const fs::path& file)
{
    std::vector<Vec3d> x, v;
    io::readPointsVdb(file, x, v);
    const std::vector<double> id = io::readPointsAttribute(file, "id"), fab = io::readPointsAttribute(file, "fab"),
                              age = io::readPointsAttribute(file, "age");
    std::map<int64_t, WrittenParticle> out;
    for (size_t n = 0; n < x.size(); ++n) {
        const bool unique = out.emplace(int64_t(id[n]), WrittenParticle{x[n], v[n], int(fab[n]), age[n]}).second;
        EXPECT_TRUE(unique) << "id " << id[n] << " appears twice in " << file;
    }
    return out;
}

fs::path runInto(const scene::Scene& s, const std::string& name, int frames)
{
    const fs::path dir = freshDir(name);
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = frames;
    scene::runScene(s, options);
    return dir;
}

std::string fileText(const fs::path& p)
{
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

} // namespace

TEST(Runner, AHoudiniFrameIsTheBlenderFrameTurnedToYUpWithTheSameObjAndStats)
{
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/dam_break.json", 16);
    s.output.particlesPly = true;
    s.output.preview = false;
    const fs::path blender = runInto(s, "up_z", 2);
    s.output.upAxis = io::UpAxis::Y;
    const fs::path houdini = runInto(s, "up_y", 2);
    const io::UpAxis y = io::UpAxis::Y;
    // Particles: every id at the turned position with the turned velocity.
    const auto z = readParticlesById(blender / "particles/particles.0002.vdb");
    const auto h = readParticlesById(houdini / "particles/particles.0002.vdb");
    ASSERT_EQ(z.size(), h.size());
    ASSERT_GT(z.size(), 1000u);
    double worst = 0.0;
    for (const auto& [id, p] : z) {
        const WrittenParticle& q = h.at(id);
        worst = std::max({worst, length(q.x - io::toFile(y, p.x)), length(q.v - io::toFile(y, p.v))});
        EXPECT_EQ(q.age, p.age);
    }
    EXPECT_LT(worst, 1e-6);
    // PLY rows (particle order) likewise.
    std::vector<Vec3d> zx, zv, hx, hv;
    io::readParticlesPly(blender / "particles/particles.0002.ply", zx, zv);
    io::readParticlesPly(houdini / "particles/particles.0002.ply", hx, hv);
    ASSERT_EQ(zx.size(), hx.size());
    for (size_t n = 0; n < zx.size(); n += 97) EXPECT_LT(length(hx[n] - io::toFile(y, zx[n])), 1e-6) << n;
    // The surface VDB: the same grids, turned (vdb_print's transform), reading back as the same surface.
    const std::vector<io::VdbGridInfo> zGrids = io::describeVdb(blender / "surface/surface.0002.vdb");
    const std::vector<io::VdbGridInfo> hGrids = io::describeVdb(houdini / "surface/surface.0002.vdb");
    ASSERT_EQ(hGrids.size(), 2u);
    EXPECT_EQ(hGrids[0].name, "surface");
    EXPECT_EQ(hGrids[1].name, "vel");
    EXPECT_EQ(hGrids[1].valueType, "vec3s");
    for (size_t g = 0; g < hGrids.size(); ++g) {
        EXPECT_EQ(hGrids[g].upAxis, "y");
        EXPECT_EQ(zGrids[g].upAxis, "z");
        EXPECT_TRUE(hGrids[g].axisAligned);
        EXPECT_EQ(hGrids[g].activeVoxels, zGrids[g].activeVoxels);
        for (int a = 0; a < 3; ++a)
            EXPECT_NEAR(hGrids[g].translation[a], io::toFile(y, zGrids[g].translation)[a], 1e-12) << hGrids[g].name;
    }
    const auto zSurface = io::loadLevelSetVdb(blender / "surface/surface.0002.vdb", "surface");
    const auto hSurface = io::loadLevelSetVdb(houdini / "surface/surface.0002.vdb", "surface", 0.0, y);
    const VectorSamples zVel = io::loadVectorGridVdb(blender / "surface/surface.0002.vdb", "vel");
    const VectorSamples hVel = io::loadVectorGridVdb(houdini / "surface/surface.0002.vdb", "vel", y);
    for (double t = 0.05; t < 1.0; t += 0.1) {
        const Vec3d x(t, 0.5, 0.3);
        EXPECT_FLOAT_EQ(float(hSurface->signedDistance(x)), float(zSurface->signedDistance(x))) << t;
        EXPECT_LT(length(hVel.sample(x) - zVel.sample(x)), 1e-6) << t;
    }
    // The OBJ is y-up for both targets (the same vertices; meshing the turned grid orders them
    // differently); stats and probes stay in scene coordinates.
    io::TriangleMesh zObj = io::readObj(blender / "surface/surface.0002.obj");
    io::TriangleMesh hObj = io::readObj(houdini / "surface/surface.0002.obj");
    ASSERT_EQ(zObj.vertices.size(), hObj.vertices.size());
    EXPECT_EQ(zObj.triangles.size(), hObj.triangles.size());
    const auto lexicographic = [](const Vec3d& a, const Vec3d& b) {
        return std::tie(a.e[0], a.e[1], a.e[2]) < std::tie(b.e[0], b.e[1], b.e[2]);
    };
    std::sort(zObj.vertices.begin(), zObj.vertices.end(), lexicographic);
    std::sort(hObj.vertices.begin(), hObj.vertices.end(), lexicographic);
    double worstVertex = 0.0;
    for (size_t n = 0; n < zObj.vertices.size(); ++n)
        worstVertex = std::max(worstVertex, length(zObj.vertices[n] - hObj.vertices[n]));
    EXPECT_LT(worstVertex, 1e-5);
    // Heights are on file y (the 0.6 m column, not the 1 m deep box) and depth on file -z.
    Vec3d lo(1e9), hi(-1e9);
    for (const Vec3d& v : zObj.vertices)
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::min(lo[a], v[a]);
            hi[a] = std::max(hi[a], v[a]);
        }
    EXPECT_NEAR(lo[1], 0.0, 1e-6);
    EXPECT_LT(hi[1], 0.65);
    EXPECT_NEAR(lo[2], -1.0, 1e-6);
    EXPECT_NEAR(hi[2], 0.0, 1e-6);
    EXPECT_EQ(fileText(blender / "probes.csv"), fileText(houdini / "probes.csv"));
    EXPECT_EQ(statsOfRun(s, "up_y_stats", 2).back().dump(), [&] {
        s.output.upAxis = io::UpAxis::Z;
        return statsOfRun(s, "up_z_stats", 2).back().dump();
    }());
}

TEST(Runner, ParticleIdsAreUniqueStableAcrossFramesAndRecordTheSeedingFab)
{
    std::ifstream in(fs::path(FABSIM_SOURCE_DIR) / "examples/fab_source_sink.json");
    nlohmann::json j = nlohmann::json::parse(in);
    j["domain"].erase("voxel_size");
    j["domain"]["resolution"] = 24;
    j["output"]["preview"]["enabled"] = false;
    j["liquid"] = nlohmann::json::parse(R"([{"shape": {"type": "box", "min": [0.6, 0, 0], "max": [1.1, 1, 0.15]}}])");
    const scene::Scene s = scene::parseScene(j, FABSIM_SOURCE_DIR "/examples");
    std::vector<fs::path> runs;
    for (int threads : {1, 2}) {
        const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        runs.push_back(runInto(s, "ids" + std::to_string(threads), 4));
    }
    const std::vector<nlohmann::json> stats = readStats(runs[0] / "stats.jsonl");
    std::map<int64_t, WrittenParticle> previous;
    size_t fromNozzle = 0;
    for (int frame = 0; frame <= 4; ++frame) {
        char name[64];
        std::snprintf(name, sizeof name, "particles/particles.%04d.vdb", frame);
        const auto now = readParticlesById(runs[0] / name);
        const double t = stats[size_t(frame)]["time"];
        EXPECT_EQ(now.size(), size_t(stats[size_t(frame)]["particles"]));
        // Bit-identical ids (and positions) at 1 and 2 threads.
        std::vector<double> ids1 = io::readPointsAttribute(runs[0] / name, "id"), ids2 = io::readPointsAttribute(runs[1] / name, "id");
        EXPECT_EQ(ids1, ids2) << "frame " << frame;
        const int64_t previousMax = previous.empty() ? -1 : previous.rbegin()->first;
        // A particle kept its id: it moved at most (speed over the frame) x (frame time); one with
        // a new id was seeded this frame (ids only grow), by the nozzle, and is younger than a frame.
        const double reach = 1.5 * std::max(double(stats[size_t(frame)]["max_speed"]), 2.5 * std::sqrt(2.0)) / 24.0;
        for (const auto& [id, p] : now) {
            EXPECT_GE(p.age, 0.0);
            EXPECT_LE(p.age, t + 1e-6);
            if (p.fab < 0) {
                EXPECT_NEAR(p.age, t, 1e-6) << "initial liquid is as old as the run";
            }
            const auto before = previous.find(id);
            if (before != previous.end()) {
                EXPECT_LT(length(p.x - before->second.x), reach) << "id " << id << " jumped";
                EXPECT_EQ(p.fab, before->second.fab);
                EXPECT_NEAR(p.age - before->second.age, 1.0 / 24, 1e-6);
            } else if (frame > 0) {
                EXPECT_GT(id, previousMax);
                EXPECT_EQ(p.fab, 0) << "only the nozzle (FAB 0) seeds";
                EXPECT_LE(p.age, 1.0 / 24 + 1e-6);
                ++fromNozzle;
            }
        }
        previous = now;
    }
    EXPECT_GT(fromNozzle, 100u);
}

TEST(Runner, AnAbortMidFrameDiscardsThatFrameAndTheSummarySaysWhy)
{
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/dam_break.json", 16);
    const fs::path dir = freshDir("abort");
    std::atomic<bool> abort{false};
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = 5;
    options.abortRequested = &abort;
    options.onProgress = [&](const scene::Progress& p) {
        if (p.frame == 3) abort = true; // as a second Ctrl-C during frame 3
    };
    const scene::RunSummary summary = scene::runScene(s, options);
    EXPECT_EQ(summary.status, "aborted");
    EXPECT_TRUE(summary.interrupted);
    EXPECT_EQ(summary.framesWritten, 2);
    EXPECT_EQ(readStats(dir / "stats.jsonl").size(), 3u);
    for (const char* f : {"particles/particles.0003.vdb", "surface/surface.0003.vdb", "surface/surface.0003.obj",
                          "preview/preview.0003.png"})
        EXPECT_FALSE(fs::exists(dir / f)) << f;
    EXPECT_TRUE(fs::exists(dir / "preview/preview.0002.png"));
    std::ifstream in(dir / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["status"], "aborted");
    EXPECT_NE(j["reason"].get<std::string>().find("frame 3 was discarded"), std::string::npos) << j["reason"];
    for (const auto& e : fs::recursive_directory_iterator(dir))
        EXPECT_FALSE(io::isTemporaryName(e.path().filename().string())) << "left a temporary " << e.path();
}

TEST(Runner, AnErrorDuringTheRunStillWritesTheSummaryWithTheReason)
{
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/dam_break.json", 16);
    const fs::path dir = freshDir("error");
    scene::RunOptions options;
    options.outputDir = dir;
    options.frames = 3;
    options.onProgress = [&](const scene::Progress& p) {
        if (p.frame == 2) throw IoError("simulated failure");
    };
    EXPECT_THROW(scene::runScene(s, options), IoError);
    std::ifstream in(dir / "summary.json");
    const nlohmann::json j = nlohmann::json::parse(in);
    EXPECT_EQ(j["status"], "error");
    EXPECT_EQ(j["frames_written"], 1);
    EXPECT_NE(j["reason"].get<std::string>().find("simulated failure (during frame 2"), std::string::npos) << j["reason"];
    // The folder now holds a run: a second run into it is refused until asked to overwrite.
    scene::RunOptions again;
    again.outputDir = dir;
    again.frames = 1;
    EXPECT_THROW(scene::runScene(s, again), InputError);
    again.overwrite = true;
    EXPECT_EQ(scene::runScene(s, again).status, "complete");
    EXPECT_EQ(readStats(dir / "stats.jsonl").size(), 2u);
}

TEST(Runner, WritingInTheBackgroundWritesTheSameFiles)
{
    // Frame N's files are written on the output thread from a snapshot while frame N + 1
    // simulates (scene/OutputThread.h): every file must be byte for byte the one written in
    // line, and the logs the same but for timings. A FAB scene, so every kind of output is there.
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/fab_source_sink.json", 16);
    s.output.particlesPly = true;
    std::map<std::string, std::string> files[2];
    std::vector<nlohmann::json> stats[2];
    for (int background : {0, 1}) {
        s.output.writeInBackground = background;
        const fs::path dir = freshDir(background ? "background" : "inline");
        scene::RunOptions options;
        options.outputDir = dir;
        options.frames = 4;
        const scene::RunSummary summary = scene::runScene(s, options);
        EXPECT_EQ(summary.status, "complete");
        EXPECT_EQ(summary.framesWritten, 4);
        EXPECT_EQ(summary.checkpoints, 4);
        for (const auto& e : fs::recursive_directory_iterator(dir)) {
            const fs::path rel = fs::relative(e.path(), dir);
            if (!e.is_regular_file() || rel.begin()->string() == "checkpoint" || rel.extension() == ".json" ||
                rel.extension() == ".jsonl")
                continue; // checkpoints and summary.json hold timings
            std::ifstream in(e.path(), std::ios::binary);
            std::string bytes(std::istreambuf_iterator<char>(in), {});
            // A VDB file's header holds a random UUID (36 characters after the 21 bytes of magic
            // number, versions and offsets flag): the rest must match.
            if (rel.extension() == ".vdb" && bytes.size() > 57) bytes.replace(21, 36, 36, '-');
            files[background][rel.string()] = std::move(bytes);
        }
        stats[background] = readStats(dir / "stats.jsonl");
        for (nlohmann::json& row : stats[background]) {
            row.erase("wall_seconds");
            row.erase("stage_seconds");
        }
    }
    ASSERT_EQ(files[0].size(), files[1].size());
    // Frames 0-4: particle VDB and PLY, surface VDB and OBJ, FAB shapes, preview; and probes.csv.
    EXPECT_EQ(files[0].size(), 5u * 6u + 1u);
    for (const auto& [name, bytes] : files[0]) {
        ASSERT_TRUE(files[1].count(name)) << name;
        EXPECT_TRUE(files[1][name] == bytes) << name << " differs when written in the background";
    }
    ASSERT_EQ(stats[0].size(), 5u);
    ASSERT_EQ(stats[0].size(), stats[1].size());
    for (size_t f = 0; f < stats[0].size(); ++f) EXPECT_EQ(stats[0][f].dump(), stats[1][f].dump()) << "frame " << f;
}
