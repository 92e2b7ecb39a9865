/// @brief Test helpers for scene files and the files they read: scratch folders, parse errors.
#pragma once

#include "fabsim/core/Error.h"
#include "fabsim/scene/Scene.h"

#include <filesystem>
#include <string>

namespace fabsim::testfiles {

/// An empty folder temp/fabsim_<name> (emptied if it was there).
inline std::filesystem::path freshDir(const std::string& name)
{
    const auto dir = std::filesystem::temp_directory_path() / ("fabsim_" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

/// The path temp/fabsim_<name>, removed if it was there and not created (a run creates it).
inline std::filesystem::path absentDir(const std::string& name)
{
    const auto dir = std::filesystem::temp_directory_path() / ("fabsim_" + name);
    std::filesystem::remove_all(dir);
    return dir;
}

/// The InputError message for parsing `scene` (relative paths from `dir`), or "" if it parsed.
inline std::string sceneError(const nlohmann::json& scene, const std::filesystem::path& dir)
{
    try {
        scene::parseScene(scene, dir);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

} // namespace fabsim::testfiles
