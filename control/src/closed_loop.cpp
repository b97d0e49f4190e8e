#include "smc/control/closed_loop.h"
#include "smc/control/control_period.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace smc::control {

void ClosedLoopOptions::validate() const {
  if (const std::string p = control_period_problem(control_period_s); !p.empty()) {
    throw std::invalid_argument("control_period_s = " + p);
  }
  if (!(settle_s >= 0.0 && settle_s <= 60.0)) {
    throw std::invalid_argument(fmt::format("settle_s = {}, expected 0..60 s", settle_s));
  }
  if (!(divergence_error_rad > 0.0)) {
    throw std::invalid_argument(
        fmt::format("divergence_error_rad = {}, expected > 0", divergence_error_rad));
  }
  if (!(error_band_rad > 0.0 && std::isfinite(error_band_rad))) {
    throw std::invalid_argument(fmt::format("error_band_rad = {}, expected > 0", error_band_rad));
  }
  guard.validate();
}

ClosedLoopResult run_closed_loop(const plant::PlantModel& model, Controller& controller,
                                 const ConverterParams& converter,
                                 const plant::Trajectory& trajectory,
                                 const ClosedLoopOptions& options) {
  options.validate();
  const int n = model.dof();
  if (trajectory.dof() != n) {
    throw std::invalid_argument(
        fmt::format("trajectory has {} joints, the robot {}", trajectory.dof(), n));
  }
  const double period = options.control_period_s;
  ControlLoop loop(model.arm(), controller, converter, period, options.guard);
  ClosedLoopResult result;
  result.controller = std::string(controller.name());
  for (const auto& j : model.arm().joints) result.joint_names.push_back(j.name);

  plant::Plant sim(model);
  plant::TrajectorySample ref;
  trajectory.sample(0.0, ref);
  // At rest where the encoders read the reference (the arm's angles less any encoder offset).
  sim.reset(ref.position_rad - model.encoder_offset_rad(), JointVectord::Zero(n));
  loop.reset(ref.position_rad, JointVectord::Zero(n));

  LoopMeasurement reading;
  LoopCommand command;
  JointVectord last_goal = ref.position_rad;
  // One control period at plant time t_plant with reference `r`: read, the loop's step, write.
  // Returns false when the loop must stop (guard fault): the goal then holds the last good
  // position.
  auto control_period = [&](double t_plant, double t_traj, const plant::TrajectorySample& r,
                            ClosedLoopRecord* rec) {
    sim.advance_to(t_plant);
    const plant::Measurement& m = sim.measurement();
    reading.time_s = t_plant;
    reading.position_rad = m.position_rad;
    reading.velocity_rad_s = m.velocity_rad_s;
    bool ran = true, ok = true;
    if (options.inject && !options.inject(t_traj, reading.position_rad, reading.velocity_rad_s)) {
      ran = false;  // missed cycle: nothing read, nothing written
      ++result.missed_cycles;
    } else {
      const LoopStatus status = loop.step(r, reading, command);
      ok = !is_stop(status);
      if (status == LoopStatus::kFault) result.fault = loop.fault();
      last_goal = command.goal_rad;
      sim.set_goal_positions(last_goal);
    }
    if (!rec) return ok;
    rec->goal_rad = last_goal;
    if (ran) {
      rec->converter_saturated = command.converter_saturated;
      rec->torque_desired_nm = command.torque_desired_nm;
      rec->sliding_rad = command.sliding_rad;
      rec->switching_gain_rad_s2 = command.switching_gain_rad_s2;
    } else {
      rec->converter_saturated.setConstant(n, false);
      rec->torque_desired_nm.setZero(n);
      rec->sliding_rad.setZero(n);
      rec->switching_gain_rad_s2.setZero(n);
    }
    rec->reference_rad = r.position_rad;
    rec->position_rad = sim.position_rad();
    rec->measured_position_rad = reading.position_rad;
    rec->motor_torque_nm = sim.motor_torque_nm();
    rec->duty = sim.duty();
    return ok;
  };
  // Settle: the controller holds the first point (zero reference velocity) before t = 0.
  plant::TrajectorySample hold = ref;
  hold.velocity_rad_s.setZero();
  hold.acceleration_rad_s2.setZero();
  const long settle_periods = std::lround(options.settle_s / period);
  bool healthy = true;
  for (long k = 0; k < settle_periods && healthy; ++k) {
    healthy = control_period(static_cast<double>(k) * period,
                             static_cast<double>(k - settle_periods) * period, hold, nullptr);
  }
  const double t0 = static_cast<double>(settle_periods) * period;

  if (const double bytes = closed_loop_record_bytes(trajectory.duration_s(), period);
      !(bytes <= kMaxClosedLoopRecordBytes)) {
    throw std::invalid_argument(fmt::format(
        "{} s at a {} s control period: {:.0f} MB of records, more than the {:.0f} MB a run may "
        "hold (shorten the run or lengthen the period)",
        trajectory.duration_s(), period, bytes / 1e6, kMaxClosedLoopRecordBytes / 1e6));
  }
  const long periods = std::lround(std::floor(trajectory.duration_s() / period + 1e-9));
  result.records.reserve(static_cast<size_t>(periods) + 1);
  for (long k = 0; k <= periods && healthy; ++k) {
    const double t = static_cast<double>(k) * period;
    trajectory.sample(t, ref);
    ClosedLoopRecord rec;
    rec.time_s = t;
    healthy = control_period(t0 + t, t, ref, &rec);
    result.records.push_back(rec);
    const double worst = (rec.position_rad - rec.reference_rad).cwiseAbs().maxCoeff();
    if (!std::isfinite(worst) || worst > options.divergence_error_rad) {
      result.metrics.diverged = true;
      break;
    }
  }
  std::vector<double> limits;
  for (const auto& s : model.robot().servos) limits.push_back(s.servo.firmware.duty_max());
  // A guard fault ends the run early like a divergence (the tuner penalises both).
  const bool diverged = result.metrics.diverged || !healthy;
  result.metrics = compute_metrics(result.records, limits, options.error_band_rad);
  result.metrics.diverged = diverged;
  result.replaced_readings = loop.replaced_readings();
  return result;
}

ClosedLoopMetrics compute_metrics(const std::vector<ClosedLoopRecord>& records,
                                  const std::vector<double>& pwm_limits, double band_rad) {
  ClosedLoopMetrics m;
  if (records.empty()) return m;
  const int n = static_cast<int>(records.front().position_rad.size());
  m.joints.assign(n, JointMetrics{});
  const double count = static_cast<double>(records.size());
  const double duration = records.back().time_s - records.front().time_s;
  double sum_sq = 0.0;
  double last_outside = -1.0;
  for (size_t k = 0; k < records.size(); ++k) {
    const ClosedLoopRecord& r = records[k];
    bool outside = false;
    for (int i = 0; i < n; ++i) {
      JointMetrics& j = m.joints[i];
      const double e = r.position_rad[i] - r.reference_rad[i];
      j.rms_error_rad += e * e;
      j.max_error_rad = std::max(j.max_error_rad, std::abs(e));
      outside = outside || std::abs(e) > band_rad;
      if (k > 0) j.tv_cmd_rad_per_s += std::abs(r.goal_rad[i] - records[k - 1].goal_rad[i]);
      j.mean_abs_torque_nm += std::abs(r.motor_torque_nm[i]);
      if (std::abs(r.duty[i]) >= pwm_limits[i] - 1e-12) j.pwm_saturation_fraction += 1.0;
      if (r.converter_saturated[i]) j.converter_saturation_fraction += 1.0;
    }
    if (outside) last_outside = r.time_s;
  }
  for (int i = 0; i < n; ++i) {
    JointMetrics& j = m.joints[i];
    sum_sq += j.rms_error_rad;
    j.rms_error_rad = std::sqrt(j.rms_error_rad / count);
    j.tv_cmd_rad_per_s = duration > 0.0 ? j.tv_cmd_rad_per_s / duration : 0.0;
    j.mean_abs_torque_nm /= count;
    j.pwm_saturation_fraction /= count;
    j.converter_saturation_fraction /= count;
    m.max_error_rad = std::max(m.max_error_rad, j.max_error_rad);
    m.tv_cmd_rad_per_s += j.tv_cmd_rad_per_s / n;
    m.mean_abs_torque_nm += j.mean_abs_torque_nm / n;
    m.pwm_saturation_fraction += j.pwm_saturation_fraction / n;
    m.converter_saturation_fraction += j.converter_saturation_fraction / n;
  }
  m.rms_error_rad = std::sqrt(sum_sq / (count * n));
  if (last_outside < records.back().time_s) {
    m.time_to_band_s = last_outside < 0.0 ? records.front().time_s : last_outside;
  }
  return m;
}

}  // namespace smc::control
