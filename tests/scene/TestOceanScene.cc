/// @brief Oceans in scene files (docs/ocean.md): named wave trains that FABs, initial liquid,
/// materials and probes refer to; every mistake fails before simulating with its JSON path.
#include "fabsim/core/Error.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/ocean/OceanTiles.h"
#include "fabsim/ocean/SpectralOcean.h"
#include "fabsim/ocean/WaveTrain.h"
#include "fabsim/scene/Runner.h"
#include "fabsim/scene/Scene.h"

#include "TestFiles.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

using namespace fabsim;
using nlohmann::json;

namespace {

/// A swell window as examples/stokes_swell_window.json, 2 m waves, dx = 1/16 m (32 cells per wave).
json swellScene()
{
    return json::parse(R"({
      "version": 1,
      "domain": {"min": [0, 0, -2], "max": [8, 0.25, 0.5], "voxel_size": 0.0625},
      "oceans": [{"name": "swell", "depth": 2.0,
                  "waves": [{"amplitude": 0.06, "wavelength": 2.0, "direction_degrees": 30}]}],
      "liquid": [{"ocean": "swell", "shape": {"type": "intersection", "shapes": [
          {"type": "half_space", "point": [0, 0, 0], "normal": [0, 0, 1]},
          {"type": "box", "min": [2, -10, -10], "max": [6, 10, 10]}]}}],
      "fabs": [{"name": "ocean", "ocean": "swell", "shape": {"type": "difference", "shapes": [
          {"type": "half_space", "point": [0, 0, 0], "normal": [0, 0, 1]},
          {"type": "box", "min": [2, -10, -10], "max": [6, 10, 10]}]}}],
      "probes": [{"name": "mid", "position": [4, 0.125, -0.5]}]
    })");
}

std::string errorOf(const json& scene) { return testfiles::sceneError(scene, "."); }

} // namespace

TEST(OceanScene, AnOceanFabIsTheLabelShapeDeformedByTheWavesWithTheWavesMaterial)
{
    // Exact with the inverse lattice off; with it (the default: here H = 2 dx = lambda / 16) within
    // its interpolation error: 1.5 thousandths of a cell at the zero level (1.01e-3 dx measured;
    // 0.92e-3 dx when the map continued as e^{kh} above the surface, which is smooth there: the
    // first-order continuation is C1 across it, so the lattice's third-order interpolation is
    // second order in the cells across the surface), and a thousandth of the orbital speed
    // a omega = 0.33 m/s.
    json exactScene = swellScene();
    exactScene["oceans"][0]["inverse_lattice"] = {{"enabled", false}};
    const scene::Scene exact = scene::parseScene(exactScene, ".");
    EXPECT_FALSE(exact.oceans.list[0].inverse);
    const scene::Scene s = scene::parseScene(swellScene(), ".");
    ASSERT_TRUE(s.oceans.list[0].inverse);
    EXPECT_DOUBLE_EQ(s.oceans.list[0].inverse->spacing(), 0.125);
    ASSERT_EQ(s.oceans.list.size(), 1u);
    const ocean::OceanMap& map = *s.oceans.list[0].map;
    ASSERT_EQ(s.fabs.size(), 1u);
    const double t = 0.37, dx = 0.0625;
    for (const scene::Scene* scene : {&exact, &s}) {
        const bool lattice = scene == &s;
        const fab::Fab& f = scene->fabs[0];
        const fab::BoundaryPtr shape = f.shape->at(t);
        // Off the axes: the 30-degree wave moves the FAB's surface to the procedural one everywhere
        // outside the window, and the material there is the map's orbital velocity at the label.
        for (double x : {0.4, 1.3, 6.8, 7.5}) {
            const double eta = map.surfaceHeight(x, 0.1, t);
            EXPECT_NEAR(shape->signedDistance({x, 0.1, eta}), 0.0, lattice ? 1.5e-3 * dx : 1e-6) << x;
            EXPECT_LT(shape->signedDistance({x, 0.1, eta - 0.05}), 0.0) << x;
            EXPECT_GT(shape->signedDistance({x, 0.1, eta + 0.05}), 0.0) << x;
            const Vec3d p(x, 0.1, -0.3);
            const Vec3d expected = map.velocity(map.label(p, t).label, t);
            EXPECT_LT(length(f.material->velocity(p, t) - expected), lattice ? 3.3e-4 : 1e-9) << x;
            EXPECT_GT(length(expected), 0.01); // not a trivially still sea
        }
    }
    const fab::BoundaryPtr shape = s.fabs[0].shape->at(t);
    // Inside the window (label x0 in [2, 6]) the FAB is absent.
    EXPECT_GT(shape->signedDistance(map.position({4.0, 0.1, -0.5}, t)), 0.0);
    // The probe's reference is the scene's only ocean.
    ASSERT_TRUE(s.probes[0].reference);
    EXPECT_EQ(s.resolved["probes"][0]["reference"], "swell");
    // The initial liquid lies on the procedural surface and moves with the waves.
    ASSERT_EQ(s.liquids.size(), 1u);
    const double eta0 = map.surfaceHeight(4.0, 0.1, 0.0);
    EXPECT_LT(s.liquids[0].shape->signedDistance({4.0, 0.1, eta0 - 0.02}), 0.0);
    EXPECT_GT(s.liquids[0].shape->signedDistance({4.0, 0.1, eta0 + 0.02}), 0.0);
    ASSERT_TRUE(s.liquids[0].velocityField);
    const Vec3d q(4.0, 0.1, -0.2);
    EXPECT_LT(length(s.liquids[0].velocityField->velocity(q, 0.0) - map.velocity(map.label(q, 0.0).label, 0.0)), 1e-9);
    // And the resolved scene reads back to the same ocean.
    const scene::Scene again = scene::parseScene(s.resolved, ".");
    EXPECT_EQ(again.resolved.dump(), s.resolved.dump());
}

TEST(OceanScene, LabelSpaceMotionCarriesTheWindowAcrossTheOcean)
{
    json j = swellScene();
    j["fabs"][0]["motion"] = json::parse(R"({"keyframes": [{"time": 0, "translate": [0, 0, 0]},
                                                          {"time": 10, "translate": [20, 0, 0]}]})");
    const scene::Scene s = scene::parseScene(j, ".");
    const ocean::OceanMap& map = *s.oceans.list[0].map;
    // At t = 0.5 the window has moved 1 m in label space: the label x0 = 3 is on its left face,
    // and x0 = 2.5, in the window at t = 0, is now in the FAB.
    const double t = 0.5;
    const Vec3d face = map.position({3.0, 0.1, -0.4}, t);
    EXPECT_NEAR(s.fabs[0].shape->at(t)->signedDistance(face), 0.0, 1e-3 * 0.0625); // the inverse lattice's error
    EXPECT_GT(s.fabs[0].shape->at(0.0)->signedDistance(map.position({2.5, 0.1, -0.4}, 0.0)), 0.0);
    EXPECT_LT(s.fabs[0].shape->at(t)->signedDistance(map.position({2.5, 0.1, -0.4}, t)), 0.0);
    // Shape velocity there: the orbital velocity plus J times the 2 m/s label motion.
    const Vec3d l = map.label(face, t).label;
    const Vec3d expected = map.velocity(l, t) + map.jacobian(l, t) * Vec3d(2.0, 0.0, 0.0);
    // At the lattice's label (within 1e-3 dx): off by at most k a omega |dl| = 1.04 /s x 6.25e-5 m.
    EXPECT_LT(length(s.fabs[0].shape->velocity(face, t) - expected), 6.5e-5);
    EXPECT_FALSE(s.fabs[0].shape->isStatic());
}

TEST(OceanScene, WavesTheGridCannotCarryAreLeftToTheFarFieldOrRefused)
{
    json j = swellScene();
    j["oceans"][0]["waves"].push_back(json::parse(R"({"amplitude": 0.005, "wavelength": 0.5})")); // 8 cells
    {
        const scene::Scene s = scene::parseScene(j, ".");
        const auto& train = dynamic_cast<const ocean::WaveTrain&>(*s.oceans.list[0].map);
        EXPECT_EQ(train.size(), 1u);
        ASSERT_TRUE(s.oceans.list[0].removedBand);
        ASSERT_FALSE(s.warnings.empty());
        EXPECT_NE(s.warnings.front().find("oceans[0].waves[1] (0.5 m)"), std::string::npos) << s.warnings.front();
    }
    j["oceans"][0]["band_limit"] = json::parse(R"({"enabled": false})");
    EXPECT_NE(errorOf(j).find("oceans[0].waves[1].wavelength: 0.5 m is 8 cells; the grid carries waves of at least 1 m"),
              std::string::npos)
        << errorOf(j);
    j["oceans"][0]["band_limit"]["keep_unresolved"] = true; // the Fig. 9b failure mode, on purpose
    const scene::Scene kept = scene::parseScene(j, ".");
    EXPECT_EQ(dynamic_cast<const ocean::WaveTrain&>(*kept.oceans.list[0].map).size(), 2u);
}

TEST(OceanScene, WallsWhereTheOceanStillMovesAreNamedInAWarning)
{
    const auto wallWarnings = [](const json& j) {
        std::vector<std::string> found;
        for (const std::string& w : scene::parseScene(j, ".").warnings)
            if (w.find("the liquid reaches") != std::string::npos) found.push_back(w);
        return found;
    };
    // The swell's sea bed is the domain's floor, and a wave along x does not cross the slab's y
    // walls: nothing is stopped.
    json j = swellScene();
    j["oceans"][0]["waves"][0]["direction_degrees"] = 0;
    EXPECT_TRUE(wallWarnings(j).empty());
    for (const std::string& w : scene::parseScene(j, ".").warnings) EXPECT_EQ(w.find("lies above the domain's floor"), std::string::npos) << w;
    // A bed above the floor: the water below it has no ocean motion, said as such (the wall
    // warning alone read "the floor still moves (198%)").
    json shallow = j;
    shallow["oceans"][0]["depth"] = 0.5;
    bool named = false;
    for (const std::string& w : scene::parseScene(shallow, ".").warnings)
        named = named || w.find("oceans[0].depth: the bed at z = -0.5 m lies above the domain's floor (z = -2 m)") != std::string::npos;
    EXPECT_TRUE(named);
    // At 30 degrees the orbits cross the y walls, which stop them.
    j["oceans"][0]["waves"][0]["direction_degrees"] = 30;
    std::vector<std::string> w = wallWarnings(j);
    ASSERT_EQ(w.size(), 2u);
    EXPECT_NE(w[0].find("liquid[0].shape: the liquid reaches the y = 0 m wall where the ocean \"swell\" still moves"),
              std::string::npos) << w[0];
    EXPECT_NE(w[1].find("the y = 0.25 m wall"), std::string::npos) << w[1];
    // Deep water: an 8 m wave still moves at the 2 m floor (e^{-k d} = 0.21 of its surface
    // orbit), so a window standing on the floor lags it; with the FAB's water beneath the
    // window (the box 0.5 m short of the floor) nothing is stopped.
    j = swellScene();
    j["oceans"][0].erase("depth");
    j["oceans"][0]["waves"][0] = json::parse(R"({"amplitude": 0.1, "wavelength": 8.0, "direction_degrees": 0})");
    w = wallWarnings(j);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_NE(w[0].find("reaches the floor (z = -2 m)"), std::string::npos) << w[0];
    const double share = std::stod(w[0].substr(w[0].find("moves (") + 7));
    EXPECT_NEAR(share, 100.0 * std::exp(-2.0 * kPi / 8.0 * (2.0 - 0.03125)) / std::sqrt(2.0), 2.0) << w[0];
    j["liquid"][0]["shape"]["shapes"][1]["min"][2] = -1.5;
    j["fabs"][0]["shape"]["shapes"][1]["min"][2] = -1.5;
    EXPECT_TRUE(wallWarnings(j).empty());
}

TEST(OceanScene, MistakesNameTheFieldAndTheFix)
{
    const auto expectError = [](const json& j, const std::string& part) {
        const std::string e = errorOf(j);
        EXPECT_NE(e.find(part), std::string::npos) << "got: " << e;
    };
    json j = swellScene();
    j["fabs"][0]["ocean"] = "swel";
    expectError(j, "fabs[0].ocean: unknown ocean \"swel\"; the scene's oceans are \"swell\" (did you mean \"swell\"?)");
    j = swellScene();
    j["oceans"][0]["waves"][0]["amplitude"] = 0.15; // a / lambda = 0.075
    expectError(j, "oceans[0].waves[0].amplitude: a / lambda = 0.1500 / 2.0000 = 0.0750 reaches the steepness limit");
    j["oceans"][0]["allow_breaking"] = true;
    EXPECT_EQ(errorOf(j), "");
    j = swellScene();
    j["oceans"][0]["depth"] = -1;
    expectError(j, "oceans[0].depth");
    j = swellScene();
    j["oceans"][0]["name"] = "none"; // a probe's word for no reference
    expectError(j, "oceans[0].name: \"none\" cannot name an ocean");
    j = swellScene();
    j["oceans"][0]["gravity"] = 1e5;
    expectError(j, "oceans[0].gravity: must be in (0, 1000]");
    j = swellScene();
    j["oceans"][0]["waves"][0]["direction"] = json::array({0, 0, 1});
    j["oceans"][0]["waves"][0].erase("direction_degrees");
    expectError(j, "oceans[0].waves[0].direction: needs a horizontal component");
    j = swellScene();
    j["oceans"][0].erase("waves");
    expectError(j, "oceans[0].waves: required");
    j = swellScene();
    j["oceans"].push_back(j["oceans"][0]);
    expectError(j, "oceans[1].name: \"swell\" names two oceans");
    j = swellScene();
    j["oceans"].push_back(j["oceans"][0]);
    j["oceans"][1]["name"] = "chop";
    EXPECT_EQ(errorOf(j), ""); // every reference names its ocean
    j["fabs"].push_back(json::parse(R"({"shape": {"type": "box", "min": [0, 0, -1], "max": [0.5, 0.25, 0]},
                                         "material": {"type": "ocean"}})"));
    expectError(j, "fabs[1].material.ocean: required: the scene has several oceans; name one");
    // The far-field extent is horizontal, [x, y] as docs/ocean.md writes it ([x, y, z] is read
    // too, its z ignored); anything else names the key.
    j = swellScene();
    j["oceans"][0]["surface"] = json::parse(R"({"min": [-2, -1], "max": [10, 1.25], "voxel_size": 0.125})");
    EXPECT_EQ(errorOf(j), "");
    j["oceans"][0]["surface"]["min"] = json::array({-2, -1, -5});
    EXPECT_EQ(errorOf(j), "");
    j["oceans"][0]["surface"]["min"] = json::array({-2});
    expectError(j, "oceans[0].surface.min: expected a horizontal point [x, y], got");
    j["oceans"][0]["surface"]["min"] = json::array({12, -1});
    expectError(j, "oceans[0].surface.max: must exceed surface.min in x and y");
}

TEST(OceanScene, ProbesReportTheirErrorAgainstTheProceduralSurface)
{
    json j = swellScene();
    j["probes"][0]["reference"] = "none";
    EXPECT_FALSE(scene::parseScene(j, ".").probes[0].reference);
    j["probes"][0]["reference"] = "sea";
    EXPECT_NE(errorOf(j).find("probes[0].reference: unknown ocean \"sea\""), std::string::npos);
}

TEST(OceanScene, KeysThatDoNotApplyAreNamedInAWarning)
{
    const auto warned = [](const json& j, const std::string& text) {
        for (const std::string& w : scene::parseScene(j, ".").warnings)
            if (w.find(text) != std::string::npos) return true;
        return false;
    };
    // keep_unresolved acts only with the band limit off; on, it was ignored without a word.
    json j = swellScene();
    EXPECT_FALSE(warned(j, "keep_unresolved"));
    j["oceans"][0]["band_limit"]["keep_unresolved"] = true;
    EXPECT_TRUE(warned(j, "oceans[0].band_limit.keep_unresolved: ignored while band_limit.enabled is true"));
    // The ignored key is left out of the resolved scene, which reads back without the warning.
    const json resolvedKeep = scene::parseScene(j, ".").resolved;
    EXPECT_FALSE(resolvedKeep["oceans"][0]["band_limit"].contains("keep_unresolved")) << resolvedKeep["oceans"][0]["band_limit"];
    EXPECT_FALSE(warned(resolvedKeep, "keep_unresolved"));
    j["oceans"][0]["band_limit"]["enabled"] = false;
    EXPECT_FALSE(warned(j, "keep_unresolved: ignored"));

    // spreading_exponent is the cos-2s exponent: with another spreading it is named, and the
    // resolved scene of a spreading that has none carries none (it reads back without a word).
    json sea = swellScene();
    sea["oceans"][0].erase("waves");
    sea["oceans"][0].erase("depth");
    sea["oceans"][0]["spectrum"] = json::parse(R"({"type": "jonswap", "wind_speed": 5, "fetch": 10000,
                                                   "tile_size": 32, "resolution": 64, "seed": 3, "spreading": "hasselmann"})");
    EXPECT_FALSE(warned(sea, "spreading_exponent"));
    const scene::Scene resolvedFrom = scene::parseScene(sea, ".");
    EXPECT_FALSE(resolvedFrom.resolved["oceans"][0]["spectrum"].contains("spreading_exponent")) << resolvedFrom.resolved["oceans"][0]["spectrum"];
    sea["oceans"][0]["spectrum"]["spreading_exponent"] = 12;
    EXPECT_TRUE(warned(sea, "oceans[0].spectrum.spreading_exponent: ignored with spreading \"hasselmann\" (its exponent follows the frequency)"));
    const json resolvedSea = scene::parseScene(sea, ".").resolved;
    EXPECT_FALSE(resolvedSea["oceans"][0]["spectrum"].contains("spreading_exponent"));
    EXPECT_FALSE(warned(resolvedSea, "spreading_exponent"));
    // Ignored, its value is not checked either (0 is no cos-2s exponent, but none is used).
    json zero = sea;
    zero["oceans"][0]["spectrum"]["spreading_exponent"] = 0;
    EXPECT_TRUE(warned(zero, "spreading_exponent: ignored"));
    sea["oceans"][0]["spectrum"]["spreading"] = "donelan_banner";
    EXPECT_TRUE(warned(sea, "ignored with spreading \"donelan_banner\" (it has no exponent)"));
    // With cos2s it is the exponent: read, and written to the resolved scene as given.
    sea["oceans"][0]["spectrum"]["spreading"] = "cos2s";
    EXPECT_FALSE(warned(sea, "spreading_exponent"));
    EXPECT_EQ(scene::parseScene(sea, ".").resolved["oceans"][0]["spectrum"]["spreading_exponent"], 12);
    sea["oceans"][0]["spectrum"].erase("spreading_exponent");
    EXPECT_TRUE(scene::parseScene(sea, ".").resolved["oceans"][0]["spectrum"].contains("spreading_exponent"));
}

TEST(OceanScene, ASpectrumIsBandLimitedToTheGridAndItsMistakesNameTheirKeys)
{
    json j = swellScene();
    j["oceans"][0].erase("waves");
    j["oceans"][0].erase("depth");
    j["oceans"][0]["spectrum"] = json::parse(R"({"type": "jonswap", "wind_speed": 5, "fetch": 10000,
                                                 "tile_size": 32, "resolution": 128, "seed": 3})");
    const scene::Scene s = scene::parseScene(j, ".");
    const scene::OceanDefinition& def = s.oceans.list[0];
    for (const std::string& w : s.warnings) EXPECT_EQ(w.find("the window will be flat"), std::string::npos) << w;
    // A fetch of 1e-300 m leaves nothing: said in a warning (the window was flat without a word).
    json flat = j;
    flat["oceans"][0]["spectrum"]["fetch"] = 1e-300;
    bool warned = false;
    for (const std::string& w : scene::parseScene(flat, ".").warnings)
        warned = warned || w.find("oceans[0].spectrum: its simulated waves are at most 0 m high") != std::string::npos;
    EXPECT_TRUE(warned);
    // The lattice reaches 2 L / N = 0.5 m, the grid 16 dx = 1 m: the simulated ocean keeps the
    // band above 1 m, the removed band holds the rest, and the far field has both.
    const auto& simulated = dynamic_cast<const ocean::SpectralOcean&>(*def.map);
    EXPECT_DOUBLE_EQ(simulated.params().minWavelength, 16 * 0.0625);
    ASSERT_TRUE(def.removedBand);
    EXPECT_EQ(dynamic_cast<const ocean::SpectralOcean&>(*def.removedBand).params().band, ocean::OceanBand::Removed);
    const auto& far = dynamic_cast<const ocean::SpectralOcean&>(*def.farField);
    EXPECT_DOUBLE_EQ(far.params().minWavelength, 0.0);
    double simulatedSquare = 0, farSquare = 0;
    for (int n = 0; n < 64; ++n) {
        const double x = 0.37 * n, y = 0.11 * n;
        simulatedSquare += std::pow(def.map->surfaceHeight(x, y, 1.0), 2);
        farSquare += std::pow(def.farField->surfaceHeight(x, y, 1.0), 2);
    }
    EXPECT_GT(farSquare, simulatedSquare); // the short waves are in the far field only
    EXPECT_GT(simulatedSquare, 0.5 * farSquare); // and most of the sea's energy is simulated

    json off = j;
    off["oceans"][0]["band_limit"] = json::parse(R"({"enabled": false})");
    EXPECT_NE(errorOf(off).find("oceans[0].spectrum.resolution: the spectrum's lattice carries waves down to"), std::string::npos)
        << errorOf(off);
    json bad = j;
    bad["oceans"][0]["spectrum"]["type"] = "jonswop";
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.type: unknown spectrum \"jonswop\""), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["fetch"] = -5;
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.fetch"), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["resolution"] = 100;
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.resolution: must be a power of two"), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["wind_speed"] = 40; // a storm on a 32 m tile: too steep
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.amplitude_scale"), std::string::npos) << errorOf(bad);
    // The fix in the scene's words, not the spectral ocean's own names.
    EXPECT_NE(errorOf(bad).find("lower amplitude_scale to about"), std::string::npos) << errorOf(bad);
    EXPECT_NE(errorOf(bad).find("or set allow_breaking"), std::string::npos) << errorOf(bad);
    EXPECT_EQ(errorOf(bad).find("amplitudeScale"), std::string::npos) << errorOf(bad);
    // A field that is the ocean's, not the spectrum's, is named where the scene takes it: a TMA
    // spectrum needs oceans[i].depth (spectrum.depth is an unknown key).
    bad = j;
    bad["oceans"][0]["spectrum"]["type"] = "tma";
    EXPECT_NE(errorOf(bad).find("oceans[0].depth: the TMA spectrum is a finite-depth spectrum"), std::string::npos) << errorOf(bad);
    bad["oceans"][0]["depth"] = 5.0;
    EXPECT_EQ(errorOf(bad), "");
}

TEST(OceanScene, TiledSpectraSplitTheBandBetweenTilesAndTheGridKeepsItsPart)
{
    // SS17 Sec. 7.3, Fig. 14: tiles chosen from the widest view and the shortest wave; each
    // tile band-limited to the grid; the kept and removed parts sum to the far field in label
    // space (no frequency counted twice or lost), and mistakes name their keys.
    json j = swellScene();
    j["oceans"][0].erase("waves");
    j["oceans"][0].erase("depth");
    j["oceans"][0]["spectrum"] = json::parse(R"({"type": "jonswap", "wind_speed": 5, "fetch": 10000,
                                                 "resolution": 128, "seed": 3, "tiles": {"largest_extent": 200}})");
    const scene::Scene s = scene::parseScene(j, ".");
    // The resolved scene reads back to itself: it must not gain a tile_size beside "tiles"
    // (which is an error) from the default that a single tile would take.
    EXPECT_FALSE(s.resolved["oceans"][0]["spectrum"].contains("tile_size"));
    EXPECT_EQ(scene::parseScene(s.resolved, ".").resolved.dump(), s.resolved.dump());
    const scene::OceanDefinition& def = s.oceans.list[0];
    // 200 m down to 4 far-field voxels (0.25 m): 0.5 x 128 x 0.25 / 2 = 8 m is the smallest
    // tile size needed, at the automatic ratio 0.93 x 8 / 2 = 3.72: 200, 53.8, 14.5, 3.9 m.
    ASSERT_EQ(def.tileSizes.size(), 4u);
    EXPECT_DOUBLE_EQ(def.tileSizes.front(), 200.0);
    EXPECT_NEAR(def.tileSizes[1], 200.0 / 3.72, 1e-9);
    EXPECT_EQ(scene::describeTiles(def), "4 tiles (3 simulated, the rest beyond the band limit): 200 m, 53.76 m, 14.45 m, 3.885 m");
    const auto parts = [](const ocean::OceanMap& map) {
        std::vector<const ocean::SpectralOcean*> list;
        if (const auto* sum = dynamic_cast<const ocean::OceanSum*>(&map))
            for (size_t i = 0; i < sum->size(); ++i) list.push_back(&dynamic_cast<const ocean::SpectralOcean&>(sum->part(i)));
        else
            list.push_back(&dynamic_cast<const ocean::SpectralOcean&>(map));
        return list;
    };
    ASSERT_TRUE(def.removedBand);
    const auto simulated = parts(*def.map), removed = parts(*def.removedBand), far = parts(*def.farField);
    EXPECT_EQ(far.size(), 4u);
    // The 3.9 m tile's window opens an octave around the crossover sqrt(13.9 x 6.47) = 9.5 rad/m
    // (13.9: half the 14.5 m tile's Nyquist; 6.47: 4 rings of the 3.9 m tile), so it carries
    // nothing below 9.5 / sqrt(2) = 6.7 rad/m: all beyond the grid's 1 m cut (6.28 rad/m), it is
    // left to the far field, and three tiles are simulated.
    EXPECT_EQ(simulated.size(), 3u);
    for (const ocean::SpectralOcean* part : simulated) {
        EXPECT_DOUBLE_EQ(part->params().minWavelength, 16 * 0.0625);
        EXPECT_LE(part->maxWavenumber(), 2 * kPi / (16 * 0.0625) * (1 + 1e-12)); // nothing the grid cannot carry
    }
    // The 200 m tile's lattice stops at 2 x 200 / 128 = 3.1 m, above the cut: nothing removed there.
    EXPECT_EQ(removed.size(), 3u);
    // Exact at the surface; below it each part has its own depth layers, each within its
    // layer tolerance (1% of a component's amplitude; two parts' errors add, so 2% here).
    for (const Vec3d& l : {Vec3d(0.3, 0.7, 0.0), Vec3d(5.1, 2.2, 0.0), Vec3d(-17.0, 3.3, -0.4), Vec3d(2.0, -9.0, -2.0)}) {
        const double t = 1.7;
        const Vec3d whole = def.farField->position(l, t) - l;
        const Vec3d split = (def.map->position(l, t) - l) + (def.removedBand->position(l, t) - l);
        EXPECT_LT(length(whole - split), l[2] == 0.0 ? 1e-9 : 0.02 * length(whole)) << l[0];
        EXPECT_GT(length(def.map->position(l, t) - l), 1e-4); // a real sea
    }

    json bad = j;
    bad["oceans"][0]["spectrum"]["tile_size"] = 64;
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.tile_size: is chosen by \"tiles\""), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["tiles"]["ratio"] = 5.5; // no octave of overlap at 128 cells
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.tiles.ratio: tiles of 128 cells cannot"), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["resolution"] = 32; // too few cells for an octave of crossfade
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.resolution: tiles of 32 cells cannot"), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["tiles"]["largest_extent"] = -3;
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.tiles.largest_extent"), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["spectrum"]["tiles"]["shortest_wave"] = 1; // a misspelt key
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.tiles.shortest_wave"), std::string::npos) << errorOf(bad);
    bad = j;
    bad["oceans"][0]["band_limit"] = json::parse(R"({"enabled": false})");
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.tiles.shortest_wavelength: the tiles carry waves down to 0.125 m"), std::string::npos)
        << errorOf(bad);
    // ... and the length it suggests is one that works: twice the grid's shortest wave (the
    // smallest tile fades out over the octave above its shortest wave).
    EXPECT_NE(errorOf(bad).find("raise tiles.shortest_wavelength to 2 m"), std::string::npos) << errorOf(bad);
    bad["oceans"][0]["spectrum"]["tiles"]["shortest_wavelength"] = 2.0;
    EXPECT_EQ(errorOf(bad), "");
    bad["oceans"][0]["spectrum"]["tiles"]["shortest_wavelength"] = 1.9;
    EXPECT_NE(errorOf(bad), "");
    bad = j;
    bad["oceans"][0]["spectrum"]["tiles"]["lowest_mode"] = 20; // too few nodes for an octave of overlap
    EXPECT_NE(errorOf(bad).find("lower tiles.lowest_mode"), std::string::npos) << errorOf(bad);
    // The tiles' sum obeys the Jacobian criterion where it is simulated (here the band limit is
    // 2 cells, so the simulated sea has nearly every wave): each tile alone passes at
    // amplitude_scale 1.3 but their sum folds; the scale the error suggests passes. A folding
    // far field, with shorter waves than the grid keeps, only warns.
    json steep = j;
    steep["oceans"][0]["band_limit"] = json::parse(R"({"min_cells_per_wavelength": 2})");
    steep["oceans"][0]["spectrum"]["wind_speed"] = 8;
    steep["oceans"][0]["spectrum"]["fetch"] = 100000;
    steep["oceans"][0]["spectrum"]["amplitude_scale"] = 1.3;
    const std::string folds = errorOf(steep);
    EXPECT_NE(folds.find("oceans[0].spectrum.amplitude_scale: the simulated tiles together fold the surface"), std::string::npos) << folds;
    const size_t at = folds.find("amplitude_scale to about ");
    ASSERT_NE(at, std::string::npos) << folds;
    steep["oceans"][0]["spectrum"]["amplitude_scale"] = std::stod(folds.substr(at + 25));
    EXPECT_EQ(errorOf(steep), "");
    json storm = j; // 30 m/s over 100 km: the far field folds (J- 0.43), the 1 m band-limited sea does not
    storm["oceans"][0]["spectrum"]["wind_speed"] = 30;
    storm["oceans"][0]["spectrum"]["fetch"] = 100000;
    bool warned = false;
    for (const std::string& w : scene::parseScene(storm, ".").warnings)
        warned = warned || w.find("oceans[0].spectrum: the far field's tiles together fold the surface") != std::string::npos;
    EXPECT_TRUE(warned);

    // One tile narrower than the domain would simulate the same water twice side by side.
    bad = j;
    bad["oceans"][0]["spectrum"].erase("tiles");
    bad["oceans"][0]["spectrum"]["tile_size"] = 4;
    bad["oceans"][0]["spectrum"]["resolution"] = 16;
    EXPECT_NE(errorOf(bad).find("oceans[0].spectrum.tile_size: the domain spans 8 m but the spectrum repeats every 4 m"),
              std::string::npos)
        << errorOf(bad);
}

TEST(OceanScene, OceanDetailPutsTheRemovedWavesBackOnTheWrittenSurface)
{
    // A 0.5 m wave (8 cells) the grid cannot carry rides the 2 m swell: the band limit leaves it
    // to the far field, and `output.surface.ocean_detail` re-applies it to the written surface
    // in label space. In the FAB water the written surface must then be the far field's.
    json j = swellScene();
    j["oceans"][0]["waves"].push_back(json::parse(R"({"amplitude": 0.008, "wavelength": 0.5, "direction_degrees": -20})"));
    j["output"]["surface"]["ocean_detail"] = true;
    const scene::Scene s = scene::parseScene(j, ".");
    const scene::OceanDefinition& def = s.oceans.list[0];
    ASSERT_TRUE(def.removedBand);
    ASSERT_TRUE(s.output.surfaceDetail);
    Simulation sim = scene::makeSimulation(s);
    sim.advanceFrame();
    sim.updateSurface();
    const GridSpec& spec = s.params.grid;
    // RMS of (mesh vertex height - far-field surface) over free-surface vertices in the FAB water.
    const auto error = [&](const SurfaceDetail* detail, const ocean::OceanMap& reference) {
        const Simulation::SurfaceBand band = sim.outputSurface(2, detail);
        const io::SurfaceMesh mesh =
            io::writeBandLevelSets({}, band.voxelSize, band.origin, band.voxels, {{"surface", &band.united}}, true);
        double sum = 0;
        int count = 0;
        for (const Vec3d& v : mesh.vertices) {
            // Off the domain's walls (the cap closes the surface there) and the window's seam.
            const bool fabWater = (v[0] > 0.3 && v[0] < 1.6) || (v[0] > 6.4 && v[0] < 7.7);
            if (!fabWater || v[1] < 2 * band.voxelSize || v[1] > 0.25 - 2 * band.voxelSize || v[2] < -0.3) continue;
            sum += std::pow(v[2] - reference.surfaceHeight(v[0], v[1], sim.time()), 2);
            ++count;
        }
        EXPECT_GT(count, 100);
        return std::sqrt(sum / std::max(count, 1));
    };
    const double without = error(nullptr, *def.farField), with = error(s.output.surfaceDetail.get(), *def.farField);
    // The floor: the written surface without detail against the simulated ocean it shows.
    const double floor = error(nullptr, *def.map);
    std::printf("written surface vs far field in the FAB water: RMS %.5f m without the detail, %.5f m with it "
                "(a = 0.008 m; without detail against the simulated ocean %.5f m)\n", without, with, floor);
    EXPECT_GT(without, 0.9 * 0.008 / std::sqrt(2.0)); // the missing wave shows, whole
    EXPECT_LT(with, 0.15 * without);
    EXPECT_LT(with, 0.02 * spec.dx);

    json bad = j;
    bad["output"]["surface"]["ocean_detail"] = "sea";
    EXPECT_NE(errorOf(bad).find("output.surface.ocean_detail: unknown ocean \"sea\""), std::string::npos) << errorOf(bad);
    bad = j;
    bad["output"]["surface"]["ocean_detail"] = 3;
    EXPECT_NE(errorOf(bad).find("output.surface.ocean_detail"), std::string::npos) << errorOf(bad);
    bad = j;
    bad.erase("oceans");
    bad.erase("fabs");
    bad["liquid"][0].erase("ocean");
    bad.erase("probes");
    EXPECT_NE(errorOf(bad).find("output.surface.ocean_detail: the scene has no \"oceans\""), std::string::npos) << errorOf(bad);
    json plain = swellScene(); // every wave carried: nothing to add, said once
    plain["output"]["surface"]["ocean_detail"] = "swell";
    const scene::Scene p = scene::parseScene(plain, ".");
    EXPECT_FALSE(p.output.surfaceDetail);
    bool warned = false;
    for (const std::string& w : p.warnings) warned = warned || w.find("ocean_detail: the ocean \"swell\" has no removed band") != std::string::npos;
    EXPECT_TRUE(warned);
}

TEST(OceanScene, TheHeightFieldMistakeMovesTheSurfaceOnlyUpAndDown)
{
    json j = swellScene();
    j["fabs"][0]["deformation"] = "height_field";
    j["fabs"][0]["material"] = json::parse(R"({"type": "shape"})");
    const scene::Scene s = scene::parseScene(j, ".");
    const ocean::OceanMap& map = *s.oceans.list[0].map;
    const double t = 0.3, x = 1.1, y = 0.1;
    const double eta = map.surfaceHeight(x, y, t);
    EXPECT_NEAR(s.fabs[0].shape->at(t)->signedDistance({x, y, eta}), 0.0, 1e-9);
    const Vec3d v = s.fabs[0].materialVelocity({x, y, eta - 0.5}, t); // the same at every depth
    EXPECT_EQ(v[0], 0.0);
    EXPECT_NEAR(v[2], (map.surfaceHeight(x, y, t + 1e-5) - map.surfaceHeight(x, y, t - 1e-5)) / 2e-5, 1e-5);
    EXPECT_GT(std::abs(v[2]), 0.01);
    j["fabs"][0]["motion"] = json::parse(R"({"keyframes": [{"time": 0}, {"time": 1, "translate": [1, 0, 0]}]})");
    EXPECT_NE(errorOf(j).find("fabs[0].deformation: \"height_field\" (the Fig. 9b mistake) takes a label-static shape"),
              std::string::npos);
}

TEST(OceanScene, TheInverseLatticesSettingsAreCheckedAndItsSpacingFollowsTheShortestWave)
{
    json j = swellScene();
    j["oceans"][0]["inverse_lattice"] = {{"nodes_per_wavelength", 2}};
    EXPECT_NE(errorOf(j).find("oceans[0].inverse_lattice.nodes_per_wavelength"), std::string::npos) << errorOf(j);
    j["oceans"][0]["inverse_lattice"] = {{"enabeld", false}};
    EXPECT_NE(errorOf(j).find("enabeld"), std::string::npos) << errorOf(j);
    // 2 m waves at 32 nodes per wavelength: 1/16 m (finer than 2 dx = 1/8 m).
    j["oceans"][0]["inverse_lattice"] = {{"nodes_per_wavelength", 32}};
    const scene::Scene s = scene::parseScene(j, ".");
    EXPECT_DOUBLE_EQ(s.oceans.list[0].inverse->spacing(), 2.0 / 32);
    EXPECT_EQ(s.resolved["oceans"][0]["inverse_lattice"]["enabled"], true);
}

namespace {

/// The probes' RMS error against the procedural surface over a run's frames [first, last], as a
/// share of the RMS wave height they see (bench/ocean_examples.sh's measure).
double probeErrorShare(const std::filesystem::path& probesCsv, int first, int last)
{
    std::ifstream in(probesCsv);
    std::string line;
    std::getline(in, line); // frame,time,probe,x,y,z,height,reference_height
    double error = 0.0, sum = 0.0, square = 0.0;
    int n = 0;
    while (std::getline(in, line)) {
        std::vector<std::string> f;
        std::stringstream row(line);
        for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
        if (f.size() < 8) continue;
        const int frame = std::stoi(f[0]);
        if (frame < first || frame > last) continue;
        const double height = std::stod(f[6]), reference = std::stod(f[7]);
        error += (height - reference) * (height - reference);
        sum += reference;
        square += reference * reference;
        ++n;
    }
    if (n == 0) return 1e9;
    const double mean = sum / n;
    return std::sqrt(error / n) / std::sqrt(std::max(square / n - mean * mean, 1e-30));
}

/// examples/deep_water_window.json, outputs off, run for `frames` frames into a fresh folder.
std::filesystem::path runDeepWindow(const std::string& superposition, int frames)
{
    const std::filesystem::path examples = std::filesystem::path(FABSIM_SOURCE_DIR) / "examples";
    std::ifstream file(examples / "deep_water_window.json");
    json j = json::parse(file);
    j["output"] = {{"particles", {{"vdb", false}}}, {"surface", {{"vdb", false}, {"obj", false}}}, {"fabs", {{"vdb", false}}},
                   {"preview", {{"enabled", false}}}, {"checkpoint_every", 0}};
    j["oceans"][0]["superposition"] = superposition;
    const scene::Scene s = scene::parseScene(j, examples);
    scene::RunOptions options;
    options.outputDir = testfiles::absentDir("test_deep_window_" + superposition);
    options.frames = frames;
    scene::runScene(s, options);
    return options.outputDir;
}

} // namespace

TEST(OceanScene, TheDeepWaterWindowMatchesTheProceduralSeaWithinTenPercent)
{
    // Issue #8 section 3, Fig. 9d: three waves in three directions (k a = 0.19, 0.13, 0.13), a
    // 3D window, 120 frames (3 peak periods): the probes' RMS error <= 10% of the RMS wave
    // height. Measured 6.8% (bench/RESULTS.md). With the plain sum the window's incompressible
    // water cannot follow the columns' second-order breathing: 11.5%, there from the first frames.
    const std::filesystem::path corrected = runDeepWindow("volume_corrected", 120);
    const double share = probeErrorShare(corrected / "probes.csv", 0, 120);
    std::printf("deep window: probe error %.1f%% of the wave RMS over 120 frames\n", 100 * share);
    EXPECT_LT(share, 0.10);
    const std::filesystem::path linear = runDeepWindow("linear", 48);
    const double early = probeErrorShare(corrected / "probes.csv", 0, 48), earlyLinear = probeErrorShare(linear / "probes.csv", 0, 48);
    std::printf("deep window, frames 0-48: %.1f%% volume-corrected, %.1f%% linear\n", 100 * early, 100 * earlyLinear);
    EXPECT_GT(earlyLinear, 1.5 * early);
}
