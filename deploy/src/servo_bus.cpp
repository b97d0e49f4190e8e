#include "smc/deploy/servo_bus.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <stdexcept>

#include "smc/common/error.h"
#include "smc/dxl/control_table.h"
#include "smc/dxl/serial_port.h"

namespace smc::deploy {

namespace x = dxl::xseries;

void validate_port_options(const std::string& port, int baud) {
  if (port.empty()) throw InputError("--port", "", "no port");
  if (!dxl::SerialPort::supported_baud(baud)) {
    throw InputError(
        "--baud", "",
        fmt::format("{}, expected an X-series Baud Rate: {}", baud, dxl::xseries::kBaudRatesText));
  }
}
void check_baud_of_servos(const plant::RobotDescription& robot, int baud) {
  const auto index = dxl::xseries::baud_index_of(baud);
  if (!index) return;  // validate_port_options refuses it
  for (size_t j = 0; j < robot.servos.size(); ++j) {
    const std::string& model = robot.servos[j].servo.model_name;
    const std::uint8_t top = dxl::xseries::max_baud_index(model);
    if (*index > top) {
      throw InputError("--baud", "",
                       fmt::format("{}: the {} of joint {} (servo ID {}) has no such rate (its "
                                   "Baud Rate (8) goes up to {} bps)",
                                   baud, model, robot.arm.joints[j].name, robot.servos[j].bus_id,
                                   dxl::xseries::baud_of_index(top)));
    }
  }
}

// A write that is never acknowledged: besides power and wiring, the e-manual's Status Return
// Level (68) below 2 (at 1 a servo answers only PING and READ). The servo is not asked for it
// at set-up, so that a run's timing does not depend on one more transaction.
constexpr const char* kNoWriteAnswer =
    "no answer: check power and wiring, and that its Status Return Level (68) is 2, the "
    "factory's (at 1 a servo does not acknowledge writes)";

// Set-up transactions are retried: on a noisy line (the tests drop 10% of replies and corrupt
// 10% more) four attempts left a 0.2^4 chance per transaction, and a set-up has about 40.
constexpr int kAttempts = 8;

void add_calibration_metadata(plant::ServoLog& log, const plant::RobotDescription& robot) {
  for (int j = 0; j < robot.arm.dof(); ++j) {
    const std::string& name = robot.arm.joints[static_cast<size_t>(j)].name;
    const plant::JointServo& js = robot.servos[static_cast<size_t>(j)];
    log.metadata["zero_ticks." + name] = std::to_string(js.zero_ticks);
    log.metadata["direction." + name] = std::to_string(js.direction);
  }
}

ServoBus::ServoBus(const std::string& port, int baud, const plant::RobotDescription& robot)
    : ServoBus(std::make_unique<dxl::SerialPort>(port, baud), port, robot) {}

ServoBus::ServoBus(dxl::Transport& transport, const std::string& port,
                   const plant::RobotDescription& robot)
    : ServoBus(std::unique_ptr<dxl::SerialPort>(), port, robot, &transport) {}

ServoBus::ServoBus(std::unique_ptr<dxl::SerialPort> owned, const std::string& port,
                   const plant::RobotDescription& robot, dxl::Transport* transport)
    : robot_(robot),
      port_name_(port),
      owned_port_(std::move(owned)),
      port_(owned_port_ ? owned_port_.get() : transport),
      bus_(*port_) {
  baud_ = port_->baud();
  // An adapter that holds replies for its latency timer: the time-outs wait for it (the bus
  // budget refuses a period it does not leave room for).
  usb_latency_s_ = usb_latency_timer_s(port).value_or(0.0);
  bus_.set_reply_delays(508e-6, usb_latency_s_);
  loop_margin_s_ = bus_.margin_s();
  bus_.set_margin_s(kSetupMargin_s);
  for (int j = 0; j < robot.arm.dof(); ++j) {
    ids_.push_back(static_cast<std::uint8_t>(robot.servos[j].bus_id));
    names_.push_back(robot.arm.joints[j].name);
  }
  settings_.resize(ids_.size());
  replies_.resize(ids_.size());
  for (dxl::SyncReply& r : replies_) r.packet.params.reserve(64);
  goal_data_.reserve(4 * ids_.size());
}

std::optional<std::uint32_t> ServoBus::read_item(std::uint8_t id, x::Item item) {
  for (int a = 0; a < kAttempts; ++a) {
    if (auto r = bus_.read(id, item)) return r;
  }
  return std::nullopt;
}

std::optional<std::uint8_t> ServoBus::write_item(std::uint8_t id, x::Item item, std::uint32_t v) {
  std::optional<std::uint8_t> err;
  for (int a = 0; a < kAttempts && !err; ++a) err = bus_.write(id, item, v);
  return err;
}

void ServoBus::must_write(int j, x::Item item, std::uint32_t v, const char* what) {
  const auto err = write_item(ids_[j], item, v);
  if (!err || (*err & 0x7F) != 0) {
    throw std::runtime_error(fmt::format("servo ID {} (joint {}): cannot set {} ({})", ids_[j],
                                         names_[j], what,
                                         err ? dxl::error_name(*err) : kNoWriteAnswer));
  }
}

void ServoBus::check() {
  for (size_t j = 0; j < ids_.size(); ++j) {
    std::optional<dxl::Packet> reply;
    for (int a = 0; a < kAttempts && !reply; ++a) reply = bus_.ping(ids_[j]);
    if (!reply) {
      throw std::runtime_error(
          fmt::format("{}: servo ID {} (joint {}) does not answer a ping: check "
                      "power, wiring, ID and baud rate ({} bps)",
                      port_name_, ids_[j], names_[j], baud_));
    }
    const std::uint16_t model = static_cast<std::uint16_t>(
        reply->params.size() >= 2 ? reply->params[0] | (reply->params[1] << 8) : 0);
    const std::uint16_t expected = x::model_number(robot_.servos[j].servo.model_name);
    if (expected != 0 && model != expected) {
      throw std::runtime_error(
          fmt::format("servo ID {} (joint {}) is model {}, the robot file says {} ({})", ids_[j],
                      names_[j], model, robot_.servos[j].servo.model_name, expected));
    }
    const auto mode = read_item(ids_[j], x::kOperatingMode);
    if (!mode || (*mode != x::kPositionMode && *mode != x::kExtendedPositionMode)) {
      throw std::runtime_error(fmt::format(
          "servo ID {} (joint {}): Operating Mode (11) = {}, expected 3 (position control) or 4 "
          "(extended position); set it with torque off",
          ids_[j], names_[j], mode ? std::to_string(*mode) : "unreadable"));
    }
    ServoSettings& st = settings_[j];
    st.operating_mode = static_cast<int>(*mode);
    const auto unreadable = [&](const char* what) {
      return std::runtime_error(
          fmt::format("servo ID {} (joint {}): cannot read {}", ids_[j], names_[j], what));
    };
    const auto drive = read_item(ids_[j], x::kDriveMode);
    const auto delay = read_item(ids_[j], x::kReturnDelayTime);
    if (!drive) throw unreadable("Drive Mode (10)");
    if (!delay) throw unreadable("Return Delay Time (9)");
    st.drive_mode = static_cast<int>(*drive);
    st.return_delay_us = 2 * static_cast<int>(*delay);
    if (st.operating_mode == x::kPositionMode) {
      const auto lo = read_item(ids_[j], x::kMinPositionLimit);
      const auto hi = read_item(ids_[j], x::kMaxPositionLimit);
      if (!lo || !hi) throw unreadable("Min/Max Position Limit (52/48)");
      st.min_ticks = static_cast<std::int32_t>(*lo);
      st.max_ticks = static_cast<std::int32_t>(*hi);
      const auto homing = read_item(ids_[j], x::kHomingOffset);
      if (!homing) throw unreadable("Homing Offset (20)");
      st.homing_offset_ticks = static_cast<std::int32_t>(*homing);
    } else {  // extended position mode: the limits are not used (e-manual, Operating Mode)
      st.min_ticks = -plant::kMaxExtendedTicks;
      st.max_ticks = plant::kMaxExtendedTicks;
    }
    if (st.min_ticks > st.max_ticks) {
      throw std::runtime_error(fmt::format(
          "servo ID {} (joint {}): Min Position Limit (52) = {} above Max Position Limit (48) = {}",
          ids_[j], names_[j], st.min_ticks, st.max_ticks));
    }
  }
  // From now on the time-outs wait for the Return Delay Times the servos actually have.
  int longest_us = 0;
  for (const ServoSettings& st : settings_) longest_us = std::max(longest_us, st.return_delay_us);
  bus_.set_reply_delays(1e-6 * longest_us, usb_latency_s_);
}

BusBudget ServoBus::check_period_fits(double period_s, std::vector<std::string>& warnings) const {
  std::vector<int> delays;
  for (const ServoSettings& st : settings_) delays.push_back(st.return_delay_us);
  return deploy::check_period_fits(port_name_, baud_, delays, usb_latency_s_, period_s, warnings,
                                   fast_sync_read_);
}

void ServoBus::check_range(int j, double lowest_rad, double highest_rad) const {
  const plant::JointServo& js = robot_.servos[static_cast<size_t>(j)];
  const ServoSettings& st = settings_.at(static_cast<size_t>(j));
  const std::int64_t a = js.ticks_of(lowest_rad), b = js.ticks_of(highest_rad);
  const std::int64_t lo = std::min(a, b), hi = std::max(a, b);
  if (lo >= st.min_ticks && hi <= st.max_ticks) return;
  const std::string registers =
      st.operating_mode == x::kPositionMode
          ? fmt::format("Min/Max Position Limit (52/48) = {}..{} ticks in Operating Mode 3",
                        st.min_ticks, st.max_ticks)
          : fmt::format("±{} ticks in Operating Mode 4", plant::kMaxExtendedTicks);
  throw std::runtime_error(fmt::format(
      "servo ID {} (joint {}): the joint's {:.3f}..{:.3f} rad are ticks {}..{} (zero_ticks {}, "
      "direction {}), outside {}: calibrate the joint (smc calibrate, docs/robot-files.md), "
      "narrow its limits, or widen the servo's limits with torque off",
      ids_[static_cast<size_t>(j)], names_[static_cast<size_t>(j)], lowest_rad, highest_rad, lo, hi,
      js.zero_ticks, js.direction, registers));
}

bool ServoBus::torque_on_keeps_position(int j, double position_rad) const {
  const ServoSettings& st = settings_.at(static_cast<size_t>(j));
  if (st.operating_mode != x::kPositionMode) return true;
  const std::int64_t ticks = robot_.servos[static_cast<size_t>(j)].ticks_of(position_rad);
  return ticks >= st.homing_offset_ticks && ticks <= st.homing_offset_ticks + 4095;
}

std::pair<double, double> ServoBus::torque_on_range_rad(int j) const {
  const ServoSettings& st = settings_.at(static_cast<size_t>(j));
  std::int64_t lo = st.min_ticks, hi = st.max_ticks;
  if (st.operating_mode == x::kPositionMode) {
    lo = std::max(lo, st.homing_offset_ticks);
    hi = std::min(hi, st.homing_offset_ticks + 4095);
  }
  const plant::JointServo& js = robot_.servos[static_cast<size_t>(j)];
  const double a = js.rad_of(static_cast<double>(lo)), b = js.rad_of(static_cast<double>(hi));
  return {std::min(a, b), std::max(a, b)};
}

void ServoBus::set_torque(int joint, bool on) {
  must_write(joint, x::kTorqueEnable, on ? 1 : 0, on ? "torque on" : "torque off");
}

void ServoBus::configure() {
  for (size_t j = 0; j < ids_.size(); ++j) {
    const auto& fw = robot_.servos[j].servo.firmware;
    const int jj = static_cast<int>(j);
    must_write(jj, x::kTorqueEnable, 0, "torque off");
    must_write(jj, x::kPositionPGain, static_cast<std::uint32_t>(fw.p_gain_raw), "Position P Gain");
    must_write(jj, x::kPositionIGain, static_cast<std::uint32_t>(fw.i_gain_raw), "Position I Gain");
    must_write(jj, x::kPositionDGain, static_cast<std::uint32_t>(fw.d_gain_raw), "Position D Gain");
    must_write(jj, x::kBusWatchdog, 0, "bus watchdog reset");
  }
}

void ServoBus::start(const plant::JointVectord& hold, int watchdog_20ms) {
  watchdog_20ms_ = watchdog_20ms;
  watchdog_armed_.assign(ids_.size(), false);
  write_goals(hold);
  for (size_t j = 0; j < ids_.size(); ++j) {
    must_write(static_cast<int>(j), x::kTorqueEnable, 1, "torque on");
    if (watchdog_20ms > 0) {
      const auto err =
          write_item(ids_[j], x::kBusWatchdog, static_cast<std::uint32_t>(watchdog_20ms));
      watchdog_armed_[j] = err && (*err & 0x7F) == 0;
    }
  }
  bus_.set_margin_s(loop_margin_s_);  // from the first period on: the loop's time-outs
}

StopReport ServoBus::stop(bool torque_off) {
  StopReport report;
  report.torque_off = torque_off;
  report.watchdog_ms = 20 * watchdog_20ms_;
  const auto acknowledged = [](const std::optional<std::uint8_t>& err) {
    return err && (*err & 0x7F) == 0;
  };
  // Every servo is tried even when the port fails on one (a USB adapter can come back).
  for (size_t j = 0; j < ids_.size(); ++j) {
    const std::uint8_t id = ids_[j];
    StopReport::Servo& s = report.servos.emplace_back();
    s.id = id;
    s.watchdog_armed_acknowledged = j < watchdog_armed_.size() && watchdog_armed_[j];
    try {
      if (torque_off) s.torque_off_acknowledged = acknowledged(write_item(id, x::kTorqueEnable, 0));
      s.watchdog_disarmed_acknowledged = acknowledged(write_item(id, x::kBusWatchdog, 0));
    } catch (const std::exception& e) {
      if (report.port_error.empty()) report.port_error = e.what();
    }
  }
  return report;
}

bool StopReport::all_acknowledged() const {
  return std::all_of(servos.begin(), servos.end(), [&](const Servo& s) {
    return (s.torque_off_acknowledged || !torque_off) && s.watchdog_disarmed_acknowledged;
  });
}

std::string StopReport::describe() const {
  const auto list = [&](auto&& pick) {
    std::string ids;
    for (const Servo& s : servos) {
      if (pick(s)) ids += fmt::format("{}{}", ids.empty() ? "" : ", ", s.id);
    }
    return ids;
  };
  const std::string what = torque_off ? "torque off and watchdog disarmed" : "watchdog disarmed";
  if (all_acknowledged()) {
    return fmt::format("{}{}, acknowledged by servo ID {}", torque_off ? "" : "holding; ", what,
                       list([](const Servo&) { return true; }));
  }
  // A servo is off once torque off is acknowledged; otherwise it holds its last goal with
  // torque on, and only its own Bus Watchdog, if still armed, stops it [BW].
  const auto off = [&](const Servo& s) { return torque_off && s.torque_off_acknowledged; };
  const auto watched = [&](const Servo& s) { return !off(s) && !s.watchdog_disarmed_acknowledged; };
  const auto holding = [&](const Servo& s) { return !off(s) && s.watchdog_disarmed_acknowledged; };
  std::string text;
  if (!port_error.empty()) text = "the port failed (" + port_error + "); ";
  const std::string none = list([&](const Servo& s) {
    return !s.torque_off_acknowledged && !s.watchdog_disarmed_acknowledged;
  });
  if (none == list([](const Servo&) { return true; })) {
    text +=
        fmt::format("nothing the stop sent was acknowledged ({} not confirmed on any servo)", what);
  } else {
    if (torque_off) {
      const std::string yes = list([](const Servo& s) { return s.torque_off_acknowledged; });
      const std::string no = list([](const Servo& s) { return !s.torque_off_acknowledged; });
      text += fmt::format("torque off acknowledged by {}{}",
                          yes.empty() ? "no servo" : "servo ID " + yes,
                          no.empty() ? "" : "; not by servo ID " + no);
    } else {
      text += "holding (the goal was sent by Sync Write, which has no status)";
    }
    const std::string wd_no =
        list([](const Servo& s) { return !s.watchdog_disarmed_acknowledged; });
    if (!wd_no.empty())
      text += fmt::format("; watchdog disarm not acknowledged by servo ID {}", wd_no);
  }
  const auto armed = [&](const Servo& s) { return watched(s) && s.watchdog_armed_acknowledged; };
  const auto unarmed = [&](const Servo& s) { return watched(s) && !s.watchdog_armed_acknowledged; };
  if (const std::string ids = list(armed); !ids.empty()) {
    text += fmt::format(
        "; what stops servo ID {} is its own Bus Watchdog ({} ms, armed before the run): it "
        "halts where it is, torque still on, until its power is cut",
        ids, watchdog_ms);
  }
  if (const std::string ids = list(unarmed); !ids.empty()) {
    text += watchdog_ms > 0
                ? fmt::format(
                      "; servo ID {} did not acknowledge its Bus Watchdog ({} ms) before the "
                      "run either: nothing is known to stop it; cut its power",
                      ids, watchdog_ms)
                : fmt::format(
                      "; servo ID {} had no Bus Watchdog armed (--watchdog 0): it holds its last "
                      "goal with torque on: cut its power",
                      ids);
  }
  if (const std::string ids = list(holding); !ids.empty() && torque_off) {
    text += fmt::format(
        "; servo ID {} holds its last goal with torque on (watchdog disarmed): cut "
        "its power",
        ids);
  }
  return text;
}

void TorqueGuard::switch_off() noexcept {
  if (!servos_) return;
  ServoBus* servos = servos_;
  servos_ = nullptr;
  try {
    report_ = servos->stop(true).describe();
  } catch (...) {  // NOLINT(bugprone-empty-catch): allocation only; the first error is reported
  }
}

void ServoBus::read(State& s) {
  const int n = static_cast<int>(ids_.size());
  if (s.position_rad.size() != n) {
    s.position_rad = s.velocity_rad_s = s.duty = plant::JointVectord::Zero(n);
    s.missing.assign(n, 0);
  }
  if (fast_sync_read_) {
    bus_.fast_sync_read(x::kPresentPwm.address, 12, ids_, replies_);
  } else {
    bus_.sync_read(x::kPresentPwm.address, 12, ids_, replies_);
  }
  s.alert = false;
  for (int j = 0; j < n; ++j) {
    const dxl::SyncReply& reply = replies_[static_cast<size_t>(j)];
    const dxl::Packet* r = &reply.packet;
    if (!reply.received || r->params.size() != 12) {
      ++s.missing[j];
      continue;
    }
    s.missing[j] = 0;
    s.alert = s.alert || r->alert();
    const plant::JointServo& js = robot_.servos[j];
    const auto pwm = static_cast<std::int16_t>(r->params[0] | (r->params[1] << 8));
    s.duty[j] = js.direction * pwm / plant::kPwmFullScaleRaw;
    s.velocity_rad_s[j] = js.direction * dxl::read_i32(r->params, 4) * js.servo.velocity_unit_rad_s;
    s.position_rad[j] = js.rad_of(dxl::read_i32(r->params, 8));
  }
}

void ServoBus::write_goals(const plant::JointVectord& goal) {
  dxl::Bytes& data = goal_data_;
  data.clear();
  for (size_t j = 0; j < ids_.size(); ++j) {
    std::int64_t ticks = robot_.servos[j].ticks_of(goal[static_cast<int>(j)]);
    const ServoSettings& st = settings_[j];
    if (ticks < st.min_ticks || ticks > st.max_ticks) {
      ++clamped_goals_;
      ticks = std::clamp(ticks, st.min_ticks, st.max_ticks);
    }
    dxl::append_u32(data, static_cast<std::uint32_t>(static_cast<std::int32_t>(ticks)));
  }
  bus_.sync_write(x::kGoalPosition.address, 4, ids_, data);
}

std::string ServoBus::hardware_errors() {
  std::string which;
  for (const std::uint8_t id : ids_) {
    const auto e = read_item(id, x::kHardwareErrorStatus);
    if (e && *e)
      which += fmt::format("{}servo ID {}: hardware error status 0x{:02X}",
                           which.empty() ? "" : "; ", id, *e);
  }
  return which.empty() ? std::string("Alert bit set") : which;
}

}  // namespace smc::deploy
