/// @brief Material velocities from data: velocity volumes and velocities on particles [SS17 Sec. 4.4].
///
/// "When an analytic expression is unavailable, it is often practical to compute the material
/// velocity on discrete particles ... If the material velocity computation is only available on
/// the surface of the FAB, we simply use nearest neighbor sampling to extend it. Finally,
/// particle velocities are rasterized to a VDB volume for efficient simulation-time lookup."
/// [SS17 Sec. 4.4]. Here the volume is a dense node grid (`VectorSamples`), sampled trilinearly;
/// nodes without data take the value of the nearest node with data, and points outside the grid
/// the value of the nearest boundary node. Sequences interpolate linearly in time between frames
/// and hold the first/last frame outside their range.
#pragma once

#include "fabsim/core/VectorSamples.h"
#include "fabsim/fab/MaterialVelocity.h"

#include <functional>
#include <vector>

namespace fabsim::fab {

/// Give every unknown node the value of (approximately) the nearest known node: a breadth-first
/// wavefront from the known nodes in which each node adopts the closest of its neighbours'
/// sources, then raster passes over 26 neighbours to repair the wavefront's misses (vector
/// propagation; the test bounds the miss). Throws InputError if no node is known.
void extendNearest(VectorSamples& samples);

/// Splat particle velocities to the nodes of a grid of spacing h (trilinear weights, weighted
/// average) over the particles' bounding box grown by `padding`, then extend by nearest
/// neighbour. Throws InputError (naming `source`) when there are no particles.
VectorSamples rasterizeVelocities(const std::vector<Vec3d>& positions, const std::vector<Vec3d>& velocities, double h,
                                  double padding, const std::string& source);

/// A static velocity volume (unknown nodes are filled by `extendNearest` first).
MaterialVelocityPtr makeSampledVelocity(VectorSamples samples);

/// Frame `index` (0-based) of a velocity sequence. Throws InputError.
using VelocityFrameLoader = std::function<VectorSamples(int index)>;

/// Velocity volumes per frame: frame n at startTime + n / fps, linear in time between frames.
/// Frames are loaded on demand (a few stay in memory). The first frame is loaded here.
MaterialVelocityPtr makeVelocitySequence(VelocityFrameLoader loader, double startTime, double fps, int frameCount);

} // namespace fabsim::fab
