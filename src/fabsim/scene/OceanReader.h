/// @brief The scene's oceans (docs/ocean.md): named wave fields that FABs, initial liquid,
/// materials and probes refer to [SS17 Secs. 5, 6.1, Fig. 12].
///
/// "oceans": [{"name": "swell", "depth": 1.0, "gravity": 9.81, "allow_breaking": false,
///             "waves": [{"amplitude": 0.03, "wavelength": 1.0, "direction_degrees": 0,
///                        "phase_degrees": 0}],
///             "spectrum": {"type": "jonswap", "wind_speed": 10, ...},
///             "band_limit": {"min_cells_per_wavelength": 16, "enabled": true},
///             "inverse_lattice": {"enabled": true, "nodes_per_wavelength": 8},
///             "surface": {"min": [x, y], "max": [x, y], "voxel_size": dx}}]
#pragma once

#include "fabsim/core/MacGrid.h"
#include "fabsim/core/Shape.h"
#include "fabsim/fab/MaterialVelocity.h"
#include "fabsim/ocean/InverseLattice.h"
#include "fabsim/ocean/OceanMap.h"
#include "fabsim/scene/JsonReader.h"
#include "fabsim/solver/SurfaceDetail.h"

#include <memory>
#include <string>
#include <vector>

namespace fabsim::scene {

/// One named ocean of the scene.
struct OceanDefinition {
    std::string name;
    ocean::OceanMapPtr map; ///< the simulated (band-limited) ocean
    /// The lattices of `map`'s inverse its FABs share (null with inverse_lattice.enabled false).
    ocean::InverseCachePtr inverse;
    /// Waves left out because the grid cannot carry them (shorter than the band limit): kept for
    /// the procedural far field the outputs may show.
    ocean::OceanMapPtr removedBand;
    ocean::OceanMapPtr farField; ///< every wave: the procedural ocean outputs and `fabsim ocean` show
    Aabb surfaceExtent;     ///< `fabsim ocean`'s surface: horizontal extent (z spans the waves)
    double surfaceVoxel = 0.0;
    /// The spectrum's tile sizes (m), largest first: one without `tiles`, none without a spectrum.
    std::vector<double> tileSizes;
    size_t simulatedTiles = 0; ///< how many of them carry waves the grid keeps
    double bandLimit = 0.0;    ///< m: the shortest wave simulated (band_limit; 0 when off)
};

/// The ocean's removed band as output-surface detail (`output.surface.ocean_detail`): at an
/// output point y, the label l of y under the simulated ocean (h clamped to the water) and the
/// removed band's displacement X_r(l, t) - l and velocity there, so the two parts add in label
/// space as in the far field (the written surface is the simulated one moved by the detail, to
/// first order in the detail's slope). Null when the ocean has no removed band.
std::shared_ptr<const SurfaceDetail> makeOceanDetail(const OceanDefinition& ocean);

/// A closed wall of the domain that an ocean liquid reaches below the still surface.
struct WallContact {
    int axis = 0, side = 0; ///< the wall: its normal axis and side (0: the low end)
    /// The ocean's RMS displacement normal to the wall over the liquid's part of it, against its
    /// RMS displacement at the surface over the domain: the share of the ocean's motion the wall
    /// stops (displacements, not speeds: the level lags by what the long waves move, and they
    /// move far for their speed).
    double share = 0.0;
};

/// The domain's walls that `labelShape`, a liquid seeded from `ocean` in label space, reaches
/// below the still surface (a top above z = 0 never), each with the share of the ocean's motion
/// it stops there. The walls are closed (u . n = 0): where the ocean still moves through one, the liquid
/// beside it cannot follow (a deep-water window standing on the floor lags the ocean's level).
/// Sampled on 24 x 24 points of each wall and of the surface at 4 times over 6.1 s.
std::vector<WallContact> oceanAtWalls(const ocean::OceanMap& ocean, const Shape& labelShape, const GridSpec& grid);

/// "the floor (z = -3 m)", "the x = 8 m wall": a wall of `grid`'s domain in a message.
std::string describeWall(const GridSpec& grid, int axis, int side);

/// "3 tiles: 1000 m, 291.4 m, 84.9 m" for a tiled spectrum (what `fabsim run` and `fabsim ocean`
/// print), empty otherwise.
std::string describeTiles(const OceanDefinition& ocean);

struct Oceans {
    std::vector<OceanDefinition> list;

    /// The ocean called `name`; `jsonPath` names the field in errors, which list the choices.
    const OceanDefinition& find(const std::string& name, const std::string& jsonPath) const;
    /// The ocean a field names, or the scene's only ocean when `key` is absent (error otherwise).
    const OceanDefinition& named(JsonObject& o, const std::string& key) const;
};

/// Reads the "oceans" array. `dx` (the simulation cell) sets the band limit and default surface
/// voxel; `domain` the default surface extent; `gravity` the default g. Warnings (waves left
/// out by the band limit) are appended to `warnings`.
Oceans readOceans(std::vector<JsonObject> objects, double dx, const Aabb& domain, double gravity,
                  std::vector<std::string>& warnings);

/// An ocean material velocity {"type": "ocean", "ocean": "swell", "depth_profile": "orbital"}:
/// the map's material velocity. "depth_profile": "surface_only" carries the surface velocity
/// to every depth (no e^{kh}): the SS17 Fig. 9b mistake, for comparisons only.
fab::MaterialVelocityPtr readOceanMaterial(JsonObject& m, const Oceans& oceans, const std::string& defaultOcean);

} // namespace fabsim::scene
