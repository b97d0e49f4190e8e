// Excitation design (smc/identify/excitation_design.h): harmonic goals per joint, candidates
// drawn with a seeded generator, each scored by the whole-arm fit's information on a log the
// plant simulates from the robot file.
#include "smc/identify/excitation_design.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

#include "fit_log_common.h"
#include "smc/common/error.h"
#include "smc/plant/plant.h"
#include "smc/plant/recorder.h"
#include "smc/plant/trajectory.h"

namespace smc::identify {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// q_j(t) = home_j + w(t) A_j Σ_i a_ji sin(2π f_ji t + φ_ji), w a quintic fade in and out.
class HarmonicTrajectory : public plant::Trajectory {
 public:
  struct Joint {
    double home = 0.0, scale = 0.0;  // scale: A_j over the sum's peak
    std::vector<double> f_hz, a, phi;
  };
  HarmonicTrajectory(std::vector<Joint> joints, double duration_s, double ramp_s)
      : joints_(std::move(joints)), duration_(duration_s), ramp_(ramp_s) {}
  int dof() const override { return static_cast<int>(joints_.size()); }
  double duration_s() const override { return duration_; }
  void sample(double t, plant::TrajectorySample& out) const override {
    const int n = dof();
    out.position_rad.resize(n);
    out.velocity_rad_s.resize(n);
    out.acceleration_rad_s2.resize(n);
    const double tc = std::clamp(t, 0.0, duration_);
    double w = 1.0, dw = 0.0, ddw = 0.0;
    const auto fade = [&](double x, double sign) {  // x in [0, 1]: 10x³ − 15x⁴ + 6x⁵
      w = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
      dw = sign * 30.0 * x * x * (1.0 - x) * (1.0 - x) / ramp_;
      ddw = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (ramp_ * ramp_);
    };
    if (tc < ramp_) fade(tc / ramp_, 1.0);
    if (tc > duration_ - ramp_) fade((duration_ - tc) / ramp_, -1.0);
    for (int j = 0; j < n; ++j) {
      const Joint& jt = joints_[static_cast<size_t>(j)];
      double s = 0.0, ds = 0.0, dds = 0.0;
      for (size_t i = 0; i < jt.f_hz.size(); ++i) {
        const double om = kTwoPi * jt.f_hz[i], arg = om * tc + jt.phi[i];
        s += jt.a[i] * std::sin(arg);
        ds += jt.a[i] * om * std::cos(arg);
        dds -= jt.a[i] * om * om * std::sin(arg);
      }
      s *= jt.scale;
      ds *= jt.scale;
      dds *= jt.scale;
      const bool moving = t >= 0.0 && t <= duration_;
      out.position_rad[j] = jt.home + w * s;
      out.velocity_rad_s[j] = moving ? dw * s + w * ds : 0.0;
      out.acceleration_rad_s2[j] = moving ? ddw * s + 2.0 * dw * ds + w * dds : 0.0;
    }
  }

 private:
  std::vector<Joint> joints_;
  double duration_, ramp_;
};

}  // namespace

const char* criterion_name(ExcitationDesignOptions::Criterion c) {
  return c == ExcitationDesignOptions::Criterion::kLogDet ? "log-det" : "worst-deviation";
}

ExcitationDesignOptions::Criterion parse_criterion(const std::string& name) {
  for (auto c : {ExcitationDesignOptions::Criterion::kLogDet,
                 ExcitationDesignOptions::Criterion::kWorstDeviation}) {
    if (name == criterion_name(c)) return c;
  }
  throw InputError("--criterion", "", "'" + name + "', expected log-det or worst-deviation");
}

void ExcitationDesignOptions::validate() const {
  const auto need = [](bool ok, const char* option, const std::string& why) {
    if (!ok) throw InputError(option, "", why);
  };
  need(base_frequency_hz > 0.0 && base_frequency_hz <= 1.0, "--base-frequency",
       fmt::format("{} Hz, expected 0 < f <= 1 Hz", base_frequency_hz));
  need(harmonics_per_joint >= 1 && harmonics_per_joint <= 20, "--harmonics",
       fmt::format("{}, expected 1..20", harmonics_per_joint));
  need(duration_s >= 1.0 / base_frequency_hz && duration_s <= plant::kMaxTrajectoryDurationS,
       "--duration",
       fmt::format("{} s, expected one period of the base frequency ({} s) .. {} s", duration_s,
                   1.0 / base_frequency_hz, plant::kMaxTrajectoryDurationS));
  need(limit_fraction > 0.0 && limit_fraction <= 1.0, "--limit-fraction",
       fmt::format("{}, expected 0 < share <= 1", limit_fraction));
  need(max_amplitude_rad > 0.0 && max_amplitude_rad <= std::numbers::pi, "--amplitude",
       fmt::format("{} rad, expected 0 < A <= π", max_amplitude_rad));
  need(velocity_fraction > 0.0 && velocity_fraction <= 1.0, "--velocity-fraction",
       fmt::format("{}, expected 0 < share <= 1", velocity_fraction));
  need(ramp_s > 0.0 && 2.0 * ramp_s < duration_s, "--ramp",
       fmt::format("{} s, expected 0 < ramp < half the duration", ramp_s));
  need(candidates >= 1 && candidates <= 1000, "--candidates",
       fmt::format("{}, expected 1..1000", candidates));
  need(sample_period_s >= 0.001 && sample_period_s <= 0.1, "--sample-period",
       fmt::format("{} s, expected 0.001..0.1 s", sample_period_s));
  need(coasts_per_joint >= 1 && coasts_per_joint <= 20, "--coasts",
       fmt::format("{}, expected 1..20 per joint", coasts_per_joint));
  need(coast_s >= sample_period_s && coast_s <= 5.0, "--coast-duration",
       fmt::format("{} s, expected one sample period..5 s", coast_s));
  for (const plant::TorqueOffInterval& i : torque_off) {
    need(i.well_formed() && i.end_s <= duration_s, "--torque-off",
         fmt::format("{}, expected 0 <= start < end <= the duration", i.describe()));
  }
  if (given_sources.size() != given_logs.size())
    throw std::invalid_argument("ExcitationDesignOptions: one given_sources name per given log");
}

namespace {

// The coasts of `coast_joints` (o.coast_joints resolved) on `trajectory`: per joint, the fastest
// goal moments in turn, each interval [t, t + coast_s) inside the fades and kCoastGap_s from every
// interval kept so far (any joint's, and o.torque_off), on the sample grid.
std::vector<plant::TorqueOffInterval> pick_coasts(const plant::Trajectory& trajectory,
                                                  const plant::RobotDescription& robot,
                                                  const ExcitationDesignOptions& o,
                                                  const std::vector<std::string>& coast_joints,
                                                  double duration_s) {
  std::vector<plant::TorqueOffInterval> kept = o.torque_off, coasts;
  const double dt = o.sample_period_s;
  const auto first = static_cast<long>(std::ceil(o.ramp_s / dt - 1e-9));
  const auto last = static_cast<long>(std::floor((duration_s - o.ramp_s - o.coast_s) / dt + 1e-9));
  plant::TrajectorySample ref;
  for (const std::string& name : coast_joints) {
    const int j = robot.arm.joint_index(name);
    std::vector<std::pair<double, long>> speed;  // (|goal velocity|, sample)
    for (long k = first; k <= last; ++k) {
      trajectory.sample(static_cast<double>(k) * dt, ref);
      speed.emplace_back(std::abs(ref.velocity_rad_s[j]), k);
    }
    std::sort(speed.begin(), speed.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
    int picked = 0;
    for (const auto& [v, k] : speed) {
      if (picked == o.coasts_per_joint) break;
      const double start = static_cast<double>(k) * dt, end = start + o.coast_s;
      const bool apart = std::none_of(kept.begin(), kept.end(), [&](const auto& i) {
        return start < i.end_s + kCoastGap_s && i.start_s < end + kCoastGap_s;
      });
      if (!apart) continue;
      kept.push_back({start, end, {name}});
      coasts.push_back({start, end, {name}});
      ++picked;
    }
  }
  std::sort(coasts.begin(), coasts.end(),
            [](const auto& a, const auto& b) { return a.start_s < b.start_s; });
  return coasts;
}

}  // namespace

std::vector<std::string> resolve_coast_joints(const plant::RobotDescription& robot,
                                              const std::vector<std::string>& names,
                                              const std::string& option) {
  std::vector<std::string> out;
  const auto add = [&](const std::string& n) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  };
  for (const std::string& name : names) {
    if (name != "auto") {
      add(name);
      continue;
    }
    const std::vector<int> free = plant::gravity_free_joints(robot.arm);
    if (free.empty()) {
      throw InputError(option, "",
                       fmt::format("auto: no joint of {} turns about the vertical at every pose "
                                   "(each would carry the arm's weight with its torque off): "
                                   "name the joints to coast",
                                   robot.source));
    }
    for (int j : free) add(robot.arm.joints[static_cast<size_t>(j)].name);
  }
  return out;
}

void check_design_joints(const plant::RobotDescription& robot, const ExcitationDesignOptions& o) {
  for (const std::string& name : resolve_coast_joints(robot, o.coast_joints)) {
    if (const std::string e = plant::unknown_joint_error(robot.arm, name); !e.empty())
      throw InputError("--coast", "", e);
  }
  plant::check_torque_off_joints(o.torque_off, robot.arm, "--torque-off");
  // A given log is fitted with the design's: it needs every joint of the arm, each as a fit
  // takes it (`smc identify --whole-arm`'s checks: enough uniform samples, the joint moving, a
  // servo the firmware model follows), refused before any candidate is simulated.
  for (size_t i = 0; i < o.given_logs.size() && i < o.given_sources.size(); ++i) {
    const std::vector<std::string>& names = o.given_logs[i].joint_names;
    for (size_t j = 0; j < robot.arm.joints.size(); ++j) {
      const std::string& name = robot.arm.joints[j].name;
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        throw InputError(o.given_sources[i], "q." + name,
                         fmt::format("--given: the arm's joint '{}' is not in the log (the "
                                     "whole-arm fit needs every joint's columns)",
                                     name));
      }
      detail::fit_log_common(o.given_logs[i], o.given_sources[i], name,
                             robot.servos[j].servo.supply_voltage_v);
    }
  }
}

ExcitationDesign design_excitation(const plant::RobotDescription& robot,
                                   const ExcitationDesignOptions& o,
                                   const DesignProgress& progress) {
  o.validate();
  check_design_joints(robot, o);
  const std::vector<std::string> coast_joints = resolve_coast_joints(robot, o.coast_joints);
  const int n = robot.arm.dof();
  const double period = 1.0 / o.base_frequency_hz;
  const double duration = std::ceil(o.duration_s / period - 1e-9) * period;
  const double top_hz = o.base_frequency_hz * (n * o.harmonics_per_joint);
  if (const std::string e = plant::excitation_frequency_error(top_hz); !e.empty()) {
    throw InputError("--harmonics", "", "the highest harmonic: " + e);
  }
  std::vector<double> amplitude(static_cast<size_t>(n)), max_speed(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    const plant::ArmJoint& jt = robot.arm.joints[static_cast<size_t>(j)];
    const double home = robot.home_rad[static_cast<size_t>(j)];
    const double room = std::min(home - jt.lower_rad, jt.upper_rad - home);
    amplitude[static_cast<size_t>(j)] = std::min(o.max_amplitude_rad, o.limit_fraction * room);
    if (!(amplitude[static_cast<size_t>(j)] > 0.0)) {
      throw InputError(robot.source, "home_rad." + jt.name,
                       "home is on a joint limit: no room to excite the joint");
    }
    // The servo's no-load speed V / k_t bounds what its goals may ask.
    const plant::ServoModel& s = robot.servos[static_cast<size_t>(j)].servo;
    max_speed[static_cast<size_t>(j)] =
        o.velocity_fraction * s.supply_voltage_v / s.motor.torque_constant_nm_per_a;
  }
  // Every candidate runs on the same plant: what a real arm shows the fit (whole ticks, a read
  // delay), the robot file's values.
  const plant::PlantModel model(robot, plant::PlantOptions{});
  plant::OpenLoopOptions oo;
  oo.sample_period_s = o.sample_period_s;
  oo.torque_off = o.torque_off;
  // The information is scored with the goals in whole ticks and the encoder continuous (the
  // designs of docs/identify.md's validation were chosen so; the fit's default takes the
  // encoder through a staircase, a difference of a fraction of a tick in the firmware's error).
  WholeArmOptions wo;
  wo.ticks = WholeArmOptions::TickModel::kGoals;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> phase(0.0, kTwoPi), weight(0.5, 1.0);
  ExcitationDesign best;
  double best_log_det = 0.0, best_worst = 0.0;
  int best_uninformed = 0;
  std::vector<double> scores, worst;
  std::vector<int> uninformed;
  WholeArmInformation given;
  if (!o.given_logs.empty())
    given = whole_arm_information(robot, o.given_logs, o.given_sources, wo);
  for (int c = 0; c < o.candidates; ++c) {
    std::vector<HarmonicTrajectory::Joint> joints(static_cast<size_t>(n));
    std::vector<double> peak_v(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) {
      HarmonicTrajectory::Joint& jt = joints[static_cast<size_t>(j)];
      jt.home = robot.home_rad[static_cast<size_t>(j)];
      for (int i = 0; i < o.harmonics_per_joint; ++i) {
        jt.f_hz.push_back(o.base_frequency_hz * (j + 1 + n * i));
        // Higher harmonics smaller (1/k), so that the velocity stays spread over them.
        jt.a.push_back(weight(rng) / (1.0 + i));
        jt.phi.push_back(phase(rng));
      }
      // The sum's peak and peak velocity over one period, on a fine grid.
      double peak = 0.0, vpeak = 0.0;
      for (double t = 0.0; t < period; t += 0.002) {
        double s = 0.0, ds = 0.0;
        for (size_t i = 0; i < jt.f_hz.size(); ++i) {
          const double om = kTwoPi * jt.f_hz[i];
          s += jt.a[i] * std::sin(om * t + jt.phi[i]);
          ds += jt.a[i] * om * std::cos(om * t + jt.phi[i]);
        }
        peak = std::max(peak, std::abs(s));
        vpeak = std::max(vpeak, std::abs(ds));
      }
      // The fade adds at most 1.875 A / ramp of velocity (the quintic's peak slope).
      double scale = amplitude[static_cast<size_t>(j)] / peak;
      const double v_bound = scale * vpeak + 1.875 * amplitude[static_cast<size_t>(j)] / o.ramp_s;
      if (v_bound > max_speed[static_cast<size_t>(j)])
        scale *= max_speed[static_cast<size_t>(j)] / v_bound;
      jt.scale = scale;
      peak_v[static_cast<size_t>(j)] = v_bound;
    }
    const HarmonicTrajectory trajectory(joints, duration, o.ramp_s);
    plant::check_trajectory_fits(trajectory, robot.arm, "--amplitude");
    plant::OpenLoopOptions run = oo;
    const std::vector<plant::TorqueOffInterval> coasts =
        pick_coasts(trajectory, robot, o, coast_joints, duration);
    run.torque_off.insert(run.torque_off.end(), coasts.begin(), coasts.end());
    std::vector<plant::ServoLog> logs = {plant::record_open_loop(model, trajectory, run)};
    // Scored with the logs already in hand, as the fit will see them all (their information
    // taken once, before the first candidate).
    const WholeArmInformation info =
        whole_arm_information(robot, logs, {fmt::format("candidate {}", c + 1)}, wo,
                              o.given_logs.empty() ? nullptr : &given);
    scores.push_back(info.log_det);
    worst.push_back(info.worst_relative_deviation_per_rad);
    uninformed.push_back(info.uninformed_parameters);
    if (progress) progress(c, o.candidates, info);
    // worst-deviation: fewer uninformed parameters first, then the smaller worst deviation.
    const bool better = c == 0 || (o.criterion == ExcitationDesignOptions::Criterion::kLogDet
                                       ? info.log_det > best_log_det
                                       : std::make_pair(info.uninformed_parameters,
                                                        info.worst_relative_deviation_per_rad) <
                                             std::make_pair(best_uninformed, best_worst));
    if (better) {
      best_log_det = info.log_det;
      best_uninformed = info.uninformed_parameters;
      best_worst = info.worst_relative_deviation_per_rad;
      best = ExcitationDesign{};
      best.chosen = c;
      best.information = info;
      best.coasts = coasts;
      best.simulated_log = std::move(logs.back());
      best.duration_s = duration;
      best.sample_period_s = o.sample_period_s;
      const long samples = std::lround(duration / o.sample_period_s);
      best.goal_rad.assign(static_cast<size_t>(n), {});
      plant::TrajectorySample ref;
      for (long k = 0; k <= samples; ++k) {
        const double t = static_cast<double>(k) * o.sample_period_s;
        trajectory.sample(t, ref);
        best.time_s.push_back(t);
        for (int j = 0; j < n; ++j)
          best.goal_rad[static_cast<size_t>(j)].push_back(ref.position_rad[j]);
      }
      best.frequencies_hz.clear();
      best.amplitude_rad.clear();
      best.joints.clear();
      for (int j = 0; j < n; ++j) {
        best.joints.push_back(robot.arm.joints[static_cast<size_t>(j)].name);
        best.frequencies_hz.push_back(joints[static_cast<size_t>(j)].f_hz);
        const auto& g = best.goal_rad[static_cast<size_t>(j)];
        const double home = robot.home_rad[static_cast<size_t>(j)];
        double peak = 0.0;
        for (double q : g) peak = std::max(peak, std::abs(q - home));
        best.amplitude_rad.push_back(peak);
      }
      best.peak_velocity_rad_s = peak_v;
    }
  }
  best.candidate_log_det = scores;
  best.candidate_worst_deviation = worst;
  best.candidate_uninformed = uninformed;
  return best;
}

std::string format_goal_csv(const ExcitationDesign& d) {
  std::string out = "t";
  for (const std::string& j : d.joints) out += ",q_cmd." + j;
  out += "\n";
  for (size_t k = 0; k < d.time_s.size(); ++k) {
    out += fmt::format("{:.6f}", d.time_s[k]);
    for (size_t j = 0; j < d.joints.size(); ++j) out += fmt::format(",{:.9g}", d.goal_rad[j][k]);
    out += "\n";
  }
  return out;
}

}  // namespace smc::identify
