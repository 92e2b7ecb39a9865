/// @brief The scene's oceans: wave trains by name, band-limited to the grid.
#include "fabsim/scene/OceanReader.h"

#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace fabsim::scene {

namespace {

ocean::StokesWave readWave(JsonObject w)
{
    ocean::StokesWave wave;
    wave.amplitude = w.requiredNumber("amplitude", Range::nonNegative());
    wave.wavelength = w.requiredNumber("wavelength", Range::positive());
    if (w.has("direction") && w.has("direction_degrees"))
        throw InputError(w.childPath("direction"), "give \"direction\" (a vector) or \"direction_degrees\" (from +x towards +y), not both");
    if (w.has("direction")) {
        const Vec3d d = w.requiredVec3("direction");
        if (std::hypot(d[0], d[1]) == 0.0)
            throw InputError(w.childPath("direction"), "needs a horizontal component (x or y); waves travel horizontally");
        wave.direction = d;
    } else {
        const double degrees = w.number("direction_degrees", 0.0);
        wave.direction = {std::cos(degrees * kPi / 180.0), std::sin(degrees * kPi / 180.0), 0.0};
    }
    wave.phase = w.number("phase_degrees", 0.0) * kPi / 180.0;
    w.finish();
    return wave;
}

std::string metres(double v)
{
    char s[64];
    std::snprintf(s, sizeof s, "%.4g m", v);
    return s;
}

/// Turns the wave train's own errors ("waves[i].amplitude") into the scene's JSON paths.
ocean::OceanMapPtr makeTrain(const std::string& path, std::vector<ocean::StokesWave> waves, double depth, double g,
                             bool allowBreaking, const std::vector<size_t>& indices)
{
    try {
        return std::make_shared<const ocean::WaveTrain>(std::move(waves), depth, g, allowBreaking);
    } catch (const InputError& e) {
        std::string field = e.path();
        const std::string message = std::string(e.what()).substr(field.empty() ? 0 : field.size() + 2);
        if (field.rfind("waves[", 0) == 0) { // renumber: the train holds only the kept waves
            const size_t close = field.find(']');
            const size_t i = std::stoul(field.substr(6, close - 6));
            field = "waves[" + std::to_string(indices[i]) + "]" + field.substr(close + 1);
        }
        throw InputError(field.empty() ? path : path + "." + field, message);
    }
}

} // namespace

const OceanDefinition& Oceans::find(const std::string& name, const std::string& jsonPath) const
{
    std::vector<std::string> names;
    for (const OceanDefinition& o : list) {
        if (o.name == name) return o;
        names.push_back(o.name);
    }
    if (names.empty()) throw InputError(jsonPath, "names the ocean \"" + name + "\", but the scene has no \"oceans\"; add one");
    std::string choices;
    for (const std::string& n : names) choices += (choices.empty() ? "\"" : ", \"") + n + "\"";
    const auto guess = closestMatch(name, names);
    throw InputError(jsonPath, "unknown ocean \"" + name + "\"; the scene's oceans are " + choices +
                                   (guess ? " (did you mean \"" + *guess + "\"?)" : ""));
}

const OceanDefinition& Oceans::named(JsonObject& o, const std::string& key) const
{
    if (o.has(key)) return find(o.requiredString(key), o.childPath(key));
    if (list.size() == 1) {
        o.string(key, list.front().name); // recorded in the resolved scene
        return list.front();
    }
    throw InputError(o.childPath(key), list.empty() ? "required: add an ocean to the scene's \"oceans\" and name it here"
                                                    : "required: the scene has several oceans; name one");
}

Oceans readOceans(std::vector<JsonObject> objects, double dx, const Aabb& domain, double gravity,
                  std::vector<std::string>& warnings)
{
    Oceans oceans;
    int index = 0;
    for (JsonObject& o : objects) {
        OceanDefinition def;
        def.name = o.string("name", "ocean" + std::to_string(index++));
        for (const OceanDefinition& other : oceans.list)
            if (other.name == def.name) throw InputError(o.childPath("name"), "\"" + def.name + "\" names two oceans; names must differ");
        const double depth = o.has("depth") ? o.number("depth", 0.0, Range::positive()) : std::numeric_limits<double>::infinity();
        const double g = o.number("gravity", gravity, Range::positive());
        const bool allowBreaking = o.boolean("allow_breaking", false);

        JsonObject band = o.object("band_limit");
        const bool filter = band.boolean("enabled", true);
        const double minCells = band.number("min_cells_per_wavelength", kDefaultMinCellsPerWavelength, Range::closed(2.0, 1024.0));
        const bool keepUnresolved = band.boolean("keep_unresolved", false);
        band.finish();
        const double shortest = minCells * dx;

        std::vector<ocean::StokesWave> kept, removed, all;
        std::vector<size_t> keptIndex, removedIndex, allIndex;
        std::string removedList;
        std::vector<JsonObject> waves = o.objects("waves");
        if (waves.empty()) throw InputError(o.childPath("waves"), "required: at least one wave {\"amplitude\": a, \"wavelength\": lambda}");
        for (size_t i = 0; i < waves.size(); ++i) {
            const std::string path = waves[i].path();
            const ocean::StokesWave w = readWave(waves[i]);
            all.push_back(w);
            allIndex.push_back(i);
            if (w.wavelength >= shortest || (!filter && keepUnresolved)) {
                kept.push_back(w);
                keptIndex.push_back(i);
                if (w.wavelength < shortest)
                    warnings.push_back(path + ": " + metres(w.wavelength) + " is simulated although the grid carries waves of at least " +
                                       metres(shortest) + " (band_limit.keep_unresolved); the window will drift from the "
                                       "procedural surface [SS17 Fig. 9b]");
            } else if (filter) {
                removed.push_back(w);
                removedIndex.push_back(i);
                removedList += (removedList.empty() ? "" : ", ") + path + " (" + metres(w.wavelength) + ")";
            } else {
                throw InputError(path + ".wavelength",
                                 metres(w.wavelength) + " is " + std::to_string(int(w.wavelength / dx)) + " cells; the grid carries waves of at least " +
                                     metres(shortest) + " (" + std::to_string(int(minCells)) +
                                     " cells, band_limit.min_cells_per_wavelength). Turn band_limit.enabled on to leave it to "
                                     "the far field, refine the grid, or set band_limit.keep_unresolved to simulate it anyway");
            }
        }
        if (!removedList.empty())
            warnings.push_back(o.path() + ": left out of the simulated ocean, shorter than " + metres(shortest) + " (" +
                               std::to_string(int(minCells)) + " cells): " + removedList);
        if (kept.empty())
            throw InputError(o.childPath("waves"), "every wave is shorter than the band limit " + metres(shortest) +
                                                       "; nothing is left to simulate (refine the grid or lower "
                                                       "band_limit.min_cells_per_wavelength)");
        def.map = makeTrain(o.path(), std::move(kept), depth, g, allowBreaking, keptIndex);
        if (!removed.empty()) def.removedBand = makeTrain(o.path(), std::move(removed), depth, g, allowBreaking, removedIndex);
        def.farField = def.removedBand ? makeTrain(o.path(), std::move(all), depth, g, allowBreaking, allIndex) : def.map;

        JsonObject surface = o.object("surface");
        const Vec3d lo = surface.vec3("min", domain.min), hi = surface.vec3("max", domain.max);
        if (!(hi[0] > lo[0] && hi[1] > lo[1]))
            throw InputError(surface.childPath("max"), "must exceed surface.min in x and y");
        def.surfaceVoxel = surface.number("voxel_size", dx, Range::positive());
        const double reach = def.farField->displacementBound();
        def.surfaceExtent = Aabb{{lo[0], lo[1], -reach - 2 * def.surfaceVoxel}, {hi[0], hi[1], reach + 2 * def.surfaceVoxel}};
        const double columns = (hi[0] - lo[0]) / def.surfaceVoxel * ((hi[1] - lo[1]) / def.surfaceVoxel);
        if (columns > 1e8)
            throw InputError(surface.childPath("voxel_size"), "gives " + std::to_string(size_t(columns)) +
                                                               " surface columns (over 1e8); use a larger voxel or a smaller extent");
        surface.finish();
        o.finish();
        oceans.list.push_back(std::move(def));
    }
    return oceans;
}

fab::MaterialVelocityPtr readOceanMaterial(JsonObject& m, const Oceans& oceans, const std::string& defaultOcean)
{
    const OceanDefinition* def;
    if (!m.has("ocean") && !defaultOcean.empty()) {
        m.string("ocean", defaultOcean);
        def = &oceans.find(defaultOcean, m.childPath("ocean"));
    } else {
        def = &oceans.named(m, "ocean");
    }
    const ocean::MaterialDepth depth = m.enumeration<ocean::MaterialDepth>(
        "depth_profile", ocean::MaterialDepth::Orbital,
        {{"orbital", ocean::MaterialDepth::Orbital}, {"surface_only", ocean::MaterialDepth::SurfaceOnly}});
    return ocean::makeWaveMaterial(def->map, depth);
}

} // namespace fabsim::scene
