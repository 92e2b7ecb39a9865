/// @brief A scene: the simulation parameters, solids, initial liquid, probes and outputs,
/// read from a versioned JSON file (schema in docs/scene-format.md).
#pragma once

#include "fabsim/io/Orientation.h"
#include "fabsim/io/Preview.h"
#include "fabsim/scene/OceanReader.h"
#include "fabsim/solver/Simulation.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace fabsim::scene {

/// Limits every front end shares (CLI flags, Python arguments, scene files): frames a run takes,
/// the highest frame number (an offset plus the frames), and worker threads. Past them a value
/// is a typo, and would only exhaust the machine.
inline constexpr int kMaxFrames = 1000000;
inline constexpr int kMaxFrameNumber = 2000000;
inline constexpr int kMaxThreads = 1024;


constexpr int kSceneVersion = 1;

struct LiquidRegion {
    ShapePtr shape;
    Vec3d velocity{0, 0, 0};
    fab::MaterialVelocityPtr velocityField; ///< when set, the initial velocity (and APIC C) instead of `velocity`
};

/// A point whose free-surface height (along z) is written to probes.csv every frame.
struct Probe {
    std::string name;
    Vec3d position;
    /// The procedural surface the probe compares against (`reference`: an ocean's name; the
    /// scene's only ocean by default), null for none. probes.csv gets its height too.
    ocean::OceanMapPtr reference;
};

struct OutputSettings {
    bool particlesVdb = true;
    bool particlesPly = false;
    bool surfaceVdb = true;
    bool surfaceObj = true;
    bool fabsVdb = true; ///< the FAB shapes per frame (when the scene has FABs)
    bool preview = true;
    io::PreviewSettings previewSettings;
    /// "surface" holds the FAB material too (SS17 Sec. 7.2); off: the simulated liquid alone.
    bool surfaceUnitesFabs = true;
    int surfaceRefinement = 2; ///< surface voxel = dx / refinement
    /// `surface.ocean_detail`: the ocean whose removed band (the waves the grid cannot carry)
    /// is re-applied to the written surface [SS17 Secs. 6.2, 7.3]; empty: none.
    std::string surfaceOceanDetail;
    /// That ocean's detail (scene/OceanReader.h), set once the oceans are read; null: none.
    std::shared_ptr<const SurfaceDetail> surfaceDetail;
    /// Target application's up axis (`output.up_axis`): z for Blender, y for Houdini and Maya.
    /// Sets the frame of the VDBs and PLY (OBJ is always y-up, io::outputFrames) and the default
    /// up axis of input files.
    io::UpAxis upAxis = io::UpAxis::Z;
    /// Particle attributes beyond P and v (id, age, fab, speed, vorticity) in VDB points and PLY.
    bool particleAttributes = true;
    bool surfaceVelocity = true; ///< the `vel` grid in the surface VDB
    bool objNormals = true;      ///< vertex normals in the OBJ
    /// A checkpoint (scene/Checkpoint.h) after every N-th frame, the last frame of a run and a
    /// stop on request; 0: none. Every frame by default: one costs about 3% of a frame of the 48^3
    /// and 64^3 dam break (30 and 70 MB; bench/RESULTS.md, issue #10).
    int checkpointEvery = 1;
    /// The number of simulation frame 0 in file names and stats (`output.frame_offset`), so frame
    /// numbers match the animation's (e.g. 1001).
    int frameOffset = 0;
    /// Write frame N's files on a background thread while frame N + 1 simulates
    /// (`output.write_in_background`; scene/OutputThread.h). The files are the same either way.
    bool writeInBackground = true;
};

struct Scene {
    std::string description;
    SimulationParams params;
    Oceans oceans;
    std::vector<KinematicSolid> solids;
    std::vector<fab::Fab> fabs;
    std::optional<Aabb> killBox;
    std::vector<LiquidRegion> liquids;
    std::vector<Probe> probes;
    OutputSettings output;
    int frames = 48;
    nlohmann::json resolved;           ///< the scene with every default filled in
    std::vector<std::string> warnings; ///< non-fatal adjustments (e.g. domain rounded to whole cells)
};

/// Command-line settings that replace the scene file's (they show in `Scene::resolved`).
struct SceneOverrides {
    std::optional<io::UpAxis> upAxis; ///< `output.up_axis` (and so the default frame of input files)
    std::optional<int> frameOffset;   ///< `output.frame_offset`
};

/// Read and validate a scene file. Throws InputError with the JSON path for any problem,
/// before anything is simulated. Relative file paths inside resolve against the scene's folder.
Scene loadSceneFile(const std::filesystem::path& path, const SceneOverrides& overrides = {});
/// Same, from the text of a scene file; `sourceName` names it in JSON syntax errors (with line
/// and column) and `baseDir` resolves relative paths.
Scene loadSceneText(const std::string& text, const std::string& sourceName, const std::filesystem::path& baseDir,
                    const SceneOverrides& overrides = {});
/// Same, from parsed JSON; `baseDir` resolves relative paths.
Scene parseScene(const nlohmann::json& json, const std::filesystem::path& baseDir);

/// A simulation with the scene's liquid seeded.
Simulation makeSimulation(const Scene& scene);

} // namespace fabsim::scene
