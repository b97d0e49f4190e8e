#include "smc/plant/recorder.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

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

ServoLog record_open_loop(const PlantModel& model, const Trajectory& trajectory,
                          const OpenLoopOptions& options) {
  const double sample_period_s = options.sample_period_s;
  if (!(sample_period_s > 0.0)) throw std::invalid_argument("record_open_loop: period must be > 0");
  const int n = model.dof();
  if (trajectory.dof() != n) throw std::invalid_argument("record_open_loop: joint count differs");
  const RobotDescription& robot = model.robot();
  ServoLog log;
  for (const auto& j : model.arm().joints) log.joint_names.push_back(j.name);
  add_identification_metadata(log, robot);
  log.metadata["seed"] = std::to_string(model.options().seed);
  log.metadata["bus_latency_s"] = fmt::format("{}", model.options().bus_latency_s);
  Plant sim(model);
  TrajectorySample ref;
  trajectory.sample(0.0, ref);
  sim.reset(ref.position_rad, JointVectord::Zero(n));
  std::vector<double> goal(n), pos(n), vel(n), duty(n), vin(n), enable(n, 1.0);
  for (int j = 0; j < n; ++j) vin[j] = robot.servos[j].servo.supply_voltage_v;
  const long samples =
      static_cast<long>(std::floor(trajectory.duration_s() / sample_period_s + 1e-9));
  for (long k = 0; k <= samples; ++k) {
    const double t = static_cast<double>(k) * sample_period_s;
    sim.advance_to(t);
    trajectory.sample(t, ref);
    const Measurement& m = sim.measurement();
    bool off = false;
    for (const auto& [start, end] : options.torque_off_s) off = off || (t >= start && t < end);
    for (int j = 0; j < n; ++j) {
      sim.set_torque_enabled(j, !off);
      enable[j] = off ? 0.0 : 1.0;
      goal[j] = ref.position_rad[j];
      pos[j] = m.position_rad[j];
      vel[j] = m.velocity_rad_s[j];
      duty[j] = m.duty[j];
    }
    log.append(t, goal.data(), pos.data(), vel.data(), duty.data(), vin.data(), enable.data());
    sim.set_goal_positions(ref.position_rad);
  }
  return log;
}

}  // namespace smc::plant
