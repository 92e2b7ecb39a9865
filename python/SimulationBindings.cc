/// @brief fabsim.Simulation: a scene's simulation stepped from Python, its particles and grids
/// as zero-copy NumPy views, its stats and output files.
///
/// Views share fabsim's storage (no copy) and keep the Simulation alive. They are valid until the
/// next step: every step sorts the particles into new arrays, FABs add and remove particles, and
/// grid arrays are rebuilt. Every step ends with the liquid surface rebuilt (as a run does after
/// each frame), so reading never changes the simulation. Stepping releases the GIL; Ctrl-C is
/// checked after every substep and raises KeyboardInterrupt there.
#include "Bindings.h"
#include "Convert.h"

#include "fabsim/core/Error.h"
#include "fabsim/scene/Runner.h"

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>

namespace fabsim::python {

namespace {

namespace fs = std::filesystem;
using ScenePtr = std::shared_ptr<scene::Scene>;

static_assert(sizeof(Vec3d) == 3 * sizeof(double) && sizeof(Mat3d) == 9 * sizeof(double),
              "particle arrays are exposed as (N, 3) and (N, 3, 3) float64 arrays");

/// A simulation with the scene it came from and the report of its last frame.
struct SimulationHandle {
    /// Seeds the liquid and builds the surface of t = 0 (call without the GIL).
    explicit SimulationHandle(ScenePtr s) : scene(std::move(s)), sim(scene::makeSimulation(*scene))
    {
        sim.updateSurface();
    }
    /// Frames completed since t = 0 (a frame boundary reached by steps counts too).
    int frame() const { return int(std::floor(sim.time() * sim.params().frameRate + 1e-6)); }
    int frameNumber() const { return scene->output.frameOffset + frame(); }

    ScenePtr scene;
    Simulation sim;
    FrameReport lastFrame;
    double lastFrameSeconds = 0.0;
    /// Set while a call steps, writes or reads the simulation (without the GIL): a second
    /// thread, or a progress callback that steps the same simulation on the same thread, is
    /// refused instead of corrupting it. A flag, not a mutex: the callback's call comes from the
    /// thread that holds it.
    std::atomic<bool> busy{false};
};

/// The simulation claimed for one call, released when it ends (also by an exception).
class Exclusive {
public:
    Exclusive(SimulationHandle& h, const char* what) : mBusy(h.busy)
    {
        bool expected = false;
        if (!mBusy.compare_exchange_strong(expected, true, std::memory_order_acquire))
            throw InputError(what, "the simulation is being stepped or written by another call (another thread, or a "
                                   "progress callback of its own advance_frame); step one Simulation from one thread at a "
                                   "time, or make one Simulation per thread");
    }
    ~Exclusive() { mBusy.store(false, std::memory_order_release); }
    Exclusive(const Exclusive&) = delete;
    Exclusive& operator=(const Exclusive&) = delete;

private:
    std::atomic<bool>& mBusy;
};

/// The Python object of `h` (the one the caller holds), the base of its views.
py::object owner(SimulationHandle& h) { return py::cast(&h, py::return_value_policy::reference); }

/// After each substep, with the GIL: the callback (fraction of the frame done, substep), or only
/// Python's pending signals; an exception from either ends the frame there.
std::function<void(const StepReport&, double)> substepCallback(const py::object& progress, int& substep)
{
    return [&progress, &substep](const StepReport&, double fraction) {
        ++substep;
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!progress.is_none()) progress(fraction, substep);
    };
}

py::dict advanceFrame(SimulationHandle& h, const py::object& progress)
{
    const Exclusive lock(h, "advance_frame");
    const auto start = std::chrono::steady_clock::now();
    int substep = 0;
    {
        py::gil_scoped_release release;
        try {
            h.lastFrame = h.sim.advanceFrame(substepCallback(progress, substep));
        } catch (const py::error_already_set&) {
            h.sim.updateSurface(); // stopped after a whole substep: the views show where it stopped
            throw;
        }
        h.sim.updateSurface(); // outputs and stats show the end of the frame, as a run's
    }
    h.lastFrameSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return toPython(scene::frameStats(h.frameNumber(), h.sim, h.lastFrame, h.sim.simulatedVolume(), h.lastFrameSeconds));
}

py::dict step(SimulationHandle& h, double dt)
{
    if (!(dt > 0) || !std::isfinite(dt)) throw InputError("dt", "is " + std::to_string(dt) + "; give a time step > 0 (s)");
    const Exclusive lock(h, "step");
    StepReport r;
    {
        py::gil_scoped_release release;
        r = h.sim.advance(dt);
        h.sim.updateSurface();
    }
    py::dict d;
    d["dt"] = r.dt;
    d["time"] = h.sim.time();
    d["particles"] = h.sim.particles().size();
    d["seeded"] = r.seeded;
    d["deleted"] = r.deleted;
    d["pressure_iterations"] = r.pressure.iterations;
    d["pressure_residual"] = r.pressure.residual;
    d["pressure_converged"] = r.pressure.converged;
    return d;
}

/// Positions are stored as float offsets from the domain's origin, so Python gets absolute
/// float64 copies (read-only: writing to a copy would change nothing) and `set_positions`.
py::array positions(SimulationHandle& h)
{
    const Exclusive lock(h, "positions");
    const Particles& p = h.sim.particles();
    py::array_t<double> out({py::ssize_t(p.size()), py::ssize_t(3)});
    double* x = out.mutable_data();
    for (size_t i = 0; i < p.size(); ++i) {
        const Vec3d xi = p.position(i);
        for (int a = 0; a < 3; ++a) x[3 * i + a] = xi[a];
    }
    out.attr("setflags")(py::arg("write") = false);
    return out;
}

std::string shapeText(const py::array& a)
{
    std::string text = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) text += (d ? ", " : "") + std::to_string(a.shape(d));
    return text + (a.ndim() == 1 ? ",)" : ")");
}

void setPositions(SimulationHandle& h, const py::array_t<double, py::array::c_style | py::array::forcecast>& x)
{
    const Exclusive lock(h, "set_positions");
    Particles& p = h.sim.particles();
    if (x.ndim() != 2 || x.shape(1) != 3 || size_t(x.shape(0)) != p.size())
        throw InputError("positions", "has shape " + shapeText(x) + "; give an (N, 3) array with N = len(sim) = " +
                                          std::to_string(p.size()));
    const double* xs = x.data();
    const GridSpec& grid = h.sim.grid().spec();
    const Vec3d lo = grid.origin, hi = grid.maxCorner();
    for (size_t i = 0; i < p.size(); ++i) {
        const Vec3d xi(xs[3 * i], xs[3 * i + 1], xs[3 * i + 2]);
        if (!std::isfinite(xi[0]) || !std::isfinite(xi[1]) || !std::isfinite(xi[2]))
            throw InputError("positions", "row " + std::to_string(i) + " is not finite; give finite positions (m)");
        for (int a = 0; a < 3; ++a)
            if (!(xi[a] > lo[a] && xi[a] < hi[a]))
                throw InputError("positions", "row " + std::to_string(i) + " (" + std::to_string(xi[0]) + ", " + std::to_string(xi[1]) +
                                                  ", " + std::to_string(xi[2]) + ") lies outside the domain [" +
                                                  std::to_string(lo[a]) + ", " + std::to_string(hi[a]) + "] along " + "xyz"[a] +
                                                  "; keep particles inside the domain (remove them by stepping a FAB or a kill box)");
    }
    for (size_t i = 0; i < p.size(); ++i) p.setPosition(i, Vec3d(xs[3 * i], xs[3 * i + 1], xs[3 * i + 2]));
}

py::array velocities(SimulationHandle& h)
{
    std::vector<Vec3f>& v = h.sim.particles().storedVelocities();
    return recordView(reinterpret_cast<const float*>(v.data()), v.size(), {3}, owner(h), true);
}

py::object affine(SimulationHandle& h)
{
    Particles& p = h.sim.particles();
    if (!p.hasAffine()) return py::none();
    return recordView(reinterpret_cast<const float*>(p.storedAffine().data()), p.size(), {3, 3}, owner(h), true);
}

void writeFrame(SimulationHandle& h, const fs::path& outputDir, std::optional<int> frame, bool overwrite)
{
    if (outputDir.empty()) throw InputError("out_dir", "is empty; give the folder for the files, e.g. \"out/frames\"");
    if (frame) requireInRange("frame", *frame, 0, scene::kMaxFrameNumber, "frame number");
    // A run's folder describes its frames in stats.jsonl: a frame written over one of them
    // without a word would contradict it.
    std::error_code ec;
    if (!overwrite && fs::exists(outputDir / "stats.jsonl", ec))
        throw InputError("out_dir", outputDir.string() + " holds a run's outputs (stats.jsonl); write into another folder, or "
                                                         "give overwrite=True to replace the frame's files anyway");
    const Exclusive lock(h, "write_frame");
    py::gil_scoped_release release;
    scene::writeFrameOutputs(*h.scene, h.sim, outputDir, frame ? *frame : h.frameNumber());
}

constexpr const char* kParticleNote = "\n\nA view of fabsim's storage (no copy), valid until the next step or advance_frame:"
                                      "\nfetch it again after stepping.";
constexpr const char* kGridNote = "\n\nA read-only view of the grid (no copy), indexed [i, j, k] in x-fastest (Fortran)"
                                  "\norder, valid until the next step or advance_frame: fetch it again after stepping.";

} // namespace

void bindSimulation(py::module_& m)
{
    py::class_<SimulationHandle>(m, "Simulation",
                                 "A scene's simulation, with its initial liquid seeded, at t = 0. Particle and grid\n"
                                 "accessors return NumPy views that share fabsim's memory and keep the Simulation alive.")
        .def(py::init([](ScenePtr s) {
                 if (!s) throw InputError("scene", "give a fabsim.Scene");
                 py::gil_scoped_release release;
                 return std::make_unique<SimulationHandle>(std::move(s));
             }),
             py::arg("scene"))
        .def_property_readonly("scene", [](const SimulationHandle& h) { return h.scene; })
        .def_property_readonly("time", [](const SimulationHandle& h) { return h.sim.time(); }, "Simulated time (s).")
        .def_property_readonly("frame", &SimulationHandle::frame, "Frames completed since t = 0.")
        .def_property_readonly("particle_count", [](const SimulationHandle& h) { return h.sim.particles().size(); })
        .def("__len__", [](const SimulationHandle& h) { return h.sim.particles().size(); })
        .def("advance_frame", &advanceFrame, py::arg("progress") = py::none(),
             "Substep (CFL) to the next frame boundary, then rebuild the surface; returns the frame's\n"
             "stats (a stats.jsonl line). progress(fraction_of_frame_done, substep) is called after each\n"
             "substep; an exception from it (or Ctrl-C) ends the frame there, after a whole substep.")
        .def("step", &step, py::arg("dt"),
             "One substep of dt seconds (no CFL bound: keep dt * max speed under dx), then rebuild the\n"
             "surface. Returns\n"
             "{'dt', 'time', 'particles', 'seeded', 'deleted', 'pressure_iterations', ...}.")
        .def("stats", [](SimulationHandle& h) {
                 const Exclusive lock(h, "stats");
                 return toPython(scene::frameStats(h.frameNumber(), h.sim, h.lastFrame, h.sim.simulatedVolume(),
                                                   h.lastFrameSeconds));
             },
             "The stats of now as a stats.jsonl line: frame, time, particles, liquid_volume (m^3, the\n"
             "simulated liquid outside FABs), per-FAB sourced_volume and sunk_volume; the solver figures\n"
             "(substeps, pressure iterations, seeded, deleted) are those of the last advance_frame.")
        .def("write_frame", &writeFrame, py::arg("out_dir"), py::arg("frame") = py::none(), py::arg("overwrite") = false,
             "Write the output files of now (those the scene's `output` asks for: particles, surface, FABs,\n"
             "preview) into out_dir as a run does, numbered `frame` (default: the current frame plus\n"
             "output.frame_offset). Replaces that frame's files; a folder holding a run (stats.jsonl) is\n"
             "refused unless overwrite=True. Raises IoError when the disk refuses.")
        .def("positions", &positions,
             "Particle positions (m), (N, 3) float64: a read-only copy (fabsim stores them in float32\n"
             "relative to the domain's origin); change them with set_positions.")
        .def("set_positions", &setPositions, py::arg("positions"),
             "Replace the particle positions (m) by an (N, 3) array, N = len(sim); stored in float32\n"
             "relative to the domain's origin (rounded to about 1e-7 of the domain's size). Raises\n"
             "InputError for another shape, a value that is not finite, or a position outside the domain.")
        .def("velocities", &velocities,
             (std::string("Particle velocities (m/s), (N, 3) float32 (fabsim's storage), writable.") + kParticleNote).c_str())
        .def("affine", &affine,
             (std::string("APIC affine velocity matrices C (1/s), (N, 3, 3) float32 row-major, writable;\n"
                          "None unless the particles carry C (APIC, and FLIP unless solver.flip_affine is false).") + kParticleNote).c_str())
        .def("ids", [](SimulationHandle& h) {
                 const auto& v = h.sim.particles().id();
                 return recordView(v.data(), v.size(), {}, owner(h), false);
             },
             (std::string("Unique particle ids, (N,) int64, read-only.") + kParticleNote).c_str())
        .def("birth_times", [](SimulationHandle& h) {
                 const auto& v = h.sim.particles().birthTime();
                 return recordView(v.data(), v.size(), {}, owner(h), false);
             },
             (std::string("Seeding times (s), (N,) float64, read-only.") + kParticleNote).c_str())
        .def("source_fab", [](SimulationHandle& h) {
                 const auto& v = h.sim.particles().sourceFab();
                 return recordView(v.data(), v.size(), {}, owner(h), false);
             },
             (std::string("The FAB that seeded each particle (index into scene.fab_names), -1 for none, (N,)\n"
                          "int32, read-only.") + kParticleNote).c_str())
        .def("liquid_phi", [](SimulationHandle& h) { return gridView(h.sim.grid().liquidPhi(), owner(h)); },
             (std::string("Liquid signed distance (m, negative in liquid) at cell centres, (nx, ny, nz)\n"
                          "float64, united with the FAB material; cell (i, j, k) is centred at\n"
                          "origin + dx (i + 1/2, j + 1/2, k + 1/2).") + kGridNote).c_str())
        .def("pressure", [](SimulationHandle& h) { return gridView(h.sim.grid().pressure(), owner(h)); },
             (std::string("Pressure (Pa) at cell centres of the last step, zero outside the liquid, (nx, ny, nz)\n"
                          "float64.") + kGridNote).c_str())
        .def("solid_phi", [](SimulationHandle& h) { return gridView(h.sim.grid().solidPhi(), owner(h)); },
             (std::string("Signed distance to the solids (m, negative inside) at cell corners, (nx+1, ny+1, nz+1)\n"
                          "float64; node (i, j, k) is at origin + dx (i, j, k).") + kGridNote).c_str())
        .def("face_velocity", [](SimulationHandle& h, int axis) {
                 if (axis < 0 || axis > 2) throw InputError("axis", std::to_string(axis) + " is not an axis; give 0, 1 or 2");
                 return gridView(h.sim.grid().velocity()[axis], owner(h));
             },
             py::arg("axis"),
             (std::string("Grid velocity component `axis` (m/s) on the faces normal to it (MAC grid): shape\n"
                          "(nx+1, ny, nz) for axis 0, and so on; face (i, j, k) of axis a is at\n"
                          "origin + dx ((i, j, k) + 1/2 - e_a / 2).") + kGridNote).c_str())
        .def_property_readonly("dx", [](const SimulationHandle& h) { return h.sim.params().grid.dx; }, "Voxel size (m).")
        .def_property_readonly("origin", [](const SimulationHandle& h) {
            const Vec3d& o = h.sim.params().grid.origin;
            return py::make_tuple(o[0], o[1], o[2]);
        }, "The grid's minimum corner (m).")
        .def_property_readonly("resolution", [](const SimulationHandle& h) {
            const Vec3i& r = h.sim.params().grid.resolution;
            return py::make_tuple(r[0], r[1], r[2]);
        }, "Cells along x, y, z.")
        .def_property_readonly("simulated_volume", [](const SimulationHandle& h) {
            return h.sim.simulatedVolume();
        }, "Volume (m^3) of the particle-built liquid outside FABs.");
}

} // namespace fabsim::python
