/// @brief The parts of the `fabsim` Python module, one function per topic (docs/python.md).
#pragma once

#include <pybind11/pybind11.h>

#include <string>

namespace fabsim::python {

namespace py = pybind11;

/// fabsim.Scene: loading (file or dict), properties, validate, to_dict.
void bindScene(py::module_& m);
/// fabsim.Simulation: stepping, particle and grid views, stats, writing a frame.
void bindSimulation(py::module_& m);
/// fabsim.run: a scene to disk with progress and a clean stop.
void bindRun(py::module_& m);

/// Raise fabsim.FabsimWarning with `message` (through Python's warnings, so filters apply).
/// Throws py::error_already_set when a filter turns the warning into an error.
void warn(const std::string& message);

} // namespace fabsim::python
