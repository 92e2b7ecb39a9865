/// @brief fabsim.Scene: a scene read from a file or a dict (docs/scene-format.md), validated on
/// loading, with its resolved form and the checks `fabsim validate` makes.
#include "Bindings.h"
#include "Convert.h"

#include "fabsim/core/Error.h"
#include "fabsim/scene/Scene.h"
#include "fabsim/scene/SceneCheck.h"

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>

namespace fabsim::python {

namespace {

namespace fs = std::filesystem;
using ScenePtr = std::shared_ptr<scene::Scene>;

ScenePtr loaded(scene::Scene s)
{
    auto ptr = std::make_shared<scene::Scene>(std::move(s));
    for (const std::string& w : ptr->warnings) warn(w);
    return ptr;
}

ScenePtr fromFile(const fs::path& path, std::optional<std::string> upAxis, std::optional<int> frameOffset)
{
    scene::SceneOverrides overrides;
    if (upAxis) {
        overrides.upAxis = io::parseUpAxis(*upAxis);
        if (!overrides.upAxis) throw InputError("up_axis", "'" + *upAxis + "' is not an up axis; give 'z' or 'y'");
    }
    overrides.frameOffset = frameOffset;
    scene::Scene s;
    {
        py::gil_scoped_release release; // reading meshes or level sets can take a while
        s = scene::loadSceneFile(path, overrides);
    }
    return loaded(std::move(s));
}

ScenePtr fromDict(py::handle dict, const fs::path& baseDir)
{
    if (!py::isinstance<py::dict>(dict)) throw InputError("", "a scene is a dict (the JSON object of a scene file)");
    const nlohmann::json json = toJson(dict);
    const fs::path base = fs::absolute(baseDir);
    scene::Scene s;
    {
        py::gil_scoped_release release;
        s = scene::parseScene(json, base);
    }
    return loaded(std::move(s));
}

void setFrames(scene::Scene& s, int frames)
{
    if (frames < 0) throw InputError("time.frames", std::to_string(frames) + " is negative; give 0 or more frames");
    // The resolved scene reproduces the run (and keys its checkpoints), so it follows.
    s.frames = frames;
    s.resolved["time"]["frames"] = frames;
}

py::dict validate(const scene::Scene& s, bool strict, std::optional<double> maxMemory)
{
    scene::SceneCheck check;
    {
        py::gil_scoped_release release;
        check = scene::checkScene(s);
    }
    const std::vector<std::string> warnings = scene::allWarnings(s, check);
    if (strict) scene::refuseWarnings(warnings, "strict", "validate without strict");
    if (maxMemory) scene::requireMemory(s, check.memory, *maxMemory, "max_memory=" + scene::formatBytes(*maxMemory));
    const scene::MemoryEstimate& m = check.memory;
    py::dict memory;
    memory["total"] = m.total();
    memory["grid"] = m.gridBytes;
    memory["particles"] = m.particleBytes;
    memory["fabs"] = m.fabBytes;
    memory["outputs"] = m.outputBytes;
    memory["base"] = m.baseBytes;
    memory["cells"] = m.cells;
    memory["particle_count"] = m.particles;
    py::dict result;
    result["warnings"] = warnings;
    result["memory"] = memory;
    result["summary"] = scene::describe(m);
    return result;
}

py::tuple tuple3(const Vec3d& v) { return py::make_tuple(v[0], v[1], v[2]); }

} // namespace

void bindScene(py::module_& m)
{
    py::class_<scene::Scene, ScenePtr>(m, "Scene",
                                       "A validated scene (docs/scene-format.md). Build one with Scene.from_file or\n"
                                       "Scene.from_dict; a bad scene raises fabsim.InputError naming the field.")
        .def_static("from_file", &fromFile, py::arg("path"), py::arg("up_axis") = py::none(),
                    py::arg("frame_offset") = py::none(),
                    "Read and validate a scene file. Relative file names inside it resolve against its folder.\n"
                    "up_axis ('z' or 'y') and frame_offset replace the file's output.up_axis and\n"
                    "output.frame_offset (as the command line's --up-axis and --frame-offset).")
        .def_static("from_dict", &fromDict, py::arg("scene"), py::arg("base_dir") = fs::path("."),
                    "Validate a scene given as a dict (the JSON object of a scene file; tuples and NumPy\n"
                    "arrays read as lists). Relative file names inside it resolve against base_dir.")
        .def("to_dict", [](const scene::Scene& s) { return toPython(s.resolved); },
             "The scene with every default filled in and file names absolute (scene.resolved.json of a run);\n"
             "Scene.from_dict(scene.to_dict()) reads it back.")
        .def("validate", &validate, py::arg("strict") = false, py::arg("max_memory") = py::none(),
             "The checks `fabsim validate` makes, without simulating: returns {'warnings': [...], 'memory':\n"
             "{'total', 'grid', 'particles', 'fabs', 'outputs', 'base' (bytes), 'cells', 'particle_count'},\n"
             "'summary': str}. strict=True raises InputError when there are warnings (liquid outside the\n"
             "domain, nothing to simulate); max_memory (bytes) raises InputError when the estimate exceeds it.")
        .def_readonly("description", &scene::Scene::description)
        .def_property("frames", [](const scene::Scene& s) { return s.frames; }, &setFrames,
                      "Frames to simulate after frame 0 (time.frames); settable.")
        .def_property_readonly("fps", [](const scene::Scene& s) { return s.params.frameRate; }, "Frames per second.")
        .def_property_readonly("dx", [](const scene::Scene& s) { return s.params.grid.dx; }, "Voxel size (m).")
        .def_property_readonly("resolution", [](const scene::Scene& s) {
            const Vec3i& r = s.params.grid.resolution;
            return py::make_tuple(r[0], r[1], r[2]);
        }, "Cells along x, y, z.")
        .def_property_readonly("domain", [](const scene::Scene& s) {
            return py::make_tuple(tuple3(s.params.grid.origin), tuple3(s.params.grid.maxCorner()));
        }, "((xmin, ymin, zmin), (xmax, ymax, zmax)) in metres, after rounding to whole cells.")
        .def_property_readonly("fab_names", [](const scene::Scene& s) {
            std::vector<std::string> names;
            for (const fab::Fab& f : s.fabs) names.push_back(f.name);
            return names;
        }, "The FABs' names in scene order (the index is a particle's source_fab).")
        .def_readonly("warnings", &scene::Scene::warnings, "Adjustments made on loading (also raised as FabsimWarning).")
        .def("__repr__", [](const scene::Scene& s) {
            const Vec3i& r = s.params.grid.resolution;
            return "<fabsim.Scene " + std::to_string(r[0]) + "x" + std::to_string(r[1]) + "x" + std::to_string(r[2]) +
                   " cells, dx " + py::str(py::float_(s.params.grid.dx)).cast<std::string>() + " m, " +
                   std::to_string(s.frames) + " frames, " + std::to_string(s.fabs.size()) + " FAB(s)>";
        });
}

} // namespace fabsim::python
