/// @brief The CLI subcommands, one file each.
#pragma once

#include <string>

namespace fabsim::cli {

struct RunArgs {
    std::string scene, out;
    std::string upAxis; ///< "z" or "y" overrides the scene's output.up_axis; empty: the scene's
    int frames = -1;
    int threads = 0;
    bool quiet = false;
};

int runCommand(const RunArgs& args);
int validateCommand(const std::string& scene, const std::string& upAxis);

} // namespace fabsim::cli
