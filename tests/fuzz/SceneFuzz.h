/// @brief Fuzzing the scene reader: malformed scene files of every kind must be refused with a
/// message (InputError naming the JSON path or file), never a crash, a hang or another exception.
///
/// Two drivers share this: the seeded mutation test in the suite (tests/fuzz/TestSceneFuzz.cc,
/// structure-aware mutations of every example plus byte-level damage), and a libFuzzer target
/// (tests/fuzz/FuzzSceneReader.cc, built with clang under -DFABSIM_LIBFUZZER=ON) whose corpus
/// is the examples folder. docs/testing.md says how to run each.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>

namespace fabsim::fuzz {

enum class Outcome {
    Accepted, ///< parsed, checked, and its memory estimate is within the limit
    Refused,  ///< InputError with a message (the expected answer to bad input)
    Defect,   ///< any other exception, or an InputError without a message
};

struct Verdict {
    Outcome outcome = Outcome::Accepted;
    std::string message; ///< the error's text (Refused, Defect)
};

/// What `fabsim validate` does with a scene file's text: read it (relative paths from
/// `baseDir`), run the pre-simulation checks (warnings, memory estimate) and refuse an
/// estimate above `memoryLimitBytes`. Never throws.
Verdict checkSceneText(const std::string& text, const std::filesystem::path& baseDir,
                       double memoryLimitBytes = 2.0 * (1ull << 30));

/// Seeded mutations of a valid scene. Each call with the same (seed, index) gives the same
/// text, so a failing input is reproduced from the two numbers the test prints.
class SceneMutator {
public:
    SceneMutator(nlohmann::json scene, uint64_t seed);

    /// Input number `index`: one to three structure-aware mutations of the scene (values
    /// replaced by hostile ones or by another node's value, numbers scaled, keys dropped,
    /// misspelt or added, arrays emptied or grown), and for about one input in five byte-level
    /// damage to the serialised text (truncation, flipped or inserted bytes).
    std::string mutate(uint64_t index) const;

private:
    nlohmann::json mScene;
    uint64_t mSeed;
};

} // namespace fabsim::fuzz
