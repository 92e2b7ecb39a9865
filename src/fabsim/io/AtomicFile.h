/// @brief Write-to-temporary-then-rename, so a killed run never leaves a half-written file.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <string>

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
    /// Atomically replace `target` with the temporary file. Throws IoError on failure.
    void commit();

private:
    std::filesystem::path mTarget, mTemporary;
    bool mCommitted = false;
};

/// Write a file through a stream, atomically. Throws IoError when the disk refuses.
void writeFileAtomically(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write,
                         bool binary = false);

/// Create `dir` and parents; throws IoError naming the directory on failure.
void ensureDirectory(const std::filesystem::path& dir);

} // namespace fabsim::io
