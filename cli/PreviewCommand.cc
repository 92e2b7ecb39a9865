/// @brief `fabsim preview OUT`: re-render the previews of a finished or running output folder
/// from its written frames (surface VDBs, scene.resolved.json), with another camera or size,
/// without simulating (scene/FolderPreviews.h).
#include "Commands.h"
#include "Flags.h"

#include "fabsim/scene/FolderPreviews.h"

#include <chrono>
#include <cstdio>
#include <unistd.h>

namespace fabsim::cli {

namespace {

Vec3d toVec3(const std::string& text)
{
    const auto v = parsePoint(text); // the flag's validator has accepted it
    return {(*v)[0], (*v)[1], (*v)[2]};
}

std::string formatPoint(const Vec3d& p)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, "%g,%g,%g", p[0], p[1], p[2]);
    return buf;
}

} // namespace

int previewCommand(const PreviewArgs& args)
{
    scene::FolderPreviewOptions o;
    o.outputDir = args.folder;
    o.previewDir = args.outDir;
    if (!args.frames.empty() && (args.startFrame >= 0 || args.endFrame >= 0))
        throw InputError("--frames", "give --frames FIRST-LAST or --start-frame/--end-frame, not both");
    if (!args.frames.empty()) {
        const auto range = parseFrameRange(args.frames);
        o.firstFrame = (*range)[0];
        o.lastFrame = (*range)[1];
        o.firstFlag = o.lastFlag = "--frames";
    }
    if (args.startFrame >= 0) o.firstFrame = args.startFrame;
    if (args.endFrame >= 0) o.lastFrame = args.endFrame;
    if (!args.camera.empty()) o.cameraPosition = toVec3(args.camera);
    if (!args.target.empty()) o.cameraTarget = toVec3(args.target);
    if (args.fov > 0) o.fovDegrees = args.fov;
    if (args.width > 0) o.width = args.width;
    if (args.height > 0) o.height = args.height;
    const bool tty = isatty(STDERR_FILENO);
    const auto start = std::chrono::steady_clock::now();
    o.onProgress = [&](int frame, int done, int total) {
        if (args.quiet) return;
        if (tty) std::fprintf(stderr, "\rfabsim preview: frame %d (%d/%d)\033[K", frame, done, total);
        else std::fprintf(stderr, "fabsim preview: frame %d (%d/%d)\n", frame, done, total);
    };
    const scene::FolderPreviewSummary s = scene::renderFolderPreviews(o);
    if (tty && !args.quiet) std::fprintf(stderr, "\n");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const io::Camera& c = s.settings.camera;
    const std::string camera =
        c.automatic ? "automatic camera" : "camera " + formatPoint(c.position) + " looking at " + formatPoint(c.target);
    std::printf("fabsim: %zu preview(s), frames %d to %d, %d x %d, %s, fov %g, in %.1f s: %s/preview.####.png\n",
                s.frames.size(), s.frames.front(), s.frames.back(), s.settings.width, s.settings.height, camera.c_str(),
                c.fovDegrees, seconds, s.previewDir.string().c_str());
    return 0;
}

} // namespace fabsim::cli
