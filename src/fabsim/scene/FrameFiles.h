/// @brief Per-frame file sequences in scene files: {"files": "boat.####.vdb", "first_frame": 1,
/// "last_frame": 48, "fps": 24, "start_time": 0}.
#pragma once

#include "fabsim/scene/JsonReader.h"

#include <filesystem>
#include <vector>

namespace fabsim::scene {

struct FrameFiles {
    std::vector<std::filesystem::path> files; ///< one per frame, first_frame first
    double startTime = 0.0;                   ///< s, time of first_frame
    double fps = 24.0;
    std::string jsonPath;                     ///< of "files", for error messages
};

/// Reads the keys above from `o` (the run of '#' in "files" is the zero-padded frame number)
/// and checks that every file exists, naming the first missing ones.
FrameFiles readFrameFiles(JsonObject& o, const std::filesystem::path& baseDir);

/// `file` relative to the scene's folder unless absolute.
std::filesystem::path resolvePath(const std::filesystem::path& baseDir, const std::string& file);

} // namespace fabsim::scene
