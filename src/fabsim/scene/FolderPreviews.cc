/// @brief Previews of an output folder from its written frames (see FolderPreviews.h).
#include "fabsim/scene/FolderPreviews.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"
#include "fabsim/io/Png.h"
#include "fabsim/io/Vdb.h"
#include "fabsim/scene/Scene.h"

#include <cstdio>
#include <fstream>
#include <map>

namespace fabsim::scene {

namespace fs = std::filesystem;

namespace {

std::string frameFile(const std::string& stem, int frame, const std::string& ext)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, ".%04d", frame);
    return stem + buf + ext;
}

/// The run's scene with only what a preview needs: the domain, the solids and the outputs. The
/// liquid, FABs, oceans and probes are left out (the frames hold the liquid), so nothing heavy
/// (FAB level-set sequences, spectra) is loaded again.
Scene previewScene(const fs::path& dir)
{
    const fs::path file = dir / "scene.resolved.json";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw InputError(dir.string(), "no such folder; give a folder that `fabsim run --out` wrote");
    std::ifstream in(file);
    if (!in)
        throw InputError(dir.string(), "is not a fabsim output folder (it has no scene.resolved.json); give the folder "
                                       "`fabsim run --out` wrote");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        throw InputError(file.string(), std::string("is not valid JSON (") + e.what() + "); was it edited by hand?");
    }
    for (const char* key : {"liquid", "fabs", "oceans", "probes", "kill_box"}) j.erase(key);
    return parseScene(j, dir);
}

/// Frame number -> time (s) of every frame stats.jsonl lists: the complete ones.
std::map<int, double> completeFrames(const fs::path& dir)
{
    std::map<int, double> frames;
    std::ifstream in(dir / "stats.jsonl");
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        try {
            const nlohmann::json row = nlohmann::json::parse(line);
            frames[row.at("frame").get<int>()] = row.at("time").get<double>();
        } catch (const nlohmann::json::exception&) {
            throw InputError((dir / "stats.jsonl").string(), "has a line that is not a frame record: " + line.substr(0, 80));
        }
    }
    return frames;
}

std::string listOf(const std::map<int, double>& frames)
{
    if (frames.empty()) return "none yet";
    return std::to_string(frames.begin()->first) + " to " + std::to_string(frames.rbegin()->first);
}

io::PreviewSettings previewSettings(const Scene& scene, const FolderPreviewOptions& o)
{
    io::PreviewSettings s = scene.output.previewSettings;
    if (o.width) s.width = *o.width;
    if (o.height) s.height = *o.height;
    if (o.fovDegrees) s.camera.fovDegrees = *o.fovDegrees;
    const GridSpec& grid = scene.params.grid;
    if (o.cameraTarget && !o.cameraPosition && s.camera.automatic)
        throw InputError("--target", "needs --camera (where the camera is); the automatic camera aims at the domain's "
                                     "centre");
    if (o.cameraPosition) {
        s.camera.position = *o.cameraPosition;
        s.camera.target = o.cameraTarget ? *o.cameraTarget : (grid.origin + grid.maxCorner()) * 0.5;
        s.camera.automatic = false;
    } else if (o.cameraTarget) {
        s.camera.target = *o.cameraTarget;
    }
    if (!s.camera.automatic && length(s.camera.target - s.camera.position) == 0.0)
        throw InputError(o.cameraTarget ? "--target" : "--camera", "the camera position and its target are the same "
                                                                   "point; give a target the camera looks at");
    return s;
}

/// Smaller of two signed distances: the simulated liquid and the FAB material together.
class UnitedSdf final : public Shape {
public:
    UnitedSdf(const Shape& a, const Shape& b) : mA(a), mB(b) {}
    double signedDistance(const Vec3d& x) const override { return std::min(mA.signedDistance(x), mB.signedDistance(x)); }
    Aabb bounds() const override { return mA.bounds().united(mB.bounds()); }

private:
    const Shape& mA;
    const Shape& mB;
};

void renderFrame(const Scene& scene, const fs::path& vdb, double time, const io::PreviewSettings& settings,
                 const fs::path& png)
{
    const io::UpAxis up = io::outputFrames(scene.output.upAxis).vdb;
    const auto grids = io::loadLevelSetsVdb(vdb, {"surface", "fab_material"}, up);
    io::PreviewContent content;
    content.grid = scene.params.grid;
    std::optional<UnitedSdf> united;
    if (grids[0] && grids[1]) {
        // `surface` holds the FAB material already unless output.surface.unite_fabs is off.
        united.emplace(*grids[0], *grids[1]);
        content.liquid = &*united;
    } else {
        content.liquid = grids[0] ? grids[0].get() : grids[1].get();
    }
    content.fabMaterial = grids[1].get();
    for (const KinematicSolid& s : scene.solids) content.solids.push_back(std::make_shared<RigidBoundary>(s.shape, time));
    io::writePng(png, io::renderPreview(content, settings)); // atomically: a temporary, then renamed
}

} // namespace

FolderPreviewSummary renderFolderPreviews(const FolderPreviewOptions& options)
{
    const fs::path& dir = options.outputDir;
    const Scene scene = previewScene(dir);
    const std::map<int, double> complete = completeFrames(dir);
    FolderPreviewSummary summary;
    summary.settings = previewSettings(scene, options);
    summary.previewDir = options.previewDir.empty() ? dir / "preview" : options.previewDir;
    if (!scene.output.surfaceVdb)
        throw InputError(dir.string(), "the run wrote no surface VDBs (its output.surface.vdb is false), and previews are "
                                       "drawn from them; run again with output.surface.vdb true");
    const std::string listed = " (stats.jsonl lists frames " + listOf(complete) + ")";
    if (options.firstFrame && options.lastFrame && *options.firstFrame > *options.lastFrame)
        throw InputError(options.firstFlag, std::to_string(*options.firstFrame) + " is after the end frame " +
                                              std::to_string(*options.lastFrame) + "; give the first frame first");
    for (const auto& [frame, time] : complete)
        if ((!options.firstFrame || frame >= *options.firstFrame) && (!options.lastFrame || frame <= *options.lastFrame))
            summary.frames.push_back(frame);
    const auto requireComplete = [&](const std::optional<int>& f, const std::string& flag) {
        if (f && !complete.count(*f))
            throw InputError(flag, "frame " + std::to_string(*f) + " is not a complete frame of " + dir.string() + listed +
                                       "; give frames it lists, or wait for a running simulation to write it");
    };
    requireComplete(options.firstFrame, options.firstFlag);
    requireComplete(options.lastFrame, options.lastFlag);
    if (summary.frames.empty())
        throw InputError(dir.string(), "has no complete frame to preview" + listed);
    for (int frame : summary.frames) {
        const fs::path vdb = dir / "surface" / frameFile("surface", frame, ".vdb");
        if (!fs::exists(vdb))
            throw InputError(vdb.string(), "is missing, though stats.jsonl lists frame " + std::to_string(frame) +
                                               "; was it moved or deleted?");
    }
    io::ensureDirectory(summary.previewDir);
    // All frames or none: each image is staged under a temporary name and the batch renamed into
    // place once every frame has rendered, so a damaged frame leaves the earlier previews as they
    // were (it replaced the frames before it).
    io::FileBatch batch;
    int done = 0;
    try {
        for (int frame : summary.frames) {
            renderFrame(scene, dir / "surface" / frameFile("surface", frame, ".vdb"), complete.at(frame), summary.settings,
                        batch.stage(summary.previewDir / frameFile("preview", frame, ".png")));
            if (options.onProgress) options.onProgress(frame, ++done, int(summary.frames.size()));
        }
    } catch (const InputError& e) {
        throw InputError(e.path(), e.message() + "; no preview was written or replaced (give --frames to leave the frame out)");
    } catch (const IoError& e) {
        throw IoError(batch.withTargetNames(e.what()) + "; no preview was written or replaced");
    }
    batch.commit();
    return summary;
}

} // namespace fabsim::scene
