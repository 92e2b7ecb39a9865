/// @brief The CLI subcommands, one file each.
#pragma once

#include <string>

namespace fabsim::cli {

struct RunArgs {
    std::string scene, out;
    int frames = -1;
    int threads = 0;
    bool quiet = false;
};

int runCommand(const RunArgs& args);
int validateCommand(const std::string& scene);

} // namespace fabsim::cli
