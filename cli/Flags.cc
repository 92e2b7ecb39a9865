/// @brief Flag validators and parse-error messages (see Flags.h).
#include "Flags.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace fabsim::cli {

namespace {

std::string inQuotes(const std::string& s) { return "\"" + s + "\""; }

bool startsWith(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

/// The subcommand the user was typing, for the help hint ("" when none was reached).
std::string activeSubcommand(const CLI::App& app)
{
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App* s) { return s->parsed(); })) return sub->get_name();
    return "";
}

} // namespace

CLI::Validator wholeNumber(long lo, long hi, const std::string& example)
{
    return CLI::Validator(
        [lo, hi, example](std::string& text) -> std::string {
            errno = 0;
            char* end = nullptr;
            const long long v = std::strtoll(text.c_str(), &end, 10);
            const std::string range = "from " + std::to_string(lo) + " to " + std::to_string(hi);
            if (text.empty() || *end != '\0' || errno == ERANGE)
                return "expected a whole number " + range + ", got " + inQuotes(text) + " (e.g. " + example + ")";
            if (v < lo || v > hi) return "must be " + range + ", got " + text + " (e.g. " + example + ")";
            return "";
        },
        "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

std::optional<uint64_t> parseMemorySize(const std::string& text)
{
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || errno == ERANGE || !std::isfinite(v) || v <= 0) return std::nullopt;
    std::string unit(end);
    for (char& c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
    if (unit.size() > 1 && (unit.ends_with("IB") || unit.ends_with("B"))) unit.resize(unit.ends_with("IB") ? unit.size() - 2 : unit.size() - 1);
    double scale = 1;
    if (unit == "K") scale = 1024.0;
    else if (unit == "M") scale = 1024.0 * 1024;
    else if (unit == "G") scale = 1024.0 * 1024 * 1024;
    else if (unit == "T") scale = 1024.0 * 1024 * 1024 * 1024;
    else if (!unit.empty() && unit != "B") return std::nullopt;
    const double bytes = v * scale;
    if (bytes < 1 || bytes > 1.8e19) return std::nullopt;
    return uint64_t(bytes);
}

CLI::Validator memorySize()
{
    return CLI::Validator(
        [](std::string& text) -> std::string {
            if (parseMemorySize(text)) return "";
            return "expected a memory size such as 8G, 512M or 1.5G (K, M, G, T are powers of 1024), got " + inQuotes(text);
        },
        "SIZE");
}

CLI::Validator existingSceneFile()
{
    return CLI::Validator(
        [](std::string& text) -> std::string {
            std::error_code ec;
            const std::filesystem::file_status s = std::filesystem::status(text, ec);
            if (!std::filesystem::exists(s))
                return "no such file " + inQuotes(text) + "; give the path of a scene .json file (examples/ has some)";
            if (!std::filesystem::is_regular_file(s)) return inQuotes(text) + " is not a file; give a scene .json file";
            return "";
        },
        "FILE");
}

CLI::Validator outputFolder(const std::string& example)
{
    return CLI::Validator(
        [example](std::string& text) -> std::string {
            if (text.empty()) return "is empty; give the folder for the files, e.g. " + example;
            std::error_code ec;
            // The nearest part of the path that exists must be a folder (a regular file there
            // cannot hold the output, and the error would be the file system's).
            for (std::filesystem::path p = std::filesystem::path(text); !p.empty(); p = p.parent_path()) {
                const std::filesystem::file_status s = std::filesystem::status(p, ec);
                if (!std::filesystem::exists(s)) {
                    if (p == p.parent_path()) break;
                    continue;
                }
                if (!std::filesystem::is_directory(s))
                    return inQuotes(p.string()) + " is a file, not a folder; give a folder for the files, e.g. " + example;
                break;
            }
            return "";
        },
        "DIR");
}

std::optional<std::array<double, 3>> parsePoint(const std::string& text)
{
    std::array<double, 3> v{};
    const char* c = text.c_str();
    for (int a = 0; a < 3; ++a) {
        errno = 0;
        char* end = nullptr;
        v[a] = std::strtod(c, &end);
        if (end == c || errno == ERANGE || !std::isfinite(v[a])) return std::nullopt;
        if (a < 2 && *end != ',') return std::nullopt;
        c = end + (a < 2 ? 1 : 0);
    }
    if (*c != '\0') return std::nullopt;
    return v;
}

CLI::Validator pointXyz(const std::string& example)
{
    return CLI::Validator(
        [example](std::string& text) -> std::string {
            if (parsePoint(text)) return "";
            return "expected three numbers x,y,z in metres (no spaces), got " + inQuotes(text) + " (e.g. " + example + ")";
        },
        "X,Y,Z");
}

CLI::Validator numberBetween(double lo, double hi, const std::string& example)
{
    return CLI::Validator(
        [lo, hi, example](std::string& text) -> std::string {
            errno = 0;
            char* end = nullptr;
            const double v = std::strtod(text.c_str(), &end);
            char range[96];
            std::snprintf(range, sizeof range, "between %g and %g (exclusive)", lo, hi);
            if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
                return std::string("expected a number ") + range + ", got " + inQuotes(text) + " (e.g. " + example + ")";
            if (v <= lo || v >= hi) return std::string("must be ") + range + ", got " + text + " (e.g. " + example + ")";
            return "";
        },
        "NUMBER");
}

std::optional<std::array<int, 2>> parseFrameRange(const std::string& text)
{
    const size_t dash = text.find('-');
    const auto whole = [](const std::string& s) -> std::optional<int> {
        if (s.empty() || s.size() > 9) return std::nullopt;
        for (char c : s)
            if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
        return std::stoi(s);
    };
    const std::optional<int> a = whole(text.substr(0, dash));
    const std::optional<int> b = dash == std::string::npos ? a : whole(text.substr(dash + 1));
    if (!a || !b || *a > *b) return std::nullopt;
    return std::array<int, 2>{*a, *b};
}

CLI::Validator frameRange()
{
    return CLI::Validator(
        [](std::string& text) -> std::string {
            if (parseFrameRange(text)) return "";
            return "expected frame numbers FIRST-LAST (first <= last) or one frame number, got " + inQuotes(text) +
                   " (e.g. --frames 1001-1024)";
        },
        "A-B");
}

CLI::Validator upAxisName()
{
    return CLI::Validator(
        [](std::string& text) -> std::string {
            if (text == "z" || text == "y") return "";
            return "expected z (Blender) or y (Houdini, Maya), got " + inQuotes(text);
        },
        "z|y");
}

std::string describeParseError(const CLI::ParseError& e, const CLI::App& app)
{
    const std::string command = activeSubcommand(app);
    const std::string help = "`fabsim " + (command.empty() ? "" : command + " ") + "--help` lists the flags";
    const std::string what = e.what();
    if (e.get_name() == "RequiredError") {
        if (startsWith(what, "A subcommand"))
            return "give a command: `fabsim run SCENE --out DIR` or `fabsim validate SCENE` (`fabsim --help`)";
        if (startsWith(what, "--out"))
            return "--out is required: give the folder for frames and stats, e.g. --out out/dam_break";
        if (startsWith(what, "folder"))
            return "the output folder is required: `fabsim preview OUT`, OUT being the folder `fabsim run --out` wrote";
        if (startsWith(what, "scene"))
            return "the scene file is required: `fabsim " + command + " SCENE.json" + (command == "run" ? " --out DIR`" : "`");
    }
    if (e.get_name() == "ExtrasError") return what + "; " + help;
    if (e.get_name() == "ArgumentMismatch") {
        const std::string flag = what.substr(0, what.find(':'));
        if (what.find("At Most") != std::string::npos) // CLI11's words for a flag given twice
            return flag + " is given more than once; give it once; " + help;
        return flag + " needs a value (e.g. " + (flag == "--out" ? "--out out/dam_break" : flag + " VALUE") + "); " + help;
    }
    return what + "; " + help;
}

} // namespace fabsim::cli
