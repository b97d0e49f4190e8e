#include "smc/deploy/recorder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "smc/common/error.h"
#include "smc/deploy/servo_bus.h"
#include "smc/dxl/serial_port.h"
#include "smc/plant/recorder.h"
#include "smc/plant/trajectory.h"

namespace smc::deploy {
namespace {

// With torque off, a joint whose reading and velocity put it beyond its limits (the URDF's, and
// its servo's goal range within the turn torque on resets to) within this time is caught (goal
// where it is, torque on). A falling arm needs room to brake: cool3's simulated shoulder, caught
// at 6.9 rad/s, travelled 0.39 rad more (its servo reversing at full PWM against gravity); 0.1 s
// at that speed is 0.69 rad (docs/deploy.md, "Torque off during a recording").
constexpr double kFallLookahead_s = 0.1;
// A servo whose torque is off and that misses this many replies in a row ends the recording:
// its fall can no longer be watched. Until then its last reading is looked ahead by the periods
// it has missed as well.
constexpr int kTorqueOffMissBudget = 5;

}  // namespace

void RecorderOptions::validate() const {
  validate_port_options(port, baud);
  if (excitation != "multisine" && excitation != "chirp" && excitation != "steps") {
    throw InputError("--excitation", "",
                     "'" + excitation + "', expected multisine, chirp or steps");
  }
  if (!(duration_s > 0.0 && duration_s <= 3600.0))
    throw InputError("--duration", "",
                     fmt::format("{} s, expected 0 < duration <= 3600", duration_s));
  if (!(amplitude_rad >= 0.0 && amplitude_rad <= 1.5))
    throw InputError("--amplitude", "", fmt::format("{} rad, expected 0..1.5", amplitude_rad));
  if (excitation == "multisine") {
    if (frequencies_hz.empty()) throw InputError("--frequencies", "", "no frequency");
    for (const double f : frequencies_hz) {
      if (const std::string e = plant::excitation_frequency_error(f); !e.empty())
        throw InputError("--frequencies", "", e);
    }
  }
  if (const std::string e = plant::excitation_frequency_error(chirp_start_hz, true); !e.empty())
    throw InputError("--chirp-start", "", e);
  if (const std::string e = plant::excitation_frequency_error(chirp_end_hz); !e.empty())
    throw InputError("--chirp-end", "", e);
  if (!(hold_s > 0.0 && std::isfinite(hold_s)))
    throw InputError("--hold", "", fmt::format("{} s, expected > 0", hold_s));
  if (!(sample_period_s >= 0.001 && sample_period_s <= 0.1))
    throw InputError("--sample-period", "",
                     fmt::format("{} s, expected 0.001..0.1", sample_period_s));
  plant::TorqueOnBlend::check(torque_on_blend_s, "--torque-on-blend");
  if (watchdog_20ms < 0 || watchdog_20ms > 127)
    throw InputError("watchdog_20ms", "", fmt::format("{}, expected 0..127", watchdog_20ms));
  for (const plant::TorqueOffInterval& i : torque_off) {
    if (!(i.well_formed() && i.end_s - i.start_s >= sample_period_s))
      throw InputError("--torque-off", "",
                       fmt::format("{}, expected 0 <= START and END - START >= the sample "
                                   "period ({} s)",
                                   i.describe(), sample_period_s));
  }
  if (timeout_budget < 1)
    throw InputError("timeout_budget", "", fmt::format("{}, expected >= 1", timeout_budget));
}

RecordSummary run_record(const plant::RobotDescription& robot, const RecorderOptions& o,
                         const std::atomic<bool>& stop, dxl::Transport* transport) {
  o.validate();
  check_baud_of_servos(robot, o.baud);
  const int n = robot.arm.dof();
  plant::ExcitationSpec spec;
  spec.kind = o.excitation;
  spec.center_rad = robot.home_rad;
  try {
    spec.amplitude_rad = plant::excitation_amplitudes(robot.arm, o.amplitude_rad, o.joints);
  } catch (const std::invalid_argument& e) {
    throw InputError("--joints", "", e.what());
  }
  spec.frequencies_hz = o.frequencies_hz;
  spec.chirp_start_hz = o.chirp_start_hz;
  spec.chirp_end_hz = o.chirp_end_hz;
  spec.hold_s = o.hold_s;
  spec.duration_s = o.duration_s;
  std::unique_ptr<plant::Trajectory> excitation;
  if (!o.trajectory.empty()) {
    std::vector<std::string> names;
    for (const auto& j : robot.arm.joints) names.push_back(j.name);
    excitation = plant::load_csv_trajectory(o.trajectory, names);
    plant::check_trajectory_fits(*excitation, robot.arm, "--trajectory");
  } else {
    excitation = plant::make_excitation(spec);
  }
  plant::check_torque_off_joints(o.torque_off, robot.arm, "--torque-off");
  for (const plant::TorqueOffInterval& i : o.torque_off) {
    if (i.end_s > excitation->duration_s() + 1e-9)
      throw InputError("--torque-off", "",
                       fmt::format("{} ends after the excitation ({} s)", i.describe(),
                                   excitation->duration_s()));
  }
  if (const auto v = plant::find_limit_violation(*excitation, robot.arm)) {
    const auto& jt = robot.arm.joints[static_cast<size_t>(v->joint)];
    throw InputError("--amplitude", "",
                     fmt::format("{} rad takes joint {} to {:.3f}..{:.3f} rad, outside its "
                                 "limits {:.3f}..{:.3f} rad",
                                 spec.amplitude_rad[static_cast<size_t>(v->joint)], jt.name,
                                 v->lowest_rad, v->highest_rad, jt.lower_rad, jt.upper_rad));
  }

  std::unique_ptr<ServoBus> bus = transport ? std::make_unique<ServoBus>(*transport, o.port, robot)
                                            : std::make_unique<ServoBus>(o.port, o.baud, robot);
  ServoBus& servos = *bus;
  servos.check();
  std::vector<std::string> warnings;
  // One sample period on the line; a torque switch adds one acknowledged Write per servo
  // switched, which the check above does not count: said when the sample cannot hold it.
  const BusBudget budget = servos.check_period_fits(o.sample_period_s, warnings);
  {
    // Said once, for the interval that switches the most servos (the first of them).
    const plant::TorqueOffInterval* worst = nullptr;
    int worst_switched = 0, late = 0;
    for (const plant::TorqueOffInterval& i : o.torque_off) {
      const int switched = i.joints.empty() ? n : static_cast<int>(i.joints.size());
      if (budget.total_s + torque_switch_s(budget, switched) <= o.sample_period_s) continue;
      ++late;
      if (switched > worst_switched) {
        worst = &i;
        worst_switched = switched;
      }
    }
    if (worst != nullptr) {
      const double extra_s = torque_switch_s(budget, worst_switched);
      warnings.push_back(fmt::format(
          "the torque switches at {} write Torque Enable to {} servo{} and wait for each "
          "status: about {:.2f} ms more on the bus ({:.2f} ms with the sample's reads and "
          "writes, at {} baud), so those samples come about {:.2f} ms late and so do the "
          "switches in the log's time{}; 1,000,000 baud and Return Delay Time 0 take about "
          "0.25 ms a servo",
          worst->describe(), worst_switched, worst_switched == 1 ? "" : "s", 1e3 * extra_s,
          1e3 * (budget.total_s + extra_s), budget.baud,
          1e3 * (budget.total_s + extra_s - o.sample_period_s),
          late > 1
              ? fmt::format(" (and those of {} more interval{})", late - 1, late == 2 ? "" : "s")
              : std::string()));
    }
  }
  {  // every goal written is the excitation (or the move to home): inside the servos' range
    plant::JointVectord lowest, highest;
    excitation->bounds(0.001, lowest, highest);
    for (int j = 0; j < n; ++j) {
      const double home = robot.home_rad[static_cast<size_t>(j)];
      servos.check_range(j, std::min(lowest[j], home), std::max(highest[j], home));
    }
  }
  servos.configure();
  ServoBus::State state;
  servos.read(state);
  TorqueGuard guard(servos);
  RecordSummary summary;
  try {
    servos.start(state.position_rad, o.watchdog_20ms);
    // To home, or to where the user's trajectory starts.
    plant::TrajectorySample start;
    excitation->sample(0.0, start);
    const std::vector<double> first =
        o.trajectory.empty()
            ? robot.home_rad
            : std::vector<double>(start.position_rad.data(), start.position_rad.data() + n);
    const auto move = plant::make_quintic(
        {{std::vector<double>(state.position_rad.data(), state.position_rad.data() + n), first},
         2.0});

    summary.warnings = warnings;
    plant::ServoLog& log = summary.log;
    for (const auto& j : robot.arm.joints) log.joint_names.push_back(j.name);
    plant::add_identification_metadata(log, robot);
    add_calibration_metadata(log, robot);
    log.metadata["source"] = "smc record";
    log.metadata["excitation"] = o.trajectory.empty() ? o.excitation : "csv " + o.trajectory;
    std::vector<double> goal(n), pos(n), vel(n), duty(n), vin(n), enable(n, 1.0);
    for (int j = 0; j < n; ++j) vin[j] = robot.servos[j].servo.supply_voltage_v;
    plant::TrajectorySample ref;
    // On the sample grid: the excitation's sample i is loop sample k_move + i, at time i dt, as
    // `smc simulate` samples it (so that torque-off rows fall where the design put them).
    const double dt = o.sample_period_s;
    const long k_move = std::lround(2.0 / dt);
    const long samples = static_cast<long>(std::floor(excitation->duration_s() / dt + 1e-9));
    dxl::Transport& line = servos.transport();
    std::vector<char> torque_on(static_cast<size_t>(n), 1), want_on(static_cast<size_t>(n), 1);
    plant::TorqueOnBlend blend(n, o.torque_on_blend_s);  // the goals after an interval
    if (o.torque_on_blend_s > 0.0)
      log.metadata["torque_on_blend_s"] = fmt::format("{}", o.torque_on_blend_s);
    // Where each joint must stay with its torque off: its URDF limits within its servo's range.
    std::vector<std::pair<double, double>> keep(static_cast<size_t>(n));
    for (int j = 0; j < n; ++j) {
      const auto& jt = robot.arm.joints[static_cast<size_t>(j)];
      const auto [lo, hi] = servos.torque_on_range_rad(j);
      keep[static_cast<size_t>(j)] = {std::max(jt.lower_rad, lo), std::min(jt.upper_rad, hi)};
    }
    const auto beyond_turn_why = [&](int j, double q) {
      return fmt::format(
          "joint {} is at {:.3f} rad, beyond the turn its servo resets Present Position into "
          "when torque comes on in Operating Mode 3 (Homing Offset + 0..4095 ticks): its torque "
          "left off",
          robot.arm.joints[static_cast<size_t>(j)].name, q);
    };
    plant::JointVectord raw;  // the readings before a catch clamps the goals into the limits
    const double t0 = line.now_s();
    for (long k = 0; k <= k_move + samples; ++k) {
      const double t = static_cast<double>(k) * dt;
      const double te = static_cast<double>(k - k_move) * dt;  // the excitation's time
      line.sleep_until_s(t0 + t);  // an absolute deadline on the transport's clock
      if (stop.load()) {
        summary.stop_reason = StopReason::kStoppedByUser;
        summary.stop_message = "stopped by the user";
        break;
      }
      servos.read(state);
      raw = state.position_rad;
      const auto worst = std::max_element(state.missing.begin(), state.missing.end());
      if (*worst >= o.timeout_budget) {
        summary.stop_reason = StopReason::kMissedReplies;
        summary.stop_message =
            fmt::format("servo ID {} missed {} replies in a row",
                        servos.ids()[static_cast<size_t>(worst - state.missing.begin())], *worst);
        break;
      }
      for (int j = 0; j < n && summary.stop_reason != StopReason::kMissedReplies; ++j) {
        if (!torque_on[static_cast<size_t>(j)] &&
            state.missing[static_cast<size_t>(j)] >= kTorqueOffMissBudget) {
          summary.stop_reason = StopReason::kMissedReplies;
          summary.stop_message = fmt::format(
              "servo ID {} (joint {}) missed {} replies in a row with its torque off: its fall "
              "cannot be watched",
              servos.ids()[static_cast<size_t>(j)], robot.arm.joints[static_cast<size_t>(j)].name,
              state.missing[static_cast<size_t>(j)]);
        }
      }
      if (summary.stop_reason == StopReason::kMissedReplies) break;
      if (state.alert) {
        summary.stop_reason = StopReason::kHardwareError;
        summary.stop_message = "hardware error: " + servos.hardware_errors();
        break;
      }
      {  // falling: a joint with torque off about to leave its range ends the recording
        int out = -1;
        for (int j = 0; j < n && out < 0; ++j) {
          if (torque_on[static_cast<size_t>(j)]) continue;
          const auto [lo, hi] = keep[static_cast<size_t>(j)];
          const double stale_s = dt * state.missing[static_cast<size_t>(j)];
          const double ahead =
              state.position_rad[j] + (kFallLookahead_s + stale_s) * state.velocity_rad_s[j];
          if (ahead < lo || ahead > hi) out = j;
        }
        if (out >= 0) {
          const auto& jt = robot.arm.joints[static_cast<size_t>(out)];
          const auto [lo, hi] = keep[static_cast<size_t>(out)];
          summary.stop_reason = StopReason::kJointLimit;
          summary.stop_message = fmt::format(
              "joint {} fell to {:.3f} rad at {:.2f} rad/s with torque off, {:.0f} ms from "
              "{:.3f}..{:.3f} rad (its limits within its servo's range): caught there; shorten "
              "the --torque-off interval or start it where the arm falls less",
              jt.name, state.position_rad[out], state.velocity_rad_s[out], 1e3 * kFallLookahead_s,
              lo, hi);
          for (int j = 0; j < n; ++j) {  // caught where it is, the goals inside the range
            const auto [a, b] = keep[static_cast<size_t>(j)];
            state.position_rad[j] = std::clamp(state.position_rad[j], a, b);
          }
          break;
        }
      }
      std::fill(want_on.begin(), want_on.end(), 1);
      if (k < k_move) {
        move->sample(t, ref);
      } else {
        // One row as `smc simulate` writes them: what was read now, and the goal and the torque
        // state written now.
        excitation->sample(te, ref);
        int lost = -1;
        for (int j = 0; j < n; ++j) {
          const auto js = static_cast<size_t>(j);
          want_on[js] = !plant::torque_off_at(o.torque_off, te, robot.arm.joints[js].name);
          if (want_on[js] && !torque_on[js]) blend.torque_on(j, te, state.position_rad[j]);
          goal[j] = ref.position_rad[j] = blend.goal(j, te, ref.position_rad[j]);
          pos[j] = state.position_rad[j];
          vel[j] = state.velocity_rad_s[j];
          duty[j] = state.duty[j];
          enable[j] = want_on[js] ? 1.0 : 0.0;
          // An interval's end: the servo drives to this goal, unless torque on would reset it.
          if (lost < 0 && want_on[js] && !torque_on[js] &&
              !servos.torque_on_keeps_position(j, state.position_rad[j]))
            lost = j;
        }
        if (lost >= 0) {
          summary.stop_reason = StopReason::kJointLimit;
          summary.stop_message = beyond_turn_why(lost, state.position_rad[lost]);
          break;
        }
        log.append(te, goal.data(), pos.data(), vel.data(), duty.data(), vin.data(), enable.data());
      }
      servos.write_goals(ref.position_rad);  // (RAM: written with torque off too [XM])
      for (int j = 0; j < n; ++j) {
        const auto js = static_cast<size_t>(j);
        if (want_on[js] != torque_on[js]) servos.set_torque(j, want_on[js] != 0);
        torque_on[js] = want_on[js];
      }
    }
    // Hold where the arm is (torque off after a hardware error, as the runtime does): the joints
    // with torque off caught first; one beyond its servo's turn keeps its torque off (on, the
    // servo would drive it a turn away), the others hold.
    const bool hardware = summary.stop_reason == StopReason::kHardwareError;
    if (!hardware) {
      servos.write_goals(state.position_rad);
      for (int j = 0; j < n; ++j) {
        if (torque_on[static_cast<size_t>(j)]) continue;
        if (servos.torque_on_keeps_position(j, raw[j])) {
          servos.set_torque(j, true);
        } else {
          const std::string why = beyond_turn_why(j, raw[j]);
          if (summary.stop_message.find(why) == std::string::npos)
            summary.stop_message += "; " + why;
        }
      }
    }
    const StopReport report = servos.stop(hardware);
    guard.release();
    summary.shutdown = report.describe();
    if (summary.stop_reason != StopReason::kCompleted)
      mark_cut_short(log, stop_reason_token(summary.stop_reason), summary.stop_message);
    return summary;
  } catch (const std::exception& e) {
    guard.switch_off();  // before anything else: the servos must not stay powered
    mark_cut_short(summary.log, "error", e.what());
    throw StoppedError(e.what(), guard.report(),
                       std::make_shared<const plant::ServoLog>(std::move(summary.log)));
  }
}

}  // namespace smc::deploy
