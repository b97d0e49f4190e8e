#include "smc/control/run_summary.h"

#include <nlohmann/json.hpp>

namespace smc::control {

RunSummary summarize(const ClosedLoopResult& r) {
  const ClosedLoopMetrics& m = r.metrics;
  RunSummary s;
  s.controller = r.controller;
  s.rms_error_rad = m.rms_error_rad;
  s.max_error_rad = m.max_error_rad;
  s.tv_cmd_rad_per_s = m.tv_cmd_rad_per_s;
  s.mean_abs_torque_nm = m.mean_abs_torque_nm;
  s.pwm_saturation_fraction = m.pwm_saturation_fraction;
  s.converter_saturation_fraction = m.converter_saturation_fraction;
  s.time_to_band_s = m.time_to_band_s;
  s.diverged = m.diverged;
  for (size_t i = 0; i < m.joints.size(); ++i) {
    const JointMetrics& jm = m.joints[i];
    s.joints.push_back({r.joint_names[i], jm.rms_error_rad, jm.max_error_rad, jm.tv_cmd_rad_per_s,
                        jm.mean_abs_torque_nm, jm.pwm_saturation_fraction,
                        jm.converter_saturation_fraction});
  }
  return s;
}

namespace {
double pwm_fraction(const nlohmann::json& j) {
  return j.contains("pwm_saturation_fraction") ? j.at("pwm_saturation_fraction").get<double>()
                                               : j.at("saturation_fraction").get<double>();
}
}  // namespace

void to_json(nlohmann::json& j, const JointRunSummary& s) {
  j = nlohmann::json{{"name", s.name},
                     {"rms_error_rad", s.rms_error_rad},
                     {"max_error_rad", s.max_error_rad},
                     {"tv_cmd_rad_per_s", s.tv_cmd_rad_per_s},
                     {"mean_abs_torque_nm", s.mean_abs_torque_nm},
                     {"pwm_saturation_fraction", s.pwm_saturation_fraction},
                     {"converter_saturation_fraction", s.converter_saturation_fraction}};
}

void from_json(const nlohmann::json& j, JointRunSummary& s) {
  j.at("name").get_to(s.name);
  j.at("rms_error_rad").get_to(s.rms_error_rad);
  j.at("max_error_rad").get_to(s.max_error_rad);
  j.at("tv_cmd_rad_per_s").get_to(s.tv_cmd_rad_per_s);
  j.at("mean_abs_torque_nm").get_to(s.mean_abs_torque_nm);
  s.pwm_saturation_fraction = pwm_fraction(j);
  j.at("converter_saturation_fraction").get_to(s.converter_saturation_fraction);
}

void to_json(nlohmann::json& j, const RunSummary& s) {
  j = nlohmann::json{{"controller", s.controller},
                     {"rms_error_rad", s.rms_error_rad},
                     {"max_error_rad", s.max_error_rad},
                     {"tv_cmd_rad_per_s", s.tv_cmd_rad_per_s},
                     {"mean_abs_torque_nm", s.mean_abs_torque_nm},
                     {"pwm_saturation_fraction", s.pwm_saturation_fraction},
                     {"converter_saturation_fraction", s.converter_saturation_fraction},
                     {"time_to_band_s", s.time_to_band_s},
                     {"diverged", s.diverged},
                     {"joints", s.joints}};
  if (!s.gains.empty()) j["gains"] = s.gains;
}

void from_json(const nlohmann::json& j, RunSummary& s) {
  j.at("controller").get_to(s.controller);
  j.at("rms_error_rad").get_to(s.rms_error_rad);
  j.at("max_error_rad").get_to(s.max_error_rad);
  j.at("tv_cmd_rad_per_s").get_to(s.tv_cmd_rad_per_s);
  j.at("mean_abs_torque_nm").get_to(s.mean_abs_torque_nm);
  s.pwm_saturation_fraction = pwm_fraction(j);
  j.at("converter_saturation_fraction").get_to(s.converter_saturation_fraction);
  j.at("time_to_band_s").get_to(s.time_to_band_s);
  j.at("diverged").get_to(s.diverged);
  s.joints = j.value("joints", std::vector<JointRunSummary>{});
  s.gains = j.value("gains", std::string());
}

void to_json(nlohmann::json& j, const SimulateSummary& s) {
  to_json(j, s.run);
  j["robot"] = s.robot;
  j["payload_scale"] = s.payload_scale;
  j["trajectory"] = s.trajectory;
  j["control_period_s"] = s.control_period_s;
  j["converter"] = s.converter;
  j["converter_lookahead_s"] = s.converter_lookahead_s;
  j["wall_time_s"] = s.wall_time_s;
  j["log"] = s.log;
  if (!s.plot.empty()) j["plot"] = s.plot;
}

void from_json(const nlohmann::json& j, SimulateSummary& s) {
  from_json(j, s.run);
  j.at("robot").get_to(s.robot);
  j.at("payload_scale").get_to(s.payload_scale);
  j.at("trajectory").get_to(s.trajectory);
  j.at("control_period_s").get_to(s.control_period_s);
  j.at("converter").get_to(s.converter);
  s.converter_lookahead_s = j.value("converter_lookahead_s", 0.0);  // absent before 0.3
  j.at("wall_time_s").get_to(s.wall_time_s);
  j.at("log").get_to(s.log);
  s.plot = j.value("plot", std::string());
}

void to_json(nlohmann::json& j, const CompareSummary& s) {
  j = nlohmann::json{
      {"controllers", s.controllers},     {"robot", s.robot},
      {"payload_scale", s.payload_scale}, {"trajectory", s.trajectory},
      {"duration_s", s.duration_s},       {"seed", s.seed},
      {"latency_s", s.latency_s},         {"position_noise_rad", s.position_noise_rad}};
}

void from_json(const nlohmann::json& j, CompareSummary& s) {
  j.at("controllers").get_to(s.controllers);
  j.at("robot").get_to(s.robot);
  j.at("payload_scale").get_to(s.payload_scale);
  j.at("trajectory").get_to(s.trajectory);
  j.at("duration_s").get_to(s.duration_s);
  s.seed = j.value("seed", 0LL);
  j.at("latency_s").get_to(s.latency_s);
  j.at("position_noise_rad").get_to(s.position_noise_rad);
}

CsvTable closed_loop_table(const ClosedLoopResult& r) {
  CsvTable t;
  t.metadata["source"] = "smc simulate --controller " + r.controller;
  t.columns.push_back("t");
  for (const std::string& j : r.joint_names) {
    for (const char* c : {"q_cmd.", "q.", "pwm.", "q_d.", "q_true.", "tau_d.", "tau_m.", "s.",
                          "k_hat.", "converter_saturated."}) {
      t.columns.push_back(c + j);
    }
  }
  t.rows.reserve(r.records.size());
  for (const ClosedLoopRecord& rec : r.records) {
    std::vector<double> row{rec.time_s};
    for (size_t j = 0; j < r.joint_names.size(); ++j) {
      const auto i = static_cast<int>(j);
      row.insert(row.end(), {rec.goal_rad[i], rec.measured_position_rad[i], rec.duty[i],
                             rec.reference_rad[i], rec.position_rad[i], rec.torque_desired_nm[i],
                             rec.motor_torque_nm[i], rec.sliding_rad[i],
                             rec.switching_gain_rad_s2[i], rec.converter_saturated[i] ? 1.0 : 0.0});
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace smc::control
