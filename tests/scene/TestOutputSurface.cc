/// @brief The written surface is the simulated water: a tank at rest meshes at its level, the
/// meshed dam break keeps the solver's liquid volume, and across a FAB window's seam the written
/// surface (simulated liquid united with the FAB material, SS17 Sec. 7.2) has no groove or
/// plateau.
#include "TestScenes.h"

#include "fabsim/io/Vdb.h"

#include <gtest/gtest.h>

using namespace fabsim;

namespace {

io::SurfaceMesh meshOf(Simulation& sim, bool united = true)
{
    sim.updateSurface();
    const Simulation::SurfaceBand band = sim.outputSurface(2);
    const std::vector<float>& values = united || band.simulated.empty() ? band.united : band.simulated;
    return io::writeBandLevelSets({}, band.voxelSize, band.origin, band.voxels, {{"surface", &values}}, true);
}

/// Enclosed volume by the divergence theorem (faces wound counter-clockwise seen from outside).
double meshVolume(const io::SurfaceMesh& m)
{
    const auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
        return dot(m.vertices[a], cross(m.vertices[b], m.vertices[c])) / 6.0;
    };
    double v = 0;
    for (const auto& t : m.triangles) v += tri(t[0], t[1], t[2]);
    for (const auto& q : m.quads) v += tri(q[0], q[1], q[2]) + tri(q[0], q[2], q[3]);
    return v;
}

/// Worst |z - level| / dx over mesh vertices of the free surface (z above level - 3 dx) that are
/// more than `margin` from the domain's side walls.
double worstLevelDeviation(const io::SurfaceMesh& m, const GridSpec& spec, double level, double margin)
{
    double worst = 0;
    for (const Vec3d& v : m.vertices) {
        if (v[2] < level - 3 * spec.dx) continue;
        bool nearWall = false;
        for (int a = 0; a < 2; ++a)
            nearWall = nearWall || v[a] < spec.origin[a] + margin || v[a] > spec.maxCorner()[a] - margin;
        if (!nearWall) worst = std::max(worst, std::abs(v[2] - level) / spec.dx);
    }
    return worst;
}

} // namespace

TEST(OutputSurface, TankAtRestMeshesAtItsLevel)
{
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    Simulation sim(params, {});
    const double level = 0.4937; // not on a cell boundary
    sim.addLiquid(*makeBox({-1, -1, -1}, {2, 2, level}), Vec3d(0.0));
    testscenes::runFor(sim, 1.0);
    const io::SurfaceMesh mesh = meshOf(sim);
    const double worst = worstLevelDeviation(mesh, params.grid, level, 2 * params.grid.dx);
    const double volume = meshVolume(mesh), expected = level * 1.0 * 1.0;
    std::printf("tank at rest after 1 s: surface mesh within %.4f dx of the level, meshed volume %+.3f%% of the water\n",
                worst, 100 * (volume / expected - 1));
    EXPECT_LT(worst, 0.05);
    EXPECT_NEAR(volume / expected, 1.0, 0.005);
}

TEST(OutputSurface, MeshedDamBreakKeepsTheSolversLiquidVolume)
{
    SimulationParams params = testscenes::boxParams({32, 32, 32}, 1.0 / 32);
    Simulation sim(params, {});
    sim.addLiquid(*makeBox({0, 0, 0}, {0.4, 1, 0.6}), Vec3d(0.0));
    double worst = 0;
    for (int f = 0; f <= 40; ++f) {
        if (f > 0) sim.advanceFrame();
        if (f % 4 != 0) continue;
        const double meshed = meshVolume(meshOf(sim)), solver = sim.simulatedVolume();
        worst = std::max(worst, std::abs(meshed / solver - 1.0));
    }
    std::printf("dam break 32^3, 40 frames: meshed volume within %.2f%% of the solver's liquid volume\n", 100 * worst);
    EXPECT_LT(worst, 0.02);
}

namespace {

/// Worst deviation (cells) of the written surface from the lake level, over the whole lake
/// (window, seam and FAB band), after a window moved by `motion` for T seconds.
double lakeSurfaceDeviation(const RigidMotion& motion, const Vec3i& resolution, double T, double* simulatedOnly)
{
    const double dx = 1.0 / 16, depth = 0.5;
    Simulation sim = testscenes::lakeWindow(resolution, dx, motion, false, depth);
    const SimulationParams& params = sim.params();
    testscenes::runFor(sim, T);
    const double margin = 2 * dx;
    if (simulatedOnly) {
        // The simulated liquid alone, where it is (inside the window, away from its walls).
        const io::SurfaceMesh m = meshOf(sim, false);
        const RigidState now = motion.at(sim.time());
        double worst = 0;
        for (const Vec3d& v : m.vertices) {
            const Vec3d local = motion.toLocal(now, v);
            if (v[2] < depth - 3 * dx || std::abs(local[0]) > 0.5 - 2 * dx || std::abs(local[1]) > 0.5 - 2 * dx) continue;
            worst = std::max(worst, std::abs(v[2] - depth) / dx);
        }
        *simulatedOnly = worst;
    }
    return worstLevelDeviation(meshOf(sim), params.grid, depth, margin);
}

} // namespace

TEST(OutputSurface, WrittenSurfaceIsContinuousAcrossTheSeamOfAStraightAndATurningWindow)
{
    double straightInside = 0, turningInside = 0;
    const RigidMotion straight({Keyframe{0.0, {1.0, 0.75, 0.0}, Quat()}, Keyframe{100.0, {101.0, 0.75, 0.0}, Quat()}}, Vec3d(0.0));
    const RigidMotion turning({Keyframe{0.0, {1.0, 1.0, 0.0}, Quat()},
                               Keyframe{100.0, {1.0, 1.0, 0.0}, Quat::fromAxisAngle({0, 0, 1}, 2000.0 * kPi / 180.0)}},
                              Vec3d(0.0));
    const double a = lakeSurfaceDeviation(straight, {48, 24, 16}, 1.0, &straightInside);
    const double b = lakeSurfaceDeviation(turning, {32, 32, 16}, 2.0, &turningInside);
    std::printf("written lake surface (liquid united with the FAB material): window moving at 1 m/s within %.3f dx, "
                "turning at 20 deg/s within %.3f dx; the simulated liquid alone inside the window: %.3f and %.3f dx\n",
                a, b, straightInside, turningInside);
    EXPECT_LT(a, 0.1);
    EXPECT_LT(b, 0.1);
    EXPECT_LT(straightInside, 0.1);
    EXPECT_LT(turningInside, 0.1);
}

TEST(OutputSurface, TheVelocityOnAMovingFabsSurfaceFarFromTheWaterIsItsMaterials)
{
    // A moving scene rasterises its boundaries near the particles only (MacGrid::boundaryRegion),
    // so past that region the grid holds no FAB velocity: the written `vel` grid takes the FAB's
    // material velocity there. A lake turning about z (a rigid material velocity) around a window
    // moving along a diagonal: on the lake's surface past the region every voxel's velocity is
    // the material's, and inside it the grid's; within a solid block moving through the lake's
    // surface far from the window, the solid's (the boundary's owner rule: solids first). A
    // second FAB, a turned box sliding through the lake's surface with its own velocity (no
    // material: a kinematic FAB, Fig. 6's m = s), after the lake in the list: where the lake
    // holds a voxel the lake's material, where only the box does the box's, elsewhere the
    // nearest one's.
    const Vec3d axis(1.2, 1.0, 0.0);
    const auto material = fab::makeRigidVelocity(Vec3d(0.0), {0.0, 0.0, 0.15}, axis);
    const RigidMotion motion({Keyframe{0.0, {1.2, 1.0, 0.0}, Quat()}, Keyframe{10.0, {5.2, 3.8, 0.0}, Quat()}}, Vec3d(0.0));
    const RigidMotion drift({Keyframe{0.0, {3.2, 3.0, 0.5}, Quat()}, Keyframe{10.0, {2.2, 3.5, 0.5}, Quat()}}, Vec3d(0.0));
    const KinematicSolid block{"block", {makeBox(Vec3d(-0.25), Vec3d(0.25)), drift}};
    const Quat turned = Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 0.5);
    const RigidMotion slide({Keyframe{0.0, {2.2, 2.6, 0.5}, turned}, Keyframe{10.0, {0.2, 3.6, 0.5}, turned}}, Vec3d(0.0));
    fab::Fab pier;
    pier.name = "pier";
    pier.shape = fab::makeRigidFabShape({makeBox(Vec3d(-0.3), Vec3d(0.3)), slide});
    Simulation sim = testscenes::lakeWindow({64, 64, 16}, 1.0 / 16, motion, false, 0.5, true, {}, material, {block}, {pier});
    const RigidBoundary solid(block.shape, 6.0 / 96);
    for (int s = 0; s < 6; ++s) sim.advance(1.0 / 96);
    const fab::BoundaryPtr lake = sim.fabs()[0].shape->at(sim.time()), box = sim.fabs()[1].shape->at(sim.time());
    sim.updateSurface();
    const Simulation::SurfaceBand band = sim.outputSurface(2);
    const GridSpec& spec = sim.params().grid;
    const CellBox region = sim.grid().boundaryRegion();
    ASSERT_FALSE(region.covers(spec.resolution));
    const CellBox inner = region.inner(spec.resolution);
    size_t past = 0, within = 0, inSolid = 0, wrong = 0, inBox = 0, nearBox = 0, inBoth = 0;
    double worst = 0.0;
    for (size_t n = 0; n < band.voxels.size(); ++n) {
        const Vec3d x = band.origin + Vec3d(band.voxels[n][0], band.voxels[n][1], band.voxels[n][2]) * band.voxelSize;
        const Vec3i c = spec.cellOf(x);
        const Vec3d v = widen(band.velocity[n]);
        if (inner.contains(c[0], c[1], c[2])) {
            ++within;
            wrong += length(v - sim.grid().sampleVelocity(x)) > 1e-6; // the grid's, as before
            continue;
        }
        ++past;
        const bool solidHolds = solid.sideOf(x) < 0.0;
        inSolid += solidHolds;
        const double dLake = lake->signedDistance(x), dBox = box->signedDistance(x);
        const bool boxOwns = !solidHolds && !(dLake < 0.0) && (dBox < 0.0 || dBox < dLake);
        inBox += boxOwns && dBox < 0.0;
        inBoth += !solidHolds && dLake < 0.0 && dBox < 0.0; // the first in the list, the lake, owns them
        nearBox += boxOwns && !(dBox < 0.0);
        const Vec3d expected = solidHolds ? solid.velocity(x) : boxOwns ? box->velocity(x) : material->velocity(x, sim.time());
        const double error = length(v - expected);
        worst = std::max(worst, error);
        wrong += error > 1e-6;
    }
    std::printf("%zu voxels past the region (worst |v - m| %.2g m/s; %zu in the solid, %zu in the box FAB alone, %zu in both "
                "FABs, %zu nearest the box), %zu within it\n", past, worst, inSolid, inBox, inBoth, nearBox, within);
    EXPECT_GT(past, 1000u);
    EXPECT_GT(inSolid, 50u);
    EXPECT_GT(inBox, 50u);
    EXPECT_GT(nearBox, 50u);
    EXPECT_GT(inBoth, 50u);
    EXPECT_GT(within, 1000u);
    EXPECT_EQ(wrong, 0u);
}
