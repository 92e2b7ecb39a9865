/// @brief Python objects to JSON and back, with the place of a bad value in its error.
#include "Convert.h"

#include "fabsim/core/Error.h"

#include <cmath>

namespace fabsim::python {

namespace {

/// Deeper than this a scene is not a scene: a dict that holds itself would recurse until the
/// stack ran out. Scene files nest six or seven levels.
constexpr int kMaxDepth = 64;

nlohmann::json convert(py::handle value, const std::string& path, int depth)
{
    if (depth > kMaxDepth)
        throw InputError(path, "nests more than " + std::to_string(kMaxDepth) +
                                   " levels of dicts and lists (does it contain itself?); a scene nests a few levels");
    const auto toJson = [depth](py::handle item, const std::string& at) { return convert(item, at, depth + 1); };
    // bool before int: Python's bool is an int.
    if (value.is_none()) return nullptr;
    if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
    if (py::isinstance<py::int_>(value)) {
        const long long n = PyLong_AsLongLong(value.ptr());
        if (n == -1 && PyErr_Occurred()) {
            PyErr_Clear();
            throw InputError(path, "is " + py::str(value).cast<std::string>() + ", beyond a 64-bit integer; give a smaller number");
        }
        return int64_t(n);
    }
    if (py::isinstance<py::float_>(value)) {
        const double x = value.cast<double>();
        if (!std::isfinite(x)) throw InputError(path, "is " + py::str(value).cast<std::string>() + "; give a finite number");
        return x;
    }
    if (py::isinstance<py::str>(value)) {
        Py_ssize_t size = 0;
        const char* utf8 = PyUnicode_AsUTF8AndSize(value.ptr(), &size);
        if (!utf8) {
            PyErr_Clear();
            throw InputError(path, "is a string that is not valid Unicode (a lone surrogate?); give text that UTF-8 can hold");
        }
        return std::string(utf8, size_t(size));
    }
    if (py::isinstance<py::dict>(value)) {
        nlohmann::json object = nlohmann::json::object();
        for (const auto& [key, item] : value.cast<py::dict>()) {
            if (!py::isinstance<py::str>(key))
                throw InputError(path, "has the key " + py::repr(key).cast<std::string>() + "; keys must be strings");
            Py_ssize_t size = 0;
            const char* utf8 = PyUnicode_AsUTF8AndSize(key.ptr(), &size);
            if (!utf8) {
                PyErr_Clear();
                throw InputError(path, "has a key that is not valid Unicode (a lone surrogate?); give keys that UTF-8 can hold");
            }
            const std::string name(utf8, size_t(size));
            object[name] = toJson(item, path.empty() ? name : path + "." + name);
        }
        return object;
    }
    if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
        nlohmann::json array = nlohmann::json::array();
        size_t index = 0;
        for (const py::handle item : value) array.push_back(toJson(item, path + "[" + std::to_string(index++) + "]"));
        return array;
    }
    // NumPy scalars and small arrays (np.float64(0.5), np.array([0, 0, 1])) read as numbers and lists.
    if (py::hasattr(value, "tolist") && py::hasattr(value, "dtype")) return toJson(value.attr("tolist")(), path);
    throw InputError(path, "is a " + py::type::of(value).attr("__name__").cast<std::string>() +
                               "; give a dict, list, str, number, bool or None");
}

} // namespace

nlohmann::json toJson(py::handle value, const std::string& path) { return convert(value, path, 0); }

void requireInRange(const std::string& key, long long value, long long lo, long long hi, const std::string& noun,
                    const std::string& tail)
{
    if (value < lo || value > hi)
        throw InputError(key, std::to_string(value) + " is not a " + noun + "; give " + std::to_string(lo) + " to " +
                                  std::to_string(hi) + tail);
}

py::object toPython(const nlohmann::json& json)
{
    switch (json.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(json.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(json.get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(json.get<uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(json.get<double>());
    case nlohmann::json::value_t::string: return py::str(json.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
        py::list list;
        for (const nlohmann::json& item : json) list.append(toPython(item));
        return list;
    }
    case nlohmann::json::value_t::object: {
        py::dict dict;
        for (const auto& [key, item] : json.items()) dict[py::str(key)] = toPython(item);
        return dict;
    }
    default: return py::none(); // binary and discarded values do not occur in scenes or stats
    }
}

} // namespace fabsim::python
