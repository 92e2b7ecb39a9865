/// @brief Command-line flag checks and messages in the style of the scene errors: each names the
/// flag, what it got, and what to give instead. Every command-line mistake exits with code 2.
#pragma once

#include <CLI/CLI.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace fabsim::cli {

/// A whole number in [lo, hi]; `example` shows a good value ("--frames 24").
CLI::Validator wholeNumber(long lo, long hi, const std::string& example);
/// A memory size: bytes, or a number with K, M, G or T (binary units, optional "B"/"iB").
CLI::Validator memorySize();
/// An existing regular file (the scene).
CLI::Validator existingSceneFile();
/// "z" or "y".
CLI::Validator upAxisName();
/// An output folder: not empty, and not below a regular file (`example` shows a good one).
CLI::Validator outputFolder(const std::string& example);

/// Three numbers "x,y,z" (a point in metres, the scene's z-up frame).
CLI::Validator pointXyz(const std::string& example);
/// A number in the open interval (lo, hi).
CLI::Validator numberBetween(double lo, double hi, const std::string& example);
/// Frame numbers "A-B" (A <= B) or one frame "A".
CLI::Validator frameRange();

/// "1,2.5,-3" -> (1, 2.5, -3); nothing for anything else.
std::optional<std::array<double, 3>> parsePoint(const std::string& text);
/// "10-20" -> {10, 20}, "7" -> {7, 7}; nothing for anything else (or A > B).
std::optional<std::array<int, 2>> parseFrameRange(const std::string& text);

/// "8G" -> 8 GiB in bytes, "512M", "1.5G", "123456" (bytes); nothing for anything else.
std::optional<uint64_t> parseMemorySize(const std::string& text);

/// The message for a command-line mistake, with the fix (e.g. "run `fabsim run --help`").
std::string describeParseError(const CLI::ParseError& e, const CLI::App& app);

} // namespace fabsim::cli
