/// @brief The output folder of a run: refuse to mix a new run with an earlier one's frames,
/// or (asked to overwrite) remove the files an earlier run wrote and only those.
#pragma once

#include "fabsim/scene/Scene.h"

#include <filesystem>
#include <string>
#include <vector>

namespace fabsim::scene {

/// The files in `dir` that a fabsim run writes: scene.resolved.json, stats.jsonl, probes.csv,
/// summary.json, the frame sequences in particles/, surface/, preview/, fabs/ (NAME.NNNN.EXT),
/// the checkpoints in checkpoint/ and temporaries a killed run left (".NAME.tmpPID.EXT"). Other
/// files are not listed.
std::vector<std::filesystem::path> earlierOutputs(const std::filesystem::path& dir);

/// Create `dir` for a run. When it exists and holds anything, throw InputError naming it and
/// the fix, unless `overwrite`: then remove `earlierOutputs(dir)` (and sequence folders left
/// empty), keeping every other file; or unless `resume` (the run continues what is there; an
/// empty or missing folder is an InputError then). Throws IoError when a file cannot be removed.
void prepareOutputFolder(const std::filesystem::path& dir, bool overwrite, bool resume = false);

/// Remove the frame files and checkpoints of `earlierOutputs(dir)` numbered after `frame`, and
/// every temporary (a resumed run computes those frames again).
void removeOutputsAfter(const std::filesystem::path& dir, int frame);

} // namespace fabsim::scene
