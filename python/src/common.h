// Shared by the binding files of the smc Python module: numpy conversions of joint vectors with
// errors that name the argument, and the registration functions of each part.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "smc/common/error.h"
#include "smc/plant/recorder.h"
#include "smc/plant/types.h"

namespace smc::python {

namespace py = pybind11;
using plant::JointMatrixd;
using plant::JointVectord;

// A float64 numpy array (any input convertible to one: list, tuple, float32 array).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// `value` as a joint vector of `n` entries; std::invalid_argument (Python ValueError) naming
// `name` when it has another shape or holds a non-finite value and `finite` is set.
inline JointVectord to_joints(const DoubleArray& value, int n, const char* name,
                              bool finite = false) {
  if (value.ndim() != 1 || value.shape(0) != n) {
    std::string shape = value.ndim() == 1 ? std::to_string(value.shape(0)) + " values"
                                          : std::to_string(value.ndim()) + "-d array";
    throw std::invalid_argument(std::string(name) + ": " + shape + ", expected " +
                                std::to_string(n) + " (one per joint)");
  }
  if (n > plant::kMaxJoints) {
    throw std::invalid_argument(std::string(name) + ": more than " +
                                std::to_string(plant::kMaxJoints) + " joints");
  }
  JointVectord v(n);
  const double* d = value.data();
  for (int j = 0; j < n; ++j) {
    if (finite && !std::isfinite(d[j])) {
      throw std::invalid_argument(std::string(name) + "[" + std::to_string(j) +
                                  "]: not a finite number");
    }
    v[j] = d[j];
  }
  return v;
}

// A copy of `v` as a 1-d float64 array.
inline py::array_t<double> to_array(const JointVectord& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

inline py::array_t<double> to_array(const std::vector<double>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

// A copy of `m` as an n × n float64 array (row-major).
inline py::array_t<double> to_array(const JointMatrixd& m) {
  py::array_t<double> out({m.rows(), m.cols()});
  auto r = out.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < m.rows(); ++i) {
    for (py::ssize_t k = 0; k < m.cols(); ++k) r(i, k) = m(i, k);
  }
  return out;
}

// A writable numpy view of a joint vector inside a Python-owned object (`owner`): no copy, and
// writes through it change the vector (a ControlInput's fields, filled in place per period).
inline py::array_t<double> view(JointVectord& v, py::handle owner) {
  return py::array_t<double>({v.size()}, {sizeof(double)}, v.data(), owner);
}

// Columns of a T × n array: out[k][j] for sample k, joint j.
inline py::array_t<double> columns_to_array(const std::vector<const std::vector<double>*>& cols,
                                            size_t rows) {
  py::array_t<double> out({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols.size())});
  auto r = out.mutable_unchecked<2>();
  for (size_t j = 0; j < cols.size(); ++j) {
    for (size_t k = 0; k < rows; ++k) {
      r(static_cast<py::ssize_t>(k), static_cast<py::ssize_t>(j)) = (*cols[j])[k];
    }
  }
  return out;
}

// Torque-off intervals from Python: (start, end) [s] for every joint, or (start, end, [joint
// names]) for those joints; InputError naming `name` otherwise.
inline std::vector<plant::TorqueOffInterval> to_torque_off(const py::sequence& items,
                                                           const char* name) {
  std::vector<plant::TorqueOffInterval> out;
  for (const py::handle item : items) {
    plant::TorqueOffInterval i;
    try {
      const auto t = item.cast<py::sequence>();
      if (t.size() != 2 && t.size() != 3) throw py::cast_error("size");
      i.start_s = t[0].cast<double>();
      i.end_s = t[1].cast<double>();
      if (t.size() == 3) i.joints = t[2].cast<std::vector<std::string>>();
    } catch (const py::builtin_exception&) {  // cast_error (a value), type_error (a sequence)
      throw InputError(name, "", "expected (start, end) or (start, end, [joint, ...]) [s]");
    }
    if (item.cast<py::sequence>().size() == 3 && i.joints.empty())
      throw InputError(name, "", "an empty joint list: leave it out for every joint");
    if (!i.well_formed()) {
      throw InputError(name, "",
                       fmt::format("({}, {}), expected 0 <= start < end [s]", i.start_s, i.end_s));
    }
    out.push_back(std::move(i));
  }
  return out;
}

// Rethrows `e` naming the Python argument where a library's message names the command line's
// option (`--kp` -> `kp`, from `arguments`); any other InputError as it is.
[[noreturn]] inline void rethrow_with_argument_name(
    const InputError& e, const std::map<std::string, std::string>& arguments) {
  const auto it = arguments.find(e.source());
  if (it == arguments.end()) throw e;
  // what() is "<source>[:<line>]: [<field>: ]<reason>" (smc/common/error.h).
  std::string prefix = e.source() + (e.line() > 0 ? ":" + std::to_string(e.line()) : "") + ": ";
  if (!e.field().empty()) prefix += e.field() + ": ";
  const std::string what = e.what();
  throw InputError(it->second, e.line(), e.field(),
                   what.substr(std::min(prefix.size(), what.size())));
}

void bind_errors(py::module_& m);
void bind_robot(py::module_& m);
void bind_plant(py::module_& m);
void bind_control(py::module_& m);
void bind_identify(py::module_& m);
void bind_tune(py::module_& m);
void bind_deploy(py::module_& m);

}  // namespace smc::python

#include <nlohmann/json.hpp>

namespace smc::python {
// A JSON value (the toolkit's --json summaries) as Python dicts, lists and numbers.
inline py::object to_python(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}
}  // namespace smc::python
