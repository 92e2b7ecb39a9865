/// @brief Atomic file replacement via rename(2) within one directory.
#include "fabsim/io/AtomicFile.h"

#include "fabsim/core/Error.h"

#include <cstring>
#include <fstream>
#include <system_error>
#include <unistd.h>

namespace fabsim::io {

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
    std::error_code ec;
    std::filesystem::rename(mTemporary, mTarget, ec);
    if (ec) throw IoError("cannot move " + mTemporary.string() + " to " + mTarget.string() + ": " + ec.message());
    mCommitted = true;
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
        if (!out) throw IoError("writing " + target.string() + " failed (disk full?)");
    }
    path.commit();
}

void ensureDirectory(const std::filesystem::path& dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw IoError("cannot create directory " + dir.string() + ": " + ec.message());
}

} // namespace fabsim::io
