/// @brief Strict JSON field access with path-qualified error messages.
#include "fabsim/scene/JsonReader.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <sstream>

namespace fabsim::scene {

namespace {

std::string formatNumber(double v)
{
    std::ostringstream s;
    s << v;
    return s.str();
}

} // namespace

std::string shortNumber(double v)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", v);
    return text;
}

namespace {

size_t editDistance(const std::string& a, const std::string& b)
{
    std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (size_t j = 1; j <= b.size(); ++j)
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

} // namespace

std::string describeType(const Json& v)
{
    switch (v.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return std::string("a boolean (") + (v.get<bool>() ? "true" : "false") + ")";
    case Json::value_t::string: return "a string (\"" + v.get<std::string>() + "\")";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float: return "a number (" + v.dump() + ")";
    case Json::value_t::array: return "an array";
    case Json::value_t::object: return "an object";
    default: return "an unsupported value";
    }
}

std::optional<std::string> closestMatch(const std::string& word, const std::vector<std::string>& candidates)
{
    std::optional<std::string> best;
    size_t bestDistance = std::max<size_t>(2, word.size() / 3) + 1;
    for (const std::string& c : candidates) {
        const size_t d = editDistance(word, c);
        if (d < bestDistance) {
            bestDistance = d;
            best = c;
        }
    }
    return best;
}

JsonObject::JsonObject(const Json& value, std::string path, Json& resolved)
    : mValue(value), mPath(std::move(path)), mResolved(resolved)
{
    if (!mValue.is_object())
        throw InputError(mPath.empty() ? "scene" : mPath, "expected an object, got " + describeType(mValue));
    if (!mResolved.is_object()) mResolved = Json::object();
}

void JsonObject::fail(const std::string& key, const std::string& message) const
{
    throw InputError(childPath(key), message);
}

const Json& JsonObject::fetch(const std::string& key) const
{
    mUsed.insert(key);
    return mValue.at(key);
}

double JsonObject::checkedNumber(const std::string& key, const Json& v, const Range& range) const
{
    if (!v.is_number()) fail(key, "expected a number, got " + describeType(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "must be a finite number");
    const bool low = range.minExclusive ? x <= range.min : x < range.min;
    const bool high = range.maxExclusive ? x >= range.max : x > range.max;
    if (low || high) {
        std::string rule;
        if (range.min > -1e299 && range.max < 1e299)
            rule = "must be in " + std::string(range.minExclusive ? "(" : "[") + formatNumber(range.min) + ", " +
                   formatNumber(range.max) + (range.maxExclusive ? ")" : "]");
        else if (range.min > -1e299)
            rule = std::string("must be ") + (range.minExclusive ? "> " : ">= ") + formatNumber(range.min);
        else
            rule = std::string("must be ") + (range.maxExclusive ? "< " : "<= ") + formatNumber(range.max);
        fail(key, rule + ", got " + formatNumber(x));
    }
    return x;
}

double JsonObject::number(const std::string& key, double fallback, const Range& range)
{
    const double x = mValue.contains(key) ? checkedNumber(key, fetch(key), range) : fallback;
    mUsed.insert(key);
    mResolved[key] = x;
    return x;
}

double JsonObject::requiredNumber(const std::string& key, const Range& range)
{
    if (!mValue.contains(key)) fail(key, "required number is missing");
    return number(key, 0.0, range);
}

int JsonObject::integer(const std::string& key, int fallback, const Range& range)
{
    int x = fallback;
    if (mValue.contains(key)) {
        const Json& v = fetch(key);
        if (!v.is_number_integer() && !(v.is_number_float() && v.get<double>() == std::floor(v.get<double>())))
            fail(key, "expected an integer, got " + describeType(v));
        const double n = checkedNumber(key, v, range);
        if (n < double(std::numeric_limits<int>::min()) || n > double(std::numeric_limits<int>::max()))
            fail(key, "is " + (std::abs(n) < 1e18 ? std::to_string(int64_t(n)) : formatNumber(n)) +
                          ", beyond the whole numbers fabsim reads (-2147483648 to 2147483647); give a smaller one");
        x = int(n);
    }
    mUsed.insert(key);
    mResolved[key] = x;
    return x;
}

bool JsonObject::boolean(const std::string& key, bool fallback)
{
    bool x = fallback;
    if (mValue.contains(key)) {
        const Json& v = fetch(key);
        if (!v.is_boolean()) fail(key, "expected true or false, got " + describeType(v));
        x = v.get<bool>();
    }
    mUsed.insert(key);
    mResolved[key] = x;
    return x;
}

std::string JsonObject::string(const std::string& key, const std::string& fallback)
{
    std::string x = fallback;
    if (mValue.contains(key)) {
        const Json& v = fetch(key);
        if (!v.is_string()) fail(key, "expected a string, got " + describeType(v));
        x = v.get<std::string>();
    }
    mUsed.insert(key);
    mResolved[key] = x;
    return x;
}

std::string JsonObject::requiredString(const std::string& key)
{
    if (!mValue.contains(key)) fail(key, "required string is missing");
    return string(key, "");
}

std::filesystem::path JsonObject::requiredFile(const std::string& key, const std::filesystem::path& baseDir)
{
    const std::filesystem::path given(requiredString(key));
    const std::filesystem::path path =
        std::filesystem::absolute(given.is_absolute() ? given : baseDir / given).lexically_normal();
    mResolved[key] = path.string();
    return path;
}

Vec3d JsonObject::components(const std::string& key, const Vec3d& fallback, int count, bool zOptional,
                              const std::string& expected)
{
    Vec3d x = fallback;
    if (mValue.contains(key)) {
        const Json& v = fetch(key);
        if (!v.is_array() || !(v.size() == size_t(count) || (zOptional && v.size() == 3)))
            fail(key, "expected " + expected + ", got " + describeType(v));
        for (int a = 0; a < count; ++a) {
            if (!v[a].is_number()) fail(key, "component " + std::to_string(a) + " must be a number, got " + describeType(v[a]));
            x[a] = v[a].get<double>();
            if (!std::isfinite(x[a])) fail(key, "component " + std::to_string(a) + " must be finite");
        }
    }
    mUsed.insert(key);
    mResolved[key] = count == 3 ? Json{x[0], x[1], x[2]} : Json{x[0], x[1]};
    return x;
}

Vec3d JsonObject::vec3(const std::string& key, const Vec3d& fallback)
{
    return components(key, fallback, 3, false, "an array of 3 numbers [x, y, z]");
}

Vec3d JsonObject::horizontal(const std::string& key, const Vec3d& fallback)
{
    return components(key, fallback, 2, true, "a horizontal point [x, y]");
}

Vec3d JsonObject::requiredVec3(const std::string& key)
{
    if (!mValue.contains(key)) fail(key, "required [x, y, z] is missing");
    return vec3(key, Vec3d(0.0));
}

JsonObject JsonObject::object(const std::string& key, bool required)
{
    mUsed.insert(key);
    if (!mValue.contains(key)) {
        if (required) fail(key, "required object is missing");
        static const Json kEmpty = Json::object(); // immutable: absent objects read as {}
        return JsonObject(kEmpty, childPath(key), mResolved[key]);
    }
    const Json& v = mValue.at(key);
    if (!v.is_object()) fail(key, "expected an object {...}, got " + describeType(v));
    return JsonObject(v, childPath(key), mResolved[key]);
}

std::vector<JsonObject> JsonObject::objects(const std::string& key, bool required)
{
    mUsed.insert(key);
    std::vector<JsonObject> out;
    if (!mValue.contains(key)) {
        if (required) fail(key, "required array is missing");
        mResolved[key] = Json::array();
        return out;
    }
    const Json& v = mValue.at(key);
    if (!v.is_array()) fail(key, "expected an array [...], got " + describeType(v));
    Json& target = mResolved[key];
    target = Json::array();
    for (size_t n = 0; n < v.size(); ++n) target.push_back(Json::object());
    for (size_t n = 0; n < v.size(); ++n) {
        const std::string p = childPath(key) + "[" + std::to_string(n) + "]";
        if (!v[n].is_object()) throw InputError(p, "expected an object {...}, got " + describeType(v[n]));
        out.emplace_back(v[n], p, target[n]);
    }
    return out;
}

void JsonObject::ignore(const std::string& key)
{
    mUsed.insert(key);
    if (mResolved.is_object()) mResolved.erase(key);
}

void JsonObject::finish() const
{
    std::vector<std::string> known(mUsed.begin(), mUsed.end());
    for (auto it = mValue.begin(); it != mValue.end(); ++it) {
        if (mUsed.count(it.key())) continue;
        const auto guess = closestMatch(it.key(), known);
        throw InputError(childPath(it.key()), "unknown key" + (guess ? "; did you mean \"" + *guess + "\"?" : std::string("; remove it")) +
                                                  " (see docs/scene-format.md)");
    }
}

} // namespace fabsim::scene
