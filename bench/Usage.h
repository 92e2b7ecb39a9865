/// @brief Command lines of the validation programs: `--help`, and options that come in pairs.
#pragma once

#include <cstdio>
#include <string>

namespace fabsim::bench {

/// -1 to go on parsing "--key value" pairs; otherwise the exit code (0 after `--help`, 2 when a
/// value is missing), with `usage` printed.
inline int checkUsage(int argc, char** argv, const char* usage)
{
    if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
        std::printf("%s", usage);
        return 0;
    }
    if (argc % 2 == 0) {
        std::fprintf(stderr, "%s: every option takes a value\n%s", argv[0], usage);
        return 2;
    }
    return -1;
}

} // namespace fabsim::bench
