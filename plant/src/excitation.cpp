// The excitations of trajectory.h (make_excitation and its helpers): one rule for the
// trajectories every command builds from its options.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "smc/common/error.h"
#include "smc/plant/trajectory.h"

namespace smc::plant {

bool is_excitation_kind(const std::string& kind) {
  return kind == "multisine" || kind == "chirp" || kind == "steps" || kind == "quintic";
}

std::unique_ptr<Trajectory> make_excitation(const ExcitationSpec& s) {
  if (!(s.duration_s > 0.0 && std::isfinite(s.duration_s))) {
    throw std::invalid_argument(fmt::format("duration_s = {} s, expected > 0", s.duration_s));
  }
  const double ramp_s = std::min(0.5, s.duration_s / 4.0);
  if (s.kind == "multisine") {
    return make_multisine({s.center_rad, s.amplitude_rad, s.frequencies_hz, s.duration_s, ramp_s});
  }
  if (s.kind == "chirp") {
    return make_chirp(
        {s.center_rad, s.amplitude_rad, s.chirp_start_hz, s.chirp_end_hz, s.duration_s, ramp_s});
  }
  if (s.kind == "steps") return make_steps({s.center_rad, s.amplitude_rad, s.hold_s, s.duration_s});
  if (s.kind == "quintic") {
    if (!(s.hold_s > 0.0 && std::isfinite(s.hold_s))) {
      throw std::invalid_argument(fmt::format("hold_s = {} s, expected > 0", s.hold_s));
    }
    // One waypoint per segment is held in memory: bounded before any is made (the int cast
    // of 1e9 segments would also overflow).
    const double wanted = std::floor(s.duration_s / s.hold_s);
    if (!(wanted <= 100000.0)) {
      throw std::invalid_argument(
          fmt::format("hold_s = {} s over duration_s = {} s: {:.0f} segments, more than 100000",
                      s.hold_s, s.duration_s, wanted));
    }
    const int segments = std::max(2, static_cast<int>(wanted));
    std::vector<std::vector<double>> waypoints(static_cast<size_t>(segments) + 1, s.center_rad);
    for (int k = 1; k < segments; ++k) {
      for (size_t j = 0; j < s.center_rad.size(); ++j) {
        waypoints[static_cast<size_t>(k)][j] += (k % 2 ? 1.0 : -1.0) * s.amplitude_rad.at(j);
      }
    }
    return make_quintic({waypoints, s.hold_s});
  }
  throw std::invalid_argument(
      fmt::format("kind = '{}', expected multisine, chirp, steps or quintic", s.kind));
}

std::vector<double> excitation_amplitudes(const ArmModel& arm, double amplitude_rad,
                                          const std::vector<std::string>& moving) {
  for (const std::string& name : moving) {
    if (arm.joint_index(name) < 0) {
      throw std::invalid_argument(fmt::format("'{}' is not a joint of {}", name, arm.name));
    }
  }
  std::vector<double> amplitude(static_cast<size_t>(arm.dof()), amplitude_rad);
  if (moving.empty()) return amplitude;
  for (size_t j = 0; j < amplitude.size(); ++j) {
    if (std::find(moving.begin(), moving.end(), arm.joints[j].name) == moving.end()) {
      amplitude[j] = 0.0;
    }
  }
  return amplitude;
}

void check_trajectory_fits(const Trajectory& trajectory, const ArmModel& arm,
                           const std::string& option) {
  if (trajectory.dof() != arm.dof()) {
    throw InputError(option, "",
                     fmt::format("{} joints, the robot has {}", trajectory.dof(), arm.dof()));
  }
  if (const auto v = find_limit_violation(trajectory, arm)) {
    const ArmJoint& joint = arm.joints[static_cast<size_t>(v->joint)];
    const auto figure = [](double x) {  // 3 decimals, and no 300-digit number
      return std::abs(x) < 1e6 ? fmt::format("{:.3f}", x) : fmt::format("{:.3g}", x);
    };
    throw InputError(option, joint.name,
                     fmt::format("spans [{}, {}] rad, beyond the joint limits [{}, {}] rad",
                                 figure(v->lowest_rad), figure(v->highest_rad),
                                 figure(joint.lower_rad), figure(joint.upper_rad)));
  }
}

std::optional<LimitViolation> find_limit_violation(const Trajectory& trajectory,
                                                   const ArmModel& arm, double dt_s) {
  JointVectord lowest, highest;
  trajectory.bounds(dt_s, lowest, highest);
  const int n = std::min(arm.dof(), trajectory.dof());
  for (int j = 0; j < n; ++j) {
    const ArmJoint& joint = arm.joints[static_cast<size_t>(j)];
    if (lowest[j] < joint.lower_rad - 1e-9 || highest[j] > joint.upper_rad + 1e-9) {
      return LimitViolation{j, lowest[j], highest[j]};
    }
  }
  return std::nullopt;
}

}  // namespace smc::plant
