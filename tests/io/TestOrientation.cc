/// @brief Every writer puts a known scene point where the target application's convention puts
/// it (z-up files: as simulated; y-up files: scene (x, y, z) at (x, z, -y), heights on y), turns
/// velocities and normals with positions, and every reader undoes it. Files are read back "raw"
/// (as z-up, i.e. untouched) to see what an application sees, and with their own up axis to see
/// what fabsim sees. The Blender OBJ importer's documented default ("forward -Z, up Y": file
/// (x, y, z) -> Blender (x, -z, y)) is applied to the OBJ to check where Blender puts it.
#include "fabsim/core/Error.h"
#include "fabsim/io/MeshIo.h"
#include "fabsim/io/Ply.h"
#include "fabsim/io/Vdb.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

using namespace fabsim;
namespace fs = std::filesystem;

namespace {

fs::path tempFile(const std::string& name) { return fs::temp_directory_path() / ("fabsim_orient_" + name); }

void expectNear(const Vec3d& a, const Vec3d& b, double tolerance, const std::string& what)
{
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(a[axis], b[axis], tolerance) << what << ", axis " << axis;
}

/// Blender's OBJ importer with its default axes: file y is up, file -z is forward (Blender +y).
Vec3d blenderObjImport(const Vec3d& file) { return {file[0], -file[2], file[1]}; }

const Vec3d kPoint{0.2, 0.7, 0.9};    // scene (z-up): 0.9 m high
const Vec3d kVelocity{1.0, 2.0, 3.0}; // rising at 3 m/s
const Vec3d kHoudiniPoint{0.2, 0.9, -0.7}, kHoudiniVelocity{1.0, 3.0, -2.0};

} // namespace

TEST(Orientation, YUpFilesHoldSceneHeightOnYAndKeepHandedness)
{
    using io::UpAxis;
    expectNear(io::toFile(UpAxis::Y, kPoint), kHoudiniPoint, 0.0, "point");
    expectNear(io::fromFile(UpAxis::Y, kHoudiniPoint), kPoint, 0.0, "back");
    expectNear(io::toFile(UpAxis::Z, kPoint), kPoint, 0.0, "z-up is the scene");
    // A rotation, not a mirror: x cross y = z in both frames.
    const Vec3d ex = io::toFile(UpAxis::Y, {1, 0, 0}), ey = io::toFile(UpAxis::Y, {0, 1, 0});
    expectNear(cross(ex, ey), io::toFile(UpAxis::Y, {0, 0, 1}), 0.0, "handedness");
    // Voxel indices turn like positions (the lattice maps onto itself).
    const Vec3i f = io::toFileIndex(UpAxis::Y, {3, -4, 5});
    expectNear(Vec3d(f[0], f[1], f[2]), io::toFile(UpAxis::Y, {3, -4, 5}), 0.0, "index");
    EXPECT_EQ(io::outputFrames(UpAxis::Z).obj, UpAxis::Y); // Blender's OBJ importer expects y-up
    EXPECT_EQ(io::outputFrames(UpAxis::Z).vdb, UpAxis::Z);
    EXPECT_EQ(io::outputFrames(UpAxis::Y).ply, UpAxis::Y);
    EXPECT_FALSE(io::parseUpAxis("x"));
}

TEST(Orientation, PointsVdbPutsAParticleAndItsVelocityWhereTheTargetExpects)
{
    const std::vector<Vec3d> x{kPoint, Vec3d(0.5)}, v{kVelocity, Vec3d(0.0)};
    for (const io::UpAxis up : {io::UpAxis::Z, io::UpAxis::Y}) {
        const fs::path p = tempFile("points.vdb");
        io::writeParticlesVdb(p, {x, v}, 0.05, up);
        std::vector<Vec3d> rawX, rawV, sceneX, sceneV;
        io::readPointsVdb(p, rawX, rawV); // as the application sees the file
        io::readPointsVdb(p, sceneX, sceneV, "", "v", up);
        ASSERT_EQ(rawX.size(), 2u);
        const size_t n = length(rawX[0] - Vec3d(0.5)) < 1e-6 ? 1 : 0; // the point order is the grid's
        const bool yUp = up == io::UpAxis::Y;
        expectNear(rawX[n], yUp ? kHoudiniPoint : kPoint, 1e-6, "raw position");
        expectNear(rawV[n], yUp ? kHoudiniVelocity : kVelocity, 1e-6, "raw velocity");
        expectNear(sceneX[n], kPoint, 1e-6, "scene position");
        expectNear(sceneV[n], kVelocity, 1e-6, "scene velocity");
        const io::VdbGridInfo info = io::describeVdb(p).at(0);
        EXPECT_EQ(info.upAxis, std::string(io::upAxisName(up)));
        EXPECT_TRUE(info.axisAligned);
    }
}

TEST(VdbPoints, ParticleAttributesRoundTripWithTheirTypes)
{
    const std::vector<Vec3d> x{Vec3d(0.1), Vec3d(0.5), Vec3d(0.9)}, v(3, Vec3d(0.0));
    const std::vector<int64_t> ids{7, 8, 12};
    const std::vector<float> age{0.0f, 0.25f, 1.5f}, speed{0.0f, 1.0f, 2.0f}, vorticity{3.0f, 4.0f, 5.0f};
    const std::vector<int32_t> fab{-1, 0, 2};
    io::ParticleAttributes a{x, v, ids, age, fab, speed, vorticity};
    const fs::path p = tempFile("attributes.vdb");
    io::writeParticlesVdb(p, a, 0.1);
    std::vector<Vec3d> readX, readV;
    io::readPointsVdb(p, readX, readV);
    const std::vector<double> readId = io::readPointsAttribute(p, "id"), readAge = io::readPointsAttribute(p, "age"),
                              readFab = io::readPointsAttribute(p, "fab"), readSpeed = io::readPointsAttribute(p, "speed"),
                              readVorticity = io::readPointsAttribute(p, "vorticity");
    ASSERT_EQ(readId.size(), 3u);
    for (size_t r = 0; r < 3; ++r) { // match by position: the grid orders points by voxel
        size_t n = 0;
        while (n < 3 && length(x[n] - readX[r]) > 1e-6) ++n;
        ASSERT_LT(n, 3u);
        EXPECT_EQ(readId[r], double(ids[n]));
        EXPECT_EQ(readAge[r], double(age[n]));
        EXPECT_EQ(readFab[r], double(fab[n]));
        EXPECT_EQ(readSpeed[r], double(speed[n]));
        EXPECT_EQ(readVorticity[r], double(vorticity[n]));
    }
    const auto& attributes = io::describeVdb(p).at(0).pointAttributes;
    const auto has = [&](const std::string& s) { return std::find(attributes.begin(), attributes.end(), s) != attributes.end(); };
    EXPECT_TRUE(has("id (int32)") && has("age (float)") && has("fab (int32)") && has("v (vec3s)")) << attributes.size();
    // Ids past 2^31 are written as int64, exactly.
    const std::vector<int64_t> wide{int64_t(1) << 40, 1, 2};
    a.id = wide;
    io::writeParticlesVdb(p, a, 0.1);
    const std::vector<double> readWide = io::readPointsAttribute(p, "id");
    EXPECT_NE(std::find(readWide.begin(), readWide.end(), double(int64_t(1) << 40)), readWide.end());
    const auto& wideAttributes = io::describeVdb(p).at(0).pointAttributes;
    EXPECT_NE(std::find(wideAttributes.begin(), wideAttributes.end(), "id (int64)"), wideAttributes.end());
    EXPECT_THROW(io::readPointsAttribute(p, "no_such"), InputError);
    // Views of the wrong size are a programming error, reported by name.
    const std::vector<float> shortAge{1.0f};
    a.age = shortAge;
    EXPECT_THROW(io::writeParticlesVdb(p, a, 0.1), std::invalid_argument);
}

namespace {

/// A narrow band of a sphere (centre c, radius r) at voxel h, with velocity field `field`.
struct SphereBand {
    double h = 0.02;
    Vec3d origin{0.01, 0.01, 0.01};
    std::vector<Vec3i> voxels;
    std::vector<float> phi;
    std::vector<Vec3f> velocity;
    SphereBand(const Vec3d& c, double r, const std::function<Vec3d(const Vec3d&)>& field)
    {
        for (int k = 0; k < 50; ++k)
            for (int j = 0; j < 50; ++j)
                for (int i = 0; i < 50; ++i) {
                    const Vec3d x = origin + Vec3d(i, j, k) * h;
                    const double d = length(x - c) - r;
                    if (std::abs(d) > 4 * h) continue;
                    voxels.push_back({i, j, k});
                    phi.push_back(float(d));
                    const Vec3d v = field(x);
                    velocity.push_back(Vec3f(float(v[0]), float(v[1]), float(v[2])));
                }
    }
};

Vec3d swirl(const Vec3d& x) { return {1.0 + x[1], 2.0 - x[0], 3.0 + 0.5 * x[2]}; }

} // namespace

TEST(Orientation, SurfaceLevelSetVelocityGridAndMeshTurnWithTheTarget)
{
    const Vec3d c(0.3, 0.6, 0.8);
    const double r = 0.15;
    const SphereBand band(c, r, swirl);
    for (const io::UpAxis up : {io::UpAxis::Z, io::UpAxis::Y}) {
        SCOPED_TRACE(std::string(io::upAxisName(up)));
        const fs::path p = tempFile("surface.vdb");
        const io::SurfaceMesh mesh = io::writeBandLevelSets(p, band.h, band.origin, band.voxels, {{"surface", &band.phi}},
                                                            true, {{"vel", &band.velocity}}, up);
        // vdb_print's transform: cubic voxels, index (0, 0, 0) at the turned origin.
        for (const io::VdbGridInfo& g : io::describeVdb(p)) {
            EXPECT_TRUE(g.axisAligned) << g.name;
            EXPECT_DOUBLE_EQ(g.voxelSize, band.h);
            expectNear(g.translation, io::toFile(up, band.origin), 1e-12, g.name);
            EXPECT_EQ(g.upAxis, std::string(io::upAxisName(up)));
        }
        // Raw: the sphere is centred at the turned centre; read with its up axis, at the centre.
        const auto raw = io::loadLevelSetVdb(p, "surface");
        const auto scene = io::loadLevelSetVdb(p, "surface", 0.0, up);
        const Vec3d top = c + Vec3d(0, 0, r); // the sphere's highest point
        EXPECT_NEAR(raw->signedDistance(io::toFile(up, top)), 0.0, 1e-3);
        EXPECT_LT(raw->signedDistance(io::toFile(up, c)), -2.5 * band.h); // inside (the band stops at 3 voxels)
        if (up == io::UpAxis::Y) {
            EXPECT_GT(raw->signedDistance(top), 0.1); // the file really is turned
        }
        EXPECT_NEAR(scene->signedDistance(top), 0.0, 1e-3);
        EXPECT_NEAR(scene->signedDistance(c + Vec3d(r, 0, 0)), 0.0, 1e-3);
        // The velocity grid: raw values are the turned velocity at the turned position.
        const VectorSamples rawVel = io::loadVectorGridVdb(p, "vel");
        const VectorSamples sceneVel = io::loadVectorGridVdb(p, "vel", up);
        for (const Vec3d& x : {top, c + Vec3d(-r, 0, 0), c + Vec3d(0, r, 0)}) {
            expectNear(rawVel.sample(io::toFile(up, x)), io::toFile(up, swirl(x)), 1e-5, "raw vel");
            expectNear(sceneVel.sample(x), swirl(x), 1e-5, "scene vel");
        }
        // The mesh comes back in scene coordinates with outward unit normals (the same either way).
        ASSERT_GT(mesh.vertices.size(), 100u);
        ASSERT_EQ(mesh.normals.size(), mesh.vertices.size());
        double worstRadius = 0.0, worstNormal = 1.0;
        for (size_t n = 0; n < mesh.vertices.size(); ++n) {
            const Vec3d radial = mesh.vertices[n] - c;
            worstRadius = std::max(worstRadius, std::abs(length(radial) - r));
            worstNormal = std::min(worstNormal, dot(mesh.normals[n], radial / length(radial)));
            EXPECT_NEAR(length(mesh.normals[n]), 1.0, 1e-9);
        }
        EXPECT_LT(worstRadius, 0.1 * band.h);
        EXPECT_GT(worstNormal, 0.99);
    }
}

TEST(Orientation, ObjIsYUpSoBlendersImporterAndHoudiniPutItWhereTheSceneHadIt)
{
    const std::vector<Vec3d> vertices{kPoint, kPoint + Vec3d(0.1, 0, 0), kPoint + Vec3d(0, 0.1, 0)};
    const std::vector<Vec3d> normals(3, Vec3d(0, 0, 1)); // facing up
    const std::vector<std::array<uint32_t, 3>> triangles{{0, 1, 2}};
    const fs::path p = tempFile("mesh.obj");
    io::writeObj(p, vertices, triangles, {}, normals, io::outputFrames(io::UpAxis::Z).obj);
    std::ifstream in(p);
    std::string line;
    std::vector<Vec3d> v, vn;
    std::string face;
    while (std::getline(in, line)) {
        std::istringstream s(line);
        std::string tag;
        s >> tag;
        Vec3d value;
        if (tag == "v" && s >> value[0] >> value[1] >> value[2]) v.push_back(value);
        if (tag == "vn" && s >> value[0] >> value[1] >> value[2]) vn.push_back(value);
        if (tag == "f") face = line;
    }
    ASSERT_EQ(v.size(), 3u);
    ASSERT_EQ(vn.size(), 3u);
    EXPECT_EQ(face, "f 1//1 2//2 3//3");
    expectNear(v[0], kHoudiniPoint, 1e-6, "Houdini reads the OBJ as is: y-up");
    expectNear(vn[0], Vec3d(0, 1, 0), 1e-6, "an upward normal points along file y");
    expectNear(blenderObjImport(v[0]), kPoint, 1e-6, "Blender's importer turns it back upright");
    expectNear(blenderObjImport(vn[0]), Vec3d(0, 0, 1), 1e-6, "Blender normal");
    // Read as an input with its up axis, it is the scene's mesh again.
    const io::TriangleMesh back = io::readObj(p, io::UpAxis::Y);
    expectNear(back.vertices[0], kPoint, 1e-6, "readObj");
    EXPECT_THROW(io::writeObj(p, vertices, triangles, {}, {Vec3d(0, 0, 1)}), std::invalid_argument);
}

TEST(Orientation, PlyFollowsTheTargetAndCarriesTheParticleAttributes)
{
    const std::vector<Vec3d> x{kPoint}, v{kVelocity};
    const std::vector<int64_t> ids{42};
    const std::vector<float> age{0.5f}, speed{float(length(kVelocity))}, vorticity{2.0f};
    const std::vector<int32_t> fab{1};
    const io::ParticleAttributes a{x, v, ids, age, fab, speed, vorticity};
    for (const io::UpAxis up : {io::UpAxis::Z, io::UpAxis::Y}) {
        const fs::path p = tempFile("particles.ply");
        io::writeParticlesPly(p, a, io::outputFrames(up).ply);
        std::vector<Vec3d> rawX, rawV, sceneX, sceneV;
        io::readParticlesPly(p, rawX, rawV);
        io::readParticlesPly(p, sceneX, sceneV, up);
        const bool yUp = up == io::UpAxis::Y;
        expectNear(rawX[0], yUp ? kHoudiniPoint : kPoint, 1e-6, "raw position");
        expectNear(rawV[0], yUp ? kHoudiniVelocity : kVelocity, 1e-6, "raw velocity");
        expectNear(sceneX[0], kPoint, 1e-6, "scene position");
        expectNear(sceneV[0], kVelocity, 1e-6, "scene velocity");
        // The header lists the attributes with PLY types; the row holds their values.
        std::ifstream in(p, std::ios::binary);
        std::string header, line;
        while (std::getline(in, line) && line != "end_header") header += line + "\n";
        for (const char* property : {"property float vx", "property int id", "property float age", "property int fab",
                                     "property float speed", "property float vorticity"})
            EXPECT_NE(header.find(property), std::string::npos) << property;
        float floats[6];
        int32_t id = 0, fabIndex = 0;
        float ageRead = 0, speedRead = 0, vorticityRead = 0;
        in.read(reinterpret_cast<char*>(floats), sizeof floats);
        in.read(reinterpret_cast<char*>(&id), 4);
        in.read(reinterpret_cast<char*>(&ageRead), 4);
        in.read(reinterpret_cast<char*>(&fabIndex), 4);
        in.read(reinterpret_cast<char*>(&speedRead), 4);
        in.read(reinterpret_cast<char*>(&vorticityRead), 4);
        ASSERT_TRUE(in);
        EXPECT_EQ(id, 42);
        EXPECT_EQ(ageRead, 0.5f);
        EXPECT_EQ(fabIndex, 1);
        EXPECT_EQ(speedRead, speed[0]);
        EXPECT_EQ(vorticityRead, 2.0f);
        EXPECT_EQ(in.peek(), std::char_traits<char>::eof()); // nothing else in the row
    }
}

TEST(Orientation, FabShapesAndVectorGridsTurnAndReadBackAsTheScene)
{
    const ShapePtr sphere = makeSphere({0.3, 0.6, 0.8}, 0.15);
    const Aabb box{Vec3d(0.1, 0.4, 0.6), Vec3d(0.5, 0.8, 1.0)};
    const fs::path p = tempFile("fabs.vdb");
    io::writeLevelSetsVdb(p, {{"boat", sphere.get(), box}}, 0.02, io::UpAxis::Y);
    const auto raw = io::loadLevelSetVdb(p, "boat"), scene = io::loadLevelSetVdb(p, "boat", 0.0, io::UpAxis::Y);
    for (const Vec3d& x : {Vec3d(0.3, 0.6, 0.95), Vec3d(0.42, 0.6, 0.8), Vec3d(0.3, 0.5, 0.8)}) {
        EXPECT_NEAR(scene->signedDistance(x), sphere->signedDistance(x), 2e-3);
        EXPECT_NEAR(raw->signedDistance(io::toFile(io::UpAxis::Y, x)), sphere->signedDistance(x), 2e-3);
    }
    // A velocity volume exported y-up (centred and staggered) reads in as the scene's field.
    for (const bool staggered : {false, true}) {
        const fs::path v = tempFile("vel.vdb");
        io::writeVectorGridVdb(v, swirl, box, 0.02, "vel", staggered, io::UpAxis::Y);
        const VectorSamples s = io::loadVectorGridVdb(v, "vel", io::UpAxis::Y);
        for (const Vec3d& x : {Vec3d(0.3, 0.6, 0.8), Vec3d(0.2, 0.7, 0.9)})
            expectNear(s.sample(x), swirl(x), 1e-5, staggered ? "staggered" : "centred");
        const VectorSamples rawField = io::loadVectorGridVdb(v, "vel");
        expectNear(rawField.sample(io::toFile(io::UpAxis::Y, Vec3d(0.3, 0.6, 0.8))),
                   io::toFile(io::UpAxis::Y, swirl({0.3, 0.6, 0.8})), 1e-5, "raw");
    }
}
