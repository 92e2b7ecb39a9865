/// @brief Output folder checks and --overwrite clean-up (see OutputFolder.h).
#include "fabsim/scene/OutputFolder.h"

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"

#include <algorithm>
#include <cctype>
#include <limits>
#include <optional>

namespace fabsim::scene {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTopFiles[] = {"scene.resolved.json", "stats.jsonl", "probes.csv", "summary.json"};

struct Sequence {
    const char* folder;
    std::vector<std::string> extensions;
};

const std::vector<Sequence>& sequences()
{
    static const std::vector<Sequence> kSequences = {
        {"particles", {".vdb", ".ply"}}, {"surface", {".vdb", ".obj"}}, {"preview", {".png"}}, {"fabs", {".vdb"}},
        {"checkpoint", {".fabck"}}};
    return kSequences;
}

/// "particles.0012.vdb" in particles/: the folder's name, a dot, digits, one of the extensions.
/// `frame` gets the number.
bool isFrameFile(const std::string& name, const Sequence& seq, long* frame = nullptr)
{
    const std::string stem = std::string(seq.folder) + ".";
    if (name.compare(0, stem.size(), stem) != 0) return false;
    const size_t dot = name.find('.', stem.size());
    if (dot == std::string::npos || dot == stem.size()) return false;
    for (size_t c = stem.size(); c < dot; ++c)
        if (!std::isdigit(static_cast<unsigned char>(name[c]))) return false;
    const std::string ext = name.substr(dot);
    if (std::find(seq.extensions.begin(), seq.extensions.end(), ext) == seq.extensions.end()) return false;
    if (frame) *frame = dot - stem.size() > 9 ? std::numeric_limits<long>::max() : std::stol(name.substr(stem.size(), dot - stem.size()));
    return true;
}

std::vector<fs::path> listFolder(const fs::path& dir)
{
    std::vector<fs::path> entries;
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) entries.push_back(e.path());
    if (ec) throw IoError("cannot list " + dir.string() + ": " + ec.message());
    std::sort(entries.begin(), entries.end());
    return entries;
}

/// The hidden folder `removeAllOrNothing` moves files into, beside them.
constexpr const char* kRemovingFolder = ".fabsim-removing";

/// Removes `files` (an earlier run's, `what` says which), or none of them. Each is first moved
/// into a hidden folder beside it (a rename within its own folder, so on its own file system);
/// a file that cannot be moved (a read-only folder, an immutable file) moves the others back
/// before the error, and only when all have moved are the hidden folders deleted. Removing the
/// files one by one left an `--overwrite` of a read-only run half deleted.
void removeAllOrNothing(const std::vector<fs::path>& files, const std::string& what)
{
    struct Moved {
        fs::path from, to;
    };
    std::vector<Moved> moved;
    std::vector<fs::path> holds;
    // Moves the files back; returns those that would not go (left in their hidden folder).
    const auto undo = [&] {
        std::string stuck;
        std::error_code ec;
        for (auto m = moved.rbegin(); m != moved.rend(); ++m) {
            fs::rename(m->to, m->from, ec);
            if (ec) stuck += (stuck.empty() ? "" : ", ") + m->to.string();
        }
        for (const fs::path& h : holds) fs::remove(h, ec); // only if empty
        return stuck;
    };
    const auto refuse = [&](const fs::path& p, const std::error_code& ec) {
        const std::string stuck = undo();
        throw IoError("cannot remove " + p.string() + " (" + what + "): " + ec.message() +
                      (stuck.empty() ? "; nothing was removed"
                                     : "; the files moved aside could not all be put back: " + stuck + " (move them back by hand)") +
                      ". Make the folder and its files writable (chmod -R u+w, or chattr -i for an immutable file), or "
                      "give another --out");
    };
    for (const fs::path& p : files) {
        std::error_code ec;
        const fs::path hold = p.parent_path() / kRemovingFolder;
        if (std::find(holds.begin(), holds.end(), hold) == holds.end()) {
            // One an interrupted clean-up left holds files that were being removed: not ours to
            // delete without a word.
            if (fs::exists(hold, ec) && !fs::is_empty(hold, ec)) {
                const std::string stuck = undo();
                throw IoError(hold.string() + " holds files an interrupted clean-up was removing (" + what +
                              "); delete the folder, or move its files back, and run again" +
                              (stuck.empty() ? "" : "; the files this run moved aside could not all be put back: " + stuck +
                                                        " (move them back by hand)"));
            }
            fs::create_directory(hold, ec);
            if (ec) refuse(p, ec);
            holds.push_back(hold);
        }
        fs::rename(p, hold / p.filename(), ec);
        if (ec) refuse(p, ec);
        moved.push_back({p, hold / p.filename()});
    }
    for (const fs::path& h : holds) {
        std::error_code ec;
        fs::remove_all(h, ec);
        if (ec)
            throw IoError("cannot remove " + h.string() + " (" + what + "): " + ec.message() +
                          "; the earlier files are all in it, out of the way: delete it by hand");
    }
}

} // namespace

std::optional<long> lastFrameWritten(const fs::path& dir)
{
    std::optional<long> last;
    for (const Sequence& seq : sequences()) {
        const fs::path sub = dir / seq.folder;
        if (std::string(seq.folder) == "checkpoint" || !fs::is_directory(sub)) continue;
        for (const fs::path& p : listFolder(sub))
            if (long number = 0; fs::is_regular_file(p) && isFrameFile(p.filename().string(), seq, &number))
                last = std::max(last.value_or(number), number);
    }
    return last;
}

std::vector<fs::path> earlierOutputs(const fs::path& dir)
{
    std::vector<fs::path> out;
    for (const fs::path& p : listFolder(dir)) {
        const std::string name = p.filename().string();
        const bool top = std::find(std::begin(kTopFiles), std::end(kTopFiles), name) != std::end(kTopFiles);
        if (fs::is_regular_file(p) && (top || io::isTemporaryName(name))) out.push_back(p);
    }
    for (const Sequence& seq : sequences()) {
        const fs::path sub = dir / seq.folder;
        if (!fs::is_directory(sub)) continue;
        for (const fs::path& p : listFolder(sub)) {
            const std::string name = p.filename().string();
            if (fs::is_regular_file(p) && (isFrameFile(name, seq) || io::isTemporaryName(name))) out.push_back(p);
        }
    }
    return out;
}

void prepareOutputFolder(const fs::path& dir, bool overwrite, bool resume)
{
    std::error_code ec;
    if (resume && overwrite)
        throw InputError("--resume", "give --resume (continue the run in " + dir.string() + ") or --overwrite (start it "
                                     "again), not both");
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw InputError(dir.string(), "is a file, not a folder; give a new or empty folder as --out");
    if (resume) {
        if (!fs::exists(dir, ec) || fs::is_empty(dir, ec))
            throw InputError("--resume", dir.string() + " holds no run to resume (it is empty or missing); check --out, "
                                         "or run without --resume");
        return;
    }
    if (!fs::exists(dir, ec) || fs::is_empty(dir, ec)) {
        io::ensureDirectory(dir);
        return;
    }
    const std::vector<fs::path> earlier = earlierOutputs(dir);
    if (!overwrite) {
        const std::vector<fs::path> entries = listFolder(dir);
        const std::string what =
            earlier.empty() ? "is not empty (it holds " + entries.front().filename().string() +
                                  (entries.size() > 1 ? ", ..." : "") + ")"
                            : "holds the outputs of an earlier run (" + std::to_string(earlier.size()) + " files)";
        throw InputError(dir.string(), what + "; give another --out, or --overwrite to replace the earlier run's "
                                              "outputs (other files in the folder are kept)");
    }
    removeAllOrNothing(earlier, "an earlier run's output, --overwrite");
    for (const Sequence& seq : sequences()) {
        const fs::path sub = dir / seq.folder;
        if (fs::is_directory(sub) && fs::is_empty(sub, ec)) fs::remove(sub, ec);
    }
}

void removeOutputsAfter(const fs::path& dir, int frame)
{
    std::vector<fs::path> remove;
    for (const Sequence& seq : sequences()) {
        const fs::path sub = dir / seq.folder;
        if (!fs::is_directory(sub)) continue;
        for (const fs::path& p : listFolder(sub)) {
            const std::string name = p.filename().string();
            long number = 0;
            const bool after = isFrameFile(name, seq, &number) && number > frame;
            if (fs::is_regular_file(p) && (after || io::isTemporaryName(name))) remove.push_back(p);
        }
    }
    for (const fs::path& p : listFolder(dir))
        if (fs::is_regular_file(p) && io::isTemporaryName(p.filename().string())) remove.push_back(p);
    removeAllOrNothing(remove, "a frame after the checkpoint, --resume computes it again");
}

} // namespace fabsim::scene
