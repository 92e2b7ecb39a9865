/// @brief Atomic file replacement: temporary, fsync, rename(2) within one directory, fsync of
/// the directory.
#include "fabsim/io/AtomicFile.h"

#include "fabsim/core/Error.h"

#include <cctype>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <system_error>
#include <unistd.h>

namespace fabsim::io {

namespace {

/// fsync a file or folder by path; the errno of the failure, 0 on success.
int syncPath(const std::filesystem::path& path, bool directory)
{
    const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
    if (fd < 0) return errno;
    const int rc = ::fsync(fd);
    const int error = rc == 0 ? 0 : errno;
    ::close(fd);
    return error;
}

} // namespace

AtomicPath::AtomicPath(std::filesystem::path target) : mTarget(std::move(target))
{
    // Same directory as the target (rename is only atomic within a filesystem); the pid keeps
    // concurrent runs apart; the extension is kept so libraries that look at it still work.
    std::string name = ".";
    name.append(mTarget.stem().string()).append(".tmp").append(std::to_string(::getpid()));
    name.append(mTarget.extension().string());
    mTemporary = mTarget.parent_path() / name;
}

AtomicPath::~AtomicPath()
{
    if (!mCommitted) {
        std::error_code ec;
        std::filesystem::remove(mTemporary, ec);
    }
}

void AtomicPath::commit()
{
    // The data must be on disk before the name points at it, or a crash can leave the final
    // name on an empty file (ext4 and XFS commit the rename before delayed data).
    if (const int error = syncPath(mTemporary, false))
        throw IoError("cannot write " + mTarget.string() + ": flushing " + mTemporary.string() + " failed: " +
                      std::strerror(error));
    std::error_code ec;
    std::filesystem::rename(mTemporary, mTarget, ec);
    if (ec) throw IoError("cannot move " + mTemporary.string() + " to " + mTarget.string() + ": " + ec.message());
    mCommitted = true;
    const std::filesystem::path folder = mTarget.has_parent_path() ? mTarget.parent_path() : ".";
    if (const int error = syncPath(folder, true))
        throw IoError("cannot sync folder " + folder.string() + " after writing " + mTarget.filename().string() + ": " +
                      std::strerror(error));
}

const std::filesystem::path& FileBatch::stage(const std::filesystem::path& target)
{
    mFiles.push_back(std::make_unique<AtomicPath>(target));
    return mFiles.back()->temporary();
}

void FileBatch::commit()
{
    for (const std::unique_ptr<AtomicPath>& f : mFiles)
        if (!std::filesystem::exists(f->temporary()))
            throw IoError("cannot write " + f->target().string() + ": its temporary " + f->temporary().string() +
                          " was never written");
    for (const std::unique_ptr<AtomicPath>& f : mFiles) f->commit();
}

std::string FileBatch::withTargetNames(std::string message) const
{
    for (const std::unique_ptr<AtomicPath>& f : mFiles) {
        const std::string from = f->temporary().string(), to = f->target().string();
        for (size_t at = message.find(from); at != std::string::npos; at = message.find(from, at + to.size()))
            message.replace(at, from.size(), to);
    }
    return message;
}

void writeFileAtomically(const std::filesystem::path& target, const std::function<void(std::ostream&)>& write,
                         bool binary)
{
    AtomicPath path(target);
    {
        std::ofstream out(path.temporary(), binary ? std::ios::binary : std::ios::out);
        if (!out) throw IoError("cannot write " + path.temporary().string() + ": " + std::strerror(errno));
        write(out);
        out.flush();
        if (!out) throw IoError("writing " + target.string() + " failed: " + std::strerror(errno) + " (disk full?)");
        out.close();
        if (!out) throw IoError("writing " + target.string() + " failed: " + std::strerror(errno) + " (disk full?)");
    }
    path.commit();
}

void ensureDirectory(const std::filesystem::path& dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError("cannot create directory " + dir.string() + ": " + ec.message());
}

bool isTemporaryName(const std::string& filename)
{
    if (filename.size() < 5 || filename[0] != '.') return false;
    const size_t at = filename.find(".tmp", 1);
    return at != std::string::npos && at + 4 < filename.size() && std::isdigit(static_cast<unsigned char>(filename[at + 4]));
}

} // namespace fabsim::io
