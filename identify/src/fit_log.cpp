// Log preparation: recorded logs turned into what the fit simulates (FitLog), and segments.
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "fit_log_common.h"
#include "smc/common/error.h"
#include "smc/identify/log_io.h"
#include "smc/identify/servo_fit.h"

namespace smc::identify {
namespace {

// The servos whose position loop the firmware model follows (SPEC §3: the Dynamixel X series'
// P loop on whole ticks, duty = kp e / (D_kp 885)), as model-name prefixes; "generic" is a
// robot file's servo without a model name (the same loop).
constexpr const char* kSupportedServos[] = {"xl330",  "xc330", "xl430", "xc430", "2xl430",
                                            "2xc430", "xm430", "xm540", "xh430", "xh540",
                                            "xw430",  "xw540", "xd430", "xd540", "generic"};

// A log that names its servo (the JSON `motor`, or the recorder's `servo.<joint>`: "XM430-W350
// id=2") must name one of those: another maker's servo (a Feetech STS3250's position loop and
// gain units differ) would be fitted as if it were an X-series servo.
void check_supported_servo(const plant::ServoLog& log, const std::string& source,
                           const std::string& joint) {
  std::string key = "motor";
  auto it = log.metadata.find(key);
  if (it == log.metadata.end()) {
    key = "servo." + joint;
    it = log.metadata.find(key);
  }
  if (it == log.metadata.end()) return;
  std::string name = it->second.substr(0, it->second.find(' '));
  for (char& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (const char* prefix : kSupportedServos) {
    if (name.rfind(prefix, 0) == 0) return;
  }
  std::string list;
  for (const char* prefix : kSupportedServos)
    list += std::string(list.empty() ? "" : ", ") + prefix;
  throw InputError(source, key,
                   fmt::format("'{}' has no firmware model here (supported servos: {}); "
                               "its position loop and gain units are not the ones this "
                               "identification simulates",
                               it->second, list));
}
}  // namespace

namespace detail {
FitLog fit_log_common(const plant::ServoLog& log, const std::string& source,
                      const std::string& joint, double default_vin) {
  check_supported_servo(log, source, joint);
  check_identifiable(log, source, {joint}, 0.01);
  const size_t j = static_cast<size_t>(
      std::find(log.joint_names.begin(), log.joint_names.end(), joint) - log.joint_names.begin());
  const plant::JointChannels& c = log.joints[j];
  FitLog f;
  f.name = source;
  const double period = mean_sample_period_s(log);
  for (size_t k = 1; k < log.size(); ++k) {
    if (std::abs(log.time_s[k] - log.time_s[k - 1] - period) > 1e-3 * period + 1e-9) {
      throw InputError(source, "t", "irregular sample times: resample the log first");
    }
  }
  f.period_s = period;
  f.goal_rad = c.goal_rad;
  f.position_rad = c.position_rad;
  if (!c.supply_voltage_v.empty()) {
    f.supply_v = c.supply_voltage_v;
  } else {
    f.supply_v.assign(log.size(),
                      default_vin > 0.0 ? default_vin : metadata_number(log, source, "vin_v"));
  }
  f.torque_on = c.torque_enable.empty() ? std::vector<double>(log.size(), 1.0) : c.torque_enable;
  f.velocity0_rad_s = c.velocity_rad_s.empty() ? 0.0 : c.velocity_rad_s[0];
  f.kp = metadata_number(log, source, "kp." + joint);
  if (!(f.kp > 0.0 && f.kp <= 16383.0)) {
    throw InputError(source, "# kp." + joint,
                     fmt::format("{}, expected a Position P Gain 0 < kp <= 16383", f.kp));
  }
  return f;
}
}  // namespace detail

using detail::fit_log_common;

FitLog make_fit_log(const plant::ServoLog& log, const std::string& source,
                    const std::string& joint) {
  FitLog f = fit_log_common(log, source, joint, 0.0);
  f.load_mass_kg = metadata_number(log, source, "load_mass_kg");
  f.load_length_m = metadata_number(log, source, "load_length_m");
  if (log.metadata.count("load_inertia_kg_m2")) {
    f.load_inertia_kg_m2 = metadata_number(log, source, "load_inertia_kg_m2");
  }
  if (!(f.load_mass_kg > 0.0) || !(f.load_length_m > 0.0) || f.load_inertia_kg_m2 < 0.0) {
    throw InputError(source, "# load_mass_kg", "the load needs mass > 0 kg and length > 0 m");
  }
  return f;
}

FitLog make_arm_fit_log(const plant::ServoLog& log, const std::string& source,
                        const std::string& joint, const plant::RobotDescription& robot) {
  const int index = robot.arm.joint_index(joint);
  if (index < 0) {
    throw InputError(source, "--joint",
                     fmt::format("'{}' is not a joint of {}", joint, robot.name));
  }
  std::vector<std::string> names;
  for (const auto& j : robot.arm.joints) names.push_back(j.name);
  std::vector<size_t> columns;
  for (const std::string& n : names) {
    const auto it = std::find(log.joint_names.begin(), log.joint_names.end(), n);
    if (it == log.joint_names.end()) {
      throw InputError(source, fmt::format("q.{}", n),
                       fmt::format("the arm's joint '{}' is not in the log", n));
    }
    columns.push_back(static_cast<size_t>(it - log.joint_names.begin()));
  }
  FitLog f = fit_log_common(log, source, joint, robot.servos[index].servo.supply_voltage_v);
  ArmLoad a;
  plant::ArmModel arm = robot.arm_with_payload();
  // The identified joint's armature is fitted; the other joints' rotors (their values from the
  // robot file) still load it where their axes are parallel to its own.
  arm.joints[index].armature_kg_m2 = 0.0;
  a.arm = std::make_shared<const plant::ArmModel>(std::move(arm));
  a.joint = index;
  for (size_t k = 0; k < log.size(); ++k) {
    std::vector<double> q;
    for (const size_t c : columns) q.push_back(log.joints[c].position_rad[k]);
    a.positions.push_back(std::move(q));
  }
  f.arm_load = std::move(a);
  return f;
}

std::vector<FitLog> split_log(const FitLog& log, double segment_s) {
  if (!(segment_s > 0.0)) throw std::invalid_argument("split_log: segment_s must be > 0");
  const size_t n = log.position_rad.size();
  const size_t len =
      std::max<size_t>(20, static_cast<size_t>(std::lround(segment_s / log.period_s)));
  std::vector<FitLog> out;
  for (size_t start = 0; start < n;) {
    size_t end = std::min(n, start + len);
    if (n - end < len / 2) end = n;  // no short tail segment
    FitLog s = log;
    s.name = fmt::format("{}[{}]", log.name, out.size());
    auto cut = [&](std::vector<double>& v) {
      v = std::vector<double>(v.begin() + static_cast<long>(start),
                              v.begin() + static_cast<long>(end));
    };
    cut(s.goal_rad);
    cut(s.position_rad);
    cut(s.supply_v);
    cut(s.torque_on);
    if (start > 0) {
      const auto& q = log.position_rad;
      s.velocity0_rad_s = (q[std::min(n - 1, start + 1)] - q[start - 1]) / (2 * log.period_s);
    }
    if (s.arm_load) {
      s.arm_load->positions = std::vector<std::vector<double>>(
          log.arm_load->positions.begin() + static_cast<long>(start),
          log.arm_load->positions.begin() + static_cast<long>(end));
    }
    out.push_back(std::move(s));
    start = end;
  }
  return out;
}

}  // namespace smc::identify
