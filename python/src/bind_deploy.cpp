// The virtual bus and the deployment runtime (smc::dxl, smc::deploy): a gain file driving
// servos over Dynamixel Protocol 2.0 — a serial port, or a virtual bus in lockstep — with a
// reference computed in Python every period.
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>

#include "common.h"
#include "smc/common/error.h"
#include "smc/deploy/reference_stream.h"
#include "smc/deploy/runtime.h"
#include "smc/dxl/simulated_line.h"
#include "smc/dxl/virtual_bus.h"

namespace smc::python {

namespace {

// Servos on a simulated line (lockstep: deterministic, as fast as the machine runs): the
// arm's plant, its bus and the line; the runtime talks to the line.
struct PyVirtualBus {
  std::unique_ptr<plant::PlantModel> model;
  std::unique_ptr<dxl::VirtualBus> bus;
  std::unique_ptr<dxl::SimulatedLine> line;
  bool used = false;  // a runtime has run on it (one run per bus)
};

// A runtime with what it refers to kept alive: the runtime keeps references to its gain file
// and robot (copies here, declared before it so that it goes first), the bus and the stream.
struct PyRuntime {
  control::GainFile gains;
  plant::RobotDescription robot;
  std::shared_ptr<PyVirtualBus> bus;
  std::shared_ptr<deploy::ReferenceStream> stream;
  std::unique_ptr<deploy::Runtime> runtime;
  std::atomic<bool> stop{false};
  bool started = false;   // start() succeeded: the servos may be powered
  bool finished = false;  // finish() ran, or the run ended in an error with the servos off
  bool failed = false;    // start() or step() threw: nothing more can be done with it
  bool busy = false;      // a call is running with the GIL released (another thread must wait)
  int n = 0;
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
  plant::TrajectorySample reference;
  py::object result;  // finish()'s (summary, log), once finished
  // What a Python signal handler raised during step() (Ctrl-C: KeyboardInterrupt): the run
  // was stopped for it; finish() raises it again unless it was a KeyboardInterrupt.
  std::optional<py::error_already_set> signal_error;

  // A runtime dropped while it runs (an exception in the caller's loop, Ctrl-C between two
  // steps) stops the servos safely as configured, as finish() would.
  ~PyRuntime() {
    if (started && !finished && runtime) {
      try {
        runtime->finish();
      } catch (...) {  // nothing to report to from a destructor: the servos were told to stop
      }
    }
  }

  double now_s() const {
    if (bus) return bus->line->now_s();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  }
};

// Marks a runtime busy for one call (taken with the GIL held, before it is released): a
// second thread calling into the same runtime meanwhile gets an error, not a data race.
class BusyGuard {
 public:
  explicit BusyGuard(PyRuntime& r) : r_(r) {
    if (r_.busy) throw std::runtime_error("Runtime: another thread is in a call on this runtime");
    r_.busy = true;
  }
  ~BusyGuard() { r_.busy = false; }
  BusyGuard(const BusyGuard&) = delete;
  BusyGuard& operator=(const BusyGuard&) = delete;

 private:
  PyRuntime& r_;
};

deploy::OnStop parse_on_stop(const std::string& s) {
  if (s == "hold") return deploy::OnStop::kHold;
  if (s == "torque-off") return deploy::OnStop::kTorqueOff;
  throw InputError("on_stop", "", "'" + s + "', expected hold or torque-off");
}

std::unique_ptr<PyRuntime> make_runtime(
    const control::GainFile& gains, const plant::RobotDescription& robot,
    std::shared_ptr<PyVirtualBus> bus, const std::string& port, int baud, double duration_s,
    double amplitude_rad, const std::vector<double>& frequencies_hz,
    std::shared_ptr<plant::Trajectory> trajectory, bool stream_reference,
    const std::string& on_stop, int timeout_budget, int watchdog_20ms, bool fast_sync_read) {
  if (!bus && port.empty()) {
    throw InputError("port", "", "give a serial port (port='/dev/ttyUSB0') or bus=VirtualBus(...)");
  }
  if (bus && bus->used) {
    throw InputError("bus", "", "this VirtualBus has run a deployment already: make a new one");
  }
  if (stream_reference && trajectory) {
    throw InputError("trajectory", "", "give a trajectory or stream_reference=True, not both");
  }
  auto r = std::make_unique<PyRuntime>();
  r->gains = gains;
  r->robot = robot;
  r->bus = bus;
  r->n = robot.arm.dof();
  deploy::DeployOptions o;
  o.port = bus ? "virtual-bus" : port;
  o.baud = baud;
  o.duration_s = duration_s;
  o.amplitude_rad = amplitude_rad;
  o.frequencies_hz = frequencies_hz;
  o.on_stop = parse_on_stop(on_stop);
  o.timeout_budget = timeout_budget;
  o.watchdog_20ms = watchdog_20ms;
  o.fast_sync_read = fast_sync_read;
  // The options' messages name the command line's options: name the arguments. Checked before
  // the reference stream is made of them (the runtime checks them again).
  const std::map<std::string, std::string> arguments = {{"--duration", "duration_s"},
                                                        {"--amplitude", "amplitude_rad"},
                                                        {"--frequencies", "frequencies_hz"},
                                                        {"--timeout-budget", "timeout_budget"},
                                                        {"--watchdog", "watchdog_20ms"}};
  try {
    o.validate();
  } catch (const InputError& e) {
    rethrow_with_argument_name(e, arguments);
  }
  if (stream_reference) {
    plant::JointVectord home(r->n);
    for (int j = 0; j < r->n; ++j) home[j] = r->robot.home_rad[static_cast<size_t>(j)];
    r->stream = std::make_shared<deploy::ReferenceStream>(r->robot.arm, home, duration_s);
    o.trajectory = r->stream;
    r->reference.position_rad = home;
    r->reference.velocity_rad_s = r->reference.acceleration_rad_s2 =
        plant::JointVectord::Zero(r->n);
  } else if (trajectory) {
    o.trajectory = trajectory;
  }
  try {
    r->runtime =
        std::make_unique<deploy::Runtime>(r->gains, r->robot, o, bus ? bus->line.get() : nullptr);
  } catch (const InputError& e) {
    rethrow_with_argument_name(e, arguments);
  }
  if (bus) bus->used = true;
  return r;
}

void start(PyRuntime& r) {
  if (r.started || r.failed) {
    throw std::logic_error("Runtime.start: already started (a Runtime runs once: make a new one)");
  }
  BusyGuard busy(r);
  try {
    py::gil_scoped_release release;
    r.runtime->start();
  } catch (...) {
    // Before torque: nothing moved; after (StoppedError): the servos were switched off.
    r.failed = true;
    throw;
  }
  r.started = true;
  r.wall0 = std::chrono::steady_clock::now();
}

py::object finish(PyRuntime& r) {
  if (r.finished && r.result) return r.result;
  if (r.failed) {
    throw std::logic_error(
        "Runtime.finish: the run ended with an error, the servos switched off then (its "
        "StoppedError carries the log)");
  }
  if (!r.started) throw std::logic_error("Runtime.finish: call start() first");
  BusyGuard busy(r);
  deploy::DeploySummary s;
  {
    py::gil_scoped_release release;
    s = r.runtime->finish();
  }
  r.finished = true;
  r.result = py::make_tuple(to_python(nlohmann::json(s)), s.log);
  if (r.signal_error && !r.signal_error->matches(PyExc_KeyboardInterrupt)) {
    py::error_already_set e = std::move(*r.signal_error);
    r.signal_error.reset();
    throw e;  // SystemExit, or what else a handler raised: the servos are stopped now
  }
  return r.result;
}

// One period, the GIL released while the runtime waits and talks to the bus. A Python signal
// (Ctrl-C) asks the runtime to stop: it then stops safely as configured and step() returns
// false.
bool step(PyRuntime& r) {
  if (!r.started) throw std::logic_error("Runtime.step: call start() first");
  if (r.finished || r.failed) throw std::logic_error("Runtime.step: the run is over");
  BusyGuard busy(r);
  if (PyErr_CheckSignals() != 0) {
    r.signal_error.emplace();  // fetches (and clears) the handler's exception
    r.stop.store(true);
  }
  try {
    py::gil_scoped_release release;
    return r.runtime->step(r.stop);
  } catch (...) {
    r.failed = true;  // a StoppedError: the servos were switched off before it was thrown
    r.finished = true;
    throw;
  }
}

}  // namespace

void bind_deploy(py::module_& m) {
  py::class_<PyVirtualBus, std::shared_ptr<PyVirtualBus>>(
      m, "VirtualBus",
      "Dynamixel X-series servos on a simulated line: the robot's simulated arm behind an "
      "emulated Protocol 2.0 control table, in lockstep with the runtime (deterministic, "
      "without hardware). One deployment per bus.")
      .def(
          py::init([](const plant::RobotDescription& robot, const plant::PlantOptions& options,
                      double drop_reply_probability, double corrupt_probability,
                      std::optional<std::vector<double>> initial_position_rad, std::uint64_t seed,
                      int baud) {
            auto b = std::make_shared<PyVirtualBus>();
            b->model = std::make_unique<plant::PlantModel>(robot, options);
            dxl::VirtualBusOptions o;
            o.drop_reply_probability = drop_reply_probability;
            o.corrupt_probability = corrupt_probability;
            if (initial_position_rad) o.initial_position_rad = *initial_position_rad;
            o.seed = seed;
            o.baud = baud;
            o.validate();
            b->bus = std::make_unique<dxl::VirtualBus>(*b->model, o);
            b->line = std::make_unique<dxl::SimulatedLine>(*b->bus, baud);
            return b;
          }),
          py::arg("robot"), py::kw_only(),
          py::arg("options") =
              [] {
                plant::PlantOptions o;
                o.bus_latency_s = 0.0;  // the line is the latency
                return o;
              }(),
          py::arg("drop_reply_probability") = 0.0, py::arg("corrupt_probability") = 0.0,
          py::arg("initial_position_rad") = py::none(), py::arg("seed") = 1,
          py::arg("baud") = 1000000,
          "options: the arm's PlantOptions (bus_latency_s 0 by default: the line is the "
          "latency); faults: each reply lost or corrupted with a probability")
      .def_property_readonly(
          "time_s", [](const PyVirtualBus& b) { return b.bus->time_s(); }, "Plant time [s]")
      .def_property_readonly(
          "position_rad",
          [](const PyVirtualBus& b) { return to_array(b.bus->plant().position_rad()); },
          "The arm's true position [rad] (for checking; the runtime never sees it)")
      .def(
          "stats",
          [](const PyVirtualBus& b) {
            return py::module_::import("json").attr("loads")(b.bus->stats_json());
          },
          "What the bus saw (packets by instruction, errors, dropped replies, ...)");

  py::class_<PyRuntime>(
      m, "Runtime",
      "The deployment runtime, as steps: start() checks and configures every servo and "
      "switches torque on; step() runs one period (Sync Read, the control loop, Sync Write) "
      "until it returns False; finish() stops safely and returns (summary dict, ServoLog). "
      "deploy() does exactly that.")
      .def(py::init(&make_runtime), py::arg("gains"), py::arg("robot"), py::kw_only(),
           py::arg("bus") = nullptr, py::arg("port") = "", py::arg("baud") = 1000000,
           py::arg("duration_s") = 5.0, py::arg("amplitude_rad") = 0.4,
           py::arg("frequencies_hz") = std::vector<double>{0.25, 0.6, 1.3},
           py::arg("trajectory") = nullptr, py::arg("stream_reference") = false,
           py::arg("on_stop") = "hold", py::arg("timeout_budget") = 5,
           py::arg("watchdog_20ms") = 25, py::arg("fast_sync_read") = false,
           "bus: a VirtualBus, or port: a serial device. The reference: the multi-sine of "
           "duration_s, amplitude_rad and frequencies_hz around home (as `smc deploy`), a "
           "Trajectory, or with stream_reference=True what push_reference() gives every period "
           "(for duration_s). Everything that needs no bus is checked here: InputError naming "
           "the option or the gain file's line")
      .def("start", &start,
           "Opens the port (or the virtual line), checks and configures every servo, switches "
           "torque on; the runtime then moves to the reference's start in 2 s")
      .def("step", &step,
           "One period; False once the run is over. Ctrl-C stops it safely. StoppedError "
           "after a bus error (the servos were switched off)")
      .def("finish", &finish,
           "Stops safely; returns (summary dict as `smc deploy --json`, ServoLog). Again: the "
           "same result")
      .def("__enter__", [](py::object self) { return self; })
      .def(
          "__exit__",
          [](PyRuntime& r, const py::object&, const py::object&, const py::object&) {
            if (r.started && !r.finished) finish(r);
            return false;
          },
          "Leaving a `with` block stops the servos safely if the run is not finished (an "
          "exception, Ctrl-C); finish() then returns the summary")
      .def("now_s", &PyRuntime::now_s,
           "The runtime's clock [s]: the virtual line's time, or seconds since start()")
      .def_property_readonly("total_periods",
                             [](const PyRuntime& r) { return r.runtime->total_periods(); })
      .def(
          "push_reference",
          [](PyRuntime& r, const DoubleArray& q_rad, const DoubleArray& qd_rad_s,
             const DoubleArray& qdd_rad_s2) {
            if (!r.stream) {
              throw std::logic_error(
                  "push_reference: the runtime was made without stream_reference=True");
            }
            r.reference.position_rad = to_joints(q_rad, r.n, "q_rad");
            r.reference.velocity_rad_s = to_joints(qd_rad_s, r.n, "qd_rad_s");
            r.reference.acceleration_rad_s2 = to_joints(qdd_rad_s2, r.n, "qdd_rad_s2");
            r.stream->push(r.reference);
          },
          py::arg("q_rad"), py::arg("qd_rad_s"), py::arg("qdd_rad_s2"),
          "The reference from now on (positions clamped to the joint limits)");

  m.def(
      "deploy",
      [](const control::GainFile& gains, const plant::RobotDescription& robot,
         std::shared_ptr<PyVirtualBus> bus, const std::string& port, const py::object& reference,
         double duration_s, double amplitude_rad, const std::vector<double>& frequencies_hz,
         const std::string& on_stop) {
        const bool streaming = !reference.is_none();
        std::unique_ptr<PyRuntime> r =
            make_runtime(gains, robot, bus, port, 1000000, duration_s, amplitude_rad,
                         frequencies_hz, nullptr, streaming, on_stop, 5, 25, false);
        start(*r);
        const double t0 = r->now_s() + 2.0;  // the runtime's move to the start takes 2 s
        while (true) {
          if (streaming) {
            try {
              const double t_s = std::max(0.0, r->now_s() - t0);
              const py::tuple parts = reference(t_s).cast<py::tuple>();
              if (parts.size() != 3) {
                throw std::invalid_argument(
                    "reference(t_s): expected (q_rad, qd_rad_s, qdd_rad_s2)");
              }
              r->reference.position_rad =
                  to_joints(parts[0].cast<DoubleArray>(), r->n, "reference q_rad", true);
              r->reference.velocity_rad_s =
                  to_joints(parts[1].cast<DoubleArray>(), r->n, "reference qd_rad_s", true);
              r->reference.acceleration_rad_s2 =
                  to_joints(parts[2].cast<DoubleArray>(), r->n, "reference qdd_rad_s2", true);
              r->stream->push(r->reference);
            } catch (...) {
              // The callback raised or returned something unusable: stop the servos safely
              // first (hold or torque off, as configured), then raise its error.
              r->stop.store(true);
              while (step(*r)) {
              }
              finish(*r);
              throw;
            }
          }
          if (!step(*r)) break;
        }
        return finish(*r);
      },
      py::arg("gains"), py::arg("robot"), py::kw_only(), py::arg("bus") = nullptr,
      py::arg("port") = "", py::arg("reference") = py::none(), py::arg("duration_s") = 5.0,
      py::arg("amplitude_rad") = 0.4,
      py::arg("frequencies_hz") = std::vector<double>{0.25, 0.6, 1.3}, py::arg("on_stop") = "hold",
      "`smc deploy`: the gain file's loop on the servos (bus=VirtualBus(...) or port=...). "
      "reference(t_s) -> (q_rad, qd_rad_s, qdd_rad_s2), called every period with the time "
      "since the 2 s move to home ended, replaces the multi-sine. Returns (summary dict, "
      "ServoLog). Ctrl-C stops safely (the summary says so).");
}

}  // namespace smc::python
