/// @brief The output folder of a run: refuse to mix a new run with an earlier one's frames,
/// or (asked to overwrite) remove the files an earlier run wrote and only those.
#pragma once

#include "fabsim/scene/Scene.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace fabsim::scene {

/// The files in `dir` that a fabsim run writes: scene.resolved.json, stats.jsonl, probes.csv,
/// summary.json, the frame sequences in particles/, surface/, preview/, fabs/ (NAME.NNNN.EXT),
/// the checkpoints in checkpoint/ and temporaries a killed run left (".NAME.tmpPID.EXT"). Other
/// files are not listed.
std::vector<std::filesystem::path> earlierOutputs(const std::filesystem::path& dir);

/// The highest frame number of the frame files in particles/, surface/, preview/ and fabs/
/// (checkpoints aside), or nothing when there are none.
std::optional<long> lastFrameWritten(const std::filesystem::path& dir);

/// Create `dir` for a run. When it exists and holds anything, throw InputError naming it and
/// the fix, unless `overwrite`: then remove `earlierOutputs(dir)` (and sequence folders left
/// empty), keeping every other file; or unless `resume` (the run continues what is there; an
/// empty or missing folder is an InputError then). Files are removed all or none: when one
/// cannot be (a read-only folder, an immutable file), IoError names it and nothing is removed.
void prepareOutputFolder(const std::filesystem::path& dir, bool overwrite, bool resume = false);

/// Remove the frame files and checkpoints of `earlierOutputs(dir)` numbered after `frame`, and
/// every temporary (a resumed run computes those frames again); all or none, as above.
void removeOutputsAfter(const std::filesystem::path& dir, int frame);

} // namespace fabsim::scene
