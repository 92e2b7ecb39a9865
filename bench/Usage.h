/// @brief Command lines of the validation programs: `--help`, and options that come in pairs.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <string>

namespace fabsim::bench {

/// -1 to go on parsing "--key value" pairs; otherwise the exit code (0 after `--help`, 2 when a
/// value is missing or, for a flag not in `textFlags`, is not a number), with `usage` printed.
inline int checkUsage(int argc, char** argv, const char* usage, std::initializer_list<const char*> textFlags = {})
{
    if (argc == 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
        std::printf("%s", usage);
        return 0;
    }
    if (argc % 2 == 0) {
        std::fprintf(stderr, "%s: every option takes a value\n%s", argv[0], usage);
        return 2;
    }
    for (int i = 1; i + 1 < argc; i += 2) {
        bool text = false;
        for (const char* flag : textFlags) text = text || std::string(argv[i]) == flag;
        char* end = nullptr;
        std::strtod(argv[i + 1], &end);
        if (!text && (end == argv[i + 1] || *end != '\0')) {
            std::fprintf(stderr, "%s: %s: expected a number, got \"%s\"\n%s", argv[0], argv[i], argv[i + 1], usage);
            return 2;
        }
    }
    return -1;
}

} // namespace fabsim::bench
