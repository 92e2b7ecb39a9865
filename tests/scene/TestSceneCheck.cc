/// @brief Checks before a run: warnings for scenes that simulate nothing, the memory estimate
/// and its refusal, the output folder rules of a re-run.
#include "fabsim/core/Error.h"
#include "fabsim/scene/OutputFolder.h"
#include "fabsim/scene/SceneCheck.h"

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>

using namespace fabsim;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json box(std::vector<double> lo, std::vector<double> hi) { return {{"type", "box"}, {"min", lo}, {"max", hi}}; }

json unitScene(int resolution)
{
    return {{"version", 1},
            {"domain", {{"min", {0, 0, 0}}, {"max", {1, 1, 1}}, {"resolution", resolution}}},
            {"time", {{"frames", 2}}}};
}

bool hasWarning(const scene::SceneCheck& c, const std::string& text)
{
    for (const std::string& w : c.warnings)
        if (w.find(text) != std::string::npos) return true;
    return false;
}

} // namespace

TEST(SceneCheck, LiquidOutsideTheDomainOrInsideASolidIsWarnedAboutByPath)
{
    json j = unitScene(8);
    j["liquid"] = {{{"shape", box({2, 2, 2}, {3, 3, 3})}}, {{"shape", box({0.1, 0.1, 0.1}, {0.3, 0.3, 0.3})}}};
    j["solids"] = {{{"name", "block"}, {"shape", box({0, 0, 0}, {0.5, 0.5, 0.5})}}};
    const scene::SceneCheck c = scene::checkScene(scene::parseScene(j, "."));
    EXPECT_EQ(c.warnings.size(), 3u);
    EXPECT_TRUE(hasWarning(c, "liquid[0].shape: lies outside the domain"));
    EXPECT_TRUE(hasWarning(c, "liquid[1].shape: lies inside solids[0] (\"block\")"));
    EXPECT_TRUE(hasWarning(c, "the scene simulates nothing"));
    EXPECT_EQ(c.memory.particles, 0u);
}

TEST(SceneCheck, ASourceFabIsSomethingToSimulateAndAnEmptySceneIsNot)
{
    json j = unitScene(8);
    EXPECT_TRUE(hasWarning(scene::checkScene(scene::parseScene(j, ".")), "the scene simulates nothing"));
    j["fabs"] = {{{"shape", box({0.2, 0.4, 0}, {0.4, 0.6, 0.2})},
                  {"material", {{"type", "constant"}, {"velocity", {0, 0, 2}}}}}};
    EXPECT_TRUE(scene::checkScene(scene::parseScene(j, ".")).warnings.empty());
    // A FAB that never reaches the domain adds nothing.
    j["fabs"][0]["shape"] = box({3, 3, 3}, {4, 4, 4});
    EXPECT_TRUE(hasWarning(scene::checkScene(scene::parseScene(j, ".")), "the scene simulates nothing"));
}

TEST(SceneCheck, ParticleEstimateIsWithinFivePercentOfTheSeeding)
{
    std::ifstream in(fs::path(FABSIM_SOURCE_DIR) / "examples/dam_break.json");
    json j = json::parse(in);
    j["domain"]["resolution"] = 24;
    j["solids"] = {{{"shape", box({0.1, 0.1, -1}, {0.2, 0.3, 2})}}}; // a pillar through the column
    const scene::Scene s = scene::parseScene(j, ".");
    const scene::SceneCheck c = scene::checkScene(s);
    EXPECT_TRUE(c.warnings.empty());
    const double seeded = double(scene::makeSimulation(s).particles().size());
    EXPECT_NEAR(double(c.memory.particles), seeded, 0.05 * seeded);
    EXPECT_EQ(c.memory.cells, size_t(24 * 24 * 24));
}

TEST(SceneCheck, AGridTooLargeToAllocateIsRefusedAtOnceWithAResolutionThatFits)
{
    json j = unitScene(1024);
    j["liquid"] = {{{"shape", box({0, 0, 0}, {0.4, 1, 0.6})}}};
    const auto start = std::chrono::steady_clock::now();
    const scene::Scene s = scene::parseScene(j, ".");
    const scene::SceneCheck c = scene::checkScene(s);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5.0);
    EXPECT_EQ(c.memory.cells, size_t(1) << 30);
    EXPECT_GT(c.memory.total(), 200.0 * (1ull << 30)); // 1024^3 cells at ~200 B each, and particles
    const double limit = 8.0 * (1ull << 30);
    std::string what;
    try {
        scene::requireMemory(s, c.memory, limit, "--max-memory 8G");
    } catch (const InputError& e) {
        what = e.what();
    }
    ASSERT_NE(what.find("more than --max-memory 8G"), std::string::npos) << what;
    ASSERT_NE(what.find("use domain.voxel_size >= "), std::string::npos) << what;
    const size_t at = what.find("domain.resolution <= ");
    ASSERT_NE(at, std::string::npos) << what;
    j["domain"]["resolution"] = std::stoi(what.substr(at + 21));
    const scene::Scene fitting = scene::parseScene(j, ".");
    EXPECT_NO_THROW(scene::requireMemory(fitting, scene::checkScene(fitting).memory, limit, "--max-memory 8G"));
}

TEST(OutputFolder, AUsedFolderIsRefusedAndOverwriteRemovesOnlyTheEarlierRunsOutputs)
{
    const fs::path dir = fs::temp_directory_path() / "fabsim_test_output_folder";
    fs::remove_all(dir);
    scene::prepareOutputFolder(dir, false); // a new folder is created
    ASSERT_TRUE(fs::is_directory(dir));
    scene::prepareOutputFolder(dir, false); // an empty one is fine
    const auto touch = [&](const fs::path& p) {
        fs::create_directories((dir / p).parent_path());
        std::ofstream(dir / p) << "x";
    };
    const std::vector<fs::path> ours = {"stats.jsonl", "summary.json", "scene.resolved.json", "probes.csv",
                                        "particles/particles.0000.vdb", "particles/particles.0012.ply",
                                        "surface/surface.0003.obj", "preview/preview.0001.png", "fabs/fabs.0002.vdb",
                                        "surface/.surface.0004.tmp123.vdb"};
    const std::vector<fs::path> theirs = {"notes.txt", "particles/particles.final.vdb", "render/beauty.0001.exr",
                                          "preview/preview.0001.png.bak"};
    for (const fs::path& p : ours) touch(p);
    for (const fs::path& p : theirs) touch(p);
    EXPECT_EQ(scene::earlierOutputs(dir).size(), ours.size());
    EXPECT_THROW(scene::prepareOutputFolder(dir, false), InputError);
    scene::prepareOutputFolder(dir, true);
    for (const fs::path& p : ours) EXPECT_FALSE(fs::exists(dir / p)) << p;
    for (const fs::path& p : theirs) EXPECT_TRUE(fs::exists(dir / p)) << p;
    EXPECT_FALSE(fs::exists(dir / "fabs"));    // emptied sequence folders go
    EXPECT_TRUE(fs::exists(dir / "particles")); // it still holds a user file
    fs::remove_all(dir);
}
