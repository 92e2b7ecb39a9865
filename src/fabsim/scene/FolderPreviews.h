/// @brief Re-rendering the previews of an output folder from its written frames, without
/// simulating (`fabsim preview OUT`): another camera or image size after a run, or the frames a
/// running simulation has finished so far.
///
/// A frame is drawn from what the run wrote: the liquid from `surface/surface.NNNN.vdb` (grid
/// `surface`, with FABs united with `fab_material`, which is also the tinted FAB material), the
/// domain and the solids at the frame's time from `scene.resolved.json`. Only frames that
/// `stats.jsonl` lists are complete (a running simulation appends to it after a frame's files
/// are in place), so a running folder is safe to read; temporaries are never opened.
#pragma once

#include "fabsim/io/Preview.h"

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace fabsim::scene {

struct FolderPreviewOptions {
    std::filesystem::path outputDir;  ///< the folder `fabsim run --out` wrote
    std::filesystem::path previewDir; ///< where the PNGs go; empty: outputDir/preview
    std::optional<int> firstFrame, lastFrame; ///< file frame numbers; none: every complete frame
    std::string firstFlag = "--start-frame", lastFlag = "--end-frame"; ///< named in errors about them
    /// Replace the scene's `output.preview` camera and size (unset: the scene's).
    std::optional<Vec3d> cameraPosition, cameraTarget;
    std::optional<double> fovDegrees;
    std::optional<int> width, height;
    /// After each frame: its number, how many are done and how many there are.
    std::function<void(int frame, int done, int total)> onProgress;
};

struct FolderPreviewSummary {
    std::vector<int> frames; ///< rendered, in order
    std::filesystem::path previewDir;
    io::PreviewSettings settings; ///< the camera and size used
};

/// Render `preview.NNNN.png` (each written atomically) for the selected complete frames. Throws
/// InputError (exit code 2 in the CLI) when the folder is not a fabsim output, a requested frame
/// is not complete or has no surface VDB, or the camera is degenerate; IoError when a PNG cannot
/// be written.
FolderPreviewSummary renderFolderPreviews(const FolderPreviewOptions& options);

} // namespace fabsim::scene
