/// @brief Internal to io/Vdb*.cc: OpenVDB start-up and atomic grid-file writing.
/// Includes OpenVDB; never include it from a public header.
#pragma once

#include "fabsim/core/Error.h"
#include "fabsim/io/AtomicFile.h"

#include <openvdb/openvdb.h>

#include <filesystem>
#include <mutex>

namespace fabsim::io::detail {

inline void initialiseOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/// Write grids to `path` through a temporary file renamed into place.
inline void writeGridsAtomically(const std::filesystem::path& path, const openvdb::GridPtrVec& grids)
{
    AtomicPath out(path);
    try {
        openvdb::io::File file(out.temporary().string());
        file.write(grids);
        file.close();
    } catch (const openvdb::Exception& e) {
        throw IoError("cannot write " + path.string() + ": " + e.what());
    }
    out.commit();
}

} // namespace fabsim::io::detail
