/// @brief File formats: OBJ errors carry line numbers, VDB level sets round-trip, atomic writes
/// leave nothing behind on failure.
#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"
#include "fabsim/io/MeshIo.h"
#include "fabsim/io/Ply.h"
#include "fabsim/io/Vdb.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <fstream>

using namespace fabsim;
namespace fs = std::filesystem;

namespace {
fs::path tempFile(const std::string& name) { return fs::temp_directory_path() / ("fabsim_io_" + name); }
} // namespace

TEST(MeshIo, BadObjLinesAreReportedWithTheirLineNumber)
{
    const fs::path p = tempFile("bad.obj");
    std::ofstream(p) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n";
    try {
        io::readObj(p);
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.obj:4"), std::string::npos) << e.what();
    }
    std::ofstream(p) << "# nothing\n";
    EXPECT_THROW(io::readObj(p), InputError);
    EXPECT_THROW(io::readObj(tempFile("missing.obj")), InputError);
}

TEST(MeshIo, ClosedMeshBecomesASignedDistance)
{
    const io::TriangleMesh mesh = io::readObj(fs::path(FABSIM_SOURCE_DIR) / "examples/meshes/paddle.obj");
    const auto sdf = io::meshToSdf(mesh.vertices, mesh.triangles, 0.01, "paddle");
    EXPECT_LT(sdf->signedDistance({0, 0, 0}), -0.015);            // inside the 4 cm thick board
    EXPECT_NEAR(sdf->signedDistance({0.05, 0, 0}), 0.03, 0.005);   // 3 cm in front: inside the 4-voxel band
    EXPECT_NEAR(sdf->signedDistance({0, 0, 0.27}), 0.02, 0.005);   // 2 cm above it
    EXPECT_GT(sdf->signedDistance({0.3, 0, 0}), 0.04);             // beyond the band: positive, a lower bound
}

TEST(Vdb, LevelSetRoundTripsThroughAFile)
{
    const fs::path p = tempFile("sphere.vdb");
    const ShapePtr sphere = makeSphere({0.5, 0.5, 0.5}, 0.3);
    io::writeLevelSetVdb(p, *sphere, {Vec3d(0.1), Vec3d(0.9)}, 0.02, "sphere");
    const auto sdf = io::loadLevelSetVdb(p);
    for (const Vec3d& x : {Vec3d(0.5, 0.5, 0.81), Vec3d(0.5, 0.5, 0.5), Vec3d(0.2, 0.5, 0.5)}) {
        const double d = sphere->signedDistance(x);
        if (std::abs(d) < 0.05) {
            EXPECT_NEAR(sdf->signedDistance(x), d, 0.005) << x[2];
        } else {
            EXPECT_EQ(sdf->signedDistance(x) < 0, d < 0);
        }
    }
    EXPECT_THROW(io::loadLevelSetVdb(p, "no_such_grid"), InputError);
    std::ofstream(tempFile("garbage.vdb")) << "not a vdb";
    EXPECT_THROW(io::loadLevelSetVdb(tempFile("garbage.vdb")), InputError);
}

TEST(Vdb, ALevelSetSampledInTilesIsTheOneOfEveryVoxelQueried)
{
    // writeLevelSetVdb bounds tiles of 4^3 voxels by one query at their centre and queries the
    // voxels of the rest only. Read back, every voxel of the box must be the shape's own value
    // where it lies within the band (3 voxels) and carry its sign beyond: for a cube turned about
    // (1, 2, 3) with a spherical bite, in a box that cuts through it (its inside reaches the
    // box's faces), for fewer than a third of the queries of every voxel; and for a sea (a half-space,
    // slightly tilted) in a thin box, as an ocean FAB in a 2D-like window is written; and a
    // sphere written y-up at negative coordinates.
    struct Counted final : Shape {
        ShapePtr inner;
        mutable std::atomic<size_t> queries{0};
        double signedDistance(const Vec3d& x) const override
        {
            queries.fetch_add(1, std::memory_order_relaxed);
            return inner->signedDistance(x);
        }
        Aabb bounds() const override { return inner->bounds(); }
    };
    Counted shape;
    const Mat3d r = Quat::fromAxisAngle(normalized(Vec3d(1, 2, 3)), 37 * kPi / 180).toMatrix();
    const ShapePtr local = makeDifference(makeBox(Vec3d(-0.3), Vec3d(0.3)), makeSphere({0.3, 0.3, 0.3}, 0.2));
    struct Turned final : Shape {
        ShapePtr local;
        Mat3d r;
        double signedDistance(const Vec3d& x) const override { return local->signedDistance(r.transposed() * (x - Vec3d(0.5))); }
        Aabb bounds() const override { return {Vec3d(0.0), Vec3d(1.0)}; }
    };
    auto turned = std::make_shared<Turned>();
    turned->local = local;
    turned->r = r;
    shape.inner = turned;
    const double h = 1.0 / 128;
    const Aabb box{Vec3d(0.1), Vec3d(0.7, 0.75, 0.8)};
    const fs::path p = tempFile("tiles.vdb");
    io::writeLevelSetVdb(p, shape, box, h, "cube");
    const ShapePtr sea = makeHalfSpace({0, 0, 0}, normalized(Vec3d(0.02, 0.01, 1.0)));
    const auto compare = [&](const Shape& truth, const Aabb& box, double h, size_t& voxels, size_t& inBand, size_t& differing,
                             size_t& wrongSign, io::UpAxis up = io::UpAxis::Z) {
        const auto sdf = io::loadLevelSetVdb(p, "", 0.0, up);
        for (int k = int(std::floor(box.min[2] / h)); k <= int(std::ceil(box.max[2] / h)); ++k)
            for (int j = int(std::floor(box.min[1] / h)); j <= int(std::ceil(box.max[1] / h)); ++j)
                for (int i = int(std::floor(box.min[0] / h)); i <= int(std::ceil(box.max[0] / h)); ++i) {
                    ++voxels;
                    const Vec3d x = Vec3d(i, j, k) * h;
                    const float exact = float(truth.signedDistance(x)), read = float(sdf->signedDistance(x));
                    if (std::abs(exact) < float(3 * h)) {
                        ++inBand;
                        differing += read != exact;
                    } else if (std::abs(exact) < float(5 * h) || &truth != sea.get()) {
                        // The sea's far voxels lie outside what loadLevelSetVdb reads back (the
                        // active voxels' box and 2 voxels): their signs are not seen here.
                        wrongSign += (read < 0.0f) != (exact < 0.0f);
                    }
                }
    };
    size_t voxels = 0, inBand = 0, differing = 0, wrongSign = 0;
    compare(*turned, box, h, voxels, inBand, differing, wrongSign);
    std::printf("  %zu voxels, %zu in the band, %zu queries\n", voxels, inBand, shape.queries.load());
    EXPECT_GT(inBand, 10000u);
    EXPECT_EQ(differing, 0u);
    EXPECT_EQ(wrongSign, 0u);
    // The writer samples the box widened to whole leaves of 8^3 voxels.
    size_t sampled = 1;
    for (int a = 0; a < 3; ++a) {
        const int first = int(std::floor(box.min[a] / h)) / 8 * 8, last = (int(std::ceil(box.max[a] / h)) / 8 + 1) * 8;
        sampled *= size_t(last - first);
    }
    EXPECT_LT(3 * shape.queries.load(), sampled);

    const double seaVoxel = 1.0 / 32;
    const Aabb thin{{0.0, 0.0, -0.5}, {2.0, 0.25, 0.5}};
    io::writeLevelSetVdb(p, *sea, thin, seaVoxel, "sea");
    size_t seaVoxels = 0, seaBand = 0, seaDiffering = 0, seaWrongSign = 0;
    compare(*sea, thin, seaVoxel, seaVoxels, seaBand, seaDiffering, seaWrongSign);
    std::printf("  sea: %zu voxels, %zu in the band, %zu of the rest with the wrong sign\n", seaVoxels, seaBand, seaWrongSign);
    EXPECT_GT(seaBand, 1000u);
    EXPECT_EQ(seaDiffering, 0u);
    EXPECT_EQ(seaWrongSign, 0u);

    // A sphere at negative coordinates in a box much larger than its bounds (most tiles are
    // bounded by the distance to them, without a query), written y-up (the leaves are whole in
    // the file's frame, whose z is the scene's -y).
    Counted ball;
    ball.inner = makeSphere({-0.4, -0.3, -0.2}, 0.15);
    const Aabb wide{{-0.8, -0.7, -0.6}, {0.1, 0.2, 0.3}};
    io::writeLevelSetVdb(p, ball, wide, 1.0 / 64, "ball", io::UpAxis::Y);
    size_t ballVoxels = 0, ballBand = 0, ballDiffering = 0, ballWrongSign = 0;
    compare(*ball.inner, wide, 1.0 / 64, ballVoxels, ballBand, ballDiffering, ballWrongSign, io::UpAxis::Y);
    std::printf("  ball, y-up: %zu voxels, %zu in the band, %zu queries\n", ballVoxels, ballBand, ball.queries.load());
    EXPECT_GT(ballBand, 3000u);
    EXPECT_EQ(ballDiffering, 0u);
    EXPECT_EQ(ballWrongSign, 0u);
    EXPECT_LT(10 * ball.queries.load(), ballVoxels);
}

TEST(AtomicFile, FailedWritesLeaveNeitherTargetNorTemporary)
{
    const fs::path dir = tempFile("atomic");
    fs::remove_all(dir);
    fs::create_directories(dir);
    EXPECT_THROW(io::writeFileAtomically(dir / "out.txt", [](std::ostream& out) {
                     out << "half";
                     throw IoError("simulated failure");
                 }),
                 IoError);
    EXPECT_TRUE(fs::is_empty(dir));
    io::writeFileAtomically(dir / "out.txt", [](std::ostream& out) { out << "whole"; });
    std::ifstream in(dir / "out.txt");
    std::string s;
    in >> s;
    EXPECT_EQ(s, "whole");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, AFrameBatchAppearsWholeOnCommitAndLeavesNothingWhenAbandoned)
{
    const fs::path dir = tempFile("batch");
    fs::remove_all(dir);
    fs::create_directories(dir);
    const auto writeText = [](const fs::path& p, const char* text) {
        io::writeFileAtomically(p, [&](std::ostream& out) { out << text; });
    };
    {
        io::FileBatch batch;
        writeText(batch.stage(dir / "a.0001.txt"), "a");
        writeText(batch.stage(dir / "b.0001.txt"), "b");
        EXPECT_FALSE(fs::exists(dir / "a.0001.txt")); // staged files are hidden until the commit
        // Abandoned (an error or an abort in the middle of a frame): nothing stays.
    }
    EXPECT_TRUE(fs::is_empty(dir));
    {
        io::FileBatch batch;
        const fs::path staged = batch.stage(dir / "a.0002.txt");
        EXPECT_TRUE(io::isTemporaryName(staged.filename().string()));
        writeText(staged, "a");
        batch.stage(dir / "b.0002.txt"); // never written: the commit refuses, naming the file
        try {
            batch.commit();
            ADD_FAILURE() << "a batch with a missing file committed";
        } catch (const IoError& e) {
            EXPECT_NE(std::string(e.what()).find("b.0002.txt"), std::string::npos) << e.what();
        }
    }
    EXPECT_TRUE(fs::is_empty(dir));
    {
        io::FileBatch batch;
        writeText(batch.stage(dir / "a.0003.txt"), "a");
        writeText(batch.stage(dir / "b.0003.txt"), "b");
        batch.commit();
    }
    EXPECT_TRUE(fs::exists(dir / "a.0003.txt"));
    EXPECT_TRUE(fs::exists(dir / "b.0003.txt"));
    EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 2);
    EXPECT_FALSE(io::isTemporaryName("a.0003.txt"));
    EXPECT_FALSE(io::isTemporaryName(".hidden_notes"));
}

TEST(Ply, TheSmallestAsciiFileIsReadAndOneByteLessIsRefused)
{
    // The row count the header declares is checked against the bytes after it (a digit and a
    // separator per value, the last value of the file needing none): one vertex of single
    // digits without a final newline is whole; a byte less is cut short.
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "fabsim_ply_smallest";
    std::filesystem::create_directories(dir);
    const std::string header = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                               "property float z\nproperty float vx\nproperty float vy\nproperty float vz\nend_header\n";
    std::ofstream(dir / "whole.ply", std::ios::binary) << header << "1 2 3 4 5 6";
    std::ofstream(dir / "short.ply", std::ios::binary) << header << "1 2 3 4 56";
    std::vector<Vec3d> x, v;
    io::readParticlesPly(dir / "whole.ply", x, v);
    ASSERT_EQ(x.size(), 1u);
    EXPECT_EQ(x[0], Vec3d(1, 2, 3));
    EXPECT_EQ(v[0], Vec3d(4, 5, 6));
    try {
        io::readParticlesPly(dir / "short.ply", x, v);
        ADD_FAILURE() << "a file a byte short of its one vertex was read";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("the header declares 1 vertices, but the 10 bytes after it"), std::string::npos) << e.what();
    }
}
