/// @brief FAB material velocity descriptions -> MaterialVelocity [SS17 Sec. 4, 4.4].
///
/// {"type": "constant", "velocity": [x, y, z]}
/// {"type": "rigid", "velocity": [..], "angular_velocity_degrees": [..], "center": [..]}
/// {"type": "volume", "file": "vel.vdb" | "files": "vel.####.vdb" + frame keys, "grid": "v"}
/// {"type": "particles", "file": "vel.ply" | "pts.vdb" | "files": ..., "attribute": "v",
///  "voxel_size": dx, "padding": 4 dx}
/// {"type": "shape"}: null, the FAB uses its shape velocity (the naive kinematic wall).
#pragma once

#include "fabsim/fab/MaterialVelocity.h"
#include "fabsim/io/Orientation.h"
#include "fabsim/scene/JsonReader.h"

#include <filesystem>

namespace fabsim::scene {

/// `dx` is the simulation cell size (default voxel size for particle velocities); `up` the default
/// up axis of the files ("volume", "particles"; each may set "up_axis").
fab::MaterialVelocityPtr readMaterial(JsonObject& object, const std::filesystem::path& baseDir, double dx,
                                      io::UpAxis up = io::UpAxis::Z);

} // namespace fabsim::scene
