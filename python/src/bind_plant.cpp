// The simulated arm (smc::plant): its options, one simulation stepped from Python, and the
// open-loop recording `smc simulate` makes.
#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>

#include "common.h"
#include "smc/common/error.h"
#include "smc/plant/plant.h"
#include "smc/plant/recorder.h"

namespace smc::python {

namespace {

using plant::Integrator;
using plant::PlantOptions;

std::string integrator_name(Integrator i) {
  return i == Integrator::kSemiImplicitEuler ? "euler" : "heun";
}

Integrator parse_integrator(const std::string& name) {
  if (name == "heun") return Integrator::kHeun;
  if (name == "euler") return Integrator::kSemiImplicitEuler;
  throw InputError("PlantOptions", "integrator", "'" + name + "', expected heun or euler");
}

// One simulation and the model it runs (a Plant refers to its model: both live here).
struct PyPlant {
  std::unique_ptr<plant::PlantModel> model;
  std::unique_ptr<plant::Plant> plant;
  int n = 0;
  bool busy = false;  // advance_to() runs with the GIL released

  PyPlant(const plant::RobotDescription& robot, const PlantOptions& options)
      : model(std::make_unique<plant::PlantModel>(robot, options)),
        plant(std::make_unique<plant::Plant>(*model)),
        n(model->dof()) {}
};

// A call that changes the plant while advance_to() runs on another thread: refused.
void check_not_busy(const PyPlant& p) {
  if (p.busy) throw std::runtime_error("Plant: another thread is advancing it");
}

py::dict measurement_dict(const plant::Measurement& m) {
  py::dict d;
  d["sample_time_s"] = m.sample_time_s;
  d["position_rad"] = to_array(m.position_rad);
  d["velocity_rad_s"] = to_array(m.velocity_rad_s);
  d["duty"] = to_array(m.duty);
  return d;
}

}  // namespace

void bind_plant(py::module_& m) {
  py::class_<PlantOptions>(
      m, "PlantOptions",
      "How the simulated arm runs (the command line's --substeps, --latency, --position-noise, "
      "--velocity-noise, --seed, --integrator, --encoder-noise-in-firmware). Checked when a plant "
      "is built: ValueError "
      "naming the field.")
      .def(py::init([](int substeps_per_tick, double bus_latency_s, double position_noise_rad,
                       double velocity_noise_rad_s, std::uint64_t seed,
                       const std::string& integrator, bool quantize, bool friction_enabled,
                       bool servos_enabled, bool end_stops, bool encoder_noise_in_firmware) {
             PlantOptions o;
             o.substeps_per_tick = substeps_per_tick;
             o.bus_latency_s = bus_latency_s;
             o.position_noise_rad = position_noise_rad;
             o.velocity_noise_rad_s = velocity_noise_rad_s;
             o.seed = seed;
             o.integrator = parse_integrator(integrator);
             o.quantize = quantize;
             o.friction_enabled = friction_enabled;
             o.servos_enabled = servos_enabled;
             o.end_stops = end_stops;
             o.encoder_noise_in_firmware = encoder_noise_in_firmware;
             o.validate();
             return o;
           }),
           py::kw_only(), py::arg("substeps_per_tick") = 1, py::arg("bus_latency_s") = 0.002,
           py::arg("position_noise_rad") = 0.0, py::arg("velocity_noise_rad_s") = 0.0,
           py::arg("seed") = 1, py::arg("integrator") = "heun", py::arg("quantize") = true,
           py::arg("friction_enabled") = true, py::arg("servos_enabled") = true,
           py::arg("end_stops") = false, py::arg("encoder_noise_in_firmware") = false)
      .def_readwrite("substeps_per_tick", &PlantOptions::substeps_per_tick,
                     "Physics steps per firmware tick")
      .def_readwrite("bus_latency_s", &PlantOptions::bus_latency_s,
                     "Age of what the host reads [s]")
      .def_readwrite("position_noise_rad", &PlantOptions::position_noise_rad,
                     "Sensor noise std. dev. before quantisation [rad]")
      .def_readwrite("velocity_noise_rad_s", &PlantOptions::velocity_noise_rad_s,
                     "Velocity noise std. dev. [rad/s]")
      .def_readwrite("seed", &PlantOptions::seed, "Noise seed: equal seeds, identical runs")
      .def_property(
          "integrator", [](const PlantOptions& o) { return integrator_name(o.integrator); },
          [](PlantOptions& o, const std::string& name) { o.integrator = parse_integrator(name); },
          "heun (2nd order, the default) or euler (semi-implicit, Bullet's own)")
      .def_readwrite("quantize", &PlantOptions::quantize,
                     "Firmware and host see whole ticks and velocity units")
      .def_readwrite("friction_enabled", &PlantOptions::friction_enabled)
      .def_readwrite("servos_enabled", &PlantOptions::servos_enabled,
                     "False: no motor torque at all (bare dynamics)")
      .def_readwrite("end_stops", &PlantOptions::end_stops,
                     "Mechanical end stops at the joint limits")
      .def_readwrite("encoder_noise_in_firmware", &PlantOptions::encoder_noise_in_firmware,
                     "True: the firmware reads the noisy position the host reads (a real "
                     "servo); False: only the host's reading is noisy")
      .def_readwrite("encoder_offset_rad", &PlantOptions::encoder_offset_rad,
                     "A calibration error per joint [rad] (empty: none; else one per joint, "
                     "-0.5..0.5, checked when a plant is built): each encoder reads its joint's "
                     "angle plus this, goals in that frame too (= simulate's --encoder-offset)")
      .def("__repr__", [](const PlantOptions& o) {
        return fmt::format(
            "PlantOptions(substeps_per_tick={}, bus_latency_s={}, position_noise_rad={}, "
            "velocity_noise_rad_s={}, seed={}, integrator='{}'{})",
            o.substeps_per_tick, o.bus_latency_s, o.position_noise_rad, o.velocity_noise_rad_s,
            o.seed, integrator_name(o.integrator),
            o.encoder_noise_in_firmware ? ", encoder_noise_in_firmware=True" : "");
      });

  py::class_<PyPlant>(
      m, "Plant",
      "One simulation of the arm (Bullet, double precision) whose joints run the servo firmware "
      "model: write goals, step, read what the host would read. Starts at rest at home.")
      .def(py::init<const plant::RobotDescription&, const PlantOptions&>(), py::arg("robot"),
           py::arg("options") = PlantOptions{})
      .def_property_readonly("dof", [](const PyPlant& p) { return p.n; })
      .def_property_readonly("physics_step_s",
                             [](const PyPlant& p) { return p.model->physics_step_s(); })
      .def_property_readonly("firmware_rate_hz",
                             [](const PyPlant& p) { return p.model->firmware_rate_hz(); })
      .def(
          "reset",
          [](PyPlant& p, const DoubleArray& q0_rad, std::optional<DoubleArray> qd0_rad_s) {
            check_not_busy(p);
            const JointVectord q = to_joints(q0_rad, p.n, "q0_rad", true);
            const JointVectord qd = qd0_rad_s ? to_joints(*qd0_rad_s, p.n, "qd0_rad_s", true)
                                              : JointVectord::Zero(p.n).eval();
            p.plant->reset(q, qd);
          },
          py::arg("q0_rad"), py::arg("qd0_rad_s") = py::none(),
          "Puts the arm at q0 (velocity qd0, default 0), time 0, goals at q0, torque on")
      .def(
          "set_goal_positions",
          [](PyPlant& p, const DoubleArray& goal_rad) {
            check_not_busy(p);
            p.plant->set_goal_positions(to_joints(goal_rad, p.n, "goal_rad", true));
          },
          py::arg("goal_rad"), "Goal Position writes [rad] (n); the firmware rounds to ticks")
      .def(
          "set_torque_enabled",
          [](PyPlant& p, int joint, bool enabled) {
            check_not_busy(p);
            if (joint < 0 || joint >= p.n) {
              throw std::invalid_argument(fmt::format("joint: {}, expected 0..{}", joint, p.n - 1));
            }
            p.plant->set_torque_enabled(joint, enabled);
          },
          py::arg("joint"), py::arg("enabled"), "Torque Enable of one joint (0-based)")
      .def(
          "set_external_torque",
          [](PyPlant& p, const DoubleArray& torque_nm) {
            check_not_busy(p);
            p.plant->set_external_torque(to_joints(torque_nm, p.n, "torque_nm", true));
          },
          py::arg("torque_nm"), "Extra joint torques [N·m] (n) on top of the servos")
      .def(
          "step",
          [](PyPlant& p) {
            check_not_busy(p);
            p.plant->step();
          },
          "Advances one physics step")
      .def(
          "advance_to",
          [](PyPlant& p, double time_s) {
            if (!std::isfinite(time_s)) throw std::invalid_argument("time_s: not a finite number");
            if (p.busy) throw std::runtime_error("Plant: another thread is advancing it");
            // In slices of 1 s of plant time, the GIL released in each: Ctrl-C (or another
            // signal) stops a long advance between two slices, the plant in a valid state.
            p.busy = true;
            try {
              while (p.plant->time_s() < time_s) {
                const double slice_end = std::min(time_s, p.plant->time_s() + 1.0);
                {
                  py::gil_scoped_release release;
                  p.plant->advance_to(slice_end);
                }
                if (PyErr_CheckSignals() != 0) throw py::error_already_set();
                if (p.plant->time_s() < slice_end) break;  // within a step of it: done
              }
            } catch (...) {
              p.busy = false;
              throw;
            }
            p.busy = false;
          },
          py::arg("time_s"),
          "Advances whole steps until the plant time reaches time_s (Ctrl-C stops it)")
      .def(
          "measurement", [](const PyPlant& p) { return measurement_dict(p.plant->measurement()); },
          "What the host reads now (sampled one bus latency ago): dict of sample_time_s, "
          "position_rad, velocity_rad_s, duty")
      .def_property_readonly("time_s", [](const PyPlant& p) { return p.plant->time_s(); })
      .def_property_readonly(
          "position_rad", [](const PyPlant& p) { return to_array(p.plant->position_rad()); },
          "True position [rad] (a controller must not see it)")
      .def_property_readonly("velocity_rad_s",
                             [](const PyPlant& p) { return to_array(p.plant->velocity_rad_s()); })
      .def_property_readonly("goal_rad",
                             [](const PyPlant& p) { return to_array(p.plant->goal_rad()); })
      .def_property_readonly("duty", [](const PyPlant& p) { return to_array(p.plant->duty()); })
      .def_property_readonly("motor_torque_nm",
                             [](const PyPlant& p) { return to_array(p.plant->motor_torque_nm()); })
      .def_property_readonly("friction_torque_nm", [](const PyPlant& p) {
        return to_array(p.plant->friction_torque_nm());
      });

  m.def(
      "simulate",
      [](const plant::RobotDescription& robot, const plant::Trajectory& trajectory,
         const PlantOptions& options, double sample_period_s, const py::sequence& torque_off_s,
         double torque_on_blend_s) {
        if (!(sample_period_s >= 1e-4 && sample_period_s <= 1.0)) {
          throw InputError("sample_period_s", "",
                           fmt::format("{} s, expected 0.0001 <= period <= 1 s", sample_period_s));
        }
        plant::OpenLoopOptions record{sample_period_s, to_torque_off(torque_off_s, "torque_off_s"),
                                      torque_on_blend_s};
        plant::check_torque_off_joints(record.torque_off, robot.arm, "torque_off_s");
        plant::TorqueOnBlend::check(torque_on_blend_s, "torque_on_blend_s");
        plant::check_trajectory_fits(trajectory, robot.arm, "trajectory");  // joints, limits
        const plant::PlantModel model(robot, options);
        plant::ServoLog log;
        const auto wall0 = std::chrono::steady_clock::now();
        {
          py::gil_scoped_release release;
          log = plant::record_open_loop(model, trajectory, record);
        }
        const double wall_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        if (const std::string e = plant::open_loop_divergence(log, model.physics_step_s());
            !e.empty()) {
          throw std::runtime_error(e + " (PlantOptions.substeps_per_tick)");
        }
        log.metadata["source"] = "smc.simulate";
        plant::OpenLoopSummary summary = plant::summarize_open_loop(log, robot);
        summary.robot = robot.source;
        summary.trajectory = "python";
        summary.duration_s = trajectory.duration_s();
        summary.physics_step_s = model.physics_step_s();
        summary.wall_time_s = wall_s;
        return py::make_tuple(log, to_python(nlohmann::json(summary)));
      },
      py::arg("robot"), py::arg("trajectory"), py::kw_only(), py::arg("options") = PlantOptions{},
      py::arg("sample_period_s") = 0.005, py::arg("torque_off_s") = py::list(),
      py::arg("torque_on_blend_s") = 0.0,
      "`smc simulate` open loop: the trajectory's goals written every sample_period_s to a "
      "fresh plant (at rest on its first point), what the servos report read back. Returns "
      "(ServoLog, summary dict as `smc simulate --json`). torque_off_s: [(start, end)] "
      "intervals [s] with every servo's torque off, or (start, end, [joint, ...]) for those "
      "joints' only. torque_on_blend_s: after each interval the goals blend from where the joint "
      "is to the trajectory's over this long [s] (0: at once; `--torque-on-blend`). The GIL is "
      "released while it runs.");
}

}  // namespace smc::python
