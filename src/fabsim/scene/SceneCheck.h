/// @brief Checks of a loaded scene before anything is allocated: the memory a run needs, and
/// warnings for scenes that would simulate nothing.
///
/// Both sample the scene's shapes at grid cell centres (at most about 2^20 samples per liquid
/// region, every cell for grids up to 101^3), so they cost well under a second even for grids
/// far too large to allocate.
#pragma once

#include "fabsim/scene/Scene.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace fabsim::scene {

/// Memory a run needs, in bytes, by part. The per-cell and per-particle figures count the
/// solver's arrays (MacGrid, particle storage with its sort scratch, pressure solve) and are
/// checked against the peak RSS of real runs in bench/RESULTS.md (issue #10).
struct MemoryEstimate {
    size_t cells = 0;
    size_t particles = 0;      ///< initial liquid, plus one seeding band per FAB that can source
    double gridBytes = 0;      ///< grid fields and per-cell solver scratch
    double particleBytes = 0;  ///< particle attributes and sort scratch, with growth slack
    double fabBytes = 0;       ///< cached frames of level-set sequence FABs, and every FAB's bands (24 bytes per cell)
    double outputBytes = 0;    ///< surface band, mesh and particle buffers while writing a frame
    double baseBytes = 0;      ///< the program itself (OpenVDB, TBB)
    double total() const { return gridBytes + particleBytes + fabBytes + outputBytes + baseBytes; }
};

struct SceneCheck {
    MemoryEstimate memory;
    /// Non-fatal problems, each naming the JSON path and the fix: liquid outside the domain or
    /// inside solids, and a scene that seeds no liquid and has no FAB that can add any.
    std::vector<std::string> warnings;
};

SceneCheck checkScene(const Scene& scene);

/// The scene's own warnings (adjustments made while reading it) followed by the check's.
std::vector<std::string> allWarnings(const Scene& scene, const SceneCheck& check);

/// Under strict checking, warnings are errors: throws InputError (path `flag`, e.g. "--strict")
/// counting them and naming the first, with `fix` (how to run without it) appended.
void refuseWarnings(const std::vector<std::string>& warnings, const std::string& flag, const std::string& fix);

/// MemAvailable from /proc/meminfo, in bytes; nothing where it cannot be read.
std::optional<uint64_t> availableMemory();

/// "1.3 GiB", "512 MiB".
std::string formatBytes(double bytes);

/// One line: the total and its parts.
std::string describe(const MemoryEstimate& m);

/// Throws InputError (path "domain") when the estimate exceeds `limitBytes`, with the estimate
/// and the voxel size / resolution that would fit. `limitName` says where the limit came from
/// ("--max-memory 2G", "the memory available").
void requireMemory(const Scene& scene, const MemoryEstimate& m, double limitBytes, const std::string& limitName);

} // namespace fabsim::scene
