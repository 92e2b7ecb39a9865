/// @brief Running scenes: outputs exist and are complete, runs are reproducible, every example
/// scene runs two coarse frames.
#include "fabsim/io/Png.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/scene/Runner.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <fstream>

using namespace fabsim;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& name)
{
    const fs::path dir = fs::temp_directory_path() / ("fabsim_test_" + name);
    fs::remove_all(dir);
    return dir;
}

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
    j["output"]["preview"]["width"] = 160;
    j["output"]["preview"]["height"] = 90;
    return scene::parseScene(j, file.parent_path());
}

} // namespace

TEST(Runner, SameSceneTwiceOnOneThreadGivesIdenticalStats)
{
    const tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / "examples/dam_break.json", 16);
    s.output = {false, false, false, false, false, false, {}};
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
    // change a single bit of the results (checked on a free-surface scene and a FAB scene).
    for (const char* example : {"examples/dam_break.json", "examples/fab_source_sink.json"}) {
        scene::Scene s = coarse(fs::path(FABSIM_SOURCE_DIR) / example, 20);
        s.output = {false, false, false, false, false, false, {}};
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

TEST(Runner, EveryExampleSceneRunsTwoCoarseFramesWithCompleteOutputs)
{
    int examples = 0;
    for (const auto& entry : fs::directory_iterator(fs::path(FABSIM_SOURCE_DIR) / "examples")) {
        if (entry.path().extension() != ".json") continue;
        ++examples;
        SCOPED_TRACE(entry.path().string());
        const scene::Scene s = coarse(entry.path(), 24);
        const fs::path dir = freshDir("example_" + entry.path().stem().string());
        scene::RunOptions options;
        options.outputDir = dir;
        options.frames = 2;
        const scene::RunSummary summary = scene::runScene(s, options);
        EXPECT_EQ(summary.framesWritten, 2);
        EXPECT_TRUE(fs::exists(dir / "scene.resolved.json"));
        EXPECT_TRUE(fs::exists(dir / "summary.json"));
        EXPECT_EQ(readStats(dir / "stats.jsonl").size(), 3u);
        for (const char* f : {"particles/particles.0002.vdb", "surface/surface.0002.vdb", "surface/surface.0002.obj",
                              "preview/preview.0002.png"})
            EXPECT_TRUE(fs::exists(dir / f)) << f;
        if (!s.fabs.empty()) { // each FAB's shape reads back as a level set named after it
            for (const fab::Fab& f : s.fabs)
                EXPECT_NO_THROW(io::loadLevelSetVdb(dir / "fabs/fabs.0002.vdb", f.name)) << f.name;
        }
        // The preview shows something besides sky: some pixels are water-blue.
        const io::Image img = io::readPng(dir / "preview/preview.0002.png");
        int water = 0;
        for (size_t p = 0; p + 2 < img.rgb.size(); p += 3) water += img.rgb[p + 2] > img.rgb[p] + 60;
        EXPECT_GT(water, 100);
        for (const auto& e : fs::recursive_directory_iterator(dir))
            EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << "left a temporary " << e.path();
    }
    EXPECT_GE(examples, 3);
}

TEST(Runner, FabShapesWrittenPerFrameReadBackAsALevelSetSequence)
{
    // fabs/fabs.NNNN.vdb of a run is a level_set_sequence: between frames it agrees with the
    // keyframed FAB within half a cell.
    scene::Scene keyed = scene::loadSceneFile(fs::path(FABSIM_SOURCE_DIR) / "examples/lake_moving_window.json");
    keyed.output = {false, false, false, false, true, false, {}};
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
