// The smc Python module (smc._core; the package smc re-exports it): the toolkit's robots,
// plant, controllers, identification, tuning and deployment, with numpy arrays in and out and
// the C++ doing the work. docs/python.md is the guide; smc/_core.pyi the typed signatures.
#include "common.h"
#include "smc/common/error.h"
#include "smc/control/controller.h"
#include "smc/deploy/stopped_error.h"

namespace smc::python {

namespace {

// Python classes of the toolkit's errors, set once when the module loads.
PyObject* g_input_error = nullptr;
PyObject* g_gain_error = nullptr;
PyObject* g_stopped_error = nullptr;

PyObject* new_exception_type(py::module_& m, const char* name, PyObject* base, const char* doc) {
  const std::string qualified = std::string("smc.") + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
  if (!type) throw py::error_already_set();
  m.add_object(name, py::handle(type));
  return type;
}

// Raises an instance of `type` with message `what` and the given attributes.
void raise_with(PyObject* type, const char* what,
                std::initializer_list<std::pair<const char*, py::object>> attributes) {
  py::object error = py::reinterpret_borrow<py::object>(type)(what);
  for (const auto& [name, value] : attributes) error.attr(name) = value;
  PyErr_SetObject(type, error.ptr());
}

}  // namespace

void bind_errors(py::module_& m) {
  g_input_error = new_exception_type(
      m, "InputError", PyExc_ValueError,
      "Bad input from a file or an argument. str(e) reads '<source>:<line>: <field>: <reason>' "
      "as the command line prints it; e.source, e.line (0 when unknown) and e.field hold the "
      "parts.");
  g_gain_error =
      new_exception_type(m, "GainError", PyExc_ValueError,
                         "A gain that violates its constraint (SPEC §4); e.gain names it.");
  g_stopped_error = new_exception_type(
      m, "StoppedError", PyExc_RuntimeError,
      "The deployment failed after torque went on (a servo refusing torque, a failing port): "
      "the servos were told to switch off first. e.shutdown says what they acknowledged, e.log "
      "is the log up to the error (a ServoLog, or None).");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      raise_with(g_input_error, e.what(),
                 {{"source", py::str(e.source())},
                  {"line", py::int_(e.line())},
                  {"field", py::str(e.field())}});
    } catch (const control::GainError& e) {
      raise_with(g_gain_error, e.what(), {{"gain", py::str(e.gain())}});
    } catch (const deploy::StoppedError& e) {
      raise_with(g_stopped_error, e.what(),
                 {{"shutdown", py::str(e.shutdown())},
                  {"log", e.log() ? py::cast(*e.log()) : py::none()}});
    }
  });
}

}  // namespace smc::python

PYBIND11_MODULE(_core, m) {
  using namespace smc::python;
  m.doc() =
      "smc-toolkit: torque-level control for position-commanded servo arms (Dynamixel and the "
      "like). Robots and their dynamics, the simulated arm, controllers and converters, "
      "identification, tuning, gain and identification files, the virtual bus and the "
      "deployment runtime. Units are in every name: _rad, _rad_s, _nm, _s, ...";
  m.attr("__version__") = SMC_VERSION;
  bind_errors(m);
  bind_robot(m);
  bind_plant(m);
  bind_control(m);
  bind_identify(m);
  bind_tune(m);
  bind_deploy(m);
}
