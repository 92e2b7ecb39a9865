/// @brief The CLI subcommands, one file each, and the checks both run before simulating.
#pragma once

#include "fabsim/scene/Scene.h"

#include <string>

namespace fabsim::cli {

/// Flags of the checks `run` and `validate` share.
struct CheckArgs {
    std::string upAxis;    ///< "z" or "y" overrides the scene's output.up_axis; empty: the scene's
    std::string maxMemory; ///< "8G" etc.; empty: the memory available
    bool strict = false;   ///< warnings are errors
    int frameOffset = -1;  ///< >= 0 overrides the scene's output.frame_offset
};

struct RunArgs {
    std::string scene, out;
    int frames = -1;
    int threads = 0;
    bool quiet = false;
    bool overwrite = false;
    bool resume = false;
    int startFrame = -1, endFrame = -1; ///< file frame numbers; < 0: not given
    CheckArgs check;
};

struct ValidateArgs {
    std::string scene;
    CheckArgs check;
};

struct OceanArgs {
    std::string scene, out;
    std::string ocean; ///< which of the scene's oceans; empty: the first
    int frames = -1;
    bool quiet = false;
    bool overwrite = false;
    CheckArgs check;
};

/// `fabsim preview OUT`: strings are empty and numbers <= 0 (frames < 0) when not given.
struct PreviewArgs {
    std::string folder, outDir;
    std::string camera, target; ///< "x,y,z"
    double fov = 0.0;
    int width = 0, height = 0;
    std::string frames; ///< "A-B" or "A"
    int startFrame = -1, endFrame = -1;
    bool quiet = false;
};

int runCommand(const RunArgs& args);
int previewCommand(const PreviewArgs& args);
int oceanCommand(const OceanArgs& args);
int validateCommand(const ValidateArgs& args);

/// Load the scene with the flags' overrides, print its warnings and memory estimate (to stderr),
/// and throw InputError when it is over the memory limit, or has warnings under --strict.
/// `frames` (>= 0) replaces the scene's frame count in the estimate.
scene::Scene loadAndCheckScene(const std::string& path, const CheckArgs& check, int frames, bool quiet);

} // namespace fabsim::cli
