/// @brief `fabsim ocean SCENE --out DIR`: the procedural far-field surface of the scene's ocean
/// per frame, for compositing with a run's surfaces and for looking at the ocean before
/// simulating (docs/ocean.md).
///
/// DIR/ocean/ocean.NNNN.obj is a height-field mesh over the ocean's `surface` extent (vertex
/// heights on the procedural surface, every wave including those the band limit leaves out of
/// the simulation), DIR/ocean/ocean.NNNN.vdb the level set `surface` of the same ocean, both in
/// the frames `fabsim run` writes its surfaces in (output.up_axis; OBJ always y-up). A frame's
/// two files appear together (io::FileBatch); Ctrl-C stops after the frame being written (130).
#include "Commands.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"
#include "fabsim/io/MeshIo.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/ocean/WaveFab.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <unistd.h>

namespace fabsim::cli {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> gOceanStop{false};

extern "C" void onOceanSignal(int sig)
{
    if (gOceanStop.exchange(true)) { // the second: stop now (a staged frame's temporaries stay hidden)
        std::signal(sig, SIG_DFL);
        std::raise(sig);
    }
}

/// The ocean's frame files already in `folder` (ocean.NNNN.obj / .vdb).
std::vector<fs::path> oceanFrames(const fs::path& folder)
{
    std::vector<fs::path> found;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        const std::string ext = e.path().extension().string();
        if (name.rfind("ocean.", 0) == 0 && (ext == ".obj" || ext == ".vdb")) found.push_back(e.path());
    }
    return found;
}

/// Height-field mesh of the surface over the extent: one vertex per voxel corner, quads.
void writeSurfaceMesh(const fs::path& path, const ocean::OceanMap& map, const Aabb& extent, double voxel, double t,
                      io::UpAxis up)
{
    const int nx = std::max(1, int(std::lround((extent.max[0] - extent.min[0]) / voxel)));
    const int ny = std::max(1, int(std::lround((extent.max[1] - extent.min[1]) / voxel)));
    const double hx = (extent.max[0] - extent.min[0]) / nx, hy = (extent.max[1] - extent.min[1]) / ny;
    std::vector<Vec3d> vertices(size_t(nx + 1) * size_t(ny + 1)), normals(vertices.size());
    const auto index = [&](int i, int j) { return uint32_t(size_t(j) * size_t(nx + 1) + size_t(i)); };
    tbb::parallel_for(0, ny + 1, [&](int j) {
        for (int i = 0; i <= nx; ++i) {
            const double x = extent.min[0] + i * hx, y = extent.min[1] + j * hy;
            vertices[index(i, j)] = {x, y, map.surfaceHeight(x, y, t)};
        }
    });
    tbb::parallel_for(0, ny + 1, [&](int j) {
        for (int i = 0; i <= nx; ++i) {
            const int i0 = std::max(i - 1, 0), i1 = std::min(i + 1, nx), j0 = std::max(j - 1, 0), j1 = std::min(j + 1, ny);
            const double dzdx = (vertices[index(i1, j)][2] - vertices[index(i0, j)][2]) / ((i1 - i0) * hx);
            const double dzdy = (vertices[index(i, j1)][2] - vertices[index(i, j0)][2]) / ((j1 - j0) * hy);
            normals[index(i, j)] = normalized(Vec3d(-dzdx, -dzdy, 1.0));
        }
    });
    std::vector<std::array<uint32_t, 4>> quads;
    quads.reserve(size_t(nx) * size_t(ny));
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) quads.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)});
    io::writeObj(path, vertices, {}, quads, normals, up);
}

} // namespace

int oceanCommand(const OceanArgs& args)
{
    const scene::Scene s = loadAndCheckScene(args.scene, args.check, args.frames, true); // no simulation: no memory estimate
    if (s.oceans.list.empty())
        throw InputError(args.scene, "has no \"oceans\"; `fabsim ocean` writes the surface of a scene's ocean "
                                     "(docs/ocean.md shows how to add one)");
    const scene::OceanDefinition& def =
        args.ocean.empty() ? s.oceans.list.front() : s.oceans.find(args.ocean, "--ocean");
    const int frames = args.frames >= 0 ? args.frames : s.frames;
    if (!args.quiet)
        if (const std::string tiles = scene::describeTiles(def); !tiles.empty())
            std::fprintf(stderr, "fabsim ocean: \"%s\": %s (spectrum.tiles)\n", def.name.c_str(), tiles.c_str());
    const fs::path dir = fs::path(args.out) / "ocean";
    io::ensureDirectory(dir);
    const std::vector<fs::path> earlier = oceanFrames(dir);
    if (!earlier.empty()) {
        if (!args.overwrite)
            throw InputError("--out", dir.string() + " already holds " + std::to_string(earlier.size()) +
                                          " ocean frame file(s) of an earlier run; add --overwrite to replace them, or "
                                          "choose another folder");
        for (const fs::path& p : earlier) fs::remove(p);
    }
    // Temporaries of a run killed mid-frame (never a frame's files: those appear together).
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec))
        if (e.is_regular_file() && io::isTemporaryName(e.path().filename().string())) fs::remove(e.path(), ec);
    // Ctrl-C (or SIGTERM) stops after the frame being written; a second one at once.
    gOceanStop = false;
    std::signal(SIGINT, onOceanSignal);
    std::signal(SIGTERM, onOceanSignal);
    const io::OutputFrames files = io::outputFrames(s.output.upAxis); // as `fabsim run` writes its surfaces
    const ShapePtr water = makeHalfSpace({0, 0, 0}, {0, 0, 1});
    const bool progress = !args.quiet && isatty(STDERR_FILENO);
    const auto start = std::chrono::steady_clock::now();
    int written = 0;
    for (int frame = 0; frame <= frames && !gOceanStop; ++frame) {
        const double t = frame / s.params.frameRate;
        char name[32];
        std::snprintf(name, sizeof name, "ocean.%04d", frame);
        // The OBJ and the VDB of a frame appear together or not at all.
        io::FileBatch batch;
        try {
            writeSurfaceMesh(batch.stage(dir / (std::string(name) + ".obj")), *def.farField, def.surfaceExtent,
                             def.surfaceVoxel, t, files.obj);
            const ocean::DeformedShape surface(def.farField, water, t);
            io::writeLevelSetVdb(batch.stage(dir / (std::string(name) + ".vdb")), surface, def.surfaceExtent,
                                 def.surfaceVoxel, "surface", files.vdb);
        } catch (const IoError& e) {
            throw IoError(batch.withTargetNames(e.what()));
        }
        batch.commit();
        ++written;
        if (progress) std::fprintf(stderr, "\rfabsim ocean: frame %d/%d (t = %.3f s)\033[K", frame, frames, t);
    }
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (progress) std::fprintf(stderr, "\n");
    std::printf("fabsim: ocean \"%s\": %d frame(s) in %.1f s%s: %s/ocean.####.obj, %s/ocean.####.vdb (level set "
                "\"surface\")\n",
                def.name.c_str(), written, seconds, gOceanStop ? ", interrupted (every frame written is whole)" : "",
                dir.string().c_str(), dir.string().c_str());
    return gOceanStop ? 130 : 0;
}

} // namespace fabsim::cli
