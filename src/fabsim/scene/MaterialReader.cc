/// @brief FAB material velocity parsing: analytic fields, velocity volumes, particle velocities.
#include "fabsim/scene/MaterialReader.h"

#include "fabsim/core/Error.h"
#include "fabsim/fab/SampledVelocity.h"
#include "fabsim/io/Ply.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/scene/FrameFiles.h"
#include "fabsim/scene/ShapeReader.h"

#include <cmath>

namespace fabsim::scene {

namespace {

enum class MaterialType { Constant, Rigid, Volume, Particles, Shape };

/// One file or a per-frame sequence, read by `load`; errors name `jsonPath` then the file.
template <typename Load>
fab::MaterialVelocityPtr readFileOrSequence(JsonObject& m, const std::filesystem::path& baseDir, Load load)
{
    if (m.has("file") == m.has("files"))
        throw InputError(m.childPath("file"), "give either \"file\" (one velocity for all times) or \"files\" "
                                              "(one per frame, e.g. \"vel.####.vdb\"), not both or neither");
    if (m.has("file")) {
        const std::string jsonPath = m.childPath("file");
        const std::filesystem::path path = m.requiredFile("file", baseDir);
        try {
            return fab::makeSampledVelocity(load(path));
        } catch (const InputError& e) {
            throw InputError(jsonPath, e.what());
        }
    }
    const FrameFiles frames = readFrameFiles(m, baseDir);
    fab::VelocityFrameLoader loader = [frames, load](int index) {
        try {
            return load(frames.files[size_t(index)]);
        } catch (const InputError& e) {
            throw InputError(frames.jsonPath, e.what());
        }
    };
    return fab::makeVelocitySequence(std::move(loader), frames.startTime, frames.fps, int(frames.files.size()));
}

/// A vector key whose length must stay under `limit` (units in `unit`): past it the value is a
/// unit mistake, and a material that fast emits nothing or takes absurd steps without a word.
Vec3d boundedVec3(JsonObject& m, const std::string& key, const Vec3d& fallback, double limit, const char* unit,
                  const char* fix, bool required = false)
{
    const Vec3d v = required ? m.requiredVec3(key) : m.vec3(key, fallback);
    if (const double size = std::hypot(v[0], v[1], v[2]); size > limit) // hypot: no overflow
        throw InputError(m.childPath(key), "its length " + shortNumber(size) + " " + unit + " is over " + shortNumber(limit) +
                                               " " + unit + "; " + fix);
    return v;
}

} // namespace

fab::MaterialVelocityPtr readMaterial(JsonObject& m, const std::filesystem::path& baseDir, double dx, io::UpAxis up)
{
    if (!m.has("type"))
        throw InputError(m.childPath("type"), "required; one of \"constant\", \"rigid\", \"volume\", \"particles\", \"shape\", \"ocean\"");
    const MaterialType type = m.enumeration<MaterialType>(
        "type", MaterialType::Constant,
        {{"constant", MaterialType::Constant}, {"rigid", MaterialType::Rigid}, {"volume", MaterialType::Volume},
         {"particles", MaterialType::Particles}, {"shape", MaterialType::Shape}});
    fab::MaterialVelocityPtr material;
    switch (type) {
    case MaterialType::Constant:
        material = fab::makeConstantVelocity(boundedVec3(m, "velocity", Vec3d(0.0), 1e4, "m/s", "give m/s", true));
        break;
    case MaterialType::Rigid: {
        const Vec3d v = boundedVec3(m, "velocity", Vec3d(0.0), 1e4, "m/s", "give m/s");
        const Vec3d w = boundedVec3(m, "angular_velocity_degrees", Vec3d(0.0), 3.6e6, "deg/s",
                                    "give degrees per second (3.6e6 is 10,000 turns a second)") *
                        (kPi / 180.0);
        const Vec3d centre = boundedVec3(m, "center", Vec3d(0.0), 1e7, "m from the origin", "give it in m, near the domain");
        material = fab::makeRigidVelocity(v, w, centre);
        break;
    }
    case MaterialType::Volume: {
        const std::string grid = m.string("grid", "");
        const io::UpAxis fileUp = readUpAxis(m, up);
        material = readFileOrSequence(m, baseDir, [grid, fileUp](const std::filesystem::path& path) {
            return io::loadVectorGridVdb(path, grid, fileUp);
        });
        break;
    }
    case MaterialType::Particles: {
        const std::string attribute = m.string("attribute", "v");
        const std::string grid = m.string("grid", "");
        const double h = m.number("voxel_size", dx, Range::positive());
        const double padding = m.number("padding", 4.0 * dx, Range::nonNegative());
        const io::UpAxis fileUp = readUpAxis(m, up);
        material = readFileOrSequence(m, baseDir, [=](const std::filesystem::path& path) {
            std::vector<Vec3d> x, v;
            const std::string ext = path.extension().string();
            if (ext == ".ply") io::readParticlesPly(path, x, v, fileUp);
            else if (ext == ".vdb") io::readPointsVdb(path, x, v, grid, attribute, fileUp);
            else throw InputError(path.string(), "particle velocities are read from .ply or .vdb (points) files");
            return fab::rasterizeVelocities(x, v, h, padding, path.string());
        });
        break;
    }
    case MaterialType::Shape: material = nullptr; break; // the naive kinematic wall, for comparison
    }
    m.finish();
    return material;
}

} // namespace fabsim::scene
