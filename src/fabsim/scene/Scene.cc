/// @brief Scene file parsing and validation (docs/scene-format.md is the reference).
#include "fabsim/scene/Scene.h"

#include "fabsim/scene/JsonReader.h"
#include "fabsim/ocean/WaveFab.h"
#include "fabsim/scene/MaterialReader.h"
#include "fabsim/scene/ShapeReader.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace fabsim::scene {

namespace {

/// Line and column of a byte offset, for JSON syntax errors.
std::string lineColumn(const std::string& text, size_t offset)
{
    size_t line = 1, column = 1;
    for (size_t n = 0; n < std::min(offset, text.size()); ++n) {
        if (text[n] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    return std::to_string(line) + ":" + std::to_string(column);
}

GridSpec readDomain(JsonObject o, std::vector<std::string>& warnings)
{
    const Vec3d lo = o.requiredVec3("min"), hi = o.requiredVec3("max");
    // Metres at a shot's scale: a coordinate past 10,000 km or a box wider than 1,000 km is a
    // unit mistake (and overflows the cell arithmetic), not a scene.
    for (const auto& [key, x] : {std::pair<const char*, Vec3d>{"min", lo}, {"max", hi}})
        for (int a = 0; a < 3; ++a)
            if (std::abs(x[a]) > 1e7)
                throw InputError(o.childPath(key), "component " + std::to_string(a) + " lies beyond 1e7 m; give the domain in metres, near the origin");
    for (int a = 0; a < 3; ++a)
        if (hi[a] <= lo[a]) throw InputError(o.childPath("max"), "must exceed domain.min on every axis");
    const Vec3d extent = hi - lo;
    for (int a = 0; a < 3; ++a)
        if (extent[a] > 1e6)
            throw InputError(o.childPath("max"), "the domain spans more than 1e6 m along axis " + std::to_string(a) + "; give it in metres");
    const bool hasVoxel = o.has("voxel_size"), hasResolution = o.has("resolution");
    if (hasVoxel == hasResolution)
        throw InputError(o.path(), "give exactly one of \"voxel_size\" (metres) or \"resolution\" (cells along the longest axis)");
    double dx;
    if (hasVoxel) {
        dx = o.number("voxel_size", 0.0, Range::positive());
    } else {
        const int n = o.integer("resolution", 0, Range::closed(1, 4096));
        dx = maxComponent(extent) / n;
    }
    GridSpec spec;
    spec.dx = dx;
    spec.origin = lo;
    // Counted in doubles first: a tiny voxel's count overflows an int (it read as 1 x 1 x 1).
    double cells = 1;
    Vec3d counts;
    for (int a = 0; a < 3; ++a) {
        counts[a] = std::max(1.0, std::round(extent[a] / dx));
        cells *= counts[a];
    }
    // Cell indices are 32-bit (particle cell keys, pressure rows); the memory a grid needs is
    // checked before a run against what is available (scene/SceneCheck.h).
    if (cells >= 2147483648.0) {
        char text[200];
        std::snprintf(text, sizeof text,
                      "gives %.3g cells (%.3g x %.3g x %.3g), more than fabsim's 2^31 - 1 (about 1290^3); use a voxel_size "
                      "of at least %.3g m",
                      cells, counts[0], counts[1], counts[2], std::cbrt(extent[0] * extent[1] * extent[2] / 2.0e9));
        throw InputError(o.childPath(hasVoxel ? "voxel_size" : "resolution"), text);
    }
    for (int a = 0; a < 3; ++a) spec.resolution[a] = int(counts[a]);
    const Vec3d actual = spec.maxCorner();
    if (length(actual - hi) > 1e-9 * length(extent)) {
        std::ostringstream s;
        s << "domain.max rounded to whole cells: [" << actual[0] << ", " << actual[1] << ", " << actual[2] << "]";
        warnings.push_back(s.str());
    }
    o.finish();
    return spec;
}

void readSolver(JsonObject o, SimulationParams& p)
{
    p.transfer.scheme = o.enumeration<transfer::Scheme>(
        "transfer", transfer::Scheme::Apic,
        {{"apic", transfer::Scheme::Apic}, {"flip", transfer::Scheme::Flip}, {"pic", transfer::Scheme::Pic}});
    p.transfer.flipRatio = o.number("flip_ratio", p.transfer.flipRatio, Range::closed(0, 1));
    p.transfer.flipAffine = o.boolean("flip_affine", p.transfer.flipAffine);
    p.gravity = o.vec3("gravity", p.gravity);
    if (const double g = std::hypot(p.gravity[0], p.gravity[1], p.gravity[2]); g > 1000.0) // hypot: no overflow
        throw InputError(o.childPath("gravity"), "|g| = " + shortNumber(g) +
                                                     " m/s^2 is over 100 times Earth's; give m/s^2 (Earth: [0, 0, -9.81])");
    p.pressure.density = o.number("density", p.pressure.density, Range::positive());
    p.cfl = o.number("cfl", p.cfl, Range::positive());
    p.cflSpeedMemory = o.integer("cfl_speed_memory", p.cflSpeedMemory, Range::closed(1, kSpeedMemory));
    p.fabFluxSubsteps = o.integer("fab_flux_substeps", p.fabFluxSubsteps, Range::closed(1, 64));
    p.fabExactFarField = o.boolean("fab_exact_far_field", p.fabExactFarField);
    p.minSubsteps = o.integer("min_substeps", p.minSubsteps, Range::closed(1, 1000));
    p.maxSubsteps = o.integer("max_substeps", p.maxSubsteps, Range::closed(1, 1000));
    if (p.maxSubsteps < p.minSubsteps)
        throw InputError(o.childPath("max_substeps"), "must be >= solver.min_substeps (" + std::to_string(p.minSubsteps) + ")");
    p.extrapolationLayers = o.integer("extrapolation_layers", p.extrapolationLayers, Range::closed(0, 64));
    p.seeding.particlesPerCell = o.integer("particles_per_cell", p.seeding.particlesPerCell, Range::closed(1, 64));
    p.seeding.seed = uint64_t(o.integer("seed", int(p.seeding.seed), Range::nonNegative()));
    p.seeding.jitter = o.number("jitter", p.seeding.jitter, Range::closed(0, 1));
    p.seeding.surfaceBand = o.number("surface_band", p.seeding.surfaceBand, Range::nonNegative());
    {
        JsonObject pressure = o.object("pressure");
        p.pressure.tolerance = pressure.number("tolerance", p.pressure.tolerance, {0.0, 1.0, true, true});
        p.pressure.maxIterations = pressure.integer("max_iterations", p.pressure.maxIterations, Range::closed(1, 100000));
        p.pressure.preconditioner = pressure.enumeration<fabsim::pressure::PreconditionerKind>(
            "preconditioner", p.pressure.preconditioner,
            {{"multigrid", fabsim::pressure::PreconditionerKind::Multigrid}, {"ic0", fabsim::pressure::PreconditionerKind::Ic0}});
        pressure.finish();
    }
    {
        JsonObject surface = o.object("surface");
        p.surface.kernelRadius = surface.number("kernel_radius", p.surface.kernelRadius, Range::closed(1.0, 4.0));
        p.surface.particleRadius = surface.number("particle_radius", p.surface.particleRadius, {0.0, 2.0, true, false});
        p.surface.exactCrossings = surface.boolean("exact_crossings", p.surface.exactCrossings);
        p.surface.curvatureCorrection = surface.boolean("curvature_correction", p.surface.curvatureCorrection);
        surface.finish();
    }
    {
        JsonObject volume = o.object("volume_control");
        p.volumeControl = volume.boolean("enabled", p.volumeControl);
        p.volumeControlSteps = volume.number("steps", p.volumeControlSteps, Range::atLeast(1.0));
        volume.finish();
    }
    {
        JsonObject density = o.object("density_projection");
        p.density.enabled = density.boolean("enabled", p.density.enabled);
        p.density.strength = density.number("strength", p.density.strength, {0.0, 1.0, true, false});
        p.density.solidStrength = density.number("solid_strength", p.density.solidStrength, {0.0, 1.0, true, false});
        p.density.maxDisplacement = density.number("max_displacement", p.density.maxDisplacement, {0.0, 2.0, true, false});
        p.density.deadBand = density.number("dead_band", p.density.deadBand, {0.0, 1.0, false, true});
        p.density.surfaceDeadBand = density.number("surface_dead_band", p.density.surfaceDeadBand, {0.0, 1.0, false, true});
        density.finish();
    }
    {
        JsonObject separate = o.object("separation");
        p.separation.enabled = separate.boolean("enabled", p.separation.enabled);
        p.separation.threshold = separate.number("threshold", p.separation.threshold, Range::atLeast(1.0));
        separate.finish();
    }
    {
        JsonObject reseed = o.object("reseeding");
        p.reseeding.enabled = reseed.boolean("enabled", p.reseeding.enabled);
        p.reseeding.birthThreshold = reseed.number("birth_threshold", p.reseeding.birthThreshold, Range::closed(0, 1));
        p.reseeding.deathThreshold = reseed.number("death_threshold", p.reseeding.deathThreshold, {1.0, 100.0, true, false});
        reseed.finish();
    }
    o.finish();
}

RigidMotion readMotion(JsonObject o)
{
    const Vec3d pivot = o.vec3("pivot", Vec3d(0.0));
    std::vector<Keyframe> keys;
    for (JsonObject k : o.objects("keyframes")) {
        Keyframe key;
        key.time = k.requiredNumber("time");
        key.translate = k.vec3("translate", Vec3d(0.0));
        JsonObject rot = k.object("rotate");
        const Vec3d axis = rot.vec3("axis", Vec3d(0, 0, 1));
        const double degrees = rot.number("degrees", 0.0);
        if (length(axis) == 0.0) throw InputError(rot.childPath("axis"), "must not be zero");
        rot.finish();
        key.rotate = Quat::fromAxisAngle(axis, degrees * kPi / 180.0);
        if (!keys.empty() && key.time <= keys.back().time)
            throw InputError(k.childPath("time"), "keyframe times must increase strictly (previous key at t = " +
                                                      std::to_string(keys.back().time) + " s)");
        keys.push_back(key);
        k.finish();
    }
    o.finish();
    return RigidMotion(std::move(keys), pivot);
}

/// A material velocity of any type: the ocean's ({"type": "ocean"}) or one readMaterial reads.
fab::MaterialVelocityPtr readAnyMaterial(JsonObject& m, const std::filesystem::path& baseDir, double dx, io::UpAxis up,
                                         const Oceans& oceans, const std::string& defaultOcean = "")
{
    if (m.has("type") && m.raw("type").is_string() && m.raw("type").get<std::string>() == "ocean") {
        m.string("type", "ocean");
        fab::MaterialVelocityPtr material = readOceanMaterial(m, oceans, defaultOcean);
        m.finish();
        return material;
    }
    return readMaterial(m, baseDir, dx, up);
}

fab::Fab readFab(JsonObject o, const std::filesystem::path& baseDir, double dx, int index, io::UpAxis up, const Oceans& oceans,
                 std::vector<std::string>& warnings)
{
    fab::Fab f;
    f.name = o.string("name", "fab" + std::to_string(index));
    JsonObject shape = o.object("shape", true);
    std::string oceanName;
    if (o.has("ocean")) { // an ocean FAB: the shape and its motion are in label space, deformed by the waves
        const OceanDefinition& ocean = oceans.named(o, "ocean");
        oceanName = ocean.name;
        if (isShapeSequence(shape))
            throw InputError(shape.childPath("type"), "an ocean FAB's shape is drawn on the still sea (label space) and "
                                                      "moved by \"motion\"; sequences are not deformed by waves");
        MovingShape label;
        label.shape = readShape(shape, baseDir, 0.5 * dx, up, warnings);
        label.motion = readMotion(o.object("motion"));
        const bool heightField = o.enumeration<bool>("deformation", false, {{"orbital", false}, {"height_field", true}});
        if (heightField && !label.motion.isStatic())
            throw InputError(o.childPath("deformation"), "\"height_field\" (the Fig. 9b mistake) takes a label-static shape; "
                                                         "remove \"motion\" or use \"orbital\"");
        f.shape = heightField ? ocean::makeHeightFieldFabShape(ocean.map, label.shape)
                              : ocean::makeWaveFabShape(ocean.map, std::move(label), ocean.inverse);
    } else if (isShapeSequence(shape)) {
        if (o.has("motion"))
            throw InputError(o.childPath("motion"), "a level_set_sequence is animated by its frames; remove \"motion\" "
                                                    "(or bake the motion into the frames)");
        f.shape = readShapeSequence(shape, baseDir, dx, up, warnings);
    } else {
        MovingShape moving;
        moving.shape = readShape(shape, baseDir, 0.5 * dx, up, warnings);
        moving.motion = readMotion(o.object("motion"));
        f.shape = fab::makeRigidFabShape(std::move(moving));
    }
    if (oceanName.empty() || o.has("material")) {
        JsonObject m = o.object("material", oceanName.empty());
        f.material = readAnyMaterial(m, baseDir, dx, up, oceans, oceanName);
    } else { // the ocean's own material velocity
        JsonObject m = o.object("material");
        m.string("type", "ocean");
        f.material = readOceanMaterial(m, oceans, oceanName);
        m.finish();
    }
    JsonObject d = o.object("damping");
    f.damping.width = d.number("width", 0.0, Range::nonNegative());
    f.damping.strength = d.number("strength", 0.0, Range::nonNegative());
    f.damping.profile = d.enumeration<fab::DampingProfile>(
        "profile", fab::DampingProfile::Quadratic,
        {{"linear", fab::DampingProfile::Linear}, {"quadratic", fab::DampingProfile::Quadratic},
         {"smooth", fab::DampingProfile::Smooth}});
    d.finish();
    f.bandMargin = o.number("band_margin", f.bandMargin, Range::closed(0.0, 16.0));
    o.finish();
    return f;
}

void readOutput(JsonObject o, OutputSettings& out)
{
    out.upAxis = readUpAxis(o, out.upAxis);
    out.checkpointEvery = o.integer("checkpoint_every", out.checkpointEvery, Range::closed(0, kMaxFrames));
    out.frameOffset = o.integer("frame_offset", out.frameOffset, Range::closed(0, kMaxFrames));
    out.writeInBackground = o.boolean("write_in_background", out.writeInBackground);
    {
        JsonObject particles = o.object("particles");
        out.particlesVdb = particles.boolean("vdb", out.particlesVdb);
        out.particlesPly = particles.boolean("ply", out.particlesPly);
        out.particleAttributes = particles.boolean("attributes", out.particleAttributes);
        particles.finish();
    }
    {
        JsonObject surface = o.object("surface");
        out.surfaceVdb = surface.boolean("vdb", out.surfaceVdb);
        out.surfaceObj = surface.boolean("obj", out.surfaceObj);
        out.surfaceVelocity = surface.boolean("velocity", out.surfaceVelocity);
        out.objNormals = surface.boolean("obj_normals", out.objNormals);
        out.surfaceUnitesFabs = surface.boolean("unite_fabs", out.surfaceUnitesFabs);
        out.surfaceRefinement = surface.integer("refinement", out.surfaceRefinement, Range::closed(1, 4));
        // true (the scene's one ocean), false, or an ocean's name; resolved once the oceans are read.
        if (surface.has("ocean_detail")) {
            if (surface.raw("ocean_detail").is_boolean())
                out.surfaceOceanDetail = surface.boolean("ocean_detail", false) ? "*" : "";
            else
                out.surfaceOceanDetail = surface.requiredString("ocean_detail");
        } else {
            surface.boolean("ocean_detail", false); // the default, into the resolved scene
        }
        surface.finish();
    }
    {
        JsonObject fabs = o.object("fabs");
        out.fabsVdb = fabs.boolean("vdb", out.fabsVdb);
        fabs.finish();
    }
    {
        JsonObject preview = o.object("preview");
        out.preview = preview.boolean("enabled", out.preview);
        io::PreviewSettings& s = out.previewSettings;
        s.width = preview.integer("width", s.width, Range::closed(16, 8192));
        s.height = preview.integer("height", s.height, Range::closed(16, 8192));
        if (preview.has("camera")) {
            JsonObject cam = preview.object("camera");
            s.camera.position = cam.requiredVec3("position");
            s.camera.target = cam.requiredVec3("target");
            s.camera.fovDegrees = cam.number("fov_degrees", s.camera.fovDegrees, {0.0, 179.0, true, false});
            if (length(s.camera.target - s.camera.position) == 0.0)
                throw InputError(cam.childPath("target"), "must differ from the camera position");
            s.camera.automatic = false;
            cam.finish();
        }
        preview.finish();
    }
    o.finish();
}

/// Closed domain walls where an ocean liquid meets water that still moves (docs/ocean.md,
/// "Windows"): the wall stops that motion, so the liquid beside it cannot follow the ocean. A
/// deep-water window standing on the floor is the common case: `tiled_ocean_window` on its floor
/// at 3 m read 16.3% of the wave RMS in error, 6.2% with FAB water beneath it (bench/RESULTS.md).
void warnOfWallsAgainstTheOcean(const OceanDefinition& ocean, const Shape& labelShape, const GridSpec& grid,
                                const std::string& path, std::vector<std::string>& warnings)
{
    constexpr double kShare = 0.02; // of the RMS displacement at the surface
    for (const WallContact& c : oceanAtWalls(*ocean.map, labelShape, grid)) {
        if (c.share <= kShare) continue;
        char share[32];
        std::snprintf(share, sizeof share, "%.0f%%", 100.0 * c.share);
        warnings.push_back(path + ": the liquid reaches " + describeWall(grid, c.axis, c.side) + " where the ocean \"" +
                           ocean.name + "\" still moves (" + share + " of its RMS displacement at the surface, "
                           "across the wall); the closed wall stops that motion, so the liquid beside it cannot follow "
                           "the ocean. End this shape and the ocean FAB's hole a few cells short of the wall, so that "
                           "the FAB's water lies between them, or move the wall out");
    }
}

} // namespace

Scene parseScene(const nlohmann::json& json, const std::filesystem::path& baseDir)
{
    Scene scene;
    scene.resolved = nlohmann::json::object();
    JsonObject root(json, "", scene.resolved);
    if (!root.has("version")) throw InputError("version", "required; this fabsim reads scene version " + std::to_string(kSceneVersion));
    const int version = root.integer("version", kSceneVersion, Range::atLeast(1));
    if (version != kSceneVersion)
        throw InputError("version", "scene version " + std::to_string(version) + " is not supported; this fabsim reads version " +
                                        std::to_string(kSceneVersion));
    scene.description = root.string("description", "");

    scene.params.grid = readDomain(root.object("domain", true), scene.warnings);
    const double dx = scene.params.grid.dx;
    readSolver(root.object("solver"), scene.params);
    {
        JsonObject time = root.object("time");
        scene.params.frameRate = time.number("fps", scene.params.frameRate, Range::positive());
        scene.frames = time.integer("frames", scene.frames, Range::closed(0, kMaxFrames));
        time.finish();
    }
    // First: its up axis is the default frame of every input file below.
    readOutput(root.object("output"), scene.output);
    const io::UpAxis up = scene.output.upAxis;
    const Aabb domain{scene.params.grid.origin, scene.params.grid.maxCorner()};
    scene.oceans = readOceans(root.objects("oceans"), dx, domain, length(scene.params.gravity), scene.warnings);
    if (const std::string& name = scene.output.surfaceOceanDetail; !name.empty()) {
        const std::string path = "output.surface.ocean_detail";
        if (scene.oceans.list.empty())
            throw InputError(path, "the scene has no \"oceans\": there is no removed band to re-apply; remove ocean_detail");
        if (name == "*" && scene.oceans.list.size() > 1)
            throw InputError(path, "the scene has several oceans; name the one whose removed band to re-apply");
        const OceanDefinition& ocean = name == "*" ? scene.oceans.list.front() : scene.oceans.find(name, path);
        scene.output.surfaceDetail = makeOceanDetail(ocean);
        if (!scene.output.surfaceDetail)
            scene.warnings.push_back(path + ": the ocean \"" + ocean.name + "\" has no removed band (the grid carries all its waves); "
                                            "the surface is written as simulated");
    }
    for (JsonObject l : root.objects("liquid")) {
        LiquidRegion region;
        JsonObject shape = l.object("shape", true);
        region.shape = readShape(shape, baseDir, 0.5 * dx, up, scene.warnings);
        std::string oceanName;
        if (l.has("ocean")) { // drawn on the still sea: starts on the procedural surface, with its velocities
            const OceanDefinition& ocean = scene.oceans.named(l, "ocean");
            oceanName = ocean.name;
            warnOfWallsAgainstTheOcean(ocean, *region.shape, scene.params.grid, shape.path(), scene.warnings);
            // Seeded with Newton's exact labels, not the FABs' inverse lattice: the layered seeding
            // takes normals by central differences of the distance, and the lattice's distance
            // is only C0 between its cells (the swell window's phase drift went from +1.78% to
            // +2.24% of a period with it; bench/RESULTS.md).
            region.shape = std::make_shared<ocean::DeformedShape>(ocean.map, region.shape, 0.0);
            if (!l.has("velocity")) region.velocityField = ocean::makeWaveMaterial(ocean.map);
        }
        if (l.has("velocity") && l.raw("velocity").is_object()) { // a velocity field, as FAB materials are given
            JsonObject v = l.object("velocity");
            region.velocityField = readAnyMaterial(v, baseDir, dx, up, scene.oceans, oceanName);
            if (!region.velocityField)
                throw InputError(v.childPath("type"), "\"shape\" is a FAB material only; initial liquid takes \"constant\", "
                                                      "\"rigid\", \"volume\", \"particles\" or \"ocean\"");
        } else if (!region.velocityField) {
            region.velocity = l.vec3("velocity", Vec3d(0.0));
            if (const double v = std::hypot(region.velocity[0], region.velocity[1], region.velocity[2]); v > 1e4)
                throw InputError(l.childPath("velocity"), "|v| = " + shortNumber(v) +
                                                              " m/s is over 10 km/s; give m/s");
        }
        l.finish();
        scene.liquids.push_back(region);
    }
    int index = 0;
    for (JsonObject s : root.objects("solids")) {
        KinematicSolid solid;
        solid.name = s.string("name", "solid" + std::to_string(index++));
        JsonObject shape = s.object("shape", true);
        solid.shape.shape = readShape(shape, baseDir, 0.5 * dx, up, scene.warnings);
        solid.shape.motion = readMotion(s.object("motion"));
        s.finish();
        scene.solids.push_back(std::move(solid));
    }
    index = 0;
    for (JsonObject f : root.objects("fabs")) {
        scene.fabs.push_back(readFab(f, baseDir, dx, index++, up, scene.oceans, scene.warnings));
        // The name is a grid's name in fabs/fabs.NNNN.vdb (which a sequence reads back by name)
        // and the key of the FAB's stats.
        const std::string& name = scene.fabs.back().name;
        const std::string path = f.childPath("name");
        if (name.empty()) throw InputError(path, "is empty; give the FAB a name (its grid's name in fabs/fabs.NNNN.vdb)");
        for (size_t other = 0; other + 1 < scene.fabs.size(); ++other)
            if (scene.fabs[other].name == name)
                throw InputError(path, "\"" + name + "\" also names fabs[" + std::to_string(other) +
                                           "]; names must differ (each is a grid in fabs/fabs.NNNN.vdb)");
    }
    if (root.has("kill_box")) {
        JsonObject k = root.object("kill_box");
        const Vec3d lo = k.requiredVec3("min"), hi = k.requiredVec3("max");
        for (int a = 0; a < 3; ++a)
            if (hi[a] <= lo[a])
                throw InputError(k.childPath("max"), "the kill box is inverted or empty on axis " + std::to_string(a) +
                                                         " (max must exceed min)");
        k.finish();
        scene.killBox = Aabb{lo, hi};
    }
    index = 0;
    for (JsonObject p : root.objects("probes")) {
        Probe probe;
        probe.name = p.string("name", "probe" + std::to_string(index++));
        // The name is a field of probes.csv: a comma, a quote or a line break would break its rows.
        if (probe.name.empty() || probe.name.find_first_of(",\"\r\n") != std::string::npos ||
            std::any_of(probe.name.begin(), probe.name.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; }))
            throw InputError(p.childPath("name"), "\"" + probe.name + "\" cannot be a column of probes.csv; give a name without "
                                                  "commas, quotes or control characters, e.g. \"bow\"");
        for (const Probe& other : scene.probes)
            if (other.name == probe.name)
                throw InputError(p.childPath("name"), "\"" + probe.name + "\" names two probes; names must differ");
        probe.position = p.requiredVec3("position");
        if (!domain.contains(probe.position)) throw InputError(p.childPath("position"), "lies outside the domain");
        if (p.has("reference")) {
            const std::string name = p.requiredString("reference");
            if (name != "none") probe.reference = scene.oceans.find(name, p.childPath("reference")).map;
        } else if (scene.oceans.list.size() == 1) {
            probe.reference = scene.oceans.list.front().map;
            p.string("reference", scene.oceans.list.front().name);
        }
        p.finish();
        scene.probes.push_back(probe);
    }
    root.finish();
    return scene;
}

Scene loadSceneFile(const std::filesystem::path& path, const SceneOverrides& overrides)
{
    std::ifstream in(path);
    if (!in) throw InputError(path.string(), "cannot open the scene file");
    std::stringstream buffer;
    buffer << in.rdbuf();
    return loadSceneText(buffer.str(), path.string(), path.parent_path(), overrides);
}

Scene loadSceneText(const std::string& text, const std::string& sourceName, const std::filesystem::path& baseDir,
                    const SceneOverrides& overrides)
{
    nlohmann::json json;
    try {
        json = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
        std::string what = e.what();
        const size_t colon = what.find("syntax error");
        throw InputError(sourceName + ":" + lineColumn(text, e.byte == 0 ? 0 : e.byte - 1),
                         "JSON " + (colon == std::string::npos ? what : what.substr(colon)));
    } catch (const nlohmann::json::out_of_range& e) {
        // A number past a double's range (1e400): the parser names it but not where it is.
        std::string what = e.what();
        const size_t quote = what.find("parsing '");
        const std::string number = quote == std::string::npos ? std::string() : what.substr(quote + 9, what.find('\'', quote + 9) - quote - 9);
        const size_t at = number.empty() ? std::string::npos : text.find(number);
        throw InputError(at == std::string::npos ? sourceName : sourceName + ":" + lineColumn(text, at),
                         "the number " + (number.empty() ? std::string("given") : number) +
                             " is beyond a double's range (about 1.8e308); give a value in the field's units");
    }
    // Overrides go in before parsing, so inputs read with them and the resolved scene shows them
    // (a scene or "output" that is not an object is reported by the parser as it is).
    const bool canOverride = json.is_object() && (!json.contains("output") || json["output"].is_object());
    if (overrides.upAxis && canOverride) json["output"]["up_axis"] = std::string(io::upAxisName(*overrides.upAxis));
    if (overrides.frameOffset && canOverride) json["output"]["frame_offset"] = *overrides.frameOffset;
    return parseScene(json, baseDir);
}

Simulation makeSimulation(const Scene& scene)
{
    Simulation sim(scene.params, scene.solids, scene.fabs, scene.killBox);
    // A probe reads the liquid's distance at the cell centres within a cell of its column, from
    // the domain's floor to its lid (surface::surfaceHeightAbove).
    std::vector<Aabb> columns;
    const GridSpec& spec = scene.params.grid;
    for (const Probe& probe : scene.probes)
        columns.push_back({{probe.position[0] - spec.dx, probe.position[1] - spec.dx, spec.origin[2]},
                           {probe.position[0] + spec.dx, probe.position[1] + spec.dx, spec.maxCorner()[2]}});
    sim.keepFabBandsExactIn(std::move(columns));
    for (const LiquidRegion& l : scene.liquids) {
        if (l.velocityField) sim.addLiquid(*l.shape, *l.velocityField);
        else sim.addLiquid(*l.shape, l.velocity);
    }
    return sim;
}

} // namespace fabsim::scene
