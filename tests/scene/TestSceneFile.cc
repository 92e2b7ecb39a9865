/// @brief Scene files: every kind of bad input is rejected with its JSON path before simulating;
/// the resolved scene reads back to the same simulation.
#include "fabsim/core/Error.h"
#include "fabsim/scene/Scene.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace fabsim;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json minimalScene()
{
    return json::parse(R"({
      "version": 1,
      "domain": {"min": [0, 0, 0], "max": [1, 1, 1], "resolution": 8},
      "liquid": [{"shape": {"type": "box", "min": [0, 0, 0], "max": [0.5, 1, 0.5]}}]
    })");
}

/// The InputError message for `scene`, or "" if it parsed.
std::string errorOf(const json& scene)
{
    try {
        scene::parseScene(scene, ".");
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

/// The InputError message of loading the scene file `path`, or "" if it loaded.
std::string loadError(const std::filesystem::path& path)
{
    try {
        scene::loadSceneFile(path);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

std::filesystem::path writeTemp(const std::string& name, const std::string& text)
{
    const std::filesystem::path p = std::filesystem::temp_directory_path() / ("fabsim_test_" + name);
    std::ofstream(p) << text;
    return p;
}

} // namespace

TEST(SceneFile, MinimalSceneParsesWithDocumentedDefaults)
{
    const scene::Scene s = scene::parseScene(minimalScene(), ".");
    EXPECT_EQ(s.params.grid.resolution, Vec3i(8, 8, 8));
    EXPECT_DOUBLE_EQ(s.params.grid.dx, 0.125);
    EXPECT_EQ(s.params.transfer.scheme, transfer::Scheme::Apic);
    EXPECT_EQ(s.params.seeding.particlesPerCell, 8);
    EXPECT_EQ(s.resolved["solver"]["transfer"], "apic");
    EXPECT_EQ(s.resolved["solver"]["pressure"]["tolerance"], 1e-6);
    EXPECT_EQ(s.frames, 48);
}

TEST(SceneFile, ResolvedSceneReadsBackIdentically)
{
    const scene::Scene a = scene::parseScene(minimalScene(), ".");
    const scene::Scene b = scene::parseScene(a.resolved, ".");
    EXPECT_EQ(a.resolved.dump(), b.resolved.dump());
}

TEST(SceneFile, ResolvedSceneNamesFilesByAbsolutePathAndReadsBackFromAnyFolder)
{
    const fs::path examples = fs::path(FABSIM_SOURCE_DIR) / "examples";
    const scene::Scene a = scene::loadSceneFile(examples / "moving_paddle.json");
    const std::string file = a.resolved["solids"][0]["shape"]["file"].get<std::string>();
    EXPECT_TRUE(fs::path(file).is_absolute()) << file;
    EXPECT_TRUE(fs::exists(file)) << file;
    // Read back against an unrelated base folder: the mesh is found all the same.
    const scene::Scene b = scene::parseScene(a.resolved, fs::temp_directory_path());
    EXPECT_EQ(a.resolved.dump(), b.resolved.dump());
}

TEST(SceneFile, SyntaxErrorsNameTheLineAndColumn)
{
    const std::string syntax =
        loadError(writeTemp("syntax.json", "{\n  \"version\": 1,\n  \"domain\": {\"min\": [0, 0, 0],,}\n}\n"));
    ASSERT_NE(syntax, "") << "accepted a syntax error";
    EXPECT_NE(syntax.find(":3:"), std::string::npos) << syntax;
    EXPECT_NE(syntax.find("syntax error"), std::string::npos) << syntax;
    // A number past a double's range is the parser's too: named with its place (it was an
    // internal error).
    const std::string huge = loadError(writeTemp("huge.json", "{\n  \"version\": 1,\n  \"domain\": {\"resolution\": 1e400}\n}\n"));
    ASSERT_NE(huge, "") << "accepted 1e400";
    EXPECT_NE(huge.find(":3:"), std::string::npos) << huge;
    EXPECT_NE(huge.find("the number 1e400 is beyond a double's range"), std::string::npos) << huge;
}

TEST(SceneFile, UnknownKeysAreRejectedWithASuggestion)
{
    json s = minimalScene();
    s["solver"]["cfll"] = 2.0;
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("solver.cfll: unknown key; did you mean \"cfl\"?"), std::string::npos) << e;
}

TEST(SceneFile, WrongTypesNameThePathAndTheType)
{
    json s = minimalScene();
    s["solver"]["cfl"] = "fast";
    EXPECT_NE(errorOf(s).find("solver.cfl: expected a number, got a string (\"fast\")"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["liquid"][0]["velocity"] = {1, 2};
    EXPECT_NE(errorOf(s).find("liquid[0].velocity: expected an array of 3 numbers"), std::string::npos) << errorOf(s);
}

TEST(SceneFile, OutOfRangeValuesSayTheRuleAndTheValue)
{
    json s = minimalScene();
    s["solver"]["cfl"] = -1;
    EXPECT_NE(errorOf(s).find("solver.cfl: must be > 0, got -1"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["solver"]["flip_ratio"] = 1.5;
    EXPECT_NE(errorOf(s).find("solver.flip_ratio: must be in [0, 1], got 1.5"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["solver"]["transfer"] = "apci";
    EXPECT_NE(errorOf(s).find("solver.transfer: unknown value \"apci\""), std::string::npos) << errorOf(s);
    EXPECT_NE(errorOf(s).find("did you mean \"apic\""), std::string::npos) << errorOf(s);
    // Values no shot has (a unit mistake) are refused before they overflow the step's arithmetic:
    // they crashed a run before (bench/RESULTS.md, the CLI check).
    s = minimalScene();
    s["domain"]["max"] = json::array({1e50, 1, 1});
    EXPECT_NE(errorOf(s).find("domain.max: component 0 lies beyond 1e7 m"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["domain"]["min"] = json::array({-6e6, 0, 0});
    s["domain"]["max"] = json::array({6e6, 1, 1});
    EXPECT_NE(errorOf(s).find("domain.max: the domain spans more than 1e6 m along axis 0"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["solver"]["gravity"] = json::array({0, 0, -1e300});
    EXPECT_NE(errorOf(s).find("solver.gravity: |g| = 1e+300 m/s^2 is over 100 times Earth's"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["liquid"][0]["velocity"] = json::array({2e4, 0, 0});
    EXPECT_NE(errorOf(s).find("liquid[0].velocity: |v| = 2e+04 m/s is over 10 km/s"), std::string::npos) << errorOf(s);
    s["liquid"][0]["velocity"] = json::array({9e3, 0, 0});
    EXPECT_EQ(errorOf(s), "");
    // A voxel so small that the cell count overflows an int read as a 1 x 1 x 1 grid before.
    s = minimalScene();
    s["domain"].erase("resolution");
    s["domain"]["voxel_size"] = 1e-12;
    EXPECT_NE(errorOf(s).find("domain.voxel_size: gives 1e+36 cells (1e+12 x 1e+12 x 1e+12)"), std::string::npos) << errorOf(s);
    EXPECT_NE(errorOf(s).find("use a voxel_size of at least"), std::string::npos) << errorOf(s);
}

TEST(SceneFile, DensityProjectionIsOffByDefaultAndItsSettingsAreChecked)
{
    json s = minimalScene();
    const scene::Scene defaults = scene::parseScene(s, ".");
    EXPECT_FALSE(defaults.params.density.enabled);
    EXPECT_EQ(defaults.resolved["solver"]["density_projection"]["surface_dead_band"], 0.1);
    s["solver"]["density_projection"] = {{"enabled", true}, {"strength", 0.5}, {"surface_dead_band", 0.0}};
    s["solver"]["volume_control"]["enabled"] = false;
    const scene::Scene on = scene::parseScene(s, ".");
    EXPECT_TRUE(on.params.density.enabled);
    EXPECT_DOUBLE_EQ(on.params.density.strength, 0.5);
    EXPECT_DOUBLE_EQ(on.params.density.surfaceDeadBand, 0.0);
    EXPECT_FALSE(on.params.volumeControl);
    s["solver"]["density_projection"]["strength"] = 0;
    EXPECT_NE(errorOf(s).find("solver.density_projection.strength: must be in (0, 1], got 0"), std::string::npos)
        << errorOf(s);
    s["solver"]["density_projection"].erase("strength");
    s["solver"]["density_projection"]["solid_strength"] = 1.5;
    EXPECT_NE(errorOf(s).find("solver.density_projection.solid_strength: must be in (0, 1], got 1.5"), std::string::npos)
        << errorOf(s);
    s["solver"]["density_projection"]["solid_strength"] = 0.5;
    s["solver"]["density_projection"]["max_displacement"] = 1.0;
    s["solver"]["density_projection"]["dead_band"] = 0.02;
    const scene::Scene tuned = scene::parseScene(s, ".");
    EXPECT_DOUBLE_EQ(tuned.params.density.solidStrength, 0.5);
    EXPECT_DOUBLE_EQ(tuned.params.density.maxDisplacement, 1.0);
    EXPECT_DOUBLE_EQ(tuned.params.density.deadBand, 0.02);
    s["solver"]["density_projection"]["dead_band"] = 1.0;
    EXPECT_NE(errorOf(s).find("solver.density_projection.dead_band: must be in [0, 1), got 1"), std::string::npos)
        << errorOf(s);
    s["solver"]["density_projection"].erase("dead_band");
    s["solver"]["density_projection"]["max_displacment"] = 1;
    EXPECT_NE(errorOf(s).find("solver.density_projection.max_displacment"), std::string::npos) << errorOf(s);
}

TEST(SceneFile, PressurePreconditionerIsMultigridOrIc0)
{
    json s = minimalScene();
    EXPECT_EQ(scene::parseScene(s, ".").params.pressure.preconditioner, pressure::PreconditionerKind::Multigrid);
    EXPECT_EQ(scene::parseScene(s, ".").resolved["solver"]["pressure"]["preconditioner"], "multigrid");
    s["solver"]["pressure"]["preconditioner"] = "ic0";
    EXPECT_EQ(scene::parseScene(s, ".").params.pressure.preconditioner, pressure::PreconditionerKind::Ic0);
    s["solver"]["pressure"]["preconditioner"] = "amg";
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("solver.pressure.preconditioner: unknown value \"amg\""), std::string::npos) << e;
    EXPECT_NE(e.find("\"multigrid\", \"ic0\""), std::string::npos) << e;
}

TEST(SceneFile, MissingMeshFilesNameTheFieldAndTheFile)
{
    json s = minimalScene();
    s["solids"] = json::parse(R"([{"shape": {"type": "mesh", "file": "no/such/paddle.obj"}}])");
    const std::string e = errorOf(s);
    EXPECT_NE(e.find("solids[0].shape.file"), std::string::npos) << e;
    EXPECT_NE(e.find("no/such/paddle.obj"), std::string::npos) << e;
    // A mesh voxel so fine that its level set would not fit names voxel_size and a size that
    // does (it hung, filling memory, before: bench/RESULTS.md, the CLI check).
    const std::string paddle = (fs::path(FABSIM_SOURCE_DIR) / "examples" / "meshes" / "paddle.obj").string();
    s["solids"] = json::array({{{"shape", {{"type", "mesh"}, {"file", paddle}, {"voxel_size", 1e-4}}}}});
    const std::string fine = errorOf(s);
    EXPECT_NE(fine.find("solids[0].shape.voxel_size: 0.0001 m voxels make a grid of"), std::string::npos) << fine;
    EXPECT_NE(fine.find("give a voxel_size of at least"), std::string::npos) << fine;
    // A folder or a VDB given as the mesh says so (it said "the mesh has no faces").
    s["solids"] = json::array({{{"shape", {{"type", "mesh"}, {"file", FABSIM_SOURCE_DIR}}}}});
    EXPECT_NE(errorOf(s).find("is a folder, not an OBJ mesh file"), std::string::npos) << errorOf(s);
    const auto vdb = writeTemp("not_a_mesh.vdb", "");
    s["solids"] = json::array({{{"shape", {{"type", "mesh"}, {"file", vdb.string()}}}}});
    EXPECT_NE(errorOf(s).find("is a VDB file, and a mesh shape reads OBJ"), std::string::npos) << errorOf(s);
}

TEST(SceneFile, AMeshThatIsNotClosedIsNamedInAWarning)
{
    // A unit cube as 12 triangles; its vertices split along one edge (as exporters do at UV
    // seams) must still read as closed.
    const std::string vertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\nv 0 0 0\n";
    const std::string sides = "f 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 9 5\nf 4 5 8\nf 5 6 7\nf 5 7 8\n";
    const std::string bottom = "f 1 3 2\nf 1 4 3\n";
    const auto warningsOf = [](const fs::path& mesh) {
        json s = json::parse(R"({"version": 1, "domain": {"min": [-1, -1, -1], "max": [2, 2, 2], "resolution": 12}})");
        s["solids"] = json::array({{{"shape", {{"type", "mesh"}, {"file", mesh.string()}}}}});
        return scene::parseScene(s, ".").warnings;
    };
    EXPECT_TRUE(warningsOf(writeTemp("closed_cube.obj", vertices + sides + bottom)).empty());
    // Without its bottom: the 4 edges of the hole border one face each.
    const std::vector<std::string> open = warningsOf(writeTemp("open_cube.obj", vertices + sides));
    ASSERT_EQ(open.size(), 1u);
    EXPECT_NE(open[0].find("solids[0].shape.file: "), std::string::npos) << open[0];
    EXPECT_NE(open[0].find("open_cube.obj is not a closed surface: 4 edge(s) border one face only"), std::string::npos) << open[0];
    EXPECT_NE(open[0].find("close the mesh (Houdini: PolyFill"), std::string::npos) << open[0];
    // A fin on the closed cube: its edge is shared by three faces.
    const std::vector<std::string> fin = warningsOf(writeTemp("fin_cube.obj", vertices + "v 0.5 -1 0.5\n" + sides + bottom + "f 1 2 10\n"));
    ASSERT_EQ(fin.size(), 1u);
    EXPECT_NE(fin[0].find("2 edge(s) border one face only"), std::string::npos) << fin[0];
    EXPECT_NE(fin[0].find("1 edge(s) are shared by more than two faces"), std::string::npos) << fin[0];
}

TEST(SceneFile, NamesAndNumbersTheOutputsCannotHoldAreRefused)
{
    // Each was accepted and broke an output or a read-back (bench/RESULTS.md, the night's bad
    // input): a seed past 2^31 wrapped to -2^31, so the resolved scene did not read back; a
    // probe name with a comma added a column to probes.csv, and one with a line break ended the
    // run with an internal error; two FABs of one name wrote two grids of that name.
    json s = minimalScene();
    s["solver"] = {{"seed", 4294967301LL}};
    EXPECT_NE(errorOf(s).find("solver.seed: is 4294967301, beyond the whole numbers fabsim reads"), std::string::npos) << errorOf(s);
    for (const char* name : {"a,b", "a\nb", "say \"hi\"", ""}) {
        s = minimalScene();
        s["probes"] = json::array({{{"name", name}, {"position", {0.5, 0.5, 0.25}}}});
        EXPECT_NE(errorOf(s).find("probes[0].name: "), std::string::npos) << name << ": " << errorOf(s);
        EXPECT_NE(errorOf(s).find("cannot be a column of probes.csv"), std::string::npos) << errorOf(s);
    }
    s = minimalScene();
    s["probes"] = json::array({{{"name", "bow"}, {"position", {0.5, 0.5, 0.25}}}, {{"name", "bow"}, {"position", {0.2, 0.5, 0.25}}}});
    EXPECT_NE(errorOf(s).find("probes[1].name: \"bow\" names two probes"), std::string::npos) << errorOf(s);
    s = minimalScene();
    const json fab = {{"name", "jet"}, {"shape", {{"type", "box"}, {"min", {0.6, 0.4, 0.0}}, {"max", {0.8, 0.6, 0.2}}}},
                      {"material", {{"type", "constant"}, {"velocity", {0, 0, 1}}}}};
    s["fabs"] = json::array({fab, fab});
    EXPECT_NE(errorOf(s).find("fabs[1].name: \"jet\" also names fabs[0]; names must differ"), std::string::npos) << errorOf(s);
    s["fabs"] = json::array({fab});
    s["fabs"][0]["name"] = "";
    EXPECT_NE(errorOf(s).find("fabs[0].name: is empty"), std::string::npos) << errorOf(s);
    // A sequence of 10^9 frames stat'ed every file name before saying they were missing (a hang).
    s = minimalScene();
    s["fabs"] = json::array({fab});
    s["fabs"][0]["shape"] = {{"type", "level_set_sequence"}, {"files", "no/shape.####.vdb"}, {"first_frame", 0}, {"last_frame", 1000000000}};
    EXPECT_NE(errorOf(s).find("fabs[0].shape.last_frame: 1000000001 frames from first_frame 0; a sequence holds at most 1000000"),
              std::string::npos)
        << errorOf(s);
    // A material past 10 km/s emitted nothing without a word (the liquid's plain velocity was
    // already refused); a spin of 1e12 deg/s stepped at 3e7 m/s.
    s["fabs"] = json::array({fab});
    s["fabs"][0]["material"]["velocity"] = {0, 0, 1e5};
    EXPECT_NE(errorOf(s).find("fabs[0].material.velocity: its length 1e+05 m/s is over 1e+04 m/s; give m/s"), std::string::npos)
        << errorOf(s);
    s["fabs"][0]["material"] = {{"type", "rigid"}, {"angular_velocity_degrees", {0, 0, 1e12}}};
    EXPECT_NE(errorOf(s).find("fabs[0].material.angular_velocity_degrees: its length 1e+12 deg/s is over"), std::string::npos)
        << errorOf(s);
    s = minimalScene();
    s["liquid"][0]["velocity"] = {{"type", "constant"}, {"velocity", {0, 0, 1e5}}};
    EXPECT_NE(errorOf(s).find("liquid[0].velocity.velocity: its length 1e+05 m/s is over"), std::string::npos) << errorOf(s);
}

TEST(SceneFile, ParticleFilesWithADamagedHeaderOrValuesNameTheProblem)
{
    // A header that claims more vertices than the file holds asked for that memory ("out of
    // memory"); a value that is not a number read as a file cut short.
    json s = minimalScene();
    const auto withPly = [&](const std::string& name, const std::string& text) {
        s["fabs"] = json::array({{{"name", "jet"},
                                  {"shape", {{"type", "box"}, {"min", {0.6, 0.4, 0.0}}, {"max", {0.8, 0.6, 0.2}}}},
                                  {"material", {{"type", "particles"}, {"file", writeTemp(name, text).string()}}}}});
        return errorOf(s);
    };
    const std::string header = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty "
                               "float z\nproperty float vx\nproperty float vy\nproperty float vz\nend_header\n";
    const std::string huge = withPly("huge.ply", header + "0.7 0.5 0.1 0 0 1\n");
    EXPECT_NE(huge.find("the header declares 4000000000 vertices, but the 18 bytes after it hold at most 1;"), std::string::npos) << huge;
    std::string one = header;
    one.replace(one.find("4000000000"), 10, "1");
    const std::string nan = withPly("nan.ply", one + "0.7 0.5 0.1 nan 0 1\n");
    EXPECT_NE(nan.find("vertex 0: its vx is nan; give finite positions"), std::string::npos) << nan;
    const std::string word = withPly("word.ply", one + "0.7 0.5 up 0 0 1\n");
    EXPECT_NE(word.find("vertex 0: \"up\" is not a number (property z)"), std::string::npos) << word;
    EXPECT_EQ(withPly("fine.ply", one + "0.7 0.5 0.1 0 0 1\n"), "");
}

TEST(SceneFile, StructuralMistakesAreCaught)
{
    json s = minimalScene();
    s.erase("version");
    EXPECT_NE(errorOf(s).find("version: required"), std::string::npos);
    s = minimalScene();
    s["version"] = 7;
    EXPECT_NE(errorOf(s).find("version: scene version 7 is not supported"), std::string::npos);
    s = minimalScene();
    s["domain"]["voxel_size"] = 0.1;
    EXPECT_NE(errorOf(s).find("domain: give exactly one of"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["solids"] = json::parse(R"([{"shape": {"type": "sphere", "center": [0.5,0.5,0.5], "radius": 0.1},
        "motion": {"keyframes": [{"time": 1}, {"time": 0.5}]}}])");
    EXPECT_NE(errorOf(s).find("solids[0].motion.keyframes[1].time: keyframe times must increase"), std::string::npos)
        << errorOf(s);
    s = minimalScene();
    s["liquid"][0]["shape"] = json::parse(R"({"type": "intersection", "shapes": [
        {"type": "box", "min": [0,0,0], "max": [0.1,0.1,0.1]}, {"type": "box", "min": [0.5,0.5,0.5], "max": [0.6,0.6,0.6]}]})");
    EXPECT_NE(errorOf(s).find("liquid[0].shape: the shape is empty"), std::string::npos) << errorOf(s);
    s = minimalScene();
    s["probes"] = json::parse(R"([{"position": [3, 0, 0]}])");
    EXPECT_NE(errorOf(s).find("probes[0].position: lies outside the domain"), std::string::npos) << errorOf(s);
}

TEST(SceneFile, InitialLiquidTakesAVelocityField)
{
    json j = minimalScene();
    j["liquid"][0]["velocity"] = {{"type", "rigid"}, {"velocity", {0.1, 0, 0}}, {"angular_velocity_degrees", {0, 0, 90}},
                                  {"center", {0.25, 0.5, 0.25}}};
    const scene::Scene s = scene::parseScene(j, ".");
    Simulation sim = scene::makeSimulation(s);
    ASSERT_GT(sim.particles().size(), 100u);
    const Vec3d omega(0, 0, kPi / 2), centre(0.25, 0.5, 0.25);
    double worstV = 0, worstC = 0;
    for (size_t p = 0; p < sim.particles().size(); ++p) {
        const Vec3d x = sim.particles().position(p);
        worstV = std::max(worstV, length(sim.particles().velocity(p) - (Vec3d(0.1, 0, 0) + cross(omega, x - centre))));
        const Mat3d g = crossMatrix(omega);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) worstC = std::max(worstC, std::abs(sim.particles().affine(p).m[r][c] - g.m[r][c]));
    }
    // Exact to the float storage of v and C (4 ulps of |v| < 1 m/s, |C| = pi/2 /s).
    EXPECT_LT(worstV, std::ldexp(1.0, -22));
    EXPECT_LT(worstC, std::ldexp(2.0, -22));
    // The naive-wall material is a FAB-only notion.
    j["liquid"][0]["velocity"] = {{"type", "shape"}};
    EXPECT_NE(errorOf(j).find("liquid[0].velocity.type"), std::string::npos) << errorOf(j);
}

TEST(SceneFile, UpAxisDefaultsToZIsCheckedAndTheCommandLineOverridesIt)
{
    const scene::Scene s = scene::parseScene(minimalScene(), ".");
    EXPECT_EQ(s.output.upAxis, io::UpAxis::Z);
    EXPECT_EQ(s.resolved["output"]["up_axis"], "z");
    EXPECT_EQ(s.resolved["output"]["particles"]["attributes"], true);
    EXPECT_EQ(s.resolved["output"]["surface"]["velocity"], true);
    EXPECT_EQ(s.resolved["output"]["surface"]["obj_normals"], true);

    json bad = minimalScene();
    bad["output"]["up_axis"] = "Z-up";
    const std::string message = errorOf(bad);
    EXPECT_NE(message.find("output.up_axis: unknown value \"Z-up\""), std::string::npos) << message;
    EXPECT_NE(message.find("\"y\" (y-up files: Houdini, Maya)"), std::string::npos) << message;
    bad["output"]["up_axis"] = 1;
    EXPECT_NE(errorOf(bad).find("output.up_axis"), std::string::npos) << errorOf(bad);
    json badMesh = minimalScene();
    badMesh["solids"] = json::parse(R"([{"shape": {"type": "mesh", "file": "none.obj", "up_axis": "x"}}])");
    EXPECT_NE(errorOf(badMesh).find("solids[0].shape.up_axis: unknown value \"x\""), std::string::npos) << errorOf(badMesh);

    // --up-axis y replaces the file's value, shows in the resolved scene, and reads back the same.
    json houdini = minimalScene();
    houdini["output"]["up_axis"] = "z";
    const auto path = writeTemp("up_axis.json", houdini.dump());
    scene::SceneOverrides overrides;
    overrides.upAxis = io::UpAxis::Y;
    const scene::Scene y = scene::loadSceneFile(path, overrides);
    EXPECT_EQ(y.output.upAxis, io::UpAxis::Y);
    EXPECT_EQ(y.resolved["output"]["up_axis"], "y");
    EXPECT_EQ(scene::parseScene(y.resolved, ".").output.upAxis, io::UpAxis::Y);
    EXPECT_EQ(scene::loadSceneFile(path).output.upAxis, io::UpAxis::Z);
}

TEST(SceneFile, InputFilesWrittenYUpReadInUprightWithTheSceneUpAxisOrTheirOwn)
{
    // A box mesh exported from a y-up application: it stands 0.5 m tall along file y.
    const auto dir = std::filesystem::temp_directory_path() / "fabsim_test_up_inputs";
    std::filesystem::create_directories(dir);
    {
        std::ofstream obj(dir / "tall_box.obj");
        for (int c = 0; c < 8; ++c) // x in [0.2, 0.4], file y (height) in [0, 0.5], file z in [-0.4, -0.2]
            obj << "v " << (c & 1 ? 0.4 : 0.2) << ' ' << (c & 2 ? 0.5 : 0.0) << ' ' << (c & 4 ? -0.2 : -0.4) << '\n';
        obj << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
    }
    json j = minimalScene();
    j["liquid"] = json::parse(R"([{"shape": {"type": "mesh", "file": "tall_box.obj"}}])");
    j["output"]["up_axis"] = "y";
    const scene::Scene s = scene::parseScene(j, dir);
    const Shape& box = *s.liquids.at(0).shape;
    EXPECT_LT(box.signedDistance({0.3, 0.3, 0.45}), 0.0); // upright: 0.45 m up in the scene
    EXPECT_GT(box.signedDistance({0.3, 0.3, 0.6}), 0.0);
    EXPECT_GT(box.signedDistance({0.3, -0.3, 0.1}), 0.0); // not lying along -y
    // A per-file "up_axis" wins over the scene's: "z" reads the same file lying down.
    j["liquid"][0]["shape"]["up_axis"] = "z";
    j["domain"]["min"] = {0, -1, -1};
    const scene::Scene lying = scene::parseScene(j, dir);
    EXPECT_LT(lying.liquids.at(0).shape->signedDistance({0.3, 0.45, -0.3}), 0.0);
    EXPECT_GT(lying.liquids.at(0).shape->signedDistance({0.3, 0.3, 0.45}), 0.0);
}
