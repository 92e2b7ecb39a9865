/// @brief Internal to io/Vdb*.cc: OpenVDB start-up and atomic grid-file writing.
/// Includes OpenVDB; never include it from a public header.
#pragma once

#include "fabsim/core/Error.h"
#include "fabsim/core/Shape.h"
#include "fabsim/io/AtomicFile.h"

#include <openvdb/io/Archive.h>
#include <openvdb/openvdb.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include <filesystem>
#include <mutex>

namespace fabsim::io::detail {

inline void initialiseOpenVdb()
{
    static std::once_flag once;
    std::call_once(once, [] { openvdb::initialize(); });
}

/// All grids of a .vdb file. Throws InputError naming the file when it is missing or unreadable.
inline openvdb::GridPtrVecPtr readGrids(const std::filesystem::path& path)
{
    if (!std::filesystem::exists(path))
        throw InputError(path.string(), "file not found (relative paths are relative to the scene file)");
    try {
        openvdb::io::File file(path.string());
        file.open();
        openvdb::GridPtrVecPtr grids = file.getGrids();
        file.close();
        return grids;
    } catch (const openvdb::Exception& e) {
        throw InputError(path.string(), std::string("not a readable OpenVDB file: ") + e.what());
    }
}

/// Throws InputError unless the grid's voxels are axis-aligned cubes (all fabsim samples assume so).
inline void requireCubicVoxels(const openvdb::GridBase& grid, const std::filesystem::path& path)
{
    const auto map = grid.transform().baseMap();
    if (!map->isType<openvdb::math::UniformScaleMap>() && !map->isType<openvdb::math::UniformScaleTranslateMap>())
        throw InputError(path.string(), "grid \"" + grid.getName() + "\" has a " + map->type() +
                                            " transform; fabsim reads axis-aligned cubic voxels only (resample it, "
                                            "e.g. Houdini's VDB Resample with a uniform voxel size and no rotation)");
}

/// Index-space voxels covering the world box `box` at `voxelSize` (voxel (i, j, k) at h (i, j, k)).
inline openvdb::CoordBBox voxelsCovering(const Aabb& box, double voxelSize)
{
    const auto index = [&](double v, bool up) { return int(up ? std::ceil(v / voxelSize) : std::floor(v / voxelSize)); };
    return {openvdb::Coord(index(box.min[0], false), index(box.min[1], false), index(box.min[2], false)),
            openvdb::Coord(index(box.max[0], true), index(box.max[1], true), index(box.max[2], true))};
}

/// "name (value type)" or, `withClass`, "name (value type, class)", appended to a list for messages.
inline void listGrid(std::string& list, const openvdb::GridBase& grid, bool withClass = false)
{
    list += (list.empty() ? "" : ", ") + grid.getName() + " (" + grid.valueType() +
            (withClass ? ", " + openvdb::GridBase::gridClassToString(grid.getGridClass()) : std::string()) + ")";
}

/// Writes what openvdb::io::File::write writes (a seekable archive), to a stream of ours: File
/// does not check its stream, so a full disk would go unnoticed and leave a truncated file.
class CheckedArchive final : public openvdb::io::Archive {
public:
    void writeTo(std::ostream& out, const openvdb::GridPtrVec& grids) const
    {
        Archive::write(out, grids, /*seekable=*/true);
    }
};

/// Write grids to `path` through a temporary file renamed into place; IoError when the disk
/// refuses any of it.
inline void writeGridsAtomically(const std::filesystem::path& path, const openvdb::GridPtrVec& grids)
{
    AtomicPath out(path);
    {
        std::ofstream file(out.temporary(), std::ios::binary | std::ios::trunc);
        if (!file) throw IoError("cannot write " + out.temporary().string() + ": " + std::strerror(errno));
        try {
            CheckedArchive().writeTo(file, grids);
        } catch (const openvdb::Exception& e) {
            throw IoError("cannot write " + path.string() + ": " + e.what());
        }
        file.flush();
        if (file) file.close();
        if (!file) throw IoError("writing " + path.string() + " failed: " + std::strerror(errno) + " (disk full?)");
    }
    out.commit();
}

} // namespace fabsim::io::detail
