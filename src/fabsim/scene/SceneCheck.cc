/// @brief Memory estimate and "simulates nothing" warnings, from samples at cell centres.
///
/// Threading: the samples of one region run in a TBB parallel_for over z-layers; counts are
/// summed per layer, then in layer order (deterministic).
#include "fabsim/scene/SceneCheck.h"

#include "fabsim/core/Error.h"
#include "fabsim/core/Parallel.h"
#include "fabsim/fab/ShapeSequence.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace fabsim::scene {

namespace {

// Bytes per grid cell: MacGrid (three face fields of doubles: velocity, FLIP's u* (only with
// FLIP) and the boundary velocity (only with solids or FABs); open fractions in float; three
// face masks; solid, liquid and pressure doubles; solid owner) 119, Simulation (particle phi,
// ghost mask, two cell-start tables) 17, projection (row index, released mask) 5, the
// multigrid's cell-to-row maps (4 bytes on the fine grid, 1/8 of it on the next) 5, and the
// stage scratch (particle-to-grid weights, node distances, extrapolation marks, output
// sampling) measured as the rest of the peak RSS (bench/RESULTS.md).
constexpr double kBytesPerCell = 119 + 17 + 5 + 5 + 40;
// Bytes per liquid cell: the PCG vectors (6 doubles), MIC(0) preconditioner and matrix rows with
// their cell (4 * 8 + 4 * 4), and the multigrid per row (coordinates, inverse diagonal, transfer
// weight, residual, colour list: 34) plus its coarse levels (about 1/7 of the rows with their
// matrices and vectors: 16).
constexpr double kBytesPerLiquidCell = 6 * 8 + 8 + 4 * 8 + 4 * 4 + 34 + 16;
// Bytes per particle: position, velocity and APIC matrix in float, id, birth time, FAB index
// (80), the sort's scratch while it runs (order 4, one gather buffer of 12 bytes that also holds
// the cells, and moves C in three passes), times 1.5 for the spare capacity of growing arrays
// and per-thread scratch.
constexpr double kBytesPerParticle = (80 + 4 + 12) * 1.5;
// Per particle while a frame goes out: its snapshot (position, velocity, id, FAB; age, speed,
// vorticity floats: 72; scene/Runner.cc) and the VDB point copies (float position and velocity,
// attributes, index: 64); the encoded checkpoint (80: the particle attributes as stored). Writing
// in the background holds two snapshots and up to two checkpoints (one written, one taken).
constexpr double kSnapshotBytesPerParticle = 72, kVdbBytesPerParticle = 64, kCheckpointBytesPerParticle = 80;
// The program before it allocates a grid: code, OpenVDB and TBB initialisation.
constexpr double kBaseBytes = 60.0 * 1024 * 1024;
// Level-set sequence frames held at once (the frames around the step's ends).
constexpr int kCachedSequenceFrames = 3;
// Samples per region at most (the sampling stride grows beyond).
constexpr double kMaxSamples = 1 << 20;

struct RegionSample {
    double inDomain = 0;  ///< cells of the region inside the domain (weighted by the stride)
    double seeded = 0;    ///< of those, outside every solid at t = 0
    int coveringSolid = -1; ///< a solid that covers some of the region (for the message)
};

/// Count the cells of `inside` (negative = inside) within `box` (clipped to the domain),
/// and those not inside any solid at t = 0.
template <typename Inside>
RegionSample sampleRegion(const Scene& scene, const Aabb& box, Inside inside)
{
    RegionSample out;
    const GridSpec& spec = scene.params.grid;
    const Aabb clipped = box.intersected({spec.origin, spec.maxCorner()});
    if (clipped.isEmpty()) return out;
    Vec3i lo, hi;
    spec.cellRange(clipped, lo, hi);
    const double cells = double(std::max(0, hi[0] - lo[0])) * std::max(0, hi[1] - lo[1]) * std::max(0, hi[2] - lo[2]);
    if (cells <= 0) return out;
    const int stride = std::max(1, int(std::ceil(std::cbrt(cells / kMaxSamples))));
    const double weight = double(stride) * stride * stride;
    BoundaryList solids;
    for (const KinematicSolid& s : scene.solids) solids.push_back(std::make_shared<RigidBoundary>(s.shape, 0.0));
    const int layers = (hi[2] - lo[2] + stride - 1) / stride;
    std::vector<RegionSample> perLayer(size_t(std::max(0, layers)));
    tbb::parallel_for(0, layers, [&](int layer) {
        RegionSample& r = perLayer[size_t(layer)];
        const int k = lo[2] + layer * stride;
        for (int j = lo[1]; j < hi[1]; j += stride)
            for (int i = lo[0]; i < hi[0]; i += stride) {
                const Vec3d x = spec.cellCenter(i, j, k);
                if (!inside(x)) continue;
                r.inDomain += weight;
                int covering = -1;
                for (size_t s = 0; s < solids.size() && covering < 0; ++s)
                    if (solids[s]->signedDistance(x) < 0) covering = int(s);
                if (covering < 0) r.seeded += weight;
                else if (r.coveringSolid < 0) r.coveringSolid = covering;
            }
    });
    for (const RegionSample& r : perLayer) {
        out.inDomain += r.inDomain;
        out.seeded += r.seeded;
        if (out.coveringSolid < 0) out.coveringSolid = r.coveringSolid;
    }
    return out;
}

std::string formatBox(const Aabb& b)
{
    std::ostringstream s;
    s << "[" << b.min[0] << ", " << b.min[1] << ", " << b.min[2] << "] to [" << b.max[0] << ", " << b.max[1] << ", "
      << b.max[2] << "]";
    return s.str();
}

/// True when the FAB can add liquid: it has a material velocity (not the naive wall) and its
/// shape reaches into the domain at some frame of the run.
bool canSource(const Scene& scene, const fab::Fab& f)
{
    if (!f.material) return false;
    const GridSpec& spec = scene.params.grid;
    const Aabb domain{spec.origin, spec.maxCorner()};
    const double end = scene.frames / scene.params.frameRate;
    constexpr int kTimes = 8;
    for (int n = 0; n <= kTimes; ++n) {
        const fab::BoundaryPtr shape = f.shape->sampleAt(end * n / kTimes);
        if (!shape->bounds().intersected(domain).isEmpty()) return true;
    }
    return false;
}

bool isSequence(const fab::Fab& f) { return dynamic_cast<const fab::ShapeSequence*>(f.shape.get()) != nullptr; }

} // namespace

SceneCheck checkScene(const Scene& scene)
{
    SceneCheck check;
    const GridSpec& spec = scene.params.grid;
    const Aabb domain{spec.origin, spec.maxCorner()};
    const double ppc = scene.params.seeding.particlesPerCell;
    double seededCells = 0;
    for (size_t l = 0; l < scene.liquids.size(); ++l) {
        const Shape& shape = *scene.liquids[l].shape;
        const std::string where = "liquid[" + std::to_string(l) + "].shape";
        const RegionSample r = sampleRegion(scene, shape.bounds(), [&](const Vec3d& x) { return shape.signedDistance(x) < 0; });
        seededCells += r.seeded;
        if (r.inDomain == 0 && shape.bounds().intersected(domain).isEmpty())
            check.warnings.push_back(where + ": lies outside the domain (the shape spans " + formatBox(shape.bounds()) +
                                     ", the domain " + formatBox(domain) + "), so no liquid is seeded from it; move it "
                                     "inside domain.min / domain.max");
        else if (r.inDomain == 0)
            check.warnings.push_back(where + ": holds no cell centre of the grid (it is thinner than a cell, dx = " +
                                     std::to_string(spec.dx) + " m), so little or no liquid is seeded from it; "
                                     "make it thicker or the grid finer");
        else if (r.seeded == 0)
            check.warnings.push_back(where + ": lies inside solids[" + std::to_string(r.coveringSolid) + "] (\"" +
                                     scene.solids[size_t(r.coveringSolid)].name + "\") at t = 0, so no liquid is seeded "
                                     "from it; move the liquid or the solid");
    }
    bool sources = false;
    double fabBandCells = 0;
    for (const fab::Fab& f : scene.fabs) {
        if (!canSource(scene, f)) continue;
        sources = true;
        // One seeding band (2 cells) around the FAB inside the domain: the particles it adds
        // per step; the liquid it sources over the run may be more.
        const fab::BoundaryPtr b = f.shape->sampleAt(0.0);
        const double band = 2 * spec.dx;
        fabBandCells += sampleRegion(scene, b->bounds().expanded(band), [&](const Vec3d& x) {
                            const double d = b->signedDistance(x);
                            return d >= 0 && d < band;
                        }).seeded;
    }
    if (seededCells == 0 && !sources)
        check.warnings.push_back("the scene simulates nothing: no liquid is seeded (\"liquid\" " +
                                 std::string(scene.liquids.empty() ? "is empty" : "lies outside the domain or inside solids") +
                                 ") and no FAB can add any; add a liquid region inside the domain, or a FAB with a material");

    MemoryEstimate& m = check.memory;
    m.cells = size_t(spec.resolution[0]) * size_t(spec.resolution[1]) * size_t(spec.resolution[2]);
    m.particles = size_t(ppc * (seededCells + fabBandCells));
    const double liquidCells = std::min(double(m.cells), seededCells + fabBandCells);
    const bool boundaries = !scene.solids.empty() || !scene.fabs.empty();
    const double cellBytes = kBytesPerCell - (scene.params.transfer.scheme == transfer::Scheme::Flip ? 0.0 : 24.0) -
                             (boundaries ? 0.0 : 24.0);
    m.gridBytes = cellBytes * double(m.cells) + kBytesPerLiquidCell * liquidCells;
    m.particleBytes = kBytesPerParticle * double(m.particles);
    for (const fab::Fab& f : scene.fabs) {
        if (isSequence(f)) m.fabBytes += kCachedSequenceFrames * 8.0 * double(m.cells) * sizeof(float);
        // Its bands (cell centres at t and t + dt, nodes), about: a tile table of 48 bytes per 64
        // points, and 8 bytes per point of the band tiles that are not one plane (fab/FabBand.h),
        // counted here as if every tile were one (a lake's hold about a quarter of it; partial
        // tiles and the pool's growth slack can add some 30% on a small or thin grid).
        m.fabBytes += 3 * (8.0 + 48.0 / 64.0) * double(m.cells);
    }
    // The written surface: a narrow band (6 voxels) at dx / refinement over six times the
    // domain's horizontal area (a splash: the 48^3 dam break's surface VDB grows 7x from frame
    // 0 to its largest), 40 bytes per band voxel (index, distances, velocity) and as much again
    // in the VDB and mesh being written.
    const OutputSettings& out = scene.output;
    const double copies = out.writeInBackground ? 2.0 : 1.0;
    if (out.surfaceVdb || out.surfaceObj) {
        const double r = out.surfaceRefinement;
        const double area = 6.0 * spec.resolution[0] * spec.resolution[1] * r * r;
        m.outputBytes += area * 6 * (40 * copies + 40);
    }
    const double n = double(m.particles);
    if (out.particlesVdb || out.particlesPly) m.outputBytes += (kSnapshotBytesPerParticle * copies + kVdbBytesPerParticle) * n;
    if (out.checkpointEvery > 0) m.outputBytes += kCheckpointBytesPerParticle * copies * n;
    if (out.preview) m.outputBytes += copies * sizeof(double) * double(m.cells); // the liquid phi it renders
    m.baseBytes = kBaseBytes;
    return check;
}

std::vector<std::string> allWarnings(const Scene& scene, const SceneCheck& check)
{
    std::vector<std::string> warnings = scene.warnings;
    warnings.insert(warnings.end(), check.warnings.begin(), check.warnings.end());
    return warnings;
}

void refuseWarnings(const std::vector<std::string>& warnings, const std::string& flag, const std::string& fix)
{
    if (warnings.empty()) return;
    throw InputError(flag, std::to_string(warnings.size()) + " warning(s) count as errors: " + warnings.front() +
                               (warnings.size() > 1 ? " (and more)" : "") + "; fix the scene, or " + fix);
}

std::optional<uint64_t> availableMemory()
{
    std::ifstream in("/proc/meminfo");
    std::string key;
    uint64_t kib = 0;
    std::string unit;
    while (in >> key >> kib >> unit)
        if (key == "MemAvailable:") return kib * 1024;
    return std::nullopt;
}

std::string formatBytes(double bytes)
{
    const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
    int u = 0;
    while (bytes >= 1024 && u < 4) {
        bytes /= 1024;
        ++u;
    }
    char buf[32];
    std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
    return buf;
}

std::string describe(const MemoryEstimate& m)
{
    std::string s = "about " + formatBytes(m.total()) + " (grid " + formatBytes(m.gridBytes) + " for " +
                    std::to_string(m.cells) + " cells, particles " + formatBytes(m.particleBytes) + " for " +
                    std::to_string(m.particles);
    if (m.fabBytes > 0) s += ", FAB level sets " + formatBytes(m.fabBytes);
    return s + ", outputs " + formatBytes(m.outputBytes) + ")";
}

void requireMemory(const Scene& scene, const MemoryEstimate& m, double limitBytes, const std::string& limitName)
{
    if (m.total() <= limitBytes) return;
    if (limitBytes < 2 * m.baseBytes)
        throw InputError("domain", "the run needs " + describe(m) + ", more than " + limitName + ": " +
                                       formatBytes(limitBytes) + ", which leaves no room beyond fabsim itself (about " +
                                       formatBytes(m.baseBytes) + "); allow more memory");
    // Everything but the base scales with the cell count, i.e. with 1 / dx^3.
    const double scale = std::cbrt((m.total() - m.baseBytes) / std::max(1.0, limitBytes - m.baseBytes)) * 1.05;
    const GridSpec& spec = scene.params.grid;
    const int longest = std::max({spec.resolution[0], spec.resolution[1], spec.resolution[2]});
    char fix[160];
    std::snprintf(fix, sizeof fix, "use domain.voxel_size >= %.4g (or domain.resolution <= %d)", spec.dx * scale,
                  std::max(1, int(longest / scale)));
    throw InputError("domain", "the run needs " + describe(m) + ", more than " + limitName + ": " +
                                   formatBytes(limitBytes) + "; " + fix + ", or free memory");
}

} // namespace fabsim::scene
