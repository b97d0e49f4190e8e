// Robots (presets and robot files), their rigid-body dynamics, trajectories and servo logs.
#include <fmt/format.h>

#include "common.h"
#include "smc/common/error.h"
#include "smc/identify/log_io.h"
#include "smc/plant/dynamics.h"
#include "smc/plant/log.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/trajectory.h"

namespace smc::python {

namespace {

using plant::RobotDescription;
using plant::ServoLog;
using plant::Trajectory;

int dof(const RobotDescription& r) {
  return r.arm.dof();
}

std::vector<std::string> joint_names(const RobotDescription& r) {
  std::vector<std::string> names;
  for (const auto& j : r.arm.joints) names.push_back(j.name);
  return names;
}

// The trajectory's samples every `dt_s` from 0 to its duration, as arrays.
py::dict sample_trajectory(const Trajectory& t, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument(fmt::format("dt_s: {} s, expected > 0", dt_s));
  }
  const double samples = t.duration_s() / dt_s + 1.0;
  if (samples > 1e7) {
    throw std::invalid_argument(
        fmt::format("dt_s: {} s gives {:.3g} samples of a {} s trajectory, at most 1e7", dt_s,
                    samples, t.duration_s()));
  }
  const auto k_max = static_cast<py::ssize_t>(std::floor(t.duration_s() / dt_s + 1e-9)) + 1;
  const py::ssize_t n = t.dof();
  py::array_t<double> time(k_max), q({k_max, n}), qd({k_max, n}), qdd({k_max, n});
  auto tt = time.mutable_unchecked<1>();
  auto rq = q.mutable_unchecked<2>(), rqd = qd.mutable_unchecked<2>(),
       rqdd = qdd.mutable_unchecked<2>();
  plant::TrajectorySample s;
  for (py::ssize_t k = 0; k < k_max; ++k) {
    tt(k) = static_cast<double>(k) * dt_s;
    t.sample(tt(k), s);
    for (py::ssize_t j = 0; j < n; ++j) {
      rq(k, j) = s.position_rad[j];
      rqd(k, j) = s.velocity_rad_s[j];
      rqdd(k, j) = s.acceleration_rad_s2[j];
    }
  }
  py::dict out;
  out["time_s"] = time;
  out["position_rad"] = q;
  out["velocity_rad_s"] = qd;
  out["acceleration_rad_s2"] = qdd;
  return out;
}

// A T × n array's columns (T samples, n joints), checked.
std::vector<std::vector<double>> joint_columns(const DoubleArray& a, size_t samples, size_t n,
                                               const char* name, bool required_finite) {
  if (a.ndim() != 2 || static_cast<size_t>(a.shape(0)) != samples ||
      static_cast<size_t>(a.shape(1)) != n) {
    throw std::invalid_argument(
        fmt::format("{}: shape ({}), expected ({}, {}) (samples × joints)", name,
                    a.ndim() == 2 ? fmt::format("{}, {}", a.shape(0), a.shape(1))
                                  : fmt::format("{}-d", a.ndim()),
                    samples, n));
  }
  std::vector<std::vector<double>> cols(n, std::vector<double>(samples));
  auto r = a.unchecked<2>();
  for (size_t k = 0; k < samples; ++k) {
    for (size_t j = 0; j < n; ++j) {
      const double v = r(static_cast<py::ssize_t>(k), static_cast<py::ssize_t>(j));
      if (required_finite && !std::isfinite(v)) {
        throw std::invalid_argument(fmt::format("{}[{}, {}]: not a finite number", name, k, j));
      }
      cols[j][k] = v;
    }
  }
  return cols;
}

// One field of every joint of the arm, as an array (n).
py::array_t<double> per_joint(const RobotDescription& r, double plant::ArmJoint::*field) {
  std::vector<double> v;
  for (const plant::ArmJoint& j : r.arm.joints) v.push_back(j.*field);
  return to_array(v);
}

py::array_t<double> log_channel(const ServoLog& log, std::vector<double> plant::JointChannels::*c) {
  std::vector<const std::vector<double>*> cols;
  for (const auto& j : log.joints) cols.push_back(&(j.*c));
  for (const auto* col : cols) {
    if (col->size() != log.size()) {  // an optional channel the log does not have
      return py::array_t<double>(
          std::vector<py::ssize_t>{0, static_cast<py::ssize_t>(cols.size())});
    }
  }
  return columns_to_array(cols, log.size());
}

}  // namespace

void bind_robot(py::module_& m) {
  py::class_<RobotDescription>(
      m, "Robot",
      "An arm: its URDF's links, joints, inertias and limits, and the servo behind each joint. "
      "Immutable; build one with load_robot().")
      .def_readonly("name", &RobotDescription::name)
      .def_readonly("source", &RobotDescription::source,
                    "Where it came from: the robot YAML's path or 'preset:NAME'")
      .def_readonly("content_hash", &RobotDescription::content_hash,
                    "FNV-1a 64 of the robot YAML and URDF (a gain file's provenance.robot_hash)")
      .def_property_readonly("dof", &dof, "Number of joints")
      .def_property_readonly("joint_names", &joint_names)
      .def_property_readonly("home_rad",
                             [](const RobotDescription& r) { return to_array(r.home_rad); })
      .def_property_readonly(
          "lower_rad",
          [](const RobotDescription& r) { return per_joint(r, &plant::ArmJoint::lower_rad); })
      .def_property_readonly(
          "upper_rad",
          [](const RobotDescription& r) { return per_joint(r, &plant::ArmJoint::upper_rad); })
      .def_property_readonly(
          "effort_limit_nm",
          [](const RobotDescription& r) { return per_joint(r, &plant::ArmJoint::effort_limit_nm); })
      .def_property_readonly("servo_models",
                             [](const RobotDescription& r) {
                               std::vector<std::string> v;
                               for (const auto& s : r.servos) v.push_back(s.servo.model_name);
                               return v;
                             })
      .def_property_readonly("bus_ids",
                             [](const RobotDescription& r) {
                               std::vector<int> v;
                               for (const auto& s : r.servos) v.push_back(s.bus_id);
                               return v;
                             })
      .def_property_readonly(
          "payload_mass_kg",
          [](const RobotDescription& r) { return r.payload ? r.payload->inertia.mass_kg : 0.0; })
      .def_property_readonly(
          "stiffness_nm_per_rad",
          [](const RobotDescription& r) {
            std::vector<double> v;
            for (const auto& s : r.servos) v.push_back(plant::stiffness_nm_per_rad(s.servo));
            return to_array(v);
          },
          "K_s of SPEC eq. (4) per joint, from the servo models")
      .def(
          "mass_matrix_kg_m2",
          [](const RobotDescription& r, const DoubleArray& q_rad) {
            const auto arm = r.arm_with_payload();
            return to_array(plant::mass_matrix<double>(arm, to_joints(q_rad, dof(r), "q_rad")));
          },
          py::arg("q_rad"), "M(q) [kg·m²] (n × n), the payload included")
      .def(
          "bias_torque_nm",
          [](const RobotDescription& r, const DoubleArray& q_rad, const DoubleArray& qd_rad_s) {
            const auto arm = r.arm_with_payload();
            return to_array(plant::bias_torque<double>(arm, to_joints(q_rad, dof(r), "q_rad"),
                                                       to_joints(qd_rad_s, dof(r), "qd_rad_s")));
          },
          py::arg("q_rad"), py::arg("qd_rad_s"), "h(q, q̇) = C(q, q̇) q̇ + G(q) [N·m] (n)")
      .def(
          "gravity_torque_nm",
          [](const RobotDescription& r, const DoubleArray& q_rad) {
            const auto arm = r.arm_with_payload();
            return to_array(plant::gravity_torque<double>(arm, to_joints(q_rad, dof(r), "q_rad")));
          },
          py::arg("q_rad"), "G(q) [N·m] (n)")
      .def(
          "coriolis_torque_nm",
          [](const RobotDescription& r, const DoubleArray& q_rad, const DoubleArray& qd_rad_s) {
            const auto arm = r.arm_with_payload();
            return to_array(plant::coriolis_torque<double>(
                arm, to_joints(q_rad, dof(r), "q_rad"), to_joints(qd_rad_s, dof(r), "qd_rad_s")));
          },
          py::arg("q_rad"), py::arg("qd_rad_s"), "C(q, q̇) q̇ [N·m] (n)")
      .def(
          "inverse_dynamics_nm",
          [](const RobotDescription& r, const DoubleArray& q_rad, const DoubleArray& qd_rad_s,
             const DoubleArray& qdd_rad_s2) {
            const auto arm = r.arm_with_payload();
            return to_array(plant::inverse_dynamics<double>(
                arm, to_joints(q_rad, dof(r), "q_rad"), to_joints(qd_rad_s, dof(r), "qd_rad_s"),
                to_joints(qdd_rad_s2, dof(r), "qdd_rad_s2")));
          },
          py::arg("q_rad"), py::arg("qd_rad_s"), py::arg("qdd_rad_s2"),
          "τ = M(q) q̈ + C(q, q̇) q̇ + G(q) [N·m] (n)")
      .def(
          "forward_dynamics_rad_s2",
          [](const RobotDescription& r, const DoubleArray& q_rad, const DoubleArray& qd_rad_s,
             const DoubleArray& tau_nm) {
            const auto arm = r.arm_with_payload();
            return to_array(plant::forward_dynamics<double>(arm, to_joints(q_rad, dof(r), "q_rad"),
                                                            to_joints(qd_rad_s, dof(r), "qd_rad_s"),
                                                            to_joints(tau_nm, dof(r), "tau_nm")));
          },
          py::arg("q_rad"), py::arg("qd_rad_s"), py::arg("tau_nm"),
          "q̈ = M(q)⁻¹ (τ − h(q, q̇)) [rad/s²] (n), no friction")
      .def(
          "kinetic_energy_j",
          [](const RobotDescription& r, const DoubleArray& q_rad, const DoubleArray& qd_rad_s) {
            return plant::kinetic_energy_j(r.arm_with_payload(), to_joints(q_rad, dof(r), "q_rad"),
                                           to_joints(qd_rad_s, dof(r), "qd_rad_s"));
          },
          py::arg("q_rad"), py::arg("qd_rad_s"))
      .def(
          "potential_energy_j",
          [](const RobotDescription& r, const DoubleArray& q_rad) {
            return plant::potential_energy_j(r.arm_with_payload(),
                                             to_joints(q_rad, dof(r), "q_rad"));
          },
          py::arg("q_rad"))
      .def("__repr__", [](const RobotDescription& r) {
        return fmt::format("<smc.Robot {} ({} joints, {})>", r.name, r.arm.dof(), r.source);
      });

  m.def("preset_names", &plant::preset_names,
        "Names of the shipped robots: pendulum1, planar2, cool3, arm6");
  m.def(
      "load_robot",
      [](const std::string& name_or_path, std::optional<int> kp, std::optional<double> vin_v,
         std::optional<double> payload_scale, std::optional<double> firmware_rate_hz) {
        RobotDescription r = plant::load_robot(name_or_path);
        try {
          plant::RobotOverrides{kp, vin_v, payload_scale, firmware_rate_hz}.apply(r);
        } catch (const InputError& e) {
          rethrow_with_argument_name(e, {{"--kp", "kp"},
                                         {"--vin", "vin_v"},
                                         {"--payload-scale", "payload_scale"},
                                         {"--firmware-rate", "firmware_rate_hz"}});
        }
        return r;
      },
      py::arg("name_or_path"), py::kw_only(), py::arg("kp") = py::none(),
      py::arg("vin_v") = py::none(), py::arg("payload_scale") = py::none(),
      py::arg("firmware_rate_hz") = py::none(),
      "A preset by name or a robot YAML file (InputError naming file, line and field), with "
      "the command line's --kp, --vin, --payload-scale and --firmware-rate overrides");

  py::class_<Trajectory, std::shared_ptr<Trajectory>>(
      m, "Trajectory", "A joint trajectory with continuous q, q̇, q̈ (a reference or goal signal)")
      .def_property_readonly("dof", &Trajectory::dof)
      .def_property_readonly("duration_s", &Trajectory::duration_s)
      .def(
          "sample",
          [](const Trajectory& t, double t_s) {
            if (!std::isfinite(t_s)) throw std::invalid_argument("t_s: not a finite number");
            plant::TrajectorySample s;
            t.sample(t_s, s);
            return py::make_tuple(to_array(s.position_rad), to_array(s.velocity_rad_s),
                                  to_array(s.acceleration_rad_s2));
          },
          py::arg("t_s"), "(position_rad, velocity_rad_s, acceleration_rad_s2) at time t_s")
      .def("samples", &sample_trajectory, py::arg("dt_s") = 0.002,
           "Every dt_s from 0 to the duration: a dict of time_s (T) and position_rad, "
           "velocity_rad_s, acceleration_rad_s2 (T × n)");

  m.def(
      "excitation",
      [](const RobotDescription& robot, const std::string& kind, double amplitude_rad,
         const std::vector<double>& frequencies_hz, double duration_s, double chirp_start_hz,
         double chirp_end_hz, double hold_s, const std::vector<std::string>& move_joints) {
        std::shared_ptr<Trajectory> t = plant::make_checked_excitation(
            {kind, duration_s, amplitude_rad, frequencies_hz, chirp_start_hz, chirp_end_hz, hold_s,
             move_joints},
            robot.arm, robot.home_rad, [](const std::string& field) { return field; });
        plant::check_trajectory_fits(*t, robot.arm, "trajectory");
        return t;
      },
      py::arg("robot"), py::arg("kind") = "multisine", py::kw_only(),
      py::arg("amplitude_rad") = 0.4,
      py::arg("frequencies_hz") = std::vector<double>{0.25, 0.6, 1.3}, py::arg("duration_s") = 10.0,
      py::arg("chirp_start_hz") = 0.1, py::arg("chirp_end_hz") = 3.0, py::arg("hold_s") = 1.0,
      py::arg("move_joints") = std::vector<std::string>{},
      "The excitation `smc simulate --trajectory KIND` runs: multisine, chirp, steps or quintic "
      "around the robot's home posture, the same options, checked against the joint limits");
  m.def(
      "trajectory_from_samples",
      [](const DoubleArray& time_s, const DoubleArray& position_rad) {
        if (time_s.ndim() != 1) throw std::invalid_argument("time_s: expected a 1-d array");
        const auto samples = static_cast<size_t>(time_s.shape(0));
        if (position_rad.ndim() != 2) {
          throw std::invalid_argument("position_rad: expected a (samples × joints) array");
        }
        const auto n = static_cast<size_t>(position_rad.shape(1));
        std::vector<double> t(time_s.data(), time_s.data() + samples);
        return std::shared_ptr<Trajectory>(plant::make_sampled_trajectory(
            t, joint_columns(position_rad, samples, n, "position_rad", true)));
      },
      py::arg("time_s"), py::arg("position_rad"),
      "A natural cubic spline through samples (time_s: T, strictly increasing; position_rad: "
      "T × n), as a goal CSV is read; time counts from time_s[0]");
  m.def(
      "load_trajectory_csv",
      [](const std::string& path, const RobotDescription& robot) {
        return std::shared_ptr<Trajectory>(plant::load_csv_trajectory(path, joint_names(robot)));
      },
      py::arg("path"), py::arg("robot"),
      "A goal CSV (column t, and q_cmd.<joint>, q_d.<joint> or <joint> per joint)");

  py::class_<ServoLog>(m, "ServoLog",
                       "A servo log (SPEC §7): per sample the time and, per joint, goal, "
                       "position, velocity, PWM duty, supply voltage and torque enable")
      .def_readonly("joint_names", &ServoLog::joint_names)
      .def_readwrite("metadata", &ServoLog::metadata)
      .def_property_readonly("time_s", [](const ServoLog& l) { return to_array(l.time_s); })
      .def_property_readonly(
          "goal_rad",
          [](const ServoLog& l) { return log_channel(l, &plant::JointChannels::goal_rad); })
      .def_property_readonly(
          "position_rad",
          [](const ServoLog& l) { return log_channel(l, &plant::JointChannels::position_rad); })
      .def_property_readonly(
          "velocity_rad_s",
          [](const ServoLog& l) { return log_channel(l, &plant::JointChannels::velocity_rad_s); })
      .def_property_readonly(
          "duty", [](const ServoLog& l) { return log_channel(l, &plant::JointChannels::duty); })
      .def_property_readonly(
          "supply_voltage_v",
          [](const ServoLog& l) { return log_channel(l, &plant::JointChannels::supply_voltage_v); })
      .def_property_readonly(
          "torque_enable",
          [](const ServoLog& l) { return log_channel(l, &plant::JointChannels::torque_enable); })
      .def("__len__", &ServoLog::size)
      .def("to_csv", &plant::format_log_csv, "The CSV text (numbers that read back exactly)")
      .def(
          "write_csv",
          [](const ServoLog& l, const std::string& path) { plant::write_log_csv(path, l); },
          py::arg("path"), "Writes the CSV atomically (no partial file is left behind)")
      .def(
          "resample",
          [](const ServoLog& l, double period_s) { return identify::resample(l, period_s); },
          py::arg("period_s"), "Linear interpolation onto a uniform period (torque_enable held)")
      .def_static(
          "from_arrays",
          [](const DoubleArray& time_s, const std::vector<std::string>& joint_names,
             const DoubleArray& goal_rad, const DoubleArray& position_rad,
             std::optional<DoubleArray> velocity_rad_s, std::optional<DoubleArray> duty,
             std::optional<DoubleArray> supply_voltage_v, std::optional<DoubleArray> torque_enable,
             const std::map<std::string, std::string>& metadata) {
            if (time_s.ndim() != 1) throw std::invalid_argument("time_s: expected a 1-d array");
            const auto samples = static_cast<size_t>(time_s.shape(0));
            const size_t n = joint_names.size();
            if (n == 0) throw std::invalid_argument("joint_names: expected at least one joint");
            ServoLog log;
            log.joint_names = joint_names;
            log.metadata = metadata;
            log.time_s.assign(time_s.data(), time_s.data() + samples);
            for (size_t k = 0; k < samples; ++k) {
              if (!std::isfinite(log.time_s[k]) ||
                  (k > 0 && !(log.time_s[k] > log.time_s[k - 1]))) {
                throw std::invalid_argument(
                    fmt::format("time_s[{}]: {} s, expected finite and after the previous sample",
                                k, log.time_s[k]));
              }
            }
            const auto goal = joint_columns(goal_rad, samples, n, "goal_rad", true);
            const auto pos = joint_columns(position_rad, samples, n, "position_rad", true);
            std::vector<std::vector<double>> vel, pwm, vin, enable;
            if (velocity_rad_s)
              vel = joint_columns(*velocity_rad_s, samples, n, "velocity_rad_s", true);
            if (duty) pwm = joint_columns(*duty, samples, n, "duty", true);
            if (supply_voltage_v)
              vin = joint_columns(*supply_voltage_v, samples, n, "supply_voltage_v", true);
            if (torque_enable)
              enable = joint_columns(*torque_enable, samples, n, "torque_enable", true);
            log.joints.resize(n);
            for (size_t j = 0; j < n; ++j) {
              log.joints[j].goal_rad = goal[j];
              log.joints[j].position_rad = pos[j];
              if (velocity_rad_s) log.joints[j].velocity_rad_s = vel[j];
              if (duty) log.joints[j].duty = pwm[j];
              if (supply_voltage_v) log.joints[j].supply_voltage_v = vin[j];
              if (torque_enable) log.joints[j].torque_enable = enable[j];
            }
            return log;
          },
          py::arg("time_s"), py::arg("joint_names"), py::arg("goal_rad"), py::arg("position_rad"),
          py::kw_only(), py::arg("velocity_rad_s") = py::none(), py::arg("duty") = py::none(),
          py::arg("supply_voltage_v") = py::none(), py::arg("torque_enable") = py::none(),
          py::arg("metadata") = std::map<std::string, std::string>{},
          "A log from arrays (time_s: T; the others T × n, one column per joint; the optional "
          "channels absent when not given); metadata as the CSV's '# key: value' lines "
          "(kp.<joint>, load_mass_kg, ...)")
      .def("__repr__", [](const ServoLog& l) {
        return fmt::format("<smc.ServoLog {} joints, {} samples>", l.joint_names.size(), l.size());
      });
  m.def("read_log", &identify::read_log, py::arg("path"),
        "A SPEC §7 CSV log or a shared XL330 JSON log (by extension), validated: InputError "
        "naming file, line and column");
}

}  // namespace smc::python
