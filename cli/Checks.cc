/// @brief The checks `run` and `validate` make before simulating: warnings (errors under
/// --strict) and the memory estimate against --max-memory or the memory available.
#include "Commands.h"
#include "Flags.h"

#include "fabsim/core/Error.h"
#include "fabsim/scene/SceneCheck.h"

#include <cstdio>

namespace fabsim::cli {

scene::Scene loadAndCheckScene(const std::string& path, const CheckArgs& check, int frames, bool quiet)
{
    scene::SceneOverrides overrides;
    if (!check.upAxis.empty()) overrides.upAxis = io::parseUpAxis(check.upAxis);
    if (check.frameOffset >= 0) overrides.frameOffset = check.frameOffset;
    scene::Scene s = scene::loadSceneFile(path, overrides);
    if (frames >= 0) {
        // The resolved scene reproduces the run, so it shows the frame count actually run.
        s.frames = frames;
        s.resolved["time"]["frames"] = frames;
    }
    const scene::SceneCheck c = scene::checkScene(s);
    const std::vector<std::string> warnings = scene::allWarnings(s, c);
    for (const std::string& w : warnings) std::fprintf(stderr, "fabsim: warning: %s\n", w.c_str());
    if (check.strict) scene::refuseWarnings(warnings, "--strict", "run without --strict");
    double limit = 0;
    std::string limitName;
    if (!check.maxMemory.empty()) {
        limit = double(*parseMemorySize(check.maxMemory)); // the flag's validator has checked it
        limitName = "--max-memory " + check.maxMemory;
    } else if (const std::optional<uint64_t> available = scene::availableMemory()) {
        limit = double(*available);
        limitName = "the memory available (MemAvailable in /proc/meminfo)";
    }
    if (!quiet) std::fprintf(stderr, "fabsim: memory: %s\n", scene::describe(c.memory).c_str());
    if (limit > 0) scene::requireMemory(s, c.memory, limit, limitName);
    return s;
}

} // namespace fabsim::cli
