/// @brief Per-frame file sequences: pattern expansion and existence checks.
#include "fabsim/scene/FrameFiles.h"

#include "fabsim/core/Error.h"
#include "fabsim/scene/Scene.h"

namespace fabsim::scene {

std::filesystem::path resolvePath(const std::filesystem::path& baseDir, const std::string& file)
{
    const std::filesystem::path p(file);
    return p.is_absolute() ? p : baseDir / p;
}

namespace {

/// "boat.####.vdb" with frame 7 -> "boat.0007.vdb" (the run of '#' sets the zero padding).
std::string frameFileName(const std::string& pattern, size_t hashAt, size_t hashCount, int frame)
{
    std::string digits = std::to_string(std::abs(frame));
    if (digits.size() < hashCount) digits.insert(0, hashCount - digits.size(), '0');
    return pattern.substr(0, hashAt) + (frame < 0 ? "-" : "") + digits + pattern.substr(hashAt + hashCount);
}

} // namespace

FrameFiles readFrameFiles(JsonObject& o, const std::filesystem::path& baseDir)
{
    FrameFiles out;
    out.jsonPath = o.childPath("files");
    const std::string pattern = o.requiredFile("files", baseDir).string();
    const size_t hashAt = pattern.find('#');
    if (hashAt == std::string::npos)
        throw InputError(out.jsonPath, "needs a run of '#' where the frame number goes, e.g. \"boat.####.vdb\"");
    const size_t end = pattern.find_first_not_of('#', hashAt);
    const size_t hashCount = (end == std::string::npos ? pattern.size() : end) - hashAt;
    const int first = o.integer("first_frame", 1);
    const int last = o.integer("last_frame", first, Range::atLeast(double(first)));
    if (double(last) - double(first) >= double(kMaxFrames))
        throw InputError(o.childPath("last_frame"), std::to_string(last - int64_t(first) + 1) + " frames from first_frame " +
                                                        std::to_string(first) + "; a sequence holds at most " +
                                                        std::to_string(kMaxFrames) + " (is a digit too many?)");
    out.fps = o.number("fps", 24.0, Range::positive());
    out.startTime = o.number("start_time", 0.0);
    std::string missing;
    int missingCount = 0;
    for (int f = first; f <= last; ++f) {
        out.files.push_back(resolvePath(baseDir, frameFileName(pattern, hashAt, hashCount, f)));
        if (!std::filesystem::exists(out.files.back()) && missingCount++ < 3)
            missing += (missing.empty() ? "" : ", ") + out.files.back().string();
    }
    if (missingCount > 0)
        throw InputError(out.jsonPath, std::to_string(missingCount) + " of " + std::to_string(out.files.size()) +
                                           " frame files are missing (" + missing + (missingCount > 3 ? ", ..." : "") +
                                           "); check the pattern, first_frame and last_frame");
    return out;
}

} // namespace fabsim::scene
