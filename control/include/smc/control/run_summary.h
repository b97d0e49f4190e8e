// The closed-loop summaries as types: what `smc simulate --controller` and `smc compare` write
// with --json and `smc report` reads, with their JSON conversions (docs/formats.md lists the
// keys). A run's metrics are those of closed_loop.h (SPEC §6).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "smc/common/csv.h"
#include "smc/control/closed_loop.h"

namespace smc::control {

struct JointRunSummary {
  std::string name;                            // joint
  double rms_error_rad = 0.0;                  // RMS of q − q_d [rad]
  double max_error_rad = 0.0;                  // max |q − q_d| [rad]
  double tv_cmd_rad_per_s = 0.0;               // total variation of the goal per second [rad/s]
  double mean_abs_torque_nm = 0.0;             // mean |τ_m| [N·m]
  double pwm_saturation_fraction = 0.0;        // share of periods at the PWM limit
  double converter_saturation_fraction = 0.0;  // share of periods the converter clamped
};

// One controller's run.
struct RunSummary {
  std::string controller;
  double rms_error_rad = 0.0;  // over all joints and periods [rad]
  double max_error_rad = 0.0;  // [rad]
  double tv_cmd_rad_per_s = 0.0;
  double mean_abs_torque_nm = 0.0;
  double pwm_saturation_fraction = 0.0;
  double converter_saturation_fraction = 0.0;
  double time_to_band_s = -1.0;  // -1: never
  bool diverged = false;
  std::vector<JointRunSummary> joints;
  std::string gains;  // compare: the gain file used, or "defaults"; empty: not written
};
RunSummary summarize(const ClosedLoopResult& result);

// `smc simulate --controller --json`: the run and its scenario.
struct SimulateSummary {
  RunSummary run;
  std::string robot;           // robot source
  double payload_scale = 1.0;  // payload of the simulated arm vs the described one
  std::string trajectory;      // the --trajectory option
  double control_period_s = 0.0;
  std::string converter;  // static | dynamic
  // What the dynamic converter was told: the gain file's lookahead, or the rule with the
  // assumed 2 ms latency — never the simulated plant's latency [s].
  double converter_lookahead_s = 0.0;
  double wall_time_s = 0.0;  // time the run took [s]
  std::string log;           // the CSV log written
  std::string plot;          // the PNG written; empty: none
};

// `smc compare --json`: every controller on one scenario.
struct CompareSummary {
  std::vector<RunSummary> controllers;
  std::string robot;
  double payload_scale = 1.0;
  std::string trajectory;
  double duration_s = 0.0;          // of the trajectory [s]
  long long seed = 0;               // the plant's noise seed
  double latency_s = 0.0;           // the plant's bus latency [s]
  double position_noise_rad = 0.0;  // the plant's position noise [rad]
};

// JSON as docs/formats.md gives it. from_json throws nlohmann::json::exception for a missing
// or mistyped key; `saturation_fraction` (the name before 0.2) is read as
// pwm_saturation_fraction.
void to_json(nlohmann::json& j, const JointRunSummary& s);
void from_json(const nlohmann::json& j, JointRunSummary& s);
void to_json(nlohmann::json& j, const RunSummary& s);
void from_json(const nlohmann::json& j, RunSummary& s);
void to_json(nlohmann::json& j, const SimulateSummary& s);
void from_json(const nlohmann::json& j, SimulateSummary& s);
void to_json(nlohmann::json& j, const CompareSummary& s);
void from_json(const nlohmann::json& j, CompareSummary& s);

// The per-period record of a run as the CSV `smc simulate --controller` writes: t, then per
// joint q_cmd, q (measured), pwm, q_d, q_true, tau_d, tau_m, s, k_hat, converter_saturated.
CsvTable closed_loop_table(const ClosedLoopResult& result);

}  // namespace smc::control
