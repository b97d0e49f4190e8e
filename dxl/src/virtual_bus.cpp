#include "smc/dxl/virtual_bus.h"

#include <fmt/format.h>
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "smc/dxl/control_table.h"

namespace smc::dxl {

namespace xseries {
std::uint16_t model_number(const std::string& name) {
  if (name.rfind("XM430-W350", 0) == 0) return 1020;
  if (name.rfind("XM430-W210", 0) == 0) return 1030;
  if (name.rfind("XL430-W250", 0) == 0) return 1060;
  if (name.rfind("XL330-M288", 0) == 0) return 1200;
  if (name.rfind("XL330-M077", 0) == 0) return 1190;
  return 0;
}
}  // namespace xseries

using namespace xseries;

void VirtualBusOptions::validate() const {
  auto probability = [](double p, const char* f) {
    if (!(p >= 0.0 && p <= 1.0))
      throw std::invalid_argument(fmt::format("virtual bus: {} = {}, expected 0..1", f, p));
  };
  probability(drop_reply_probability, "drop_reply_probability");
  probability(corrupt_probability, "corrupt_probability");
  if (!(extra_latency_s >= 0.0 && extra_latency_s < 1.0)) {
    throw std::invalid_argument("virtual bus: extra_latency_s expected 0..1 s");
  }
  if (!(burst_latency_s >= 0.0 && burst_latency_s < 1.0)) {
    throw std::invalid_argument("virtual bus: burst_latency_s expected 0..1 s");
  }
  if (!(burst_from_s <= burst_to_s) || !(silent_from_s >= 0.0)) {
    throw std::invalid_argument("virtual bus: burst_from_s <= burst_to_s and silent_from_s >= 0");
  }
}

VirtualBus::VirtualBus(const plant::PlantModel& model, const VirtualBusOptions& options)
    : model_(&model), plant_(model), options_(options), rng_(options.seed) {
  options_.validate();
  const auto& robot = model.robot();
  if (options_.overload_joint >= robot.arm.dof()) {
    throw std::invalid_argument("virtual bus: overload_joint beyond the arm's joints");
  }
  if (options_.spike_joint >= robot.arm.dof() || !std::isfinite(options_.spike_rad) ||
      !(options_.spike_duration_s >= 0.0)) {
    throw std::invalid_argument("virtual bus: spike_joint beyond the arm's joints, or a bad spike");
  }
  if (options_.silent_joint >= robot.arm.dof()) {
    throw std::invalid_argument("virtual bus: silent_joint beyond the arm's joints");
  }
  for (int j = 0; j < robot.arm.dof(); ++j) {
    const plant::JointServo& js = robot.servos[j];
    Servo s;
    s.id = static_cast<std::uint8_t>(js.bus_id);
    s.joint = j;
    set(s, kModelNumber.address, kModelNumber.size, model_number(js.servo.model_name));
    set(s, kFirmwareVersion.address, 1, 52);
    set(s, kId.address, 1, s.id);
    set(s, kBaudRate.address, 1, 3);  // 1 Mbps
    set(s, kReturnDelayTime.address, 1, 0);
    set(s, kOperatingMode.address, 1, kPositionMode);
    set(s, kPwmLimit.address, 2, static_cast<std::uint32_t>(js.servo.firmware.pwm_limit_raw));
    set(s, kMaxPositionLimit.address, 4, 4095);  // factory values (e-manual, addresses 48/52)
    set(s, kMinPositionLimit.address, 4, 0);
    set(s, kShutdown.address, 1, 0x34);
    set(s, kStatusReturnLevel.address, 1, 2);
    set(s, kPositionPGain.address, 2, static_cast<std::uint32_t>(js.servo.firmware.p_gain_raw));
    set(s, kPositionIGain.address, 2, static_cast<std::uint32_t>(js.servo.firmware.i_gain_raw));
    set(s, kPositionDGain.address, 2, static_cast<std::uint32_t>(js.servo.firmware.d_gain_raw));
    set(s, kTorqueEnable.address, 1, 0);
    set(s, kPresentTemperature.address, 1, 40);
    servos_.push_back(s);
    plant_.set_torque_enabled(j, false);  // servos power up with torque off
  }
  advance_to(0.0);
}

VirtualBus::Servo* VirtualBus::find(std::uint8_t id) {
  for (Servo& s : servos_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

std::uint32_t VirtualBus::get(const Servo& s, std::uint16_t a, std::uint8_t size) const {
  std::uint32_t v = 0;
  for (int i = size - 1; i >= 0; --i) v = (v << 8) | s.table[a + static_cast<std::uint16_t>(i)];
  return v;
}

void VirtualBus::set(Servo& s, std::uint16_t a, std::uint8_t size, std::uint32_t v) {
  for (int i = 0; i < size; ++i)
    s.table[a + static_cast<std::uint16_t>(i)] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF);
}

double VirtualBus::return_delay_s(std::uint8_t id) const {
  for (const Servo& s : servos_) {
    if (s.id == id) return 2e-6 * s.table[kReturnDelayTime.address];
  }
  return 0.0;
}

void VirtualBus::advance_to(double t) {
  plant::JointVectord goal = plant_.goal_rad();
  for (Servo& s : servos_) {
    const plant::JointServo& js = model_->robot().servos[s.joint];
    const bool torque = s.table[kTorqueEnable.address] != 0;
    const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
    const auto ticks = static_cast<std::int32_t>(get(s, kGoalPosition.address, 4));
    if (torque) goal[s.joint] = js.rad_of(ticks - homing);
    plant_.set_torque_enabled(s.joint, torque);
  }
  plant_.set_goal_positions(goal);
  plant_.advance_to(t);
  const plant::Measurement& m = plant_.measurement();
  for (Servo& s : servos_) {
    const int j = s.joint;
    const plant::JointServo& js = model_->robot().servos[j];
    const plant::ServoModel& sm = js.servo;
    // The overload the options inject: latched, torque off, until a reboot.
    if (j == options_.overload_joint && plant_.time_s() >= options_.overload_at_s &&
        !(s.table[kHardwareErrorStatus.address] & kOverloadError)) {
      s.table[kHardwareErrorStatus.address] |= kOverloadError;
      s.table[kTorqueEnable.address] = 0;
      plant_.set_torque_enabled(j, false);
      options_.overload_joint = -1;  // once
    }
    // Bus watchdog: no instruction for watchdog × 20 ms with torque on → hold, and read −1.
    const std::uint8_t wd = s.table[kBusWatchdog.address];
    if (wd != 0 && wd != 0xFF && s.table[kTorqueEnable.address] &&
        plant_.time_s() - s.last_instruction_s > wd * 0.020) {
      s.table[kBusWatchdog.address] = 0xFF;
      const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
      set(s, kGoalPosition.address, 4,
          static_cast<std::uint32_t>(static_cast<std::int32_t>(js.ticks_of(m.position_rad[j])) +
                                     homing));
    }
    const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
    const double now = plant_.time_s();
    const double spike = j == options_.spike_joint && now >= options_.spike_at_s &&
                                 now < options_.spike_at_s + options_.spike_duration_s
                             ? options_.spike_rad
                             : 0.0;
    set(s, kPresentPosition.address, 4,
        static_cast<std::uint32_t>(
            static_cast<std::int32_t>(js.ticks_of(m.position_rad[j] + spike)) + homing));
    set(s, kPresentVelocity.address, 4,
        static_cast<std::uint32_t>(static_cast<std::int32_t>(
            std::lround(js.direction * m.velocity_rad_s[j] / sm.velocity_unit_rad_s))));
    set(s, kPresentPwm.address, 2,
        static_cast<std::uint32_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(
            std::lround(js.direction * m.duty[j] * plant::kPwmFullScaleRaw)))));
    set(s, kPresentInputVoltage.address, 2,
        static_cast<std::uint32_t>(std::lround(sm.supply_voltage_v * 10.0)));
    const double goal_error = std::abs(goal[j] - m.position_rad[j]);
    s.table[kMoving.address] = std::abs(m.velocity_rad_s[j]) > 0.05 || goal_error > 0.01 ? 1 : 0;
  }
}

Bytes VirtualBus::status(const Servo& s, std::uint8_t error, std::span<const std::uint8_t> params) {
  const bool alert = s.table[kHardwareErrorStatus.address] != 0;
  return encode_status(s.id, static_cast<std::uint8_t>(error | (alert ? kAlertBit : 0)), params);
}

void VirtualBus::deliver(Bytes packet, std::vector<Bytes>& out) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // A status packet is FF FF FD 00 ID ...: the silent servo's never leave it.
  if (options_.silent_joint >= 0 && plant_.time_s() >= options_.silent_from_s &&
      packet.size() > 4 &&
      packet[4] == model_->robot().servos[static_cast<size_t>(options_.silent_joint)].bus_id) {
    ++dropped_;
    return;
  }
  if (options_.drop_reply_probability > 0.0 && u(rng_) < options_.drop_reply_probability) {
    ++dropped_;
    return;
  }
  if (options_.corrupt_probability > 0.0 && u(rng_) < options_.corrupt_probability) {
    packet[packet.size() - 1] ^= 0x5A;
    ++corrupted_;
  }
  out.push_back(std::move(packet));
}

std::uint8_t VirtualBus::write(Servo& s, std::uint16_t address,
                               std::span<const std::uint8_t> data) {
  if (address + data.size() > kTableSize) return kDataRangeError;
  const bool torque = s.table[kTorqueEnable.address] != 0;
  // EEPROM items only with torque off; a latched hardware error refuses torque on.
  if (torque && address < kEepromEnd) return kAccessError;
  for (size_t i = 0; i < data.size(); ++i) {
    const auto a = static_cast<std::uint16_t>(address + i);
    if (a == kTorqueEnable.address && data[i] && s.table[kHardwareErrorStatus.address])
      return kResultFail;
    if (a == kHardwareErrorStatus.address ||
        (a >= kMoving.address && a < kPresentTemperature.address + 1) ||
        a == kModelNumber.address || a == kModelNumber.address + 1 ||
        a == kFirmwareVersion.address) {
      return kAccessError;  // read-only
    }
  }
  // (Writing 0 to the bus watchdog clears an expired one, as on the servo.)
  for (size_t i = 0; i < data.size(); ++i) s.table[address + i] = data[i];
  return kNoError;
}

std::vector<Bytes> VirtualBus::handle(const Packet& in) {
  std::vector<Bytes> out;
  const double now = plant_.time_s();
  const bool broadcast = in.id == kBroadcastId;
  auto touch = [&](Servo& s) { s.last_instruction_s = now; };
  switch (in.instruction) {
    case kPing: {
      for (Servo& s : servos_) {
        if (!broadcast && s.id != in.id) continue;
        touch(s);
        Bytes p;
        append_u16(p, static_cast<std::uint16_t>(get(s, kModelNumber.address, 2)));
        p.push_back(s.table[kFirmwareVersion.address]);
        deliver(status(s, kNoError, p), out);  // Ping answers even a broadcast
      }
      break;
    }
    case kRead: {
      Servo* s = find(in.id);
      if (!s || in.params.size() != 4) break;
      touch(*s);
      const std::uint16_t a = static_cast<std::uint16_t>(in.params[0] | (in.params[1] << 8));
      const std::uint16_t len = static_cast<std::uint16_t>(in.params[2] | (in.params[3] << 8));
      if (a + len > kTableSize) {
        deliver(status(*s, kDataRangeError, {}), out);
        break;
      }
      deliver(status(*s, kNoError, std::span<const std::uint8_t>(s->table.data() + a, len)), out);
      break;
    }
    case kWrite: {
      if (in.params.size() < 3) break;
      const std::uint16_t a = static_cast<std::uint16_t>(in.params[0] | (in.params[1] << 8));
      const std::span<const std::uint8_t> data(in.params.data() + 2, in.params.size() - 2);
      for (Servo& s : servos_) {
        if (!broadcast && s.id != in.id) continue;
        touch(s);
        const std::uint8_t err = write(s, a, data);
        if (!broadcast) deliver(status(s, err, {}), out);
      }
      break;
    }
    case kReboot: {
      Servo* s = find(in.id);
      if (!s) break;
      touch(*s);
      deliver(status(*s, kNoError, {}), out);  // answers, then restarts
      s->table[kHardwareErrorStatus.address] = 0;
      s->table[kTorqueEnable.address] = 0;
      s->table[kBusWatchdog.address] = 0;
      plant_.set_torque_enabled(s->joint, false);
      break;
    }
    case kSyncRead: {
      if (in.params.size() < 5) break;
      const std::uint16_t a = static_cast<std::uint16_t>(in.params[0] | (in.params[1] << 8));
      const std::uint16_t len = static_cast<std::uint16_t>(in.params[2] | (in.params[3] << 8));
      for (size_t k = 4; k < in.params.size(); ++k) {
        Servo* s = find(in.params[k]);
        if (!s) continue;
        touch(*s);
        if (a + len > kTableSize) {
          deliver(status(*s, kDataRangeError, {}), out);
        } else {
          deliver(status(*s, kNoError, std::span<const std::uint8_t>(s->table.data() + a, len)),
                  out);
        }
      }
      break;
    }
    case kSyncWrite: {
      if (in.params.size() < 4) break;
      const std::uint16_t a = static_cast<std::uint16_t>(in.params[0] | (in.params[1] << 8));
      const std::uint16_t len = static_cast<std::uint16_t>(in.params[2] | (in.params[3] << 8));
      if (len == 0) break;
      for (size_t k = 4; k + len < in.params.size() + 1; k += 1 + len) {
        Servo* s = find(in.params[k]);
        if (!s) continue;
        touch(*s);
        write(*s, a, std::span<const std::uint8_t>(in.params.data() + k + 1, len));  // no reply
      }
      break;
    }
    default: {
      Servo* s = find(in.id);
      if (s && !broadcast) deliver(status(*s, kInstructionError, {}), out);
    }
  }
  return out;
}

void VirtualBus::serve(int fd, const std::atomic<bool>& stop) {
  StreamParser parser;
  std::array<std::uint8_t, 512> buffer{};
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  while (!stop.load()) {
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, 1);
    if (r > 0 && (p.revents & POLLIN)) {
      const ssize_t n = ::read(fd, buffer.data(), buffer.size());
      if (n > 0) parser.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<size_t>(n)));
    }
    advance_to(wall());
    while (auto packet = parser.next()) {
      if (packet->is_status()) continue;  // our own echo cannot happen on a pty; ignore
      std::vector<Bytes> replies = handle(*packet);
      const double t = plant_.time_s();
      const double latency =
          options_.extra_latency_s +
          (t >= options_.burst_from_s && t < options_.burst_to_s ? options_.burst_latency_s : 0.0);
      if (!replies.empty() && latency > 0.0) {
        std::this_thread::sleep_for(std::chrono::duration<double>(latency));
      }
      for (const Bytes& reply : replies) {
        size_t done = 0;
        while (done < reply.size()) {
          const ssize_t w = ::write(fd, reply.data() + done, reply.size() - done);
          if (w > 0)
            done += static_cast<size_t>(w);
          else
            std::this_thread::sleep_for(std::chrono::microseconds(100));
        }
      }
    }
  }
}

}  // namespace smc::dxl
