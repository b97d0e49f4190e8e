// The closed loop: a controller at its control period on the simulated arm, seeing the
// quantised, delayed measurements the servos give, its torques turned into goal positions by
// a converter. Records what happened and the metrics of SPEC §6.
#pragma once

#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "smc/control/control_loop.h"
#include "smc/control/controller.h"
#include "smc/control/converter.h"
#include "smc/control/measurement_guard.h"
#include "smc/plant/plant.h"
#include "smc/plant/trajectory.h"

namespace smc::control {

struct ClosedLoopOptions {
  double control_period_s = 0.002;  // L [s]
  double error_band_rad = 0.01;     // band for the time-to-band metric [rad]
  // Before t = 0 the controller holds the trajectory's first point for this long (the arm
  // powered on and holding, as on the bench), so each starts from its own settled state.
  double settle_s = 1.0;
  // A run whose error exceeds this [rad] (or turns non-finite) stops and is marked diverged.
  double divergence_error_rad = 2.0 * std::numbers::pi;
  // Every reading passes the measurement guard before the controller sees it; a guard fault
  // stops the run holding the last good position (result.fault says why).
  GuardOptions guard;
  // Fault injection, to try a controller against sensor faults in simulation (docs/control.md,
  // the table of injected faults): called with each period's reading, trajectory time t_s
  // (< 0 while settling), before the guard; may change it. Returning false skips the period:
  // a missed cycle, the servos keep their last goal. Empty: no faults.
  std::function<bool(double t_s, JointVectord& q, JointVectord& qd)> inject;

  void validate() const;  // throws std::invalid_argument naming the field
};

// One row per control period; every vector has one entry per joint.
struct ClosedLoopRecord {
  double time_s = 0.0;                 // trajectory time [s]
  JointVectord reference_rad;          // q_d [rad]
  JointVectord position_rad;           // true position q [rad]
  JointVectord measured_position_rad;  // what the controller saw (after the guard) [rad]
  JointVectord goal_rad;               // goal sent [rad]
  JointVectord torque_desired_nm;      // τ_d from the controller [N·m] (0 for kinematic)
  JointVectord motor_torque_nm;        // τ_m the servo produced at that instant [N·m]
  JointVectord sliding_rad;            // s [rad] (0 where the law has none)
  JointVectord switching_gain_rad_s2;  // K̂ [rad/s²]
  JointVectord duty;                   // PWM duty [-1, 1]
  JointMask converter_saturated;       // the converter clamped to its band
};

// Metrics of one run, per joint and overall. Tracking errors use the true position.
struct JointMetrics {
  double rms_error_rad = 0.0;
  double max_error_rad = 0.0;
  double tv_cmd_rad_per_s = 0.0;         // total variation of the goal per second (chattering)
  double mean_abs_torque_nm = 0.0;       // mean |τ_m| the servo produced
  double pwm_saturation_fraction = 0.0;  // share of periods with |duty| at the PWM limit
  double converter_saturation_fraction = 0.0;  // share of periods the converter clamped
};

struct ClosedLoopMetrics {
  std::vector<JointMetrics> joints;
  double rms_error_rad = 0.0;  // over all joints and periods
  double max_error_rad = 0.0;
  double tv_cmd_rad_per_s = 0.0;         // mean over joints
  double mean_abs_torque_nm = 0.0;       // mean over joints
  double pwm_saturation_fraction = 0.0;  // mean over joints
  double converter_saturation_fraction = 0.0;
  double time_to_band_s = -1.0;  // from then on every joint stays within the band; -1: never
  bool diverged = false;         // a non-finite state or an error beyond 2π stopped the run
};

struct ClosedLoopResult {
  std::vector<std::string> joint_names;
  std::string controller;
  std::vector<ClosedLoopRecord> records;
  ClosedLoopMetrics metrics;
  std::string fault;           // the guard's fault that stopped the run, or empty
  long replaced_readings = 0;  // joint-periods the guard replaced by its prediction
  long missed_cycles = 0;      // periods skipped by `inject`
};

// The records a run holds in memory are bounded before it starts: at most 512 MiB of them
// (about 480,000 periods, 16 min at 2 ms; the CSV written from them is as large again).
inline constexpr double kMaxClosedLoopRecordBytes = 512.0 * 1024 * 1024;
// What a run along `duration_s` at `control_period_s` holds [bytes].
inline double closed_loop_record_bytes(double duration_s, double control_period_s) {
  return (duration_s / control_period_s + 1.0) * static_cast<double>(sizeof(ClosedLoopRecord));
}

// Runs `controller` on a fresh plant of `model` along `trajectory`, starting with the
// controller holding the trajectory's first point (see settle_s). Record times are
// trajectory times. Each period is one ControlLoop::step (control_loop.h) between the plant's
// measurement and its goal positions; the converter is used when the controller outputs
// torques. std::invalid_argument when the records would exceed kMaxClosedLoopRecordBytes.
ClosedLoopResult run_closed_loop(const plant::PlantModel& model, Controller& controller,
                                 const ConverterParams& converter,
                                 const plant::Trajectory& trajectory,
                                 const ClosedLoopOptions& options);

// Metrics of a recorded run: what run_closed_loop reports in ClosedLoopResult::metrics, for
// records of one's own.
ClosedLoopMetrics compute_metrics(const std::vector<ClosedLoopRecord>& records,
                                  const std::vector<double>& pwm_limits, double band_rad);

}  // namespace smc::control
