/// @brief fabsim.run: `fabsim run` from Python (scene/Runner.h), with a progress callback and
/// a clean stop.
///
/// The run releases the GIL; after every substep it takes it back to call `progress` (or, with
/// none, only to let Python see Ctrl-C). A callback returning False, or a first
/// KeyboardInterrupt, stops the run after the frame in progress (written whole, as the CLI's
/// first Ctrl-C); a second KeyboardInterrupt, or any other exception from the callback, stops
/// it at once, discarding the frame in progress. The exception is raised again once the run has
/// written summary.json.
#include "Bindings.h"
#include "Convert.h"

#include "fabsim/core/Error.h"
#include "fabsim/scene/Runner.h"

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <tbb/global_control.h>

#include <atomic>
#include <fstream>
#include <memory>
#include <optional>

namespace fabsim::python {

namespace {

namespace fs = std::filesystem;

py::dict progressDict(const scene::Progress& p)
{
    py::dict d;
    d["frame"] = p.frame;
    d["first_frame"] = p.firstFrame;
    d["last_frame"] = p.lastFrame;
    d["frames"] = p.frames;
    d["frame_fraction"] = p.frameFraction;
    d["done"] = p.frames > 0 ? ((p.frame - p.firstFrame) + p.frameFraction) / p.frames : 1.0;
    d["substep"] = p.substep;
    d["particles"] = p.particles;
    d["elapsed_seconds"] = p.elapsedSeconds;
    d["eta_seconds"] = p.etaSeconds >= 0 ? py::object(py::float_(p.etaSeconds)) : py::object(py::none());
    return d;
}

/// A false NumPy boolean scalar (np.False_, what a comparison returns); anything else, arrays
/// and other libraries' objects included, is not a request to stop.
bool isNumpyFalse(const py::object& answer)
{
    try {
        const py::object type = py::type::of(answer);
        if (!py::hasattr(type, "__module__") || type.attr("__module__").cast<std::string>() != "numpy") return false;
        return answer.attr("dtype").attr("kind").cast<std::string>() == "b" && answer.attr("ndim").cast<int>() == 0 &&
               !answer.cast<bool>();
    } catch (const std::exception&) {
        PyErr_Clear();
        return false;
    }
}

/// What the callbacks of one run share: the stop flags and the first Python exception.
struct RunControl {
    std::atomic<bool> stop{false}, abort{false};
    std::optional<py::error_already_set> error; ///< touched with the GIL held only
    std::string abortReason; ///< what ended the run at once, for summary.json (GIL held)
    int interrupts = 0;

    /// Called with the GIL held. `source`: what raised it ("the progress callback").
    void onPythonError(py::error_already_set e, const char* source)
    {
        const bool interrupt = e.matches(PyExc_KeyboardInterrupt);
        if (interrupt && ++interrupts == 1) stop = true;
        else {
            abort = true;
            if (!interrupt && abortReason.empty())
                abortReason = std::string(source) + " raising " + py::str(py::type::handle_of(e.value()).attr("__name__")).cast<std::string>() +
                              ": " + py::str(e.value()).cast<std::string>();
        }
        if (!error) error = std::move(e);
    }
};

void runWithGilReleased(const scene::Scene& s, const scene::RunOptions& options,
                                                    std::optional<int> threads)
{
    py::gil_scoped_release release;
    std::unique_ptr<tbb::global_control> limit;
    if (threads) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(*threads));
    scene::runScene(s, options);
}

py::object run(const std::shared_ptr<scene::Scene>& scenePtr, const fs::path& outDir, std::optional<int> frames,
               std::optional<int> startFrame, std::optional<int> endFrame, std::optional<int> threads, bool overwrite,
               bool resume, const py::object& progress)
{
    if (!scenePtr) throw InputError("scene", "give a fabsim.Scene");
    if (threads) requireInRange("threads", *threads, 1, scene::kMaxThreads, "thread count", ", or None");
    if (frames) requireInRange("frames", *frames, 0, scene::kMaxFrames, "frame count");
    if (startFrame) requireInRange("start_frame", *startFrame, 0, scene::kMaxFrameNumber, "frame number");
    if (endFrame) requireInRange("end_frame", *endFrame, 0, scene::kMaxFrameNumber, "frame number");
    scene::Scene s = *scenePtr;
    if (frames) {
        // As the CLI's --frames: the resolved scene shows the frame count actually run.
        s.frames = *frames;
        s.resolved["time"]["frames"] = *frames;
    }
    RunControl control;
    scene::RunOptions options;
    options.outputDir = outDir;
    options.startFrame = startFrame;
    options.endFrame = endFrame;
    options.overwrite = overwrite;
    options.resume = resume;
    options.stopRequested = &control.stop;
    options.abortRequested = &control.abort;
    options.abortReason = [&control] { return control.abortReason; }; // read after the run, on this thread
    options.onProgress = [&](const scene::Progress& p) {
        py::gil_scoped_acquire acquire;
        if (PyErr_CheckSignals() != 0) {
            control.onPythonError(py::error_already_set(), "a signal handler");
            return;
        }
        if (progress.is_none()) return;
        try {
            const py::object answer = progress(progressDict(p));
            if (answer.is(py::bool_(false)) || isNumpyFalse(answer)) control.stop = true;
        } catch (py::error_already_set& e) {
            control.onPythonError(std::move(e), "the progress callback");
        }
    };
    options.onWarning = [&](const std::string& message) {
        py::gil_scoped_acquire acquire;
        try {
            warn(message);
        } catch (py::error_already_set& e) {
            control.onPythonError(std::move(e), "a warning filter");
        }
    };
    runWithGilReleased(s, options, threads);
    if (control.error) throw *control.error;
    std::ifstream in(outDir / "summary.json");
    if (!in) throw IoError((outDir / "summary.json").string() + ": cannot read the run's summary");
    py::dict summary = toPython(nlohmann::json::parse(in));
    summary["output_dir"] = fs::absolute(outDir).string();
    return summary;
}

} // namespace

void bindRun(py::module_& m)
{
    m.def("run", &run, py::arg("scene"), py::arg("out_dir"), py::arg("frames") = py::none(),
          py::arg("start_frame") = py::none(), py::arg("end_frame") = py::none(), py::arg("threads") = py::none(),
          py::arg("overwrite") = false, py::arg("resume") = false, py::arg("progress") = py::none(),
          "Simulate `scene` into out_dir as `fabsim run` does (frames, previews, stats.jsonl, summary.json,\n"
          "checkpoints; README.md) and return summary.json as a dict (plus 'output_dir').\n\n"
          "frames, start_frame, end_frame, overwrite, resume: as --frames, --start-frame, --end-frame,\n"
          "--overwrite, --resume. threads: a worker limit for this run. progress(p) is called after every\n"
          "substep with a dict: frame, first_frame, last_frame, frames, frame_fraction, done (0..1),\n"
          "substep, particles, elapsed_seconds, eta_seconds (None while unknown). Returning False stops\n"
          "the run after the frame in progress (summary status 'interrupted'). Ctrl-C (KeyboardInterrupt)\n"
          "stops after the frame in progress, a second one at once; then, as for any exception raised by\n"
          "progress (which stops at once), the exception is raised again after summary.json is written.\n"
          "Warnings of the run arrive as fabsim.FabsimWarning. Raises InputError (an unusable out_dir:\n"
          "one that holds files without overwrite or resume), IoError.");
}

} // namespace fabsim::python
