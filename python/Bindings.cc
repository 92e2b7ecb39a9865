/// @brief The `fabsim` Python module: exceptions, threads, and the topics of Bindings.h.
///
/// fabsim's typed errors (core/Error.h) arrive as Python exceptions: InputError as
/// fabsim.InputError (a ValueError) whose `json_path` names the bad field, IoError as
/// fabsim.IoError (an OSError), InternalError as fabsim.InternalError (a RuntimeError).
/// Threads: TBB's worker count, process-wide, as the command line's --threads.
#include "Bindings.h"
#include "Convert.h"

#include "fabsim/core/Allocator.h"
#include "fabsim/core/Error.h"
#include "fabsim/scene/Scene.h"

#include <tbb/global_control.h>

#include <limits>
#include <memory>

namespace fabsim::python {

namespace {

/// The exception types, created once at import (the module is never unloaded).
struct ExceptionTypes {
    py::handle input, io, internal, warning;
};
ExceptionTypes gTypes;

/// The thread limit set by fabsim.set_threads (none: TBB's default, every core).
std::unique_ptr<tbb::global_control> gThreadLimit;

py::handle newType(py::module_& m, const char* name, PyObject* base, const char* doc)
{
    const std::string qualified = std::string("fabsim.") + name;
    PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
    if (!type) throw py::error_already_set();
    m.add_object(name, py::handle(type)); // the module holds the reference from here on
    return type;
}

void raise(py::handle type, const std::string& message)
{
    PyErr_SetString(type.ptr(), message.c_str());
}

void translate(std::exception_ptr error)
{
    try {
        if (error) std::rethrow_exception(error);
    } catch (const InputError& e) {
        py::object instance = py::reinterpret_borrow<py::object>(gTypes.input)(e.what());
        instance.attr("json_path") = e.path();
        PyErr_SetObject(gTypes.input.ptr(), instance.ptr());
    } catch (const IoError& e) {
        raise(gTypes.io, e.what());
    } catch (const InternalError& e) {
        raise(gTypes.internal, e.what());
    }
}

void setThreads(py::object count)
{
    if (count.is_none()) {
        gThreadLimit.reset();
        return;
    }
    if (!py::isinstance<py::int_>(count) || py::isinstance<py::bool_>(count))
        throw InputError("threads", "give an int from 1 to " + std::to_string(scene::kMaxThreads) + ", or None for every core; got " +
                                        std::string(py::str(py::type::of(count).attr("__name__"))));
    const long long n = PyLong_AsLongLong(count.ptr());
    const bool unreadable = n == -1 && PyErr_Occurred();
    if (unreadable) PyErr_Clear(); // past 64 bits: reported as the most there is
    requireInRange("threads", unreadable ? std::numeric_limits<long long>::max() : n, 1, scene::kMaxThreads, "thread count",
                   ", or None for every core");
    gThreadLimit.reset(); // the old limit goes before the new one is made (global_controls nest)
    gThreadLimit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(n));
}

int threads()
{
    return int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

} // namespace

void warn(const std::string& message)
{
    if (PyErr_WarnEx(gTypes.warning.ptr(), message.c_str(), 1) < 0) throw py::error_already_set();
}

} // namespace fabsim::python

namespace py = pybind11;

PYBIND11_MODULE(fabsim, m)
{
    namespace fp = fabsim::python;
    fabsim::reuseFreedMemoryAcrossSteps(); // on import, before the first parallel loop makes threads
    m.doc() = "fabsim: a FLIP/APIC liquid simulator with Fluxed Animated Boundaries [Stomakhin & Selle 2017].\n\n"
              "Scene.from_file / Scene.from_dict read a scene (docs/scene-format.md), Simulation steps it and\n"
              "shows particles and grids as NumPy views, run() writes a whole run to disk. docs/python.md.";
    m.attr("__version__") = FABSIM_VERSION;

    fp::gTypes.input = fp::newType(m, "InputError", PyExc_ValueError,
                                   "Bad input (scene, file, argument). `json_path` names the field at fault, e.g.\n"
                                   "'domain.voxel_size' or 'fabs[0].shape.type' (or a file name; '' when none).");
    fp::gTypes.io = fp::newType(m, "IoError", PyExc_OSError, "A file could not be read or written (disk full, permissions).");
    fp::gTypes.internal = fp::newType(m, "InternalError", PyExc_RuntimeError,
                                      "An internal invariant failed: a bug in fabsim rather than bad input.");
    fp::gTypes.warning = fp::newType(m, "FabsimWarning", PyExc_UserWarning,
                                     "A non-fatal problem of a scene or a run (domain rounded to whole cells, a\n"
                                     "corrupted checkpoint skipped); filter it with the warnings module.");
    py::register_exception_translator(&fp::translate);

    m.def("set_threads", &fp::setThreads, py::arg("count"),
          "Limit fabsim's worker threads (TBB) process-wide to `count`; None: every core (the default).\n"
          "run(threads=...) limits one run further; the smaller limit wins.");
    m.def("threads", &fp::threads, "The number of worker threads fabsim uses now.");

    fp::bindScene(m);
    fp::bindSimulation(m);
    fp::bindRun(m);
}
