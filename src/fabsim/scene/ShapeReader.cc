/// @brief Shape parsing: {"type": "box" | "sphere" | "half_space" | "union" | "intersection" |
/// "difference" | "offset" | "mesh" | "level_set", ...}, and FAB level-set sequences.
#include "fabsim/scene/ShapeReader.h"

#include "fabsim/io/MeshIo.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/scene/FrameFiles.h"

#include <cmath>
#include <cstdio>

namespace fabsim::scene {

namespace {

enum class ShapeType { Box, Sphere, HalfSpace, Union, Intersection, Difference, Offset, Mesh, LevelSet };

std::vector<ShapePtr> readChildren(JsonObject& object, const std::filesystem::path& baseDir, double voxelSize,
                                   size_t minCount, io::UpAxis up, std::vector<std::string>& warnings)
{
    std::vector<JsonObject> children = object.objects("shapes", true);
    if (children.size() < minCount)
        throw InputError(object.childPath("shapes"), "needs at least " + std::to_string(minCount) + " shapes, got " +
                                                         std::to_string(children.size()));
    std::vector<ShapePtr> shapes;
    for (JsonObject& c : children) shapes.push_back(readShape(c, baseDir, voxelSize, up, warnings));
    return shapes;
}

/// A mesh's level set is sampled over its box at `voxel` (the interior filled): refuse a voxel
/// so fine that the grid would not fit (it hung, filling memory, at 1e-4 m for a 0.3 m mesh),
/// naming the key that sets it and the voxel that would.
void checkMeshVoxels(const io::TriangleMesh& mesh, double voxel, const std::string& key)
{
    if (mesh.vertices.empty()) return;
    Vec3d lo = mesh.vertices.front(), hi = lo;
    for (const Vec3d& v : mesh.vertices) lo = cwiseMin(lo, v), hi = cwiseMax(hi, v);
    constexpr double kMaxVoxels = double(1 << 28); // 1 GiB of float distances
    const auto count = [&](double h) {
        double n = 1.0;
        for (int a = 0; a < 3; ++a) n *= (hi[a] - lo[a]) / h + 8.0; // the band's padding
        return n;
    };
    const double voxels = count(voxel);
    if (voxels <= kMaxVoxels) return;
    double side = std::cbrt(voxels / kMaxVoxels) * voxel; // a voxel that fits, the padding included
    while (count(side) > kMaxVoxels) side *= 1.01;
    char text[256];
    std::snprintf(text, sizeof text,
                  "%.3g m voxels make a grid of %.3g voxels over the mesh's %.3g x %.3g x %.3g m box (at most %.3g); "
                  "give a voxel_size of at least %.3g m (the default is half a cell)",
                  voxel, voxels, hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], kMaxVoxels, side);
    throw InputError(key, text);
}

/// What a mesh that is not closed does to its level set, and the fixes (both warnings end with it).
constexpr const char* kCloseTheMesh =
    "flood-filling the level set's signs, which leaks through holes; close the mesh (Houdini: PolyFill or PolyCap; Blender: "
    "Select All by Trait > Non Manifold, then Fill)";

/// A mesh that is not closed has no inside of its own: OpenVDB's conversion decides one by
/// flood-filling the signs from outside, which leaks through a hole (the solid may come out
/// hollow, or fill its box). Named with an edge to find the hole by, and the usual fixes.
void warnOfOpenEdges(const io::TriangleMesh& mesh, const std::string& where, std::vector<std::string>& warnings)
{
    const io::MeshEdges e = io::meshEdges(mesh);
    if (e.open == 0 && e.nonManifold == 0) return;
    std::string text = where + " is not a closed surface:";
    if (e.open > 0)
        text += " " + std::to_string(e.open) + " edge(s) border one face only (e.g. between vertices " +
                std::to_string(e.firstOpen[0] + 1) + " and " + std::to_string(e.firstOpen[1] + 1) + ", 1-based)";
    if (e.nonManifold > 0)
        text += std::string(e.open > 0 ? ";" : "") + " " + std::to_string(e.nonManifold) + " edge(s) are shared by more than two faces";
    text += std::string(". Its inside is guessed by ") + kCloseTheMesh;
    warnings.push_back(text);
}

} // namespace

io::UpAxis readUpAxis(JsonObject& o, io::UpAxis fallback)
{
    const std::string name = o.string("up_axis", std::string(io::upAxisName(fallback)));
    const std::optional<io::UpAxis> up = io::parseUpAxis(name);
    if (!up)
        throw InputError(o.childPath("up_axis"), "unknown value \"" + name + "\"; use \"z\" (z-up files: Blender, "
                                                 "fabsim) or \"y\" (y-up files: Houdini, Maya)");
    return *up;
}

ShapePtr readShape(JsonObject& o, const std::filesystem::path& baseDir, double voxelSize, io::UpAxis up,
                   std::vector<std::string>& warnings)
{
    if (!o.has("type"))
        throw InputError(o.childPath("type"), "required; one of \"box\", \"sphere\", \"half_space\", \"union\", "
                                              "\"intersection\", \"difference\", \"offset\", \"mesh\", \"level_set\"");
    const ShapeType type = o.enumeration<ShapeType>(
        "type", ShapeType::Box,
        {{"box", ShapeType::Box}, {"sphere", ShapeType::Sphere}, {"half_space", ShapeType::HalfSpace},
         {"union", ShapeType::Union}, {"intersection", ShapeType::Intersection}, {"difference", ShapeType::Difference},
         {"offset", ShapeType::Offset}, {"mesh", ShapeType::Mesh}, {"level_set", ShapeType::LevelSet}});
    ShapePtr shape;
    switch (type) {
    case ShapeType::Box: {
        const Vec3d lo = o.requiredVec3("min"), hi = o.requiredVec3("max");
        for (int a = 0; a < 3; ++a)
            if (hi[a] <= lo[a])
                throw InputError(o.childPath("max"), "must exceed min on every axis (axis " + std::to_string(a) +
                                                         ": min " + std::to_string(lo[a]) + ", max " + std::to_string(hi[a]) + ")");
        shape = makeBox(lo, hi);
        break;
    }
    case ShapeType::Sphere:
        shape = makeSphere(o.requiredVec3("center"), o.requiredNumber("radius", Range::positive()));
        break;
    case ShapeType::HalfSpace: {
        const Vec3d point = o.requiredVec3("point"), normal = o.requiredVec3("normal");
        if (length(normal) == 0.0) throw InputError(o.childPath("normal"), "must not be zero; it points out of the half-space");
        shape = makeHalfSpace(point, normal);
        break;
    }
    case ShapeType::Union: shape = makeUnion(readChildren(o, baseDir, voxelSize, 1, up, warnings)); break;
    case ShapeType::Intersection: shape = makeIntersection(readChildren(o, baseDir, voxelSize, 1, up, warnings)); break;
    case ShapeType::Difference: {
        std::vector<ShapePtr> s = readChildren(o, baseDir, voxelSize, 2, up, warnings);
        if (s.size() != 2) throw InputError(o.childPath("shapes"), "difference takes exactly 2 shapes [a, b] (a minus b)");
        shape = makeDifference(s[0], s[1]);
        break;
    }
    case ShapeType::Offset: {
        JsonObject inner = o.object("shape", true);
        const ShapePtr base = readShape(inner, baseDir, voxelSize, up, warnings);
        shape = makeOffset(base, o.requiredNumber("distance"));
        break;
    }
    case ShapeType::Mesh: {
        const std::filesystem::path path = o.requiredFile("file", baseDir);
        const double h = o.number("voxel_size", voxelSize, Range::positive());
        const io::UpAxis fileUp = readUpAxis(o, up);
        try {
            const io::TriangleMesh mesh = io::readObj(path, fileUp);
            checkMeshVoxels(mesh, h, o.childPath("voxel_size"));
            warnOfOpenEdges(mesh, o.childPath("file") + ": " + path.string(), warnings);
            shape = io::meshToSdf(mesh.vertices, mesh.triangles, h, path.string());
        } catch (const InputError& e) {
            if (e.path() == o.childPath("voxel_size")) throw;
            throw InputError(o.childPath("file"), e.what());
        }
        break;
    }
    case ShapeType::LevelSet: {
        const std::filesystem::path file = o.requiredFile("file", baseDir);
        const std::string grid = o.string("grid", "");
        const io::UpAxis fileUp = readUpAxis(o, up);
        try {
            shape = io::loadLevelSetVdb(file, grid, 0.0, fileUp);
        } catch (const InputError& e) {
            throw InputError(o.childPath("file"), e.what());
        }
        break;
    }
    }
    o.finish();
    if (shape->bounds().isEmpty()) throw InputError(o.path(), "the shape is empty (it contains no points)");
    return shape;
}

bool isShapeSequence(const JsonObject& object)
{
    if (!object.has("type") || !object.raw("type").is_string()) return false;
    const std::string type = object.raw("type").get<std::string>();
    return type == "level_set_sequence" || type == "mesh_sequence";
}

fab::FabShapePtr readShapeSequence(JsonObject& o, const std::filesystem::path& baseDir, double dx, io::UpAxis up,
                                   std::vector<std::string>& warnings)
{
    const bool meshes = o.requiredString("type") == "mesh_sequence";
    const FrameFiles frames = readFrameFiles(o, baseDir);
    fab::ShapeSequenceSettings settings;
    settings.fps = frames.fps;
    settings.startTime = frames.startTime;
    settings.frameCount = int(frames.files.size());
    settings.source = frames.jsonPath;
    settings.method = o.enumeration<fab::SubframeMethod>(
        "subframe", fab::SubframeMethod::Hybrid,
        {{"hybrid", fab::SubframeMethod::Hybrid}, {"advect", fab::SubframeMethod::FullAdvection}});
    settings.downsample = o.integer("downsample", 2, Range::closed(1, 8));
    settings.activeWidth = 4.0 * dx;
    const std::string grid = meshes ? "" : o.string("grid", "");
    const double voxel = meshes ? o.number("voxel_size", 0.5 * dx, Range::positive()) : 0.0;
    const io::UpAxis fileUp = readUpAxis(o, up);
    o.finish();

    // The band must hold distances across the interpolation's active width plus a frame's motion.
    fab::FrameLoader loader = [frames, grid, dx, meshes, voxel, fileUp](int index) -> std::shared_ptr<const SampledSdf> {
        const std::filesystem::path& file = frames.files[size_t(index)];
        try {
            if (!meshes) return io::loadLevelSetVdb(file, grid, 6.0 * dx, fileUp);
            const io::TriangleMesh mesh = io::readObj(file, fileUp);
            checkMeshVoxels(mesh, voxel, file.string() + " (voxel_size)");
            return io::meshToSdf(mesh.vertices, mesh.triangles, voxel, file.string(), 6.0 * dx);
        } catch (const InputError& e) {
            throw InputError(frames.jsonPath, e.what());
        }
    };
    // Every frame checked now: a broken frame found when the simulation reaches it would stop
    // the run after frames were written. The first frame is loaded by the sequence below.
    std::vector<std::string> open;
    double firstVoxel = 0.0;
    for (size_t n = 0; n < frames.files.size(); ++n) {
        const std::filesystem::path& file = frames.files[n];
        try {
            if (!meshes) {
                const double voxel = io::checkLevelSetVdb(file, grid);
                if (n == 0) firstVoxel = voxel;
                else if (std::abs(voxel - firstVoxel) > 1e-6 * firstVoxel)
                    throw InputError(file.string(), "has voxel size " + std::to_string(voxel) + " m but the first frame " +
                                                        std::to_string(firstVoxel) +
                                                        " m; export every frame of the sequence at the same voxel size");
                continue;
            }
            const io::TriangleMesh mesh = io::readObj(file, fileUp);
            checkMeshVoxels(mesh, voxel, file.string() + " (voxel_size)");
            if (const io::MeshEdges e = io::meshEdges(mesh); e.open > 0 || e.nonManifold > 0) open.push_back(file.filename().string());
        } catch (const InputError& e) {
            throw InputError(frames.jsonPath, e.what());
        }
    }
    if (!open.empty())
        warnings.push_back(frames.jsonPath + ": " + std::to_string(open.size()) + " of the " +
                           std::to_string(frames.files.size()) + " meshes are not closed surfaces (" + open.front() +
                           (open.size() > 1 ? ", ..., " + open.back() : std::string()) +
                           "): edges border one face only, or more than two. Each one's inside is guessed by " +
                           kCloseTheMesh);
    return std::make_shared<fab::ShapeSequence>(std::move(loader), settings);
}

} // namespace fabsim::scene
