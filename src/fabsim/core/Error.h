/// @brief Typed exceptions: every message says what is wrong, where, and how to fix it.
///
/// The library never prints or exits; the CLI and the Python bindings catch these and report.
#pragma once

#include <stdexcept>
#include <string>

namespace fabsim {

/// Bad user input (scene file, mesh, VDB, command-line flag). `path()` is the JSON path or the
/// file name that is at fault, e.g. "solver.cfl" or "meshes/paddle.obj".
class InputError : public std::runtime_error {
public:
    InputError(std::string path, const std::string& message)
        : std::runtime_error(path.empty() ? message : path + ": " + message), mPath(std::move(path))
    {
    }
    const std::string& path() const { return mPath; }
    /// The message without its "path: " prefix (to raise it again under another path).
    std::string message() const { return std::string(what()).substr(mPath.empty() ? 0 : mPath.size() + 2); }

private:
    std::string mPath;
};

/// A file could not be read or written (disk full, permissions).
class IoError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// An internal invariant failed; indicates a bug in fabsim rather than bad input.
class InternalError : public std::logic_error {
public:
    using std::logic_error::logic_error;
};

} // namespace fabsim
