#include "smc/deploy/runtime.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "smc/common/error.h"
#include "smc/control/control_loop.h"
#include "smc/control/controller.h"
#include "smc/control/converter.h"
#include "smc/deploy/servo_bus.h"
#include "smc/plant/trajectory.h"

namespace smc::deploy {

using control::JointVectord;

void DeployOptions::validate() const {
  validate_port_options(port, baud);
  if (!(duration_s > 0.0 && duration_s <= 3600.0))
    throw InputError("--duration", "",
                     fmt::format("{} s, expected 0 < duration <= 3600", duration_s));
  if (!(amplitude_rad >= 0.0 && amplitude_rad <= 1.5))
    throw InputError("--amplitude", "", fmt::format("{} rad, expected 0..1.5", amplitude_rad));
  if (frequencies_hz.empty()) throw InputError("--frequencies", "", "no frequency");
  for (const double f : frequencies_hz) {
    if (const std::string e = plant::excitation_frequency_error(f); !e.empty())
      throw InputError("--frequencies", "", e);
  }
  if (timeout_budget < 1)
    throw InputError("--timeout-budget", "", fmt::format("{}, expected >= 1", timeout_budget));
  if (watchdog_20ms < 0 || watchdog_20ms > 127)
    throw InputError("--watchdog", "", fmt::format("{}, expected 0..127", watchdog_20ms));
  if (!(max_goal_rate_rad_s > 0.0) || !(max_goal_rate_s > 0.0 && max_goal_rate_s <= 10.0) ||
      !(max_saturation_s > 0.0 && max_saturation_s <= 60.0)) {
    throw InputError("DeployOptions", "",
                     fmt::format("instability limits {} rad/s for {} s, saturation {} s: "
                                 "expected > 0 (at most 10 s and 60 s)",
                                 max_goal_rate_rad_s, max_goal_rate_s, max_saturation_s));
  }
}

const char* stop_reason_token(StopReason r) {
  switch (r) {
    case StopReason::kCompleted:
      return "completed";
    case StopReason::kStoppedByUser:
      return "stopped_by_user";
    case StopReason::kMissedReplies:
      return "missed_replies";
    case StopReason::kHardwareError:
      return "hardware_error";
    case StopReason::kMeasurementFault:
      return "measurement_fault";
    case StopReason::kNonFiniteGoal:
      return "non_finite_goal";
    case StopReason::kUnstable:
      return "unstable";
    case StopReason::kJointLimit:
      return "joint_limit";
  }
  return "unknown";
}

namespace {

// The multi-sine around home, checked against the joint limits: InputError naming the option.
std::unique_ptr<plant::Trajectory> make_deploy_sine(const plant::RobotDescription& r,
                                                    const DeployOptions& o) {
  plant::ExcitationSpec spec;
  spec.kind = "multisine";
  spec.center_rad = r.home_rad;
  spec.amplitude_rad = plant::excitation_amplitudes(r.arm, o.amplitude_rad, {});
  spec.frequencies_hz = o.frequencies_hz;
  spec.duration_s = o.duration_s;
  auto sine = plant::make_excitation(spec);
  if (const auto v = plant::find_limit_violation(*sine, r.arm)) {
    const auto& jt = r.arm.joints[static_cast<size_t>(v->joint)];
    throw InputError("--amplitude", "",
                     fmt::format("{} rad takes joint {} to {:.3f}..{:.3f} rad, outside its "
                                 "limits {:.3f}..{:.3f} rad",
                                 o.amplitude_rad, jt.name, v->lowest_rad, v->highest_rad,
                                 jt.lower_rad, jt.upper_rad));
  }
  return sine;
}

}  // namespace

JointVectord check_start_posture(const plant::RobotDescription& robot, const JointVectord& q) {
  std::string problems;
  JointVectord hold = q;
  for (int j = 0; j < q.size(); ++j) {
    const auto& jt = robot.arm.joints[static_cast<size_t>(j)];
    const double beyond = std::max(q[j] - jt.upper_rad, jt.lower_rad - q[j]);
    if (!std::isfinite(q[j])) {
      problems += fmt::format("\n  joint {} (servo ID {}) reads no finite position", jt.name,
                              robot.servos[static_cast<size_t>(j)].bus_id);
    } else if (beyond > kStartBeyondLimitRad) {
      problems += fmt::format(
          "\n  joint {} (servo ID {}) reads {:.3f} rad, {:.3f} rad beyond its "
          "limits {:.3f}..{:.3f} rad",
          jt.name, robot.servos[static_cast<size_t>(j)].bus_id, q[j], beyond, jt.lower_rad,
          jt.upper_rad);
    }
    hold[j] = std::clamp(q[j], jt.lower_rad, jt.upper_rad);
  }
  if (!problems.empty()) {
    throw std::runtime_error(
        "the arm stands outside its joint limits (torque is off, nothing moved):" + problems +
        "\nmove it inside them by hand and start again (or, if the robot file's limits are "
        "wrong, correct them: docs/robot-files.md)");
  }
  return hold;
}

namespace {

constexpr double kMoveS = 2.0;  // the quintic from where the arm is to the reference's start [s]

}  // namespace

struct Runtime::Impl {
  const control::GainFile& gains;
  const plant::RobotDescription& robot;
  DeployOptions options;
  int n;
  double period_s;
  std::vector<std::string> names;
  std::unique_ptr<control::Controller> controller;
  std::unique_ptr<control::ControlLoop> loop;
  std::shared_ptr<const plant::Trajectory> path;  // the reference after the move
  std::unique_ptr<plant::Trajectory> move;

  dxl::Transport* transport = nullptr;  // given to the constructor, else the port opened
  std::unique_ptr<ServoBus> servos;
  std::unique_ptr<TorqueGuard> torque_guard;
  ServoBus::State state;

  // The loop's workspace, sized before the first period.
  control::LoopMeasurement reading;
  control::LoopCommand command;
  plant::TrajectorySample ref;
  std::vector<double> goal_v, pos_v, vel_v, duty_v, vin_v, en_v;  // one log row (n each)
  std::vector<double> periods_ms;                                 // measured loop periods
  double t0_s = 0.0, last_s = 0.0;                                // on the transport's clock
  long k = 0;                                                     // next period
  double err_sq = 0.0;
  long err_count = 0;
  int stop_servo = -1;  // index of the servo that missed its budget of replies
  int stop_missed = 0;

  DeploySummary sum;
  bool running = false;

  Impl(const control::GainFile& g, const plant::RobotDescription& r, const DeployOptions& o)
      : gains(g), robot(r), options(o), n(r.arm.dof()), period_s(g.control_period_s) {}

  void sample_reference(double t) {
    if (t < kMoveS) {
      move->sample(t, ref);
    } else {
      path->sample(t - kMoveS, ref);
    }
  }
  // The error to throw once the guard switched the servos off: what it confirmed and the log
  // so far, marked cut short.
  StoppedError stopped(const std::string& what) {
    mark_cut_short(sum.log, "error", what);
    return StoppedError(what, torque_guard->report(),
                        std::make_shared<const plant::ServoLog>(std::move(sum.log)));
  }
  // Whether a joint's goal has swung, or its PWM stayed saturated, beyond the options' limits
  // (the counts run over consecutive periods; set unstable_why).
  std::vector<int> fast_periods, saturated_periods;  // (n), sized before the loop
  std::vector<double> last_goal;                     // (n)
  bool have_last_goal = false;
  std::string unstable_why;
  bool unstable(double t) {
    if (!have_last_goal) {
      for (int ji = 0; ji < n; ++ji) last_goal[static_cast<size_t>(ji)] = command.goal_rad[ji];
      have_last_goal = true;
      return false;
    }
    const int fast_limit =
        std::max(1, static_cast<int>(std::ceil(options.max_goal_rate_s / period_s - 1e-9)));
    const int sat_limit =
        std::max(1, static_cast<int>(std::ceil(options.max_saturation_s / period_s - 1e-9)));
    for (int ji = 0; ji < n; ++ji) {
      const auto j = static_cast<size_t>(ji);
      const double rate = std::abs(command.goal_rad[ji] - last_goal[j]) / period_s;
      last_goal[j] = command.goal_rad[ji];
      fast_periods[j] = rate > options.max_goal_rate_rad_s ? fast_periods[j] + 1 : 0;
      const double duty_max = robot.servos[j].servo.firmware.duty_max();
      saturated_periods[j] =
          std::abs(state.duty[ji]) >= duty_max - 1e-3 ? saturated_periods[j] + 1 : 0;
      const std::string& name = names[j];
      if (fast_periods[j] >= fast_limit) {
        unstable_why = fmt::format(
            "unstable: joint {}'s goal moved faster than {:g} rad/s for {:g} s in a row at t = "
            "{:.3f} s (last {:.3g} rad/s): check the gains (`smc gains check`)",
            name, options.max_goal_rate_rad_s, options.max_goal_rate_s, t, rate);
        return true;
      }
      if (saturated_periods[j] >= sat_limit) {
        unstable_why = fmt::format(
            "unstable: joint {}'s PWM stayed at its limit for {:g} s in a row at t = {:.3f} s "
            "(pushing against something, or gains too high: `smc gains check`)",
            name, options.max_saturation_s, t);
        return true;
      }
    }
    return false;
  }

  // Ends the run with `reason`; the sentence is made in finish(), outside the loop.
  bool end(StopReason reason) {
    sum.stop_reason = reason;
    running = false;
    return false;
  }
};

Runtime::Runtime(const control::GainFile& gains, const plant::RobotDescription& robot,
                 const DeployOptions& options, dxl::Transport* transport)
    : impl_(std::make_unique<Impl>(gains, robot, options)) {
  Impl& m = *impl_;
  m.transport = transport;
  m.options.validate();
  check_baud_of_servos(robot, m.options.baud);
  for (const auto& j : robot.arm.joints) m.names.push_back(j.name);
  if (!gains.joint_names.empty() && gains.joint_names != m.names) {
    throw std::runtime_error(fmt::format("gain file {} is for {} joints, the robot {} has {}",
                                         gains.source, gains.joint_names.size(), robot.name, m.n));
  }
  m.controller =
      control::make_controller(gains.controller, robot, gains.gains, gains.control_period_s);
  const control::ConverterParams converter = control::make_converter(robot, gains);
  control::GuardOptions guard_options;
  guard_options.max_bad_cycles = m.options.timeout_budget;  // a missed reply is a replaced reading
  m.loop = std::make_unique<control::ControlLoop>(robot.arm, *m.controller, converter, m.period_s,
                                                  guard_options);
  if (m.options.trajectory) {
    m.path = m.options.trajectory;
    plant::check_trajectory_fits(*m.path, robot.arm, "--trajectory");
  } else {
    m.path = make_deploy_sine(robot, m.options);
  }
  total_periods_ = static_cast<long>(std::floor((kMoveS + m.path->duration_s()) / m.period_s));

  // Everything the loop writes, sized now.
  const auto rows = static_cast<size_t>(total_periods_ + 1);
  m.periods_ms.reserve(rows);
  for (const auto& name : m.names) m.sum.log.joint_names.push_back(name);
  m.sum.log.metadata["source"] = "smc deploy";
  m.sum.log.metadata["robot"] = robot.source;
  m.sum.log.metadata["gains"] = gains.source;
  // (A kinematic controller's goals go out as they are: no converter runs.)
  if (gains.controller == "kinematic") {
    m.sum.log.metadata["converter"] = "none";
  } else {
    m.sum.log.metadata["converter"] =
        control::converter_kind_of(gains) == control::ConverterKind::kStatic ? "static" : "dynamic";
    m.sum.log.metadata["converter_lookahead_s"] =
        fmt::format("{}", control::converter_lookahead_s(gains));
  }
  for (int j = 0; j < m.n; ++j) {
    m.sum.log.metadata["kp." + m.names[static_cast<size_t>(j)]] =
        std::to_string(robot.servos[static_cast<size_t>(j)].servo.firmware.p_gain_raw);
  }
  add_calibration_metadata(m.sum.log, robot);
  m.sum.log.reserve(rows);
  const auto n = static_cast<size_t>(m.n);
  m.goal_v.assign(n, 0.0);
  m.pos_v.assign(n, 0.0);
  m.vel_v.assign(n, 0.0);
  m.duty_v.assign(n, 0.0);
  m.fast_periods.assign(n, 0);
  m.saturated_periods.assign(n, 0);
  m.last_goal.assign(n, 0.0);
  m.en_v.assign(n, 1.0);
  m.vin_v.resize(n);
  for (size_t j = 0; j < n; ++j) m.vin_v[j] = robot.servos[j].servo.supply_voltage_v;
}

Runtime::~Runtime() = default;

void Runtime::start() {
  Impl& m = *impl_;
  m.servos = m.transport ? std::make_unique<ServoBus>(*m.transport, m.options.port, m.robot)
                         : std::make_unique<ServoBus>(m.options.port, m.options.baud, m.robot);
  m.servos->set_fast_sync_read(m.options.fast_sync_read);
  m.servos->check();  // throws before anything moves
  // The period must fit on the line (docs/deploy.md, "Bus timing").
  m.sum.bus_budget = m.servos->check_period_fits(m.period_s, m.sum.warnings);
  // Every goal the loop can write must be one the firmware accepts: the joint limits (the
  // loop clamps goals to them) inside each servo's goal range, or for a joint without limits
  // the trajectory's extent.
  {
    JointVectord lowest, highest;
    m.path->bounds(0.001, lowest, highest);
    for (int j = 0; j < m.n; ++j) {
      const auto& jt = m.robot.arm.joints[static_cast<size_t>(j)];
      if (std::isfinite(jt.lower_rad) && std::isfinite(jt.upper_rad)) {
        m.servos->check_range(j, jt.lower_rad, jt.upper_rad);
      } else {  // the move goes from a reading (inside the range) to the reference's start
        m.servos->check_range(j, lowest[j], highest[j]);
      }
    }
  }
  m.servos->configure();
  for (int attempt = 0; attempt < 10; ++attempt) {
    m.servos->read(m.state);
    if (std::all_of(m.state.missing.begin(), m.state.missing.end(), [](int x) { return x == 0; }))
      break;
    std::fill(m.state.missing.begin(), m.state.missing.end(), 0);
    if (attempt == 9) throw std::runtime_error("a servo does not report its position");
  }
  const JointVectord q = m.state.position_rad, qd = m.state.velocity_rad_s;
  // The arm must stand within its joint limits before torque goes on: the loop clamps every
  // goal into them, so an arm further out would be pulled in by a step. Within
  // kStartBeyondLimitRad (a few ticks: resting on an end stop at the limit, read in whole
  // ticks) the hold goal and the move start from the nearest posture inside.
  const JointVectord hold = check_start_posture(m.robot, q);
  m.torque_guard = std::make_unique<TorqueGuard>(*m.servos);
  try {
    m.servos->start(hold, m.options.watchdog_20ms);
    plant::TrajectorySample start;
    m.path->sample(0.0, start);
    m.move = plant::make_quintic(
        {{std::vector<double>(hold.data(), hold.data() + hold.size()),
          std::vector<double>(start.position_rad.data(), start.position_rad.data() + m.n)},
         kMoveS});
    m.loop->reset(q, qd);
    m.reading.position_rad = q;
    m.reading.velocity_rad_s = qd;
    m.sample_reference(0.0);
    m.command.goal_rad = hold;
    m.sum.stop_reason = StopReason::kCompleted;
    m.running = true;
    m.t0_s = m.last_s = m.servos->transport().now_s();
  } catch (const std::exception& e) {
    m.torque_guard->switch_off();  // before anything else: the servos must not stay powered
    throw m.stopped(e.what());
  }
}

bool Runtime::step(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  if (!m.running) return false;
  if (m.k > total_periods_) return m.end(StopReason::kCompleted);
  try {
    const long k = m.k++;
    // An absolute deadline (clock_nanosleep TIMER_ABSTIME on a serial port): a late period
    // does not push the later ones back.
    dxl::Transport& line = m.servos->transport();
    line.sleep_until_s(m.t0_s + static_cast<double>(k) * m.period_s);
    const double now_s = line.now_s();
    if (k > 0) {
      const double ms = 1e3 * (now_s - m.last_s);
      m.periods_ms.push_back(ms);
      if (ms > 1.5e3 * m.period_s) ++m.sum.overruns;
    }
    m.last_s = now_s;
    if (stop.load()) return m.end(StopReason::kStoppedByUser);
    const double t = static_cast<double>(k) * m.period_s;
    m.servos->read(m.state);
    const auto worst_it = std::max_element(m.state.missing.begin(), m.state.missing.end());
    if (*worst_it > 0) ++m.sum.faults;
    if (*worst_it >= m.options.timeout_budget) {
      m.stop_servo = static_cast<int>(worst_it - m.state.missing.begin());
      m.stop_missed = *worst_it;
      return m.end(StopReason::kMissedReplies);
    }
    if (m.state.alert) return m.end(StopReason::kHardwareError);
    // A missing reply is a reading the guard replaces by its prediction (not the stale
    // value); non-finite values, spikes and a frozen sensor likewise (docs/control.md).
    m.reading.time_s = t;
    m.reading.position_rad = m.state.position_rad;
    m.reading.velocity_rad_s = m.state.velocity_rad_s;
    for (int j = 0; j < m.n; ++j) {
      if (m.state.missing[static_cast<size_t>(j)] > 0) {
        m.reading.position_rad[j] = m.reading.velocity_rad_s[j] = NAN;
      }
    }
    m.sample_reference(t);
    const control::LoopStatus status = m.loop->step(m.ref, m.reading, m.command);
    if (status == control::LoopStatus::kFault) return m.end(StopReason::kMeasurementFault);
    if (status == control::LoopStatus::kNonFiniteGoal) return m.end(StopReason::kNonFiniteGoal);
    for (int j = 0; j < m.n; ++j) {
      const auto& jt = m.robot.arm.joints[static_cast<size_t>(j)];
      if (m.command.goal_rad[j] < jt.lower_rad || m.command.goal_rad[j] > jt.upper_rad)
        ++m.sum.goals_outside_limits;
    }
    m.servos->write_goals(m.command.goal_rad);
    if (m.unstable(t)) return m.end(StopReason::kUnstable);
    if (t >= kMoveS + 1.0) {  // the multi-sine, after its fade-in
      m.err_sq += (m.reading.position_rad - m.ref.position_rad).squaredNorm();
      m.err_count += m.n;
    }
    for (int j = 0; j < m.n; ++j) {
      const auto js = static_cast<size_t>(j);
      m.goal_v[js] = m.command.goal_rad[j];
      m.pos_v[js] = m.reading.position_rad[j];
      m.vel_v[js] = m.reading.velocity_rad_s[j];
      m.duty_v[js] = m.state.duty[j];
    }
    m.sum.log.append(t, m.goal_v.data(), m.pos_v.data(), m.vel_v.data(), m.duty_v.data(),
                     m.vin_v.data(), m.en_v.data());
    ++m.sum.periods;
    return true;
  } catch (const std::exception& e) {
    m.running = false;
    m.torque_guard->switch_off();  // before anything else: the servos must not stay powered
    throw m.stopped(e.what());
  }
}

DeploySummary Runtime::finish() {
  Impl& m = *impl_;
  // The caller stopped stepping before the run ended (an exception in its loop, Ctrl-C
  // between two steps): the run was stopped, as by the stop flag, not completed.
  if (m.running) m.sum.stop_reason = StopReason::kStoppedByUser;
  m.running = false;
  try {
    DeploySummary& sum = m.sum;
    switch (sum.stop_reason) {
      case StopReason::kCompleted:
        sum.stop_message = "completed";
        break;
      case StopReason::kStoppedByUser:
        sum.stop_message = "stopped by the user";
        break;
      case StopReason::kMissedReplies:
        sum.stop_message =
            m.servos->fast_sync_read()
                ? fmt::format(
                      "the Fast Sync Read of every servo missed {} replies in a row (one "
                      "servo that does not answer loses the whole reply: read with Sync "
                      "Read to find which)",
                      m.stop_missed)
                : fmt::format("servo ID {} missed {} replies in a row",
                              m.servos->ids()[static_cast<size_t>(m.stop_servo)], m.stop_missed);
        break;
      case StopReason::kHardwareError:
        sum.stop_message = "hardware error: " + m.servos->hardware_errors();
        break;
      case StopReason::kMeasurementFault:
        sum.stop_message = "measurement fault: " + m.loop->fault();
        break;
      case StopReason::kNonFiniteGoal:
        sum.stop_message = "non-finite goal";
        break;
      case StopReason::kUnstable:
        sum.stop_message = m.unstable_why;
        break;
      case StopReason::kJointLimit:  // (the recorder's only)
        break;
    }
    sum.completed = sum.stop_reason == StopReason::kCompleted;
    // Stop safely: hold where the arm is, or torque off (always after a hardware error).
    const bool hardware = sum.stop_reason == StopReason::kHardwareError;
    if (m.options.on_stop == OnStop::kHold && !hardware) {
      m.servos->write_goals(m.reading.position_rad);
    }
    const StopReport report = m.servos->stop(m.options.on_stop == OnStop::kTorqueOff || hardware);
    m.torque_guard->release();
    sum.shutdown = report.describe();
    sum.shutdown_acknowledged = report.all_acknowledged();
    if (!sum.completed)
      mark_cut_short(sum.log, stop_reason_token(sum.stop_reason), sum.stop_message);
    // NaN (JSON null) when no period was measured: a run stopped during the move to the start
    // tracked nothing, which an RMS of 0 would claim as perfect.
    sum.rms_error_rad = m.err_count ? std::sqrt(m.err_sq / static_cast<double>(m.err_count))
                                    : std::numeric_limits<double>::quiet_NaN();
    if (!m.periods_ms.empty()) {
      std::vector<double>& p = m.periods_ms;
      std::sort(p.begin(), p.end());
      sum.period_p50_ms = p[p.size() / 2];
      sum.period_p99_ms = p[std::min(p.size() - 1, p.size() * 99 / 100)];
    }
    sum.timeouts = m.servos->timeouts();
    sum.replaced_readings = m.loop->replaced_readings();
    sum.crc_errors = m.servos->crc_errors();
    sum.clamped_goals = m.servos->clamped_goals();
    return std::move(sum);
  } catch (const std::exception& e) {
    m.torque_guard->switch_off();
    throw m.stopped(e.what());
  }
}

void to_json(nlohmann::json& j, const DeploySummary& s) {
  j = nlohmann::json{{"completed", s.completed},
                     {"stop_reason", s.stop_message},
                     {"stop", stop_reason_token(s.stop_reason)},
                     {"rms_error_rad", s.rms_error_rad},
                     {"loop_period_p50_ms", s.period_p50_ms},
                     {"loop_period_p99_ms", s.period_p99_ms},
                     {"periods", s.periods},
                     {"overruns", s.overruns},
                     {"timeouts", s.timeouts},
                     {"crc_errors", s.crc_errors},
                     {"faults", s.faults},
                     {"replaced_readings", s.replaced_readings},
                     {"goals_outside_limits", s.goals_outside_limits},
                     {"clamped_goals", s.clamped_goals},
                     {"bus_period_ms", 1e3 * s.bus_budget.total_s},
                     {"fast_sync_read", s.bus_budget.fast_sync_read},
                     {"warnings", s.warnings},
                     {"shutdown", s.shutdown},
                     {"shutdown_acknowledged", s.shutdown_acknowledged},
                     {"log", s.log_path}};
}

void from_json(const nlohmann::json& j, DeploySummary& s) {
  j.at("completed").get_to(s.completed);
  j.at("stop_reason").get_to(s.stop_message);
  const std::string token = j.value("stop", std::string());
  s.stop_reason = s.completed ? StopReason::kCompleted : StopReason::kStoppedByUser;
  for (const StopReason r :
       {StopReason::kCompleted, StopReason::kStoppedByUser, StopReason::kMissedReplies,
        StopReason::kHardwareError, StopReason::kMeasurementFault, StopReason::kNonFiniteGoal,
        StopReason::kUnstable, StopReason::kJointLimit}) {
    if (token == stop_reason_token(r)) s.stop_reason = r;
  }
  s.rms_error_rad = j.at("rms_error_rad").is_null() ? std::numeric_limits<double>::quiet_NaN()
                                                    : j.at("rms_error_rad").get<double>();
  j.at("loop_period_p50_ms").get_to(s.period_p50_ms);
  j.at("loop_period_p99_ms").get_to(s.period_p99_ms);
  j.at("periods").get_to(s.periods);
  j.at("overruns").get_to(s.overruns);
  j.at("timeouts").get_to(s.timeouts);
  j.at("crc_errors").get_to(s.crc_errors);
  j.at("faults").get_to(s.faults);
  j.at("replaced_readings").get_to(s.replaced_readings);
  j.at("goals_outside_limits").get_to(s.goals_outside_limits);
  s.clamped_goals = j.value("clamped_goals", 0L);  // summaries before these lack them
  s.bus_budget.total_s = 1e-3 * j.value("bus_period_ms", 0.0);
  s.bus_budget.fast_sync_read = j.value("fast_sync_read", false);
  s.warnings = j.value("warnings", std::vector<std::string>());
  s.shutdown = j.value("shutdown", std::string());  // summaries before these lack them
  s.shutdown_acknowledged = j.value("shutdown_acknowledged", false);
  j.at("log").get_to(s.log_path);
}

DeploySummary run_deploy(const control::GainFile& gains, const plant::RobotDescription& robot,
                         const DeployOptions& options, const std::atomic<bool>& stop,
                         dxl::Transport* transport) {
  Runtime runtime(gains, robot, options, transport);
  runtime.start();
  while (runtime.step(stop)) {
  }
  return runtime.finish();
}

}  // namespace smc::deploy
