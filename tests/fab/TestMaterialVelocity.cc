/// @brief Material velocities from data [SS17 Sec. 4.4]: nearest-neighbour extension, particle
/// rasterisation (volume and surface-only), velocity volumes (collocated, staggered, per frame)
/// and particles from PLY / VDB points through the scene file, a FAB sourcing with a volume
/// material, and bad velocity input rejected with the JSON path.
#include "TestFiles.h"
#include "TestScenes.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Random.h"
#include "fabsim/fab/SampledVelocity.h"
#include "fabsim/io/Ply.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/scene/Scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace fabsim;
using nlohmann::json;
using testfiles::freshDir;
using testfiles::sceneError;

namespace {

constexpr double kDx = 1.0 / 32;

/// A rigid rotation about z through (0.5, 0.5, 0.5) plus a drift: linear in x, so trilinear
/// sampling reproduces it exactly.
Vec3d swirl(const Vec3d& x) { return Vec3d(0.3, 0, 0.1) + cross(Vec3d(0, 0, 2.0), x - Vec3d(0.5)); }

/// Successive uniform numbers in [0, 1) from a counter.
double next(uint64_t& counter) { return uniform01(1, counter++, 0); }

json sceneWithMaterial(const json& material)
{
    json scene = json::parse(R"({
      "version": 1,
      "domain": {"min": [0, 0, 0], "max": [1, 1, 1], "resolution": 32},
      "fabs": [{"shape": {"type": "box", "min": [0.3, 0.3, 0.3], "max": [0.7, 0.7, 0.7]}}]
    })");
    scene["fabs"][0]["material"] = material;
    return scene;
}

/// Largest |material - swirl| over random points of the FAB box, relative to max |swirl| there.
double worstRelativeError(const fab::MaterialVelocity& material, double t = 0.0)
{
    uint64_t state = 7;
    double worst = 0.0;
    for (int n = 0; n < 2000; ++n) {
        const Vec3d x(0.3 + 0.4 * next(state), 0.3 + 0.4 * next(state), 0.3 + 0.4 * next(state));
        worst = std::max(worst, length(material.velocity(x, t) - swirl(x)));
    }
    return worst / (length(Vec3d(0.3, 0, 0.1)) + 2.0 * 0.2 * std::sqrt(2.0));
}

} // namespace

TEST(MaterialVelocity, NearestNeighbourExtensionPicksTheNearestKnownNode)
{
    VectorSamples s;
    s.h = 0.1;
    s.values.resize({24, 20, 16});
    s.known.resize({24, 20, 16}, 0);
    // Known nodes: a spherical shell; each holds its own position, so after the extension every
    // node's value says which node it copied.
    const Vec3d centre(1.1, 0.9, 0.8);
    for (size_t m = 0; m < s.known.count(); ++m) {
        const Vec3i p = s.known.coordinates(m);
        const Vec3d x = s.node(p[0], p[1], p[2]);
        if (std::abs(length(x - centre) - 0.55) < 0.5 * s.h) {
            s.known[m] = 1;
            s.values[m] = x;
        }
    }
    std::vector<Vec3d> sources;
    for (size_t m = 0; m < s.known.count(); ++m)
        if (s.known[m]) sources.push_back(s.values[m]);
    fab::extendNearest(s);
    double worst = 0.0;
    for (size_t m = 0; m < s.known.count(); ++m) {
        const Vec3i p = s.known.coordinates(m);
        const Vec3d x = s.node(p[0], p[1], p[2]);
        double nearest = 1e30;
        for (const Vec3d& y : sources) nearest = std::min(nearest, length(x - y));
        worst = std::max(worst, length(x - s.values[m]) - nearest);
    }
    std::printf("nearest-neighbour extension: chosen source at most %.3f cells farther than the nearest\n", worst / s.h);
    EXPECT_LT(worst, 0.5 * s.h);
}

TEST(MaterialVelocity, RasterisedParticleVelocitiesReproduceTheField)
{
    // Volume particles: jittered, two per cell per axis.
    uint64_t state = 3;
    std::vector<Vec3d> x, v;
    for (double z = 0.2; z < 0.8; z += 0.5 * kDx)
        for (double y = 0.2; y < 0.8; y += 0.5 * kDx)
            for (double xx = 0.2; xx < 0.8; xx += 0.5 * kDx) {
                const Vec3d p = Vec3d(xx, y, z) + Vec3d(next(state), next(state), next(state)) * (0.5 * kDx);
                x.push_back(p);
                v.push_back(swirl(p));
            }
    const auto volume = fab::makeSampledVelocity(fab::rasterizeVelocities(x, v, kDx, 2 * kDx, "test"));
    const double volumeError = worstRelativeError(*volume);

    // Surface-only velocities of a rigid rotation (the case Sec. 4.4 extends by nearest neighbour):
    // inside, the extension gives the velocity of the nearest surface point, off by |omega| * depth.
    x.clear();
    v.clear();
    const Vec3d omega(0, 0, 2.0), centre(0.5);
    for (int n = 0; n < 20000; ++n) {
        const double zc = 1.0 - (n + 0.5) / 10000.0, r = std::sqrt(1.0 - zc * zc), a = n * 2.39996323;
        const Vec3d p = centre + Vec3d(r * std::cos(a), r * std::sin(a), zc) * 0.3;
        x.push_back(p);
        v.push_back(cross(omega, p - centre));
    }
    const auto surface = fab::makeSampledVelocity(fab::rasterizeVelocities(x, v, kDx, 2 * kDx, "test"));
    double surfaceWorst = 0.0;
    uint64_t s2 = 11;
    for (int n = 0; n < 2000; ++n) {
        const Vec3d dir = normalized(Vec3d(next(s2) - 0.5, next(s2) - 0.5, next(s2) - 0.5));
        const double depth = 2 * kDx * (next(s2) - 0.5); // within a cell of the surface, both sides
        const Vec3d p = centre + dir * (0.3 + depth);
        const Vec3d nearestSurface = cross(omega, dir * 0.3);
        surfaceWorst = std::max(surfaceWorst, length(surface->velocity(p, 0.0) - nearestSurface));
    }
    const double surfaceSpeed = 2.0 * 0.3;
    std::printf("rasterised velocities: volume particles worst %.2f%% of the speed; surface-only particles worst "
                "%.2f%% of the surface speed within a cell of the surface\n", 100 * volumeError,
                100 * surfaceWorst / surfaceSpeed);
    EXPECT_LT(volumeError, 0.02);
    // Trilinear blending across one cell of a field whose values differ by |omega| dx per cell.
    EXPECT_LT(surfaceWorst, 2.0 * kDx * 2.0 + 0.02 * surfaceSpeed);
}

TEST(MaterialVelocity, VolumesFromVdbFilesThroughTheSceneFile)
{
    const auto dir = freshDir("vel_volume");
    const Aabb box{Vec3d(0.2), Vec3d(0.8)};
    io::writeVectorGridVdb(dir / "vel.vdb", swirl, box, kDx, "vel");
    io::writeVectorGridVdb(dir / "staggered.vdb", swirl, box, kDx, "vel", true);
    for (int f = 1; f <= 3; ++f) // frame f: the swirl scaled by f
        io::writeVectorGridVdb(dir / ("seq." + std::to_string(f) + ".vdb"),
                               [f](const Vec3d& x) { return swirl(x) * double(f); }, box, kDx, "vel");

    const auto materialOf = [&](const json& m) { return scene::parseScene(sceneWithMaterial(m), dir).fabs.at(0).material; };
    const double collocated = worstRelativeError(*materialOf({{"type", "volume"}, {"file", "vel.vdb"}}));
    const double staggered = worstRelativeError(*materialOf({{"type", "volume"}, {"file", "staggered.vdb"}, {"grid", "vel"}}));
    std::printf("velocity volume: worst %.2e (collocated), %.2e (staggered) relative to the speed\n", collocated, staggered);
    EXPECT_LT(collocated, 1e-5);
    EXPECT_LT(staggered, 1e-5);

    const auto sequence = materialOf({{"type", "volume"}, {"files", "seq.#.vdb"}, {"first_frame", 1},
                                      {"last_frame", 3}, {"fps", 10}, {"start_time", 1.0}});
    const Vec3d p(0.45, 0.61, 0.52);
    EXPECT_NEAR(length(sequence->velocity(p, 1.15) - swirl(p) * 2.5), 0.0, 1e-5) << "halfway between frames 2 and 3";
    EXPECT_NEAR(length(sequence->velocity(p, 0.0) - swirl(p)), 0.0, 1e-5) << "holds the first frame before it";
    EXPECT_NEAR(length(sequence->velocity(p, 9.0) - swirl(p) * 3.0), 0.0, 1e-5) << "holds the last frame after it";
    // The fastest voxel of frame 3: the corner voxel centre (6 / 32, 6 / 32) of the written box.
    EXPECT_NEAR(sequence->maxSpeed(box, 1.15), 3.0 * length(swirl({6 * kDx, 6 * kDx, 0.5})), 1e-5);
}

TEST(MaterialVelocity, ParticlesFromPlyAndVdbPointsThroughTheSceneFile)
{
    const auto dir = freshDir("vel_particles");
    std::vector<Vec3d> x, v;
    for (double z = 0.25; z < 0.75; z += 0.5 * kDx)
        for (double y = 0.25; y < 0.75; y += 0.5 * kDx)
            for (double xx = 0.25; xx < 0.75; xx += 0.5 * kDx) {
                x.push_back({xx, y, z});
                v.push_back(swirl({xx, y, z}));
            }
    io::writeParticlesPly(dir / "vel.ply", {x, v});
    io::writeParticlesVdb(dir / "vel.vdb", {x, v}, kDx);
    for (const char* file : {"vel.ply", "vel.vdb"}) {
        const auto m = scene::parseScene(sceneWithMaterial({{"type", "particles"}, {"file", file}}), dir).fabs.at(0).material;
        const double error = worstRelativeError(*m);
        std::printf("particle velocities from %s: worst %.2e relative to the speed\n", file, error);
        EXPECT_LT(error, 1e-4) << file;
    }
}

TEST(MaterialVelocity, FabWithAVolumeMaterialSourcesAtTheFluxRate)
{
    // [SS17 Fig. 6] case (s, m) = (0, 1) with m read from a velocity volume: L^2 m T emitted.
    const auto dir = freshDir("vel_source");
    io::writeVectorGridVdb(dir / "vel.vdb", [](const Vec3d&) { return Vec3d(1, 0, 0); }, {Vec3d(0.0), Vec3d(0.75)}, kDx);
    json scene = sceneWithMaterial({{"type", "volume"}, {"file", "vel.vdb"}});
    scene["domain"] = {{"min", {0, 0, 0}}, {"max", {2, 1, 1}}, {"resolution", 64}};
    scene["fabs"][0]["shape"] = {{"type", "box"}, {"min", {0.375, 0.375, 0.375}}, {"max", {0.625, 0.625, 0.625}}};
    scene["solver"] = {{"gravity", {0, 0, 0}}};
    const scene::Scene s = scene::parseScene(scene, dir);
    Simulation sim = scene::makeSimulation(s);
    const double T = 0.5;
    testscenes::runFor(sim, T);
    const double volume = double(sim.particles().size()) * std::pow(s.params.grid.dx, 3) / s.params.seeding.particlesPerCell;
    const double expected = 0.25 * 0.25 * T;
    double meanVx = 0.0;
    for (size_t p = 0; p < sim.particles().size(); ++p) meanVx += sim.particles().velocity(p)[0] / double(sim.particles().size());
    std::printf("volume-material FAB (s=0, m=1): emitted %.5f m^3, expected %.5f (%+.2f%%), mean speed %.4f m/s\n", volume,
                expected, 100 * (volume / expected - 1), meanVx);
    EXPECT_NEAR(volume / expected, 1.0, 0.03);
    EXPECT_NEAR(meanVx, 1.0, 0.02);
}

TEST(MaterialVelocity, BadVelocityInputIsRejectedWithTheJsonPath)
{
    const auto dir = freshDir("vel_bad");
    io::writeLevelSetVdb(dir / "sdf.vdb", *makeSphere(Vec3d(0.5), 0.2), {Vec3d(0.2), Vec3d(0.8)}, kDx);
    io::writeVectorGridVdb(dir / "vel.vdb", swirl, {Vec3d(0.2), Vec3d(0.8)}, kDx, "vel");
    const std::vector<Vec3d> point{Vec3d(0.5)}, velocity{Vec3d(1, 0, 0)};
    io::writeParticlesVdb(dir / "points.vdb", {point, velocity}, kDx);
    std::ofstream(dir / "novel.ply") << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                        "property float z\nend_header\n0.5 0.5 0.5\n";
    std::ofstream(dir / "short.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                        "property float z\nproperty float vx\nproperty float vy\nproperty float vz\n"
                                        "end_header\n0.5 0.5 0.5 1 0 0\n";
    const std::vector<std::pair<json, std::string>> cases = {
        {{{"type", "volume"}, {"file", "sdf.vdb"}},
         "fabs[0].material.file: " + (dir / "sdf.vdb").string() + ": holds no vector grid; grids in the file: surface (float)"},
        {{{"type", "volume"}, {"file", "vel.vdb"}, {"grid", "density"}}, "has no grid \"density\"; grids in the file: vel (vec3s)"},
        {{{"type", "volume"}, {"file", "sdf.vdb"}, {"grid", "surface"}},
         "grid \"surface\" is float; a velocity grid must hold vectors (vec3s or vec3d)"},
        {{{"type", "volume"}, {"file", "missing.vdb"}}, "missing.vdb: file not found"},
        {{{"type", "volume"}, {"file", "vel.vdb"}, {"files", "vel.#.vdb"}}, "fabs[0].material.file: give either \"file\""},
        {{{"type", "volume"}}, "fabs[0].material.file: give either \"file\""},
        {{{"type", "volume"}, {"files", "vel.#.vdb"}, {"first_frame", 1}, {"last_frame", 2}},
         "fabs[0].material.files: 2 of 2 frame files are missing"},
        {{{"type", "particles"}, {"file", "points.vdb"}, {"attribute", "vel"}},
         "the points have no attribute \"vel\" (they have: P, v)"},
        {{{"type", "particles"}, {"file", "novel.ply"}}, "the vertices have no velocity vx vy vz (properties: x y z)"},
        {{{"type", "particles"}, {"file", "short.ply"}}, "the header declares 3 vertices, but the 18 bytes after it hold at most 1; the file is cut short"},
        {{{"type", "particles"}, {"file", "vel.txt"}}, "particle velocities are read from .ply or .vdb (points) files"},
        {{{"type", "particle"}, {"file", "vel.ply"}}, "fabs[0].material.type: unknown value \"particle\""},
    };
    for (const auto& [material, expected] : cases) {
        const std::string error = sceneError(sceneWithMaterial(material), dir);
        EXPECT_NE(error.find(expected), std::string::npos) << "material " << material.dump() << "\n  gave: " << error;
    }
}

TEST(MaterialVelocity, BadFabShapesAreRejectedWithTheJsonPath)
{
    const auto dir = freshDir("vel_badshape");
    io::writeVectorGridVdb(dir / "vel.vdb", swirl, {Vec3d(0.2), Vec3d(0.8)}, kDx, "vel");
    json emptyShape = sceneWithMaterial({{"type", "constant"}, {"velocity", {1, 0, 0}}});
    emptyShape["fabs"][0]["shape"] = {{"type", "intersection"},
                                      {"shapes", {{{"type", "sphere"}, {"center", {0.2, 0.2, 0.2}}, {"radius", 0.1}},
                                                  {{"type", "sphere"}, {"center", {0.8, 0.8, 0.8}}, {"radius", 0.1}}}}};
    EXPECT_NE(sceneError(emptyShape, dir).find("fabs[0].shape: the shape is empty"), std::string::npos) << sceneError(emptyShape, dir);

    json notLevelSet = sceneWithMaterial({{"type", "constant"}, {"velocity", {1, 0, 0}}});
    notLevelSet["fabs"][0]["shape"] = {{"type", "level_set"}, {"file", "vel.vdb"}};
    EXPECT_NE(sceneError(notLevelSet, dir).find("fabs[0].shape.file: " + (dir / "vel.vdb").string() +
                                             ": holds no float level set; grids in the file: vel (vec3s"),
              std::string::npos)
        << sceneError(notLevelSet, dir);

    json inverted = sceneWithMaterial({{"type", "constant"}, {"velocity", {1, 0, 0}}});
    inverted["kill_box"] = {{"min", {0.9, 0, 0}}, {"max", {0.1, 1, 1}}};
    EXPECT_NE(sceneError(inverted, dir).find("kill_box.max"), std::string::npos) << sceneError(inverted, dir);
}
