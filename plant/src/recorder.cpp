#include "smc/plant/recorder.h"

#include <nlohmann/json.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "smc/common/error.h"

namespace smc::plant {

void add_identification_metadata(ServoLog& log, const RobotDescription& robot) {
  const ArmModel arm = robot.arm_with_payload();
  const int n = arm.dof();
  log.metadata["robot"] = robot.source;
  for (int j = 0; j < n; ++j) {
    const ServoModel& s = robot.servos[j].servo;
    const std::string& name = log.joint_names[j];
    log.metadata["servo." + name] = fmt::format("{} id={}", s.model_name, robot.servos[j].bus_id);
    log.metadata["kp." + name] = std::to_string(s.firmware.p_gain_raw);
    log.metadata["p_divisor." + name] = fmt::format("{}", s.firmware.p_divisor);
    log.metadata["pwm_limit." + name] = std::to_string(s.firmware.pwm_limit_raw);
  }
  if (n == 1) {
    // The load of a one-joint robot as a pendulum: mass, distance of the centre of mass from
    // the axis, inertia about the centre of mass around the axis.
    const ArmJoint& j = arm.joints[0];
    const Eigen::Vector3d radial = j.link.com_m - j.link.com_m.dot(j.axis) * j.axis;
    log.metadata["load_mass_kg"] = fmt::format("{}", j.link.mass_kg);
    log.metadata["load_length_m"] = fmt::format("{}", radial.norm());
    log.metadata["load_inertia_kg_m2"] =
        fmt::format("{}", j.axis.dot(j.link.inertia_kg_m2 * j.axis));
    log.metadata["vin_v"] = fmt::format("{}", robot.servos[0].servo.supply_voltage_v);
  }
  if (robot.payload) {
    log.metadata["payload"] =
        fmt::format("{} kg on {}", robot.payload->inertia.mass_kg, robot.payload->link);
  }
}

bool TorqueOffInterval::covers(double t, const std::string& joint) const {
  return t >= start_s && t < end_s &&
         (joints.empty() || std::find(joints.begin(), joints.end(), joint) != joints.end());
}

bool TorqueOffInterval::well_formed() const {
  return std::isfinite(start_s) && std::isfinite(end_s) && start_s >= 0.0 && end_s > start_s;
}

std::string TorqueOffInterval::describe() const {
  std::string names;
  for (const std::string& j : joints) names += (names.empty() ? "" : ",") + j;
  return fmt::format("{}:{} s{}", start_s, end_s, names.empty() ? "" : " (" + names + ")");
}

bool torque_off_at(const std::vector<TorqueOffInterval>& intervals, double t,
                   const std::string& joint) {
  return std::any_of(intervals.begin(), intervals.end(),
                     [&](const TorqueOffInterval& i) { return i.covers(t, joint); });
}

std::string unknown_joint_error(const ArmModel& arm, const std::string& name) {
  if (arm.joint_index(name) >= 0) return "";
  std::string known;
  for (const ArmJoint& j : arm.joints) known += (known.empty() ? "" : ", ") + j.name;
  return fmt::format("no joint '{}' (the arm has {})", name, known);
}

void check_torque_off_joints(const std::vector<TorqueOffInterval>& intervals, const ArmModel& arm,
                             const std::string& source) {
  for (const TorqueOffInterval& i : intervals) {
    for (const std::string& name : i.joints) {
      if (const std::string e = unknown_joint_error(arm, name); !e.empty())
        throw InputError(source, "", i.describe() + ": " + e);
    }
  }
}

TorqueOnBlend::TorqueOnBlend(int joints, double duration_s)
    : duration_s_(duration_s),
      start_s_(static_cast<size_t>(joints), std::numeric_limits<double>::quiet_NaN()),
      from_rad_(static_cast<size_t>(joints), 0.0) {}

void TorqueOnBlend::torque_on(int j, double t_s, double q_rad) {
  if (!(duration_s_ > 0.0)) return;
  start_s_[static_cast<size_t>(j)] = t_s;
  from_rad_[static_cast<size_t>(j)] = q_rad;
}

double TorqueOnBlend::goal(int j, double t_s, double goal_rad) const {
  const double start = start_s_[static_cast<size_t>(j)];
  if (std::isnan(start) || t_s >= start + duration_s_) return goal_rad;
  const double w = 0.5 * (1.0 - std::cos(std::numbers::pi * (t_s - start) / duration_s_));
  const double from = from_rad_[static_cast<size_t>(j)];
  return from + w * (goal_rad - from);
}

void TorqueOnBlend::check(double duration_s, const std::string& source) {
  if (!(std::isfinite(duration_s) && duration_s >= 0.0 && duration_s <= 10.0))
    throw InputError(source, "", fmt::format("{} s, expected 0..10 s", duration_s));
}

ServoLog record_open_loop(const PlantModel& model, const Trajectory& trajectory,
                          const OpenLoopOptions& options) {
  const double sample_period_s = options.sample_period_s;
  if (!(sample_period_s > 0.0)) throw std::invalid_argument("record_open_loop: period must be > 0");
  const int n = model.dof();
  if (trajectory.dof() != n) throw std::invalid_argument("record_open_loop: joint count differs");
  check_torque_off_joints(options.torque_off, model.arm(), "--torque-off");
  TorqueOnBlend::check(options.torque_on_blend_s, "--torque-on-blend");
  const RobotDescription& robot = model.robot();
  ServoLog log;
  for (const auto& j : model.arm().joints) log.joint_names.push_back(j.name);
  add_identification_metadata(log, robot);
  log.metadata["seed"] = std::to_string(model.options().seed);
  log.metadata["bus_latency_s"] = fmt::format("{}", model.options().bus_latency_s);
  if (options.torque_on_blend_s > 0.0)
    log.metadata["torque_on_blend_s"] = fmt::format("{}", options.torque_on_blend_s);
  if (model.options().encoder_noise_in_firmware) {
    log.metadata["encoder_noise_in_firmware"] = std::to_string(1);  // (GCC 12 warns on = "1")
  }
  for (int j = 0; j < n; ++j) {  // the calibration error the readings carry (PlantOptions)
    const double off = model.encoder_offset_rad()[j];
    if (off != 0.0)
      log.metadata["encoder_offset_rad." + log.joint_names[static_cast<size_t>(j)]] =
          fmt::format("{}", off);
  }
  Plant sim(model);
  TrajectorySample ref;
  trajectory.sample(0.0, ref);
  // At rest where the encoders read the first goal (the arm's angles less their offsets).
  sim.reset(ref.position_rad - model.encoder_offset_rad(), JointVectord::Zero(n));
  std::vector<double> goal(n), pos(n), vel(n), duty(n), vin(n), enable(n, 1.0);
  for (int j = 0; j < n; ++j) vin[j] = robot.servos[j].servo.supply_voltage_v;
  const long samples =
      static_cast<long>(std::floor(trajectory.duration_s() / sample_period_s + 1e-9));
  TorqueOnBlend blend(n, options.torque_on_blend_s);
  for (long k = 0; k <= samples; ++k) {
    const double t = static_cast<double>(k) * sample_period_s;
    sim.advance_to(t);
    trajectory.sample(t, ref);
    const Measurement& m = sim.measurement();
    for (int j = 0; j < n; ++j) {
      const bool off = torque_off_at(options.torque_off, t, model.arm().joints[j].name);
      if (!off && enable[j] == 0.0) blend.torque_on(j, t, m.position_rad[j]);
      sim.set_torque_enabled(j, !off);
      enable[j] = off ? 0.0 : 1.0;
      goal[j] = ref.position_rad[j] = blend.goal(j, t, ref.position_rad[j]);  // as written
      pos[j] = m.position_rad[j];
      vel[j] = m.velocity_rad_s[j];
      duty[j] = m.duty[j];
    }
    log.append(t, goal.data(), pos.data(), vel.data(), duty.data(), vin.data(), enable.data());
    sim.set_goal_positions(ref.position_rad);
  }
  return log;
}

OpenLoopSummary summarize_open_loop(const ServoLog& log, const RobotDescription& robot) {
  OpenLoopSummary summary;
  const int n = robot.arm.dof();
  // Each reading against the goal of the sample before: size − 1 pairs (none in a one-row log).
  const double samples = std::max(1.0, static_cast<double>(log.size()) - 1.0);
  double total_sq = 0.0, total_max = 0.0, total_sat = 0.0;
  for (int j = 0; j < n; ++j) {
    const auto js = static_cast<size_t>(j);
    const JointChannels& ch = log.joints[js];
    double sq = 0.0, mx = 0.0, sat = 0.0;
    const ServoModel& servo = robot.servos[js].servo;
    const double limit = servo.firmware.duty_max();
    for (size_t k = 1; k < log.size(); ++k) {
      const double e = ch.position_rad[k] - ch.goal_rad[k - 1];
      sq += e * e;
      mx = std::max(mx, std::abs(e));
      if (std::abs(ch.duty[k]) >= limit - 1e-12) sat += 1.0;
    }
    summary.joints.push_back({robot.arm.joints[js].name, std::sqrt(sq / samples), mx, sat / samples,
                              stiffness_nm_per_rad(servo), back_emf_damping_nm_s_per_rad(servo)});
    total_sq += sq;
    total_max = std::max(total_max, mx);
    total_sat += sat;
  }
  summary.rms_goal_error_rad = std::sqrt(total_sq / (samples * n));
  summary.max_goal_error_rad = total_max;
  summary.pwm_saturation_fraction = total_sat / (samples * n);
  return summary;
}

void to_json(nlohmann::json& j, const OpenLoopJointSummary& s) {
  j = nlohmann::json{{"name", s.name},
                     {"rms_goal_error_rad", s.rms_goal_error_rad},
                     {"max_goal_error_rad", s.max_goal_error_rad},
                     {"pwm_saturation_fraction", s.pwm_saturation_fraction},
                     {"stiffness_nm_per_rad", s.stiffness_nm_per_rad},
                     {"back_emf_damping_nm_s_per_rad", s.back_emf_damping_nm_s_per_rad}};
}

void from_json(const nlohmann::json& j, OpenLoopJointSummary& s) {
  j.at("name").get_to(s.name);
  j.at("rms_goal_error_rad").get_to(s.rms_goal_error_rad);
  j.at("max_goal_error_rad").get_to(s.max_goal_error_rad);
  j.at("pwm_saturation_fraction").get_to(s.pwm_saturation_fraction);
  j.at("stiffness_nm_per_rad").get_to(s.stiffness_nm_per_rad);
  j.at("back_emf_damping_nm_s_per_rad").get_to(s.back_emf_damping_nm_s_per_rad);
}

void to_json(nlohmann::json& j, const OpenLoopSummary& s) {
  j = nlohmann::json{{"robot", s.robot},
                     {"trajectory", s.trajectory},
                     {"duration_s", s.duration_s},
                     {"physics_step_s", s.physics_step_s},
                     {"wall_time_s", s.wall_time_s},
                     {"log", s.log},
                     {"joints", s.joints},
                     {"rms_goal_error_rad", s.rms_goal_error_rad},
                     {"max_goal_error_rad", s.max_goal_error_rad},
                     {"pwm_saturation_fraction", s.pwm_saturation_fraction}};
}

void from_json(const nlohmann::json& j, OpenLoopSummary& s) {
  j.at("robot").get_to(s.robot);
  j.at("trajectory").get_to(s.trajectory);
  j.at("duration_s").get_to(s.duration_s);
  j.at("physics_step_s").get_to(s.physics_step_s);
  j.at("wall_time_s").get_to(s.wall_time_s);
  j.at("log").get_to(s.log);
  j.at("joints").get_to(s.joints);
  j.at("rms_goal_error_rad").get_to(s.rms_goal_error_rad);
  j.at("max_goal_error_rad").get_to(s.max_goal_error_rad);
  j.at("pwm_saturation_fraction").get_to(s.pwm_saturation_fraction);
}

std::string open_loop_divergence(const ServoLog& log, double physics_step_s) {
  for (size_t j = 0; j < log.joints.size(); ++j) {
    double fastest = 0.0;  // NaN once a velocity or position is not finite
    for (size_t k = 0; k < log.size(); ++k) {
      const double v = log.joints[j].velocity_rad_s[k];
      if (!std::isfinite(v) || !std::isfinite(log.joints[j].position_rad[k])) {
        fastest = std::numeric_limits<double>::quiet_NaN();
        break;
      }
      fastest = std::max(fastest, std::abs(v));
    }
    if (!(fastest <= kDivergedSpeedRadS)) {
      return fmt::format(
          "the simulation diverged: joint {} reached {:.3g} rad/s (beyond {:.0f} rad/s); the "
          "physics step ({:.3g} ms) is too long for this arm: raise the substeps",
          log.joint_names[j], fastest, kDivergedSpeedRadS, 1e3 * physics_step_s);
    }
  }
  return "";
}

}  // namespace smc::plant
