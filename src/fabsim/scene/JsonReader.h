/// @brief Strict reading of JSON scene objects: typed getters with defaults and ranges, unknown
/// keys rejected, every error naming its JSON path and the fix.
///
/// Each getter also records the value it returns (the default when the key is absent) into a
/// `resolved` JSON object, so the scene as actually simulated can be written out verbatim.
#pragma once

#include "fabsim/core/Error.h"
#include "fabsim/core/Math.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace fabsim::scene {

using Json = nlohmann::json;

/// Inclusive/exclusive bounds for numeric fields.
struct Range {
    double min = -1e300, max = 1e300;
    bool minExclusive = false, maxExclusive = false;

    static Range positive() { return {0.0, 1e300, true, false}; }
    static Range nonNegative() { return {0.0, 1e300, false, false}; }
    static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
    static Range atLeast(double lo) { return {lo, 1e300, false, false}; }
};

class JsonObject {
public:
    /// `value` must outlive this reader; `resolved` receives the values read.
    JsonObject(const Json& value, std::string path, Json& resolved);

    const std::string& path() const { return mPath; }
    std::string childPath(const std::string& key) const { return mPath.empty() ? key : mPath + "." + key; }
    bool has(const std::string& key) const { return mValue.contains(key); }

    double number(const std::string& key, double fallback, const Range& range = {});
    double requiredNumber(const std::string& key, const Range& range = {});
    int integer(const std::string& key, int fallback, const Range& range = {});
    bool boolean(const std::string& key, bool fallback);
    std::string string(const std::string& key, const std::string& fallback);
    std::string requiredString(const std::string& key);
    /// A required file name (or frame pattern): relative names resolve against `baseDir` (the
    /// scene file's folder). The resolved scene records the absolute path, so it reads back
    /// from any folder.
    std::filesystem::path requiredFile(const std::string& key, const std::filesystem::path& baseDir);
    Vec3d vec3(const std::string& key, const Vec3d& fallback);
    Vec3d requiredVec3(const std::string& key);
    /// A horizontal point [x, y] (z from `fallback`); [x, y, z] is read too, its z ignored.
    Vec3d horizontal(const std::string& key, const Vec3d& fallback);

    /// A string enum: the value must be one of `choices`' keys.
    template <typename E>
    E enumeration(const std::string& key, E fallback, const std::vector<std::pair<std::string, E>>& choices);

    /// Nested object (empty object when absent and not required).
    JsonObject object(const std::string& key, bool required = false);
    /// Array of objects; each element is read with its own reader ("key[3]").
    std::vector<JsonObject> objects(const std::string& key, bool required = false);

    /// A key that has no effect here (the caller warns): accepted, and left out of the resolved
    /// scene, so that the resolved scene reads back without the warning.
    void ignore(const std::string& key);

    /// Throw for keys present but never read. Call after all getters.
    void finish() const;

    /// The raw value of `key` (for fields read by another module's parser).
    const Json& raw(const std::string& key) const { return mValue.at(key); }

private:
    /// `count` numbers (2: x, y; 3: x, y, z) into `fallback`'s place; with `zOptional` a third
    /// is accepted and ignored. `expected` names the form in the error.
    Vec3d components(const std::string& key, const Vec3d& fallback, int count, bool zOptional, const std::string& expected);
    const Json& fetch(const std::string& key) const;
    [[noreturn]] void fail(const std::string& key, const std::string& message) const;
    double checkedNumber(const std::string& key, const Json& v, const Range& range) const;

    const Json& mValue;
    std::string mPath;
    Json& mResolved;
    mutable std::set<std::string> mUsed;
};

/// Human-readable JSON type name ("a number", "a string", ...).
std::string describeType(const Json& v);
/// A number for a message, to 3 significant digits ("0.0235", "1e+50", "inf").
std::string shortNumber(double v);
/// Closest candidate by edit distance, if it is plausibly a typo.
std::optional<std::string> closestMatch(const std::string& word, const std::vector<std::string>& candidates);

template <typename E>
E JsonObject::enumeration(const std::string& key, E fallback, const std::vector<std::pair<std::string, E>>& choices)
{
    mUsed.insert(key);
    std::vector<std::string> names;
    for (const auto& c : choices) names.push_back(c.first);
    if (!mValue.contains(key)) {
        for (const auto& c : choices)
            if (c.second == fallback) mResolved[key] = c.first;
        return fallback;
    }
    const Json& v = mValue.at(key);
    if (!v.is_string()) fail(key, "expected a string, got " + describeType(v));
    const std::string s = v.get<std::string>();
    for (const auto& c : choices)
        if (c.first == s) {
            mResolved[key] = s;
            return c.second;
        }
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + ("\"" + n + "\"");
    const auto guess = closestMatch(s, names);
    fail(key, "unknown value \"" + s + "\"; expected one of " + list + (guess ? " (did you mean \"" + *guess + "\"?)" : ""));
}

} // namespace fabsim::scene
