/// @brief The scene's oceans: wave trains by name, band-limited to the grid.
#include "fabsim/scene/OceanReader.h"

#include "fabsim/ocean/OceanTiles.h"
#include "fabsim/ocean/SpectralOcean.h"
#include "fabsim/ocean/Spectrum.h"
#include "fabsim/ocean/WaveFab.h"
#include "fabsim/ocean/WaveTrain.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <string_view>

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
                             bool allowBreaking, ocean::Superposition superposition, const std::vector<size_t>& indices)
{
    try {
        return std::make_shared<const ocean::WaveTrain>(std::move(waves), depth, g, allowBreaking, superposition);
    } catch (const InputError& e) {
        std::string field = e.path();
        const std::string message = e.message();
        if (field.rfind("waves[", 0) == 0) { // renumber: the train holds only the kept waves
            const size_t close = field.find(']');
            const size_t i = std::stoul(field.substr(6, close - 6));
            field = "waves[" + std::to_string(indices[i]) + "]" + field.substr(close + 1);
        }
        throw InputError(field.empty() ? path : path + "." + field, message);
    }
}

/// The scene path of a SpectrumParams field, for the spectral ocean's own errors: most are keys
/// of `spectrumPath` (oceans[i].spectrum), but the depth, the gravity and the band limit are the
/// ocean's own keys (oceans[i].depth, oceans[i].band_limit.min_cells_per_wavelength).
std::string spectrumFieldPath(const std::string& spectrumPath, const std::string& field)
{
    const std::string ocean = spectrumPath.substr(0, spectrumPath.rfind(".spectrum"));
    if (field == "depth" || field == "gravity") return ocean + "." + field;
    if (field == "minWavelength") return ocean + ".band_limit.min_cells_per_wavelength";
    static const std::pair<const char*, const char*> kKeys[] = {
        {"windSpeed", "wind_speed"}, {"fetch", "fetch"}, {"gamma", "gamma"}, {"spreadingExponent", "spreading_exponent"},
        {"swell", "swell"}, {"smallWaveLength", "small_wave_length"}, {"tileSize", "tile_size"},
        {"resolution", "resolution"}, {"loopPeriod", "loop_period"}, {"amplitudeScale", "amplitude_scale"},
        {"depthLayers", "depth_layers"}, {"layerTolerance", "layer_tolerance"}, {"maxWavelength", "max_wavelength"}};
    for (const auto& [name, key] : kKeys)
        if (field == name) return spectrumPath + "." + key;
    return spectrumPath + "." + field;
}

/// {"type": "jonswap", "wind_speed": 10, ...}: a Tessendorf FFT ocean (ocean/SpectralOcean.h), its
/// band (`minWavelength`) and whether to keep the complement instead.
ocean::SpectrumParams readSpectrumParams(JsonObject& o, double depth, double g, bool allowBreaking, std::vector<std::string>& warnings)
{
    ocean::SpectrumParams p;
    const std::string type = o.string("type", "jonswap");
    p.spectrum = ocean::spectrumFromName(type, o.childPath("type"));
    p.spreading = ocean::spreadingFromName(o.string("spreading", ocean::spreadingName(p.spreading)), o.childPath("spreading"));
    p.windSpeed = o.number("wind_speed", p.windSpeed, Range::positive());
    p.fetch = o.number("fetch", p.fetch, Range::positive());
    p.windDirection = o.number("wind_direction_degrees", p.windDirection);
    p.gamma = o.number("gamma", p.gamma, Range::atLeast(1.0));
    // The exponent s is the cos-2s family's own; Mitsuyasu's and Hasselmann's come from the
    // frequency and the others have none. Elsewhere it is named in a warning and left out of
    // the resolved scene.
    if (p.spreading == ocean::SpreadingKind::Cos2s) {
        p.spreadingExponent = o.number("spreading_exponent", p.spreadingExponent, Range::positive());
    } else if (o.has("spreading_exponent")) {
        warnings.push_back(o.childPath("spreading_exponent") + ": ignored with spreading \"" + ocean::spreadingName(p.spreading) + "\"" +
                           (p.spreading == ocean::SpreadingKind::Mitsuyasu || p.spreading == ocean::SpreadingKind::Hasselmann
                                ? " (its exponent follows the frequency)"
                                : " (it has no exponent)") +
                           "; it applies to \"cos2s\" only. Remove it, or set spreading to \"cos2s\"");
        o.ignore("spreading_exponent");
    }
    p.swell = o.number("swell", p.swell, Range::atLeast(-1.0));
    p.smallWaveLength = o.number("small_wave_length", p.smallWaveLength, Range::nonNegative());
    // With "tiles" the sizes are chosen (readTilePlan) and tile_size beside it is an error, so
    // the resolved scene must not gain one either (it would not read back).
    if (!o.has("tiles")) p.tileSize = o.number("tile_size", p.tileSize, Range::positive());
    p.resolution = o.integer("resolution", p.resolution, Range::closed(8, 4096));
    p.seed = uint64_t(o.integer("seed", int(p.seed), Range::nonNegative()));
    p.loopPeriod = o.number("loop_period", p.loopPeriod, Range::nonNegative());
    p.amplitudeScale = o.number("amplitude_scale", p.amplitudeScale, Range::nonNegative());
    p.maxWavelength = o.has("max_wavelength") ? o.number("max_wavelength", 0.0, Range::positive()) : p.maxWavelength;
    p.depthLayers = o.integer("depth_layers", p.depthLayers, Range::closed(0, 64));
    p.layerTolerance = o.number("layer_tolerance", p.layerTolerance, {0.0, 0.5, true, true}); // SpectralOcean's rule
    p.bandFilter = o.enumeration<ocean::BandFilter>("filter", p.bandFilter,
                                                    {{"smooth", ocean::BandFilter::Smooth}, {"sharp", ocean::BandFilter::Sharp}});
    p.depth = depth;
    p.gravity = g;
    p.allowBreaking = allowBreaking;
    return p;
}

/// `message` with each of a module's own names replaced by the scene's words for it.
std::string inSceneWords(std::string message, std::initializer_list<std::pair<std::string_view, std::string_view>> renames)
{
    for (const auto& [name, key] : renames)
        for (size_t at = message.find(name); at != std::string::npos; at = message.find(name, at + key.size()))
            message.replace(at, name.size(), key);
    return message;
}

/// A spectral ocean, its errors named by the scene's keys.
ocean::OceanMapPtr makeSpectrum(const std::string& path, const ocean::SpectrumParams& p)
{
    try {
        ocean::validate(p);
        return std::make_shared<const ocean::SpectralOcean>(p);
    } catch (const InputError& e) {
        // The spectral ocean's own names for the fixes, as the scene spells them.
        const std::string message = inSceneWords(e.message(), {{"amplitudeScale", "amplitude_scale"},
                                                                {"cut short waves with minWavelength",
                                                                 "cut short waves with small_wave_length or the band limit"},
                                                                {"or allow breaking", "or set allow_breaking"}});
        throw InputError(spectrumFieldPath(path, e.path()), message);
    }
}

/// Tiles of `base` [SS17 Sec. 7.3, Fig. 14] from `oceans[i].spectrum.tiles`: sizes chosen from
/// the widest view and the shortest wave (ocean/OceanTiles.h), their errors named by the keys.
std::vector<ocean::SpectrumParams> readTilePlan(JsonObject& t, const std::string& spectrumPath, const ocean::SpectrumParams& base,
                                                double defaultExtent, double defaultShortest, ocean::TileSettings& s)
{
    // At most the widest domain fabsim takes (1e6 m): past it a tile's window is below rounding.
    s.largestExtent = t.number("largest_extent", defaultExtent, Range{0.0, 1e6, true, false});
    s.shortestWavelength = t.number("shortest_wavelength", defaultShortest, Range{0.0, 1e6, true, false});
    s.lowestMode = t.integer("lowest_mode", s.lowestMode, Range::closed(1, 64));
    s.highFraction = t.number("high_fraction", s.highFraction, {0.0, 1.0, true, false});
    s.ratio = t.has("ratio") ? t.number("ratio", 0.0, Range::atLeast(2.0)) : 0.0;
    try {
        return ocean::planTiles(base, s);
    } catch (const InputError& e) {
        const std::string field = e.path();
        // The planner's own names for its settings, as the scene spells them.
        const std::string message = inSceneWords(e.message(), {{"lowestMode", "tiles.lowest_mode"}, {"give a ratio", "give tiles.ratio"}});
        static const std::pair<const char*, const char*> kKeys[] = {{"tiles.ratio", "ratio"},
                                                                    {"tiles.largestExtent", "largest_extent"},
                                                                    {"tiles.shortestWavelength", "shortest_wavelength"},
                                                                    {"tiles.lowestMode", "lowest_mode"},
                                                                    {"tiles.highFraction", "high_fraction"}};
        for (const auto& [name, key] : kKeys)
            if (field == name) throw InputError(t.childPath(key), message);
        throw InputError(spectrumFieldPath(spectrumPath, field), message);
    }
}

/// The smallest eigenvalue J- of the horizontal Jacobian of `map`'s surface (labels at h = 0;
/// the spec's Jacobian criterion, ocean-waves P8) at the `perSide`^2 nodes of a square of side
/// `side` from (x0, y0), at `times` times over `period`; `worstTime` receives where it is.
double worstSurfaceJacobian(const ocean::OceanMap& map, double x0, double y0, double side, int perSide, double period, int times,
                            double& worstTime)
{
    double worst = 1.0;
    for (int n = 0; n < times; ++n) {
        const double t = period * n / times;
        for (int j = 0; j < perSide; ++j)
            for (int i = 0; i < perSide; ++i) {
                const Mat3d J = map.jacobian({x0 + side * i / perSide, y0 + side * j / perSide, 0.0}, t);
                const double jxx = J.m[0][0], jyy = J.m[1][1], jxy = 0.5 * (J.m[0][1] + J.m[1][0]);
                const double jMinus = 0.5 * (jxx + jyy) - std::sqrt(0.25 * (jxx - jyy) * (jxx - jyy) + jxy * jxy);
                if (jMinus < worst) {
                    worst = jMinus;
                    worstTime = t;
                }
            }
    }
    return worst;
}

/// Whether some wavenumber of `p`'s lattice carries power through its tile window and band
/// filter (a tile whose whole band lies beyond the grid's cut carries nothing there).
bool carriesPower(const ocean::SpectrumParams& p)
{
    const double dk = 2.0 * kPi / p.tileSize, kMax = std::sqrt(2.0) * kPi * p.resolution / p.tileSize;
    for (int m = 0; m <= 512; ++m) {
        const double k = dk * std::pow(kMax / dk, m / 512.0);
        if (ocean::tileWindow(p, k) * ocean::bandFilter(p, k) > 0.0) return true;
    }
    return false;
}

} // namespace

namespace {

class OceanDetail final : public SurfaceDetail {
public:
    /// Well above the surface (labels with h beyond a quarter of the band limit's wavelength:
    /// spray, splashes) the detail fades as e^{-k (h - lambda / 4)}, k the band limit's
    /// wavenumber, as the removed waves decay below it. Nearer than that it is whole: the
    /// voxels beside the zero level set where the mesh crosses (a fade from h = 0 moved the
    /// written surface, RMS 0.65 against 0.47 mm in the test).
    OceanDetail(ocean::OceanMapPtr simulated, ocean::OceanMapPtr removed, double bandLimit)
        : mSimulated(std::move(simulated)), mRemoved(std::move(removed)), mFadeRate(bandLimit > 0.0 ? 2.0 * kPi / bandLimit : 0.0),
          mFadeStart(0.25 * bandLimit)
    {
    }
    void sample(std::span<const Vec3d> ys, double t, std::span<Vec3d> offsets, std::span<Vec3d> velocities) const override
    {
        // The point p of the simulated surface that the detail moves to y solves
        // p = y - D_r(l(p)): two fixed-point steps from p = y leave an error of order
        // (k_r a_r)^2 a_r, one k_r a_r^2 (in the test, a_r = 8 mm: RMS 0.47 mm against the far
        // field with two, 0.77 mm with one, 5.65 mm without the detail). The
        // second step's label is the first's moved by J^{-1} (p - y), the simulated map's
        // Jacobian there: one inversion per point.
        for (size_t n = 0; n < ys.size(); ++n) {
            const ocean::OceanMap::Inversion r = mSimulated->label(ys[n], t);
            const double det = determinant(r.jacobian);
            if (!r.converged || !(det > 1e-9)) { // no label (air above a steep trough): no detail
                offsets[n] = velocities[n] = Vec3d(0.0);
                continue;
            }
            // Labels above the surface take the surface's detail (e^{kh} would amplify it), faded.
            const auto detailAt = [&](const Vec3d& l, Vec3d& velocity) {
                const Vec3d surface(l[0], l[1], std::min(l[2], 0.0));
                const double fade = l[2] > mFadeStart ? std::exp(-mFadeRate * (l[2] - mFadeStart)) : 1.0;
                velocity = mRemoved->velocity(surface, t) * fade;
                return (mRemoved->position(surface, t) - surface) * fade;
            };
            const Vec3d d1 = detailAt(r.label, velocities[n]);
            offsets[n] = detailAt(r.label - solve(r.jacobian, d1, det), velocities[n]);
        }
    }
    double bound() const override { return mRemoved->displacementBound(); }

private:
    ocean::OceanMapPtr mSimulated, mRemoved;
    double mFadeRate, mFadeStart; ///< 1/m, m
};

} // namespace

std::shared_ptr<const SurfaceDetail> makeOceanDetail(const OceanDefinition& ocean)
{
    if (!ocean.removedBand) return nullptr;
    return std::make_shared<const OceanDetail>(ocean.map, ocean.removedBand, ocean.bandLimit);
}

std::vector<WallContact> oceanAtWalls(const ocean::OceanMap& ocean, const Shape& labelShape, const GridSpec& grid)
{
    constexpr int kPerSide = 24;
    // s: unevenly spaced, so that no period of 1-10 s puts all of them on one phase
    constexpr double kTimes[] = {0.0, 1.3, 3.7, 6.1};
    std::vector<WallContact> contacts;
    if (ocean.isStill()) return contacts;
    const Vec3d lo = grid.origin, hi = grid.maxCorner();
    const double top = std::min(hi[2], 0.0); // labels of the water: h <= 0
    if (top <= lo[2]) return contacts;
    const auto along = [&](int axis, int n) { // the n-th of kPerSide samples across the water's span of `axis`
        const double end = axis == 2 ? top : hi[axis];
        return lo[axis] + (end - lo[axis]) * (n + 0.5) / kPerSide;
    };
    double surface = 0.0;
    for (const double t : kTimes)
        for (int j = 0; j < kPerSide; ++j)
            for (int i = 0; i < kPerSide; ++i) {
                const Vec3d l{along(0, i), along(1, j), 0.0};
                const Vec3d d = ocean.position(l, t) - l;
                surface += dot(d, d);
            }
    surface /= double(std::size(kTimes) * kPerSide * kPerSide);
    if (surface <= 0.0) return contacts;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            Vec3d label;
            label[axis] = side == 0 ? lo[axis] + 0.5 * grid.dx : hi[axis] - 0.5 * grid.dx; // the first cells' centres
            if (axis == 2 && label[2] > 0.0) continue; // a floor or top in the air (a top above the sea, usually)
            double normal = 0.0;
            size_t count = 0;
            for (int j = 0; j < kPerSide; ++j)
                for (int i = 0; i < kPerSide; ++i) {
                    label[a1] = along(a1, i);
                    label[a2] = along(a2, j);
                    if (labelShape.signedDistance(label) >= 0.0) continue;
                    for (const double t : kTimes) {
                        const double dn = ocean.position(label, t)[axis] - label[axis];
                        normal += dn * dn;
                        ++count;
                    }
                }
            if (count > 0) contacts.push_back({axis, side, std::sqrt(normal / double(count) / surface)});
        }
    return contacts;
}

std::string describeWall(const GridSpec& grid, int axis, int side)
{
    const double at = side == 0 ? grid.origin[axis] : grid.maxCorner()[axis];
    const std::string where = std::string(1, "xyz"[axis]) + " = " + metres(at);
    if (axis == 2) return std::string(side == 0 ? "the floor (" : "the top (") + where + ")";
    return "the " + where + " wall";
}

std::string describeTiles(const OceanDefinition& ocean)
{
    if (ocean.tileSizes.size() < 2) return {};
    std::string text = std::to_string(ocean.tileSizes.size()) + " tiles";
    if (ocean.simulatedTiles < ocean.tileSizes.size())
        text += " (" + std::to_string(ocean.simulatedTiles) + " simulated, the rest beyond the band limit)";
    text += ":";
    for (size_t i = 0; i < ocean.tileSizes.size(); ++i) text += (i ? ", " : " ") + metres(ocean.tileSizes[i]);
    return text;
}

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
        if (def.name == "none" || def.name.empty())
            throw InputError(o.childPath("name"), "\"" + def.name + "\" cannot name an ocean (a probe's \"reference\": \"none\" "
                                                  "means no ocean); give another name, e.g. \"sea\"");
        const double depth = o.has("depth") ? o.number("depth", 0.0, Range::positive()) : std::numeric_limits<double>::infinity();
        // As solver.gravity: past 1000 m/s^2 it is a unit mistake (and an absurd flow).
        // Labels below the bed move by a continuation of cosh and sinh, not as water: the
        // domain's floor should not lie below it.
        if (std::isfinite(depth) && domain.min[2] < -depth - 0.5 * dx)
            warnings.push_back(o.childPath("depth") + ": the bed at z = " + metres(-depth) + " lies above the domain's floor (z = " +
                               metres(domain.min[2]) + "): liquid and FABs below the bed move by no ocean's motion. Give the "
                               "depth of the floor (" + metres(-domain.min[2]) + "), or raise domain.min");
        const double g = o.number("gravity", gravity, Range{0.0, 1000.0, true, false});
        const bool allowBreaking = o.boolean("allow_breaking", false);

        JsonObject band = o.object("band_limit");
        const bool filter = band.boolean("enabled", true);
        const double minCells = band.number("min_cells_per_wavelength", ocean::kMinCellsPerWavelength, Range::closed(2.0, 1024.0));
        const bool keepUnresolved = band.boolean("keep_unresolved", false);
        if (filter && keepUnresolved) {
            warnings.push_back(band.childPath("keep_unresolved") + ": ignored while band_limit.enabled is true (the band limit "
                                                                   "leaves the unresolved waves to the far field); set enabled to "
                                                                   "false to simulate them anyway [SS17 Fig. 9b], or remove it");
            band.ignore("keep_unresolved");
        }
        band.finish();
        JsonObject lattice = o.object("inverse_lattice");
        const bool useLattice = lattice.boolean("enabled", true);
        const double nodesPerWavelength = lattice.number("nodes_per_wavelength", 8.0, Range::closed(4.0, 64.0));
        lattice.finish();
        const double shortest = minCells * dx;
        def.bandLimit = filter ? shortest : 0.0;

        std::vector<ocean::StokesWave> kept, removed, all;
        std::vector<size_t> keptIndex, removedIndex, allIndex;
        std::string removedList;
        std::vector<JsonObject> waves = o.objects("waves");
        const bool hasSpectrum = o.has("spectrum");
        if (waves.empty() && !hasSpectrum)
            throw InputError(o.childPath("waves"), "required: at least one wave {\"amplitude\": a, \"wavelength\": lambda}, "
                                                   "or a \"spectrum\" (docs/ocean.md)");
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
        if (kept.empty() && !waves.empty() && !hasSpectrum)
            throw InputError(o.childPath("waves"), "every wave is shorter than the band limit " + metres(shortest) +
                                                       "; nothing is left to simulate (refine the grid or lower "
                                                       "band_limit.min_cells_per_wavelength)");
        // The waves' sum: the linear one of [SS17 eq. 4], or corrected so that the water keeps its
        // volume to second order, as the simulated water does (ocean/WaveTrain.h).
        if (o.has("superposition") && waves.empty())
            throw InputError(o.childPath("superposition"), "applies to \"waves\"; a spectrum's components add linearly. "
                                                           "Remove it, or give the waves");
        const ocean::Superposition superposition =
            waves.empty() ? ocean::Superposition::Linear
                          : o.enumeration<ocean::Superposition>(
                                "superposition", ocean::Superposition::VolumeCorrected,
                                {{"volume_corrected", ocean::Superposition::VolumeCorrected}, {"linear", ocean::Superposition::Linear}});
        const bool corrected = superposition == ocean::Superposition::VolumeCorrected;
        std::vector<ocean::OceanMapPtr> simulated, removedParts, farParts;
        if (!kept.empty()) simulated.push_back(makeTrain(o.path(), kept, depth, g, allowBreaking, superposition, keptIndex));
        if (!removed.empty())
            removedParts.push_back(makeTrain(o.path(), std::move(removed), depth, g, allowBreaking, superposition, removedIndex));
        // The far field is what the window's outputs show (the simulated waves plus the removed
        // band): with the correction, each train corrected on its own, so that no pair between
        // the two is in one and not in the other.
        if (corrected && !simulated.empty() && !removedParts.empty()) {
            farParts.push_back(simulated.front());
            farParts.push_back(removedParts.front());
        } else if (!all.empty()) {
            farParts.push_back(kept.size() == all.size() ? simulated.front()
                                                         : makeTrain(o.path(), std::move(all), depth, g, allowBreaking, superposition, allIndex));
        }
        JsonObject surface = o.object("surface");
        const Vec3d lo = surface.horizontal("min", domain.min), hi = surface.horizontal("max", domain.max);
        if (!(hi[0] > lo[0] && hi[1] > lo[1]))
            throw InputError(surface.childPath("max"), "must exceed surface.min in x and y");
        def.surfaceVoxel = surface.number("voxel_size", dx, Range::positive());
        if (hasSpectrum) {
            JsonObject spectrum = o.object("spectrum");
            const std::string path = spectrum.path();
            const bool tiled = spectrum.has("tiles");
            if (tiled && spectrum.has("tile_size"))
                throw InputError(spectrum.childPath("tile_size"), "is chosen by \"tiles\" (from tiles.largest_extent and "
                                                                  "tiles.shortest_wavelength); remove tile_size or tiles");
            ocean::SpectrumParams p = readSpectrumParams(spectrum, depth, g, allowBreaking, warnings);
            // One tile, or tiles from the widest view (default: the far-field surface, at least the
            // domain) down to the shortest wave the far-field surface shows (4 of its voxels).
            std::vector<ocean::SpectrumParams> plan{p};
            ocean::TileSettings settings;
            if (tiled) {
                JsonObject t = spectrum.object("tiles");
                const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], domain.max[0] - domain.min[0], domain.max[1] - domain.min[1]});
                plan = readTilePlan(t, path, p, extent, 4.0 * def.surfaceVoxel, settings);
                t.finish();
            }
            spectrum.finish();
            // The periodic ocean repeats every (largest) tile: a domain wider than that would
            // simulate the same water twice side by side.
            const double span = std::max(domain.max[0] - domain.min[0], domain.max[1] - domain.min[1]);
            if (plan.front().tileSize < span)
                throw InputError(tiled ? path + ".tiles.largest_extent" : path + ".tile_size",
                                 "the domain spans " + metres(span) + " but the spectrum repeats every " + metres(plan.front().tileSize) +
                                     ": the window would hold the same waves twice; raise it to at least " + metres(span) +
                                     (tiled ? "" : " (or use \"tiles\")"));
            const auto tiles = [&](std::vector<ocean::SpectrumParams> ps) -> ocean::OceanMapPtr {
                std::vector<ocean::OceanMapPtr> parts;
                for (const ocean::SpectrumParams& q : ps) parts.push_back(makeSpectrum(path, q));
                if (parts.size() == 1) return parts.front();
                return std::make_shared<const ocean::OceanSum>(std::move(parts));
            };
            // The lattice's shortest wave is 2 L / N (its Nyquist); the grid's is `shortest`.
            // A tiled plan's smallest tile fades out over the octave above its shortest wave.
            const double latticeShortest = std::max(2.0 * plan.back().tileSize / p.resolution, tiled ? 0.5 * settings.shortestWavelength : 0.0);
            if (filter) {
                // Each tile band-limited to the grid; tiles with nothing left are not simulated,
                // and the removed band holds every tile's complement that carries power.
                std::vector<ocean::SpectrumParams> kept, rest;
                for (ocean::SpectrumParams q : plan) {
                    q.minWavelength = shortest;
                    if (carriesPower(q) || plan.size() == 1) kept.push_back(q);
                    q.band = ocean::OceanBand::Removed;
                    if (plan.size() == 1 ? latticeShortest < shortest : carriesPower(q)) rest.push_back(q);
                }
                if (kept.empty())
                    throw InputError(o.childPath("band_limit.min_cells_per_wavelength"),
                                     "every tile's waves are shorter than the band limit " + metres(shortest) +
                                         "; nothing is left to simulate (refine the grid or lower band_limit.min_cells_per_wavelength)");
                def.simulatedTiles = kept.size();
                simulated.push_back(tiles(kept));
                farParts.push_back(tiles(plan));
                if (!rest.empty()) removedParts.push_back(tiles(rest));
            } else {
                const std::string resolutionKey = tiled ? path + ".tiles.shortest_wavelength" : path + ".resolution";
                // Tiles carry waves down to half their shortest wavelength (or their lattice's limit).
                if (latticeShortest < shortest && !keepUnresolved)
                    throw InputError(resolutionKey,
                                     std::string(tiled ? "the tiles carry waves down to " : "the spectrum's lattice carries waves down to 2 tile_size / resolution = ") +
                                         metres(latticeShortest) + ", shorter than the grid carries (" + metres(shortest) + ", " +
                                         std::to_string(int(minCells)) + " cells); turn band_limit.enabled on (the short waves then go to the far field), " +
                                         (tiled ? "raise tiles.shortest_wavelength to " + metres(2.0 * shortest)
                                                : "lower the resolution to " + std::to_string(int(2.0 * p.tileSize / shortest)) + " or less") +
                                         ", or set band_limit.keep_unresolved");
                if (latticeShortest < shortest)
                    warnings.push_back(path + ": simulates waves down to " + metres(latticeShortest) + " although the grid carries " +
                                       metres(shortest) + " (band_limit.keep_unresolved): the window will drift [SS17 Fig. 9b]");
                def.simulatedTiles = plan.size();
                simulated.push_back(tiles(plan));
                farParts.push_back(simulated.back());
            }
            // A spectrum whose parameters leave it nothing (a fetch of 1e-300 m, a wind of 1e-300
            // m/s, a small_wave_length past the tile) simulates a flat sea without a word.
            if (const double high = simulated.back()->displacementBound(); high < 1e-3 * dx)
                warnings.push_back(path + ": its simulated waves are at most " + metres(high) + " high, under a thousandth of a " +
                                   "cell: the window will be flat. Check wind_speed, fetch, amplitude_scale and small_wave_length, "
                                   "or the band limit (" + metres(shortest) + ")");
            for (const ocean::SpectrumParams& q : plan) def.tileSizes.push_back(q.tileSize);
            if (plan.size() > 1 && !allowBreaking) {
                // Each tile passed the steepness limits on its own; their sum must too, where the
                // solver inverts it: the simulated (band-limited) ocean is refused if it folds.
                // The far field, with the short waves of every tile, only warns (its rendered
                // surface would show loops). Sampled over the domain (at least the smallest tile)
                // at about the smallest tile's node spacing (at most 2 N per side), at 4 times of
                // a peak period; with the scene's waves when it has some.
                const double period = 2.0 * kPi / ocean::peakOmega(p);
                const double side = std::max({plan.back().tileSize, domain.max[0] - domain.min[0], domain.max[1] - domain.min[1]});
                const int perSide = std::min(2 * p.resolution, int(std::ceil(side / plan.back().tileSize * p.resolution)));
                const auto worstOf = [&](const ocean::OceanMap& map, double& when) {
                    return worstSurfaceJacobian(map, domain.min[0], domain.min[1], side, perSide, period, 4, when);
                };
                const double limit = ocean::minimumSurfaceJacobian();
                const bool withWaves = simulated.size() > 1;
                const ocean::OceanMapPtr simulatedSum = withWaves ? std::make_shared<const ocean::OceanSum>(simulated) : simulated.back();
                double when = 0.0;
                const double worst = worstOf(*simulatedSum, when);
                if (worst < limit) {
                    // 1 - J- grows linearly with the amplitudes; 2% below the line for the rounding.
                    const double scale = 0.98 * p.amplitudeScale * (1.0 - limit) / (1.0 - worst);
                    throw InputError(path + ".amplitude_scale",
                                     std::string(withWaves ? "the simulated tiles and waves" : "the simulated tiles") +
                                         " together fold the surface toward a cusp: its horizontal Jacobian J- falls to " + shortNumber(worst) +
                                         " at t = " + shortNumber(when) + " s, below " + shortNumber(limit) +
                                         " (the Jacobian criterion for spectra, ocean-waves P8; each tile alone passes); lower "
                                         "amplitude_scale to about " + shortNumber(scale) +
                                         (withWaves ? " or the waves' amplitudes" : " (or the wind speed)") + ", or set allow_breaking");
                }
                const double farWorst = farParts.back() == simulated.back() ? worst : worstOf(*farParts.back(), when);
                if (farWorst < limit)
                    warnings.push_back(path + ": the far field's tiles together fold the surface (J- " + shortNumber(farWorst) + " at t = " +
                                       shortNumber(when) + " s, below " + shortNumber(limit) + "): `fabsim ocean`'s surface and the "
                                       "re-applied detail may show loops; raise tiles.shortest_wavelength or lower amplitude_scale");
            }
        }
        if (simulated.empty())
            throw InputError(o.childPath("waves"), "every wave is shorter than the band limit " + metres(shortest) +
                                                       "; nothing is left to simulate (refine the grid or lower "
                                                       "band_limit.min_cells_per_wavelength)");
        const auto combine = [](std::vector<ocean::OceanMapPtr> parts) -> ocean::OceanMapPtr {
            if (parts.empty()) return nullptr;
            if (parts.size() == 1) return parts.front();
            return std::make_shared<const ocean::OceanSum>(std::move(parts));
        };
        def.map = combine(std::move(simulated));
        if (useLattice) // the FABs' labels and velocities from a lattice over the domain (InverseLattice.h)
            def.inverse = std::make_shared<const ocean::InverseCache>(
                def.map, domain.expanded(2.0 * dx), ocean::inverseLatticeSpacing(*def.map, dx, nodesPerWavelength));
        def.removedBand = combine(std::move(removedParts));
        def.farField = combine(std::move(farParts));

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
    return ocean::makeWaveMaterial(def->map, depth, def->inverse);
}

} // namespace fabsim::scene
