/// @brief Conversions between Python objects and JSON, and the zero-copy NumPy views of the
/// bindings (docs/python.md).
///
/// JSON objects become dicts, arrays lists; a Python value that JSON cannot hold (a set, NaN, a
/// non-string key) is an InputError naming its place in the dict, as the scene reader names a
/// bad field. Views are `numpy.ndarray`s over fabsim's own storage whose base is the Python
/// object that owns the storage, so the owner lives as long as any view of it.
#pragma once

#include "fabsim/core/Array3.h"

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

namespace fabsim::python {

namespace py = pybind11;

/// A dict, list, str, bool, int, float or None (nested) as JSON; `path` names `value` in errors
/// ("domain.voxel_size", "fabs[0].shape").
nlohmann::json toJson(py::handle value, const std::string& path = "");
/// JSON as plain Python objects.
py::object toPython(const nlohmann::json& json);

/// Throws InputError(`key`, "V is not a `noun`; give lo to hi`tail`") unless lo <= value <= hi:
/// the bounds the CLI's flags have (scene/Scene.h's kMaxFrames, kMaxThreads).
void requireInRange(const std::string& key, long long value, long long lo, long long hi, const std::string& noun,
                    const std::string& tail = "");

/// A view of `count` records of `shape` T each (e.g. {3} for a Vec3d, {3, 3} for a Mat3d) at
/// `data`: shape (count, shape...), C order, base `owner`; read-only unless `writable`.
template <typename T>
py::array recordView(const T* data, size_t count, std::vector<py::ssize_t> shape, py::handle owner, bool writable)
{
    shape.insert(shape.begin(), py::ssize_t(count));
    std::vector<py::ssize_t> strides(shape.size(), py::ssize_t(sizeof(T)));
    for (size_t d = shape.size() - 1; d-- > 0;) strides[d] = strides[d + 1] * shape[d + 1];
    py::array view(py::dtype::of<T>(), shape, strides, data, owner);
    if (!writable) view.attr("setflags")(py::arg("write") = false);
    return view;
}

/// A read-only view of a grid array, shape (nx, ny, nz) indexed [i, j, k], in the storage's
/// x-fastest (Fortran) order, base `owner`.
template <typename T>
py::array gridView(const Array3<T>& array, py::handle owner)
{
    const Vec3i n = array.size();
    const Vec3<size_t> s = array.strides();
    const std::vector<py::ssize_t> shape{n[0], n[1], n[2]};
    const std::vector<py::ssize_t> strides{py::ssize_t(s[0] * sizeof(T)), py::ssize_t(s[1] * sizeof(T)),
                                           py::ssize_t(s[2] * sizeof(T))};
    py::array view(py::dtype::of<T>(), shape, strides, array.data(), owner);
    view.attr("setflags")(py::arg("write") = false);
    return view;
}

} // namespace fabsim::python
