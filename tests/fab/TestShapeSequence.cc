/// @brief FAB shapes from per-frame level sets at substep times [SS17 Sec. 4.3]: a VDB sequence
/// of a keyframed motion agrees with the keyframes between frames, its finite-difference shape
/// velocity is the motion's normal velocity, a sequence FAB sources like the rigid FAB, and bad
/// sequences are rejected with the JSON path.
#include "TestFiles.h"
#include "TestScenes.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/MeshIo.h"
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

constexpr double kDx = 1.0 / 32; // the simulation cell the tolerances are stated in
constexpr double kFps = 24.0;

/// A MovingShape frozen at one time, as a plain Shape (for writing frames).
class Posed final : public Shape {
public:
    Posed(const MovingShape& shape, double t) : mShape(shape), mState(shape.motion.at(t)) {}
    double signedDistance(const Vec3d& x) const override { return mShape.signedDistance(mState, x); }
    Aabb bounds() const override { return mShape.bounds(mState); }

private:
    const MovingShape& mShape;
    RigidState mState;
};

/// Writes frames 1..count of `shape` (frame f at t = (f - 1) / fps) as dir/shape.####.vdb.
void writeFrames(const std::filesystem::path& dir, const MovingShape& shape, int count, double voxel, double fps = kFps)
{
    for (int f = 1; f <= count; ++f) {
        const Posed posed(shape, (f - 1) / fps);
        char name[32];
        std::snprintf(name, sizeof name, "shape.%04d.vdb", f);
        io::writeLevelSetVdb(dir / name, posed, posed.bounds().expanded(4 * voxel), voxel);
    }
}

json sceneWithSequence(const json& shape)
{
    json scene = json::parse(R"({
      "version": 1,
      "domain": {"min": [0, 0, 0], "max": [1.5, 1.5, 1], "resolution": 48},
      "fabs": [{"material": {"type": "constant", "velocity": [0, 0, 0]}}]
    })");
    scene["fabs"][0]["shape"] = shape;
    return scene;
}

json sequenceJson(int lastFrame, const std::string& subframe = "hybrid", double fps = kFps)
{
    return {{"type", "level_set_sequence"}, {"files", "shape.####.vdb"}, {"first_frame", 1},
            {"last_frame", lastFrame},      {"fps", fps},                {"subframe", subframe}};
}

/// Largest |phi_sequence - phi_exact| over lattice points within one cell of the exact surface, in cells.
double surfaceError(const BoundaryField& sequence, const MovingShape& exact, double t)
{
    const Posed truth(exact, t);
    const Aabb box = truth.bounds().expanded(kDx);
    const double step = 0.25 * kDx;
    double worst = 0.0;
    for (double z = box.min[2]; z <= box.max[2]; z += step)
        for (double y = box.min[1]; y <= box.max[1]; y += step)
            for (double x = box.min[0]; x <= box.max[0]; x += step) {
                const double d = truth.signedDistance({x, y, z});
                if (std::abs(d) < kDx) worst = std::max(worst, std::abs(sequence.signedDistance({x, y, z}) - d));
            }
    return worst / kDx;
}

/// A sphere that accelerates, turns and stops: up to 1.7 m/s, 2.3 cells per frame.
MovingShape acceleratingSphere()
{
    return {makeSphere({0.4, 0.5, 0.5}, 0.2),
            RigidMotion({Keyframe{0.0, {0, 0, 0}, Quat()}, Keyframe{0.25, {0.25, 0, 0}, Quat()},
                         Keyframe{0.5, {0.35, 0.4, 0.1}, Quat()}},
                        Vec3d(0.0))};
}

/// A slab spinning at 90 deg/s about z through its centre: corners move 0.45 cells per frame.
MovingShape spinningSlab()
{
    return {makeBox({0.55, 0.65, 0.4}, {0.95, 0.85, 0.6}),
            RigidMotion({Keyframe{0.0, {0, 0, 0}, Quat()},
                         Keyframe{0.5, {0, 0, 0}, Quat::fromAxisAngle({0, 0, 1}, 0.25 * kPi)}},
                        Vec3d(0.75, 0.75, 0.5))};
}

} // namespace

TEST(ShapeSequence, VdbSequenceMatchesKeyframesAtSubstepTimes)
{
    struct Case {
        const char* name;
        MovingShape shape;
    };
    const std::vector<Case> cases = {{"sphere", acceleratingSphere()}, {"slab", spinningSlab()}};
    const std::vector<double> times = {0.0131, 0.0502, 0.1007, 0.1875, 0.2600, 0.3333, 0.4150, 0.4970};
    for (const Case& c : cases) {
        const auto dir = freshDir("seq_" + std::string(c.name));
        writeFrames(dir, c.shape, 13, 0.5 * kDx);
        for (const std::string method : {"hybrid", "advect"}) {
            const scene::Scene s = scene::parseScene(sceneWithSequence(sequenceJson(13, method)), dir);
            const fab::FabShape& sequence = *s.fabs.at(0).shape;
            double worst = 0.0;
            for (double t : times) worst = std::max(worst, surfaceError(*sequence.at(t), c.shape, t));
            std::printf("%s, %s: worst surface error between frames %.3f cells\n", c.name, method.c_str(), worst);
            EXPECT_LT(worst, 0.5) << c.name << " with " << method;
        }
    }
}

TEST(ShapeSequence, ObjMeshSequenceMatchesKeyframesAtSubstepTimes)
{
    // The slab as a triangle mesh per frame (what an animation package exports), moved by its
    // keyframes: read as a mesh_sequence it agrees with the keyframed box between frames.
    const MovingShape slab = spinningSlab();
    const Vec3d lo(0.55, 0.65, 0.4), hi(0.95, 0.85, 0.6);
    std::vector<Vec3d> corners;
    for (int c = 0; c < 8; ++c) corners.push_back({(c & 1) ? hi[0] : lo[0], (c & 2) ? hi[1] : lo[1], (c & 4) ? hi[2] : lo[2]});
    // Outward-wound faces of the box, two triangles each.
    const std::vector<std::array<uint32_t, 3>> triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                                                            {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    const auto dir = freshDir("seq_meshes");
    for (int f = 1; f <= 13; ++f) {
        const RigidState state = slab.motion.at((f - 1) / kFps);
        std::vector<Vec3d> moved;
        for (const Vec3d& c : corners) moved.push_back(slab.motion.toWorld(state, c));
        char name[32];
        std::snprintf(name, sizeof name, "slab.%04d.obj", f);
        io::writeObj(dir / name, moved, triangles);
    }
    json shape = {{"type", "mesh_sequence"}, {"files", "slab.####.obj"}, {"first_frame", 1}, {"last_frame", 13}, {"fps", kFps}};
    const scene::Scene s = scene::parseScene(sceneWithSequence(shape), dir);
    double worst = 0.0;
    for (double t : {0.0131, 0.1007, 0.2600, 0.4150}) worst = std::max(worst, surfaceError(*s.fabs.at(0).shape->at(t), slab, t));
    std::printf("slab from OBJ frames: worst surface error between frames %.3f cells\n", worst);
    EXPECT_LT(worst, 0.5);

    shape["files"] = "slab.###.obj";
    const std::string missing = sceneError(sceneWithSequence(shape), dir);
    EXPECT_NE(missing.find("fabs[0].shape.files: 13 of 13 frame files are missing"), std::string::npos) << missing;
    std::ofstream(dir / "slab.0002.obj") << "v 0 0 0\nf 1 2 3\n";
    shape["files"] = "slab.####.obj";
    // Refused when the scene is read (every frame is parsed then), not when the run reaches it.
    const std::string broken = sceneError(sceneWithSequence(shape), dir);
    EXPECT_NE(broken.find("fabs[0].shape.files: " + (dir / "slab.0002.obj").string() + ":2: face index '2'"), std::string::npos)
        << broken;
}

TEST(ShapeSequence, FiniteDifferenceVelocityConvergesToTheNormalVelocityOfTheMotion)
{
    // A sphere of radius R translating by d per frame: phi_{n+1} - phi_n = -d.N + |d_t|^2 / (2R) + ...,
    // so the finite-difference normal velocity is off by up to |v|^2 dT / (2R) where the motion is
    // tangential, and that error halves when the frame rate doubles.
    const MovingShape sphere = acceleratingSphere();
    const auto worstError = [&](double fps) {
        const auto dir = freshDir("seq_velocity" + std::to_string(int(fps)));
        const int frames = int(std::lround(0.5 * fps)) + 1;
        writeFrames(dir, sphere, frames, 0.5 * kDx, fps);
        const scene::Scene s = scene::parseScene(sceneWithSequence(sequenceJson(frames, "hybrid", fps)), dir);
        const fab::FabShape& sequence = *s.fabs.at(0).shape;
        double worst = 0.0;
        for (double t : {0.1, 0.3, 0.45}) {
            const RigidState state = sphere.motion.at(t);
            const Vec3d centre = Vec3d(0.4, 0.5, 0.5) + state.translate;
            for (int n = 0; n < 64; ++n) { // points on the surface at t, a Fibonacci spiral
                const double zc = 1.0 - (n + 0.5) / 32.0, r = std::sqrt(1.0 - zc * zc), a = n * 2.39996323;
                const Vec3d normal(r * std::cos(a), r * std::sin(a), zc);
                const double exact = dot(state.linearVelocity, normal);
                worst = std::max(worst, std::abs(dot(sequence.velocity(centre + normal * 0.2, t), normal) - exact));
            }
        }
        return worst;
    };
    const double speed = length(sphere.motion.at(0.3).linearVelocity);
    const double e24 = worstError(24.0), e48 = worstError(48.0);
    const double bound24 = speed * speed / 24.0 / (2 * 0.2);
    std::printf("normal shape velocity at up to %.2f m/s: worst error %.4f m/s at 24 fps (truncation bound %.4f), "
                "%.4f m/s at 48 fps\n", speed, e24, bound24, e48);
    EXPECT_LT(e24, 1.1 * bound24);
    EXPECT_LT(e48, 0.6 * e24) << "first-order convergence in the frame interval";
}

TEST(ShapeSequence, SequenceFabSourcesLikeTheRigidFab)
{
    // [SS17 Fig. 6] case (s, m) = (1, 0) with the moving cube given as a VDB sequence: the wake it
    // leaves is |m - s| L^2 T, as with the keyframed cube.
    const double L = 0.25, T = 0.5;
    const MovingShape cube{makeBox(Vec3d(0.5 - 0.5 * L), Vec3d(0.5 + 0.5 * L)),
                           RigidMotion({Keyframe{0.0, {0, 0, 0}, Quat()}, Keyframe{1.0, {1, 0, 0}, Quat()}}, Vec3d(0.0))};
    const auto dir = freshDir("seq_source");
    writeFrames(dir, cube, 14, 0.5 * kDx);
    json scene = sceneWithSequence(sequenceJson(14));
    scene["domain"] = {{"min", {0.25, 0, 0}}, {"max", {2.25, 1, 1}}, {"resolution", 32}};
    scene["solver"] = {{"gravity", {0, 0, 0}}};
    const auto emitted = [&](const json& description) {
        const scene::Scene s = scene::parseScene(description, dir);
        Simulation sim = scene::makeSimulation(s);
        testscenes::runFor(sim, T);
        return double(sim.particles().size()) * std::pow(s.params.grid.dx, 3) / s.params.seeding.particlesPerCell;
    };
    const double fromFrames = emitted(scene);
    scene["fabs"][0]["shape"] = {{"type", "box"}, {"min", {0.375, 0.375, 0.375}}, {"max", {0.625, 0.625, 0.625}}};
    scene["fabs"][0]["motion"] = {{"keyframes", {{{"time", 0}, {"translate", {0, 0, 0}}}, {{"time", 1}, {"translate", {1, 0, 0}}}}}};
    const double keyframed = emitted(scene);
    const double expected = L * L * T;
    std::printf("cube FAB (s=1, m=0), emitted: VDB sequence %.5f m^3 (%+.2f%%), keyframed %.5f m^3 (%+.2f%%), "
                "expected %.5f\n", fromFrames, 100 * (fromFrames / expected - 1), keyframed,
                100 * (keyframed / expected - 1), expected);
    EXPECT_NEAR(fromFrames / expected, 1.0, 0.03);
    EXPECT_NEAR(fromFrames / keyframed, 1.0, 0.02);
}

TEST(ShapeSequence, BadSequencesAreRejectedWithTheJsonPath)
{
    const auto dir = freshDir("seq_bad");
    writeFrames(dir, acceleratingSphere(), 3, 0.5 * kDx);

    json noHashes = sequenceJson(3);
    noHashes["files"] = "shape.vdb";
    EXPECT_NE(sceneError(sceneWithSequence(noHashes), dir).find("fabs[0].shape.files: needs a run of '#'"), std::string::npos)
        << sceneError(sceneWithSequence(noHashes), dir);

    const std::string missing = sceneError(sceneWithSequence(sequenceJson(5)), dir);
    EXPECT_NE(missing.find("fabs[0].shape.files: 2 of 5 frame files are missing"), std::string::npos) << missing;

    json withMotion = sceneWithSequence(sequenceJson(3));
    withMotion["fabs"][0]["motion"] = {{"keyframes", json::array()}};
    EXPECT_NE(sceneError(withMotion, dir).find("fabs[0].motion: a level_set_sequence is animated by its frames"),
              std::string::npos)
        << sceneError(withMotion, dir);

    // A VDB whose only grid is a vector field is not a level set.
    io::writeVectorGridVdb(dir / "shape.0001.vdb", [](const Vec3d&) { return Vec3d(1, 0, 0); },
                           {Vec3d(0.0), Vec3d(0.25)}, kDx, "v");
    const std::string notLevelSet = sceneError(sceneWithSequence(sequenceJson(3)), dir);
    EXPECT_NE(notLevelSet.find("fabs[0].shape.files:"), std::string::npos) << notLevelSet;
    EXPECT_NE(notLevelSet.find("holds no float level set; grids in the file: v (vec3s"), std::string::npos) << notLevelSet;

    // Frames at different voxel sizes.
    const MovingShape sphere = acceleratingSphere();
    const Posed first(sphere, 0.0);
    io::writeLevelSetVdb(dir / "shape.0001.vdb", first, first.bounds().expanded(0.1), 0.5 * kDx);
    const Posed second(sphere, 1 / kFps);
    io::writeLevelSetVdb(dir / "shape.0002.vdb", second, second.bounds().expanded(0.1), 0.25 * kDx);
    // Refused when the scene is read, from the headers (it was found when the run reached frame 2).
    const std::string mixed = sceneError(sceneWithSequence(sequenceJson(3)), dir);
    EXPECT_NE(mixed.find("fabs[0].shape.files: " + (dir / "shape.0002.vdb").string() + ": has voxel size"), std::string::npos)
        << mixed;
    EXPECT_NE(mixed.find("export every frame of the sequence at the same voxel size"), std::string::npos) << mixed;
}

TEST(ShapeSequence, ABrokenLaterFrameIsFoundWhenTheSceneIsRead)
{
    // A frame the run would reach later (frame 3 of 4) that is not a VDB, or holds another grid:
    // refused when the scene is read, before anything is written (it stopped the run after
    // frame 0 had been written: bench/RESULTS.md, bad input from the command line).
    const auto dir = freshDir("seq_late");
    writeFrames(dir, acceleratingSphere(), 4, 0.5 * kDx);
    EXPECT_EQ(sceneError(sceneWithSequence(sequenceJson(4)), dir), "");
    std::ofstream(dir / "shape.0003.vdb") << "not a vdb at all";
    const std::string garbage = sceneError(sceneWithSequence(sequenceJson(4)), dir);
    EXPECT_NE(garbage.find("fabs[0].shape.files:"), std::string::npos) << garbage;
    EXPECT_NE(garbage.find("shape.0003.vdb: not a readable OpenVDB file"), std::string::npos) << garbage;
    io::writeVectorGridVdb(dir / "shape.0003.vdb", [](const Vec3d&) { return Vec3d(1, 0, 0); }, {Vec3d(0.0), Vec3d(0.25)},
                           kDx, "v");
    const std::string vector = sceneError(sceneWithSequence(sequenceJson(4)), dir);
    EXPECT_NE(vector.find("shape.0003.vdb: holds no float level set; grids in the file: v (vec3s"), std::string::npos) << vector;
    json named = sequenceJson(4);
    named["grid"] = "surface"; // writeLevelSetVdb's name: frames 1, 2 and 4 hold it, frame 3 does not
    writeFrames(dir, acceleratingSphere(), 2, 0.5 * kDx);
    const std::string missingGrid = sceneError(sceneWithSequence(named), dir);
    EXPECT_NE(missingGrid.find("shape.0003.vdb: has no grid \"surface\""), std::string::npos) << missingGrid;
}
