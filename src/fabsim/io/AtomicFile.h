/// @brief Write-to-temporary-then-rename, so a killed run never leaves a half-written file, and
/// file batches, so the files of one frame appear together or not at all.
///
/// A file is written under a hidden temporary name in its own folder (".NAME.tmpPID.EXT"),
/// flushed to disk (fsync), renamed into place (atomic within one filesystem), and the folder
/// is synced so the rename itself survives a power cut.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

namespace fabsim::io {

/// Holds a temporary path next to `target`; `commit()` renames it into place, and the
/// destructor removes it if `commit()` was never reached (an exception or a crash in between).
class AtomicPath {
public:
    explicit AtomicPath(std::filesystem::path target);
    ~AtomicPath();
    AtomicPath(const AtomicPath&) = delete;
    AtomicPath& operator=(const AtomicPath&) = delete;

    const std::filesystem::path& temporary() const { return mTemporary; }
    const std::filesystem::path& target() const { return mTarget; }
    /// Flush the temporary file to disk and atomically replace `target` with it. Throws IoError
    /// (removing the temporary) when the file is missing or the disk refuses.
    void commit();

private:
    std::filesystem::path mTarget, mTemporary;
    bool mCommitted = false;
};

/// Files that appear together or not at all (one frame's particles, surface, preview ...):
/// each is written under the name `stage()` returns, and `commit()` moves them all into place
/// once every one is complete. Destroyed before `commit()`, it removes what was staged.
/// @note Renaming N files is N steps: a SIGKILL inside `commit()` (microseconds) can still leave
/// part of the batch; callers record completed batches afterwards (stats.jsonl lists frames).
class FileBatch {
public:
    FileBatch() = default;
    FileBatch(const FileBatch&) = delete;
    FileBatch& operator=(const FileBatch&) = delete;

    /// The temporary name to write `target` under.
    const std::filesystem::path& stage(const std::filesystem::path& target);
    void commit();
    /// `message` with every staged temporary name replaced by its target's (for errors that a
    /// writer raised about the name it was given).
    std::string withTargetNames(std::string message) const;

private:
    std::vector<std::unique_ptr<AtomicPath>> mFiles;
};

/// Write a file through a stream, atomically. Throws IoError when the disk refuses.
void writeFileAtomically(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write,
                         bool binary = false);

/// Create `dir` and parents; throws IoError naming the directory on failure.
void ensureDirectory(const std::filesystem::path& dir);

/// True for the names AtomicPath gives its temporaries (".NAME.tmpPID.EXT"), of any process.
bool isTemporaryName(const std::string& filename);

} // namespace fabsim::io
