#include "smc/dxl/virtual_bus.h"

#include <fmt/format.h>
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "smc/dxl/control_table.h"
#include "smc/dxl/line_timing.h"
#include "smc/dxl/serial_port.h"

// The rules below cite the ROBOTIS e-manual pages they come from (repository
// ROBOTIS-GIT/emanual, published at https://emanual.robotis.com/):
//   [P2]  docs/en/dxl/protocol2.md            (/docs/en/dxl/protocol2/)
//   [XM]  docs/en/dxl/x/xm430-w350.md         (/docs/en/dxl/x/xm430-w350/)
//   [XL]  docs/en/dxl/x/xl330-m288.md, docs/en/dxl/x/xl330-m077.md (the XL330's own table:
//         control_table.cpp; the rules below are the same pages' includes)
//   [BW]  _includes/en/dxl/control_table_buswatchdog.md        (XM430 page, Bus Watchdog)
//   [SRL] _includes/en/dxl/control_table_status_return_lv.md   (XM430 page, Status Return Level)
//   [GP]  _includes/en/dxl/control_table_goal_position_2.md    (XM430 page, Goal Position)
//   [IND] _includes/en/dxl/control_table_indirect_data.md      (XM430 page, Indirect Address)
//   [BR]  _includes/en/dxl/control_table_baudrate_2.md         (XM430 page, Baud Rate)
//   [FSR] Fast Sync Read (0x8A): the e-manual's protocol page as stored here has no section
//         for it; the layout follows ROBOTIS's own clients, which read its slots by position
//         and check the final CRC (DynamixelSDK c++/src/dynamixel_sdk/group_fast_sync_read.cpp,
//         Dynamixel2Arduino's fast_parse_dxl2_0_packet): docs/deploy.md, "Fast Sync Read".

namespace smc::dxl {

using namespace xseries;

namespace {

const char* instruction_name(std::uint8_t i) {
  switch (i) {
    case kPing:
      return "ping";
    case kRead:
      return "read";
    case kWrite:
      return "write";
    case kRegWrite:
      return "reg_write";
    case kAction:
      return "action";
    case kFactoryReset:
      return "factory_reset";
    case kReboot:
      return "reboot";
    case kClear:
      return "clear";
    case kSyncRead:
      return "sync_read";
    case kSyncWrite:
      return "sync_write";
    case kFastSyncRead:
      return "fast_sync_read";
    case kBulkRead:
      return "bulk_read";
    case kBulkWrite:
      return "bulk_write";
    default:
      return "unknown";
  }
}

bool is_goal_item(std::uint16_t address) {
  return address == kGoalPwm.address || address == kGoalCurrent.address ||
         address == kGoalVelocity.address || address == kGoalPosition.address;
}

std::uint16_t u16_at(std::span<const std::uint8_t> p, size_t k) {
  return static_cast<std::uint16_t>(p[k] | (p[k + 1] << 8));
}

}  // namespace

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
  if (!baud_index_of(baud)) {
    throw std::invalid_argument(fmt::format(
        "virtual bus: baud = {}, expected an X-series speed (9600, 57600, 115200, 1000000, "
        "2000000, 3000000, 4000000, 4500000)",
        baud));
  }
  if (return_delay_us < 0 || return_delay_us > 508 || return_delay_us % 2 != 0) {
    throw std::invalid_argument(fmt::format(
        "virtual bus: return_delay_us = {}, expected an even number 0..508 (2 µs units)",
        return_delay_us));
  }
  if (!(usb_latency_s >= 0.0 && usb_latency_s < 1.0)) {
    throw std::invalid_argument("virtual bus: usb_latency_s expected 0..1 s");
  }
}

VirtualBus::VirtualBus(const plant::PlantModel& model, const VirtualBusOptions& options)
    : model_(model.robot(),
             [&model] {
               plant::PlantOptions o = model.options();
               o.end_stops = true;
               o.bus_latency_s = 0.0;
               return o;
             }()),
      plant_(model_),
      options_(options),
      rng_(options.seed) {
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
  if (!options_.initial_position_rad.empty()) {
    const int n = robot.arm.dof();
    if (static_cast<int>(options_.initial_position_rad.size()) != n) {
      throw std::invalid_argument(
          fmt::format("virtual bus: initial_position_rad has {} values for {} joints",
                      options_.initial_position_rad.size(), n));
    }
    plant::JointVectord q0(n);
    for (int j = 0; j < n; ++j) {
      const auto& jt = robot.arm.joints[static_cast<size_t>(j)];
      q0[j] = options_.initial_position_rad[static_cast<size_t>(j)];
      if (!(q0[j] >= jt.lower_rad && q0[j] <= jt.upper_rad)) {
        throw std::invalid_argument(fmt::format(
            "virtual bus: initial_position_rad[{}] = {} rad is outside joint {}'s limits "
            "{}..{} rad (its end stops)",
            j, q0[j], jt.name, jt.lower_rad, jt.upper_rad));
      }
    }
    plant_.reset(q0, plant::JointVectord::Zero(n));
  }
  stats_.refused_goal_writes.assign(static_cast<size_t>(robot.arm.dof()), 0);
  for (int j = 0; j < robot.arm.dof(); ++j) {
    const plant::JointServo& js = robot.servos[j];
    Servo s;
    s.joint = j;
    s.model = &model_table(js.servo.model_name);
    factory_reset(s, kResetAll);  // the e-manual's Initial Value column [XM] [XL]
    // ... then what a user configured (EEPROM) before this run: ID, speed, return delay, and
    // the PWM Limit of the robot file; the robot file's position gains (RAM) stand for what
    // the runtime writes at start-up (the plant runs them whatever the table says).
    const std::uint16_t model_no = model_number(js.servo.model_name);
    set(s, kModelNumber.address, 2, model_no != 0 ? model_no : 1020);
    s.id = static_cast<std::uint8_t>(js.bus_id);
    set(s, kId.address, 1, s.id);
    set(s, kBaudRate.address, 1, *baud_index_of(options_.baud));
    set(s, kReturnDelayTime.address, 1, static_cast<std::uint32_t>(options_.return_delay_us / 2));
    set(s, kPwmLimit.address, 2, static_cast<std::uint32_t>(js.servo.firmware.pwm_limit_raw));
    reset_for_mode(s);  // Goal PWM at that PWM Limit
    set(s, kPositionPGain.address, 2, static_cast<std::uint32_t>(js.servo.firmware.p_gain_raw));
    set(s, kPositionIGain.address, 2, static_cast<std::uint32_t>(js.servo.firmware.i_gain_raw));
    set(s, kPositionDGain.address, 2, static_cast<std::uint32_t>(js.servo.firmware.d_gain_raw));
    servos_.push_back(s);
    plant_.set_torque_enabled(j, false);  // servos power up with torque off
  }
  advance_to(0.0);
  // At power-up Goal Position is the present position (the servo holds where it is).
  for (Servo& s : servos_) set(s, kGoalPosition.address, 4, get(s, kPresentPosition.address, 4));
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

// Factory Reset [P2 "Factory Reset"]: the whole table back to the Initial Value column of the
// servo's model [XM] [XL], but the ID (option 0x01) or the ID and the Baud Rate (0x02) kept.
void VirtualBus::factory_reset(Servo& s, std::uint8_t option) {
  const std::uint8_t id = s.table[kId.address], baud = s.table[kBaudRate.address];
  const std::uint16_t model_no = static_cast<std::uint16_t>(get(s, kModelNumber.address, 2));
  s.table.fill(0);
  for (const ItemInfo& i : s.model->items)
    set(s, i.address, i.size, static_cast<std::uint32_t>(i.factory));
  if (model_no != 0) set(s, kModelNumber.address, 2, model_no);
  reset_ram(s);
  if (option == kResetAllButId || option == kResetAllButIdAndBaud) s.table[kId.address] = id;
  if (option == kResetAllButIdAndBaud) s.table[kBaudRate.address] = baud;
  s.id = s.table[kId.address];
}

// What an Operating Mode change resets [XM control_table_opmode_six_2]: Profile Velocity and
// Acceleration to 0, Goal PWM and Goal Current to PWM Limit and Current Limit (the power-up
// values too: the e-manual's Initial Value column leaves them "-").
void VirtualBus::reset_for_mode(Servo& s) {
  set(s, kProfileVelocity.address, 4, 0);
  set(s, kProfileAcceleration.address, 4, 0);
  set(s, kGoalPwm.address, 2, get(s, kPwmLimit.address, 2));
  set(s, kGoalCurrent.address, 2, get(s, kCurrentLimit.address, 2));
}

// Reboot: RAM (64 .. the table's end) back to its Initial Value [XM] [XL], EEPROM kept; the
// goal is where the arm is (the servo restarts holding still); a latched hardware error is
// cleared.
void VirtualBus::reset_ram(Servo& s) {
  for (const ItemInfo& i : s.model->items) {
    if (i.address >= kEepromEnd) set(s, i.address, i.size, static_cast<std::uint32_t>(i.factory));
  }
  for (const IndirectBlock& b : s.model->indirect) {
    for (int n = 0; n < b.count; ++n)
      set(s, static_cast<std::uint16_t>(b.address + 2 * n), 2,
          static_cast<std::uint32_t>(b.data + n));
  }
  reset_for_mode(s);
  s.registered.clear();
  s.turn_offset_ticks = 0;
  {
    const plant::JointServo& js = model_.robot().servos[static_cast<size_t>(s.joint)];
    const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
    const auto present =
        static_cast<std::int32_t>(js.ticks_of(plant_.measurement().position_rad[s.joint]) + homing);
    set(s, kGoalPosition.address, 4, static_cast<std::uint32_t>(present));
    set(s, kPresentPosition.address, 4, static_cast<std::uint32_t>(present));
  }
}

void VirtualBus::advance_to(double t) {
  plant::JointVectord goal = plant_.goal_rad();
  for (Servo& s : servos_) {
    const plant::JointServo& js = model_.robot().servos[s.joint];
    const bool torque = s.table[kTorqueEnable.address] != 0;
    const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
    const auto ticks = static_cast<std::int32_t>(get(s, kGoalPosition.address, 4));
    if (torque)
      goal[s.joint] = js.rad_of(static_cast<std::int32_t>(ticks - homing + s.turn_offset_ticks));
    plant_.set_torque_enabled(s.joint, torque);
  }
  const double dt = std::max(0.0, t - plant_.time_s());
  plant_.set_goal_positions(goal);
  plant_.advance_to(t);
  const plant::Measurement& m = plant_.measurement();
  for (Servo& s : servos_) {
    const int j = s.joint;
    const plant::JointServo& js = model_.robot().servos[j];
    const plant::ServoModel& sm = js.servo;
    // The overload the options inject: latched, torque off, until a reboot.
    if (j == options_.overload_joint && plant_.time_s() >= options_.overload_at_s &&
        !(s.table[kHardwareErrorStatus.address] & kOverloadError)) {
      s.table[kHardwareErrorStatus.address] |= kOverloadError;
      s.table[kTorqueEnable.address] = 0;
      plant_.set_torque_enabled(j, false);
      options_.overload_joint = -1;  // once
    }
    const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
    const auto present_ticks = [&](double q) {
      return static_cast<std::int32_t>(js.ticks_of(q) + homing - s.turn_offset_ticks);
    };
    // Bus Watchdog [BW]: no instruction for watchdog × 20 ms with torque on → the servo
    // stops (goal = where it is), Bus Watchdog reads −1 and the goals refuse writes (write()).
    const std::uint8_t wd = s.table[kBusWatchdog.address];
    if (wd != 0 && wd != 0xFF && s.table[kTorqueEnable.address] &&
        plant_.time_s() - s.last_instruction_s > wd * 0.020) {
      s.table[kBusWatchdog.address] = 0xFF;
      set(s, kGoalPosition.address, 4,
          static_cast<std::uint32_t>(present_ticks(m.position_rad[j])));
    }
    const double now = plant_.time_s();
    const double spike = j == options_.spike_joint && now >= options_.spike_at_s &&
                                 now < options_.spike_at_s + options_.spike_duration_s
                             ? options_.spike_rad
                             : 0.0;
    set(s, kPresentPosition.address, 4,
        static_cast<std::uint32_t>(present_ticks(m.position_rad[j] + spike)));
    set(s, kPresentVelocity.address, 4,
        static_cast<std::uint32_t>(static_cast<std::int32_t>(
            std::lround(js.direction * m.velocity_rad_s[j] / sm.velocity_unit_rad_s))));
    set(s, kPresentPwm.address, 2,
        static_cast<std::uint32_t>(static_cast<std::uint16_t>(static_cast<std::int16_t>(
            std::lround(js.direction * m.duty[j] * plant::kPwmFullScaleRaw)))));
    // Present Current (126): the winding current of the DC motor model, i = (duty·V_in −
    // k_t·ω)/R (k_t and ω joint side, so k_t·ω is the back-EMF), in the model's unit: about
    // 2.69 mA for the XM430-W350 [XM "Current Limit"/"Goal Current"], about 1 mA for the XL330
    // [XL "Current Limit"]; signed by the joint's direction. (The XL330 pages note that it
    // measures the current at its power input, not the motor's phase current; not modelled.)
    const double current_a = (m.duty[j] * sm.supply_voltage_v -
                              sm.motor.torque_constant_nm_per_a * m.velocity_rad_s[j]) /
                             sm.motor.resistance_ohm;
    const double current_raw =
        std::clamp(js.direction * current_a / s.model->current_unit_a, -32768.0, 32767.0);
    set(s, kPresentCurrent.address, 2,
        static_cast<std::uint32_t>(
            static_cast<std::uint16_t>(static_cast<std::int16_t>(std::lround(current_raw)))));
    // Present Input Voltage (144, 0.1 V): the robot file's supply, constant (no sag modelled).
    set(s, kPresentInputVoltage.address, 2,
        static_cast<std::uint32_t>(std::lround(sm.supply_voltage_v * 10.0)));
    // Present Temperature (146, °C): a first-order thermal model of the winding, not from the
    // e-manual (which gives no thermal constants): T' = (T_ambient + R_th i² R − T) / τ with
    // T_ambient 25 °C, R_th 5 K/W, τ 300 s — illustrative values for a 430-size servo.
    constexpr double kAmbientC = 25.0, kThermalResistanceKPerW = 5.0, kThermalTauS = 300.0;
    const double target_c =
        kAmbientC + kThermalResistanceKPerW * current_a * current_a * sm.motor.resistance_ohm;
    s.temperature_c += (target_c - s.temperature_c) * (1.0 - std::exp(-dt / kThermalTauS));
    s.table[kPresentTemperature.address] =
        static_cast<std::uint8_t>(std::clamp(std::lround(s.temperature_c), 0L, 255L));
    // Realtime Tick (120): milliseconds, 0 ~ 32,767, wrapping.
    set(s, kRealtimeTick.address, 2,
        static_cast<std::uint32_t>(static_cast<long>(std::floor(now * 1000.0)) % 32768));
    const double goal_error = std::abs(goal[j] - m.position_rad[j]);
    s.table[kMoving.address] = std::abs(m.velocity_rad_s[j]) > 0.05 || goal_error > 0.01 ? 1 : 0;
  }
}

std::uint8_t VirtualBus::status_return_level(const Servo& s) const {
  return s.table[kStatusReturnLevel.address];
}

bool VirtualBus::hears(const Servo& s) {
  // A servo at another speed sees noise: no packet, no answer [BR].
  if (line_baud_ != 0 && baud_of_index(s.table[kBaudRate.address]) != line_baud_) {
    ++stats_.baud_mismatches;
    return false;
  }
  return true;
}

void VirtualBus::count_error(std::uint8_t error) {
  if ((error & 0x7F) != 0) ++stats_.errors_by_kind[error_name(error)];
}

// A status packet, if Status Return Level lets it out [SRL]: 0 answers Ping only, 1 Ping and
// Read (Sync Read and Bulk Read are reads too: the e-manual is silent on them, and answering
// them is what makes a level-1 bus usable), 2 every instruction. A write that changes the
// level is answered (or not) by the new one: the e-manual is silent, and silence is what a
// client must be ready for. Then fault injection.
bool VirtualBus::lets_out(const Servo& s, std::uint8_t instruction) {
  const std::uint8_t level = status_return_level(s);
  const bool is_read = instruction == kRead || instruction == kSyncRead ||
                       instruction == kBulkRead || instruction == kFastSyncRead;
  if (instruction != kPing && (level == 0 || (level == 1 && !is_read))) {
    ++stats_.status_suppressed;
    return false;
  }
  if (s.joint == options_.silent_joint && plant_.time_s() >= options_.silent_from_s) {
    ++stats_.replies_dropped;
    return false;
  }
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (options_.drop_reply_probability > 0.0 && u(rng_) < options_.drop_reply_probability) {
    ++stats_.replies_dropped;
    return false;
  }
  return true;
}

std::uint8_t VirtualBus::alert_bit(const Servo& s) const {
  return s.table[kHardwareErrorStatus.address] != 0 ? kAlertBit : 0;
}

void VirtualBus::corrupt_maybe(Bytes& packet) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (options_.corrupt_probability > 0.0 && u(rng_) < options_.corrupt_probability) {
    packet[packet.size() - 1] ^= 0x5A;
    ++stats_.replies_corrupted;
  }
}

void VirtualBus::answer(Servo& s, std::uint8_t instruction, std::uint8_t error,
                        std::span<const std::uint8_t> params, std::vector<Reply>& out) {
  if (!lets_out(s, instruction)) return;
  Bytes packet = encode_status(s.id, static_cast<std::uint8_t>(error | alert_bit(s)), params);
  corrupt_maybe(packet);
  out.push_back(Reply{std::move(packet), s.table[kReturnDelayTime.address]});
}

bool VirtualBus::read(const Servo& s, std::uint16_t address, std::uint16_t length,
                      Bytes& out) const {
  out.clear();
  // (A read past the table's last address, 661 (XM430) or 227 (XL330): Data Range Error — the
  // e-manual is silent on reads that overrun the table; reserved bytes inside it read 0, as
  // Dynamixel Wizard's whole-table reads show.)
  const std::uint16_t size = s.model->size;
  if (length == 0 || address + length > size) return false;
  for (std::uint16_t a = address; a < address + length; ++a) {
    std::uint16_t target = indirect_target(s, a);
    if (target >= size) target = a;
    out.push_back(s.table[target]);
  }
  return true;
}

// The byte Indirect Data n at `a` stands for: the address Indirect Address n holds [IND]; `a`
// itself for any other address.
std::uint16_t VirtualBus::indirect_target(const Servo& s, std::uint16_t a) const {
  for (const IndirectBlock& b : s.model->indirect) {
    if (a >= b.data && a < b.data + b.count) {
      const auto n = static_cast<std::uint16_t>(a - b.data);
      return static_cast<std::uint16_t>(get(s, static_cast<std::uint16_t>(b.address + 2 * n), 2));
    }
  }
  return a;
}

// A write of `data` at `address`, all or nothing: the error code of the status packet [P2
// "Error"]. Indirect Data n writes the byte Indirect Address n names, with that item's size,
// range and access [IND]. In order: an undefined address or a read-only item, or EEPROM with
// torque on → Access Error (0x07); a write that does not cover whole items → Data Length Error
// (0x05); a value outside the item's range → Data Range Error (0x04) (and a goal while the Bus
// Watchdog has expired [BW]); a goal outside its limit item (Goal Position outside Min/Max
// Position Limit in Operating Mode 3 [GP], Goal PWM/Current/Velocity beyond PWM/Current/
// Velocity Limit) → Data Limit Error (0x06). The e-manual does not say which error wins when
// several apply; this order is the one it lists Access Error's causes in.
std::uint8_t VirtualBus::write(Servo& s, std::uint16_t address,
                               std::span<const std::uint8_t> data) {
  const std::uint16_t size = s.model->size;
  if (data.empty() || address + data.size() > size) return kAccessError;
  // Where each byte goes.
  std::vector<std::uint16_t>& target = write_targets_;
  target.resize(data.size());
  for (size_t i = 0; i < data.size(); ++i) {
    const auto a = static_cast<std::uint16_t>(address + i);
    target[i] = indirect_target(s, a);
    if (target[i] != a && (target[i] < kEepromEnd || target[i] >= size)) return kAccessError;
  }
  const bool torque = s.table[kTorqueEnable.address] != 0;
  // The items touched, each with its new value assembled from the bytes written to it.
  std::vector<TouchedItem>& touched = write_items_;
  touched.resize(data.size());
  size_t n_touched = 0;
  for (size_t i = 0; i < data.size(); ++i) {
    const auto item = item_at(*s.model, target[i]);
    if (!item) return kAccessError;  // not defined [P2 "Access Error"]
    if (item->access == Access::kRead) return kAccessError;
    if (item->address < kEepromEnd && torque) return kAccessError;  // ROM lock [XM]
    TouchedItem* t = nullptr;
    for (size_t k = 0; k < n_touched; ++k) {
      if (touched[k].item.address == item->address) t = &touched[k];
    }
    if (!t) {
      t = &touched[n_touched++];
      *t = TouchedItem{};
      t->item = *item;
    }
    const int byte = target[i] - item->address;
    t->bytes[static_cast<size_t>(byte)] = data[i];
    t->seen = static_cast<std::uint8_t>(t->seen | (1 << byte));
  }
  const std::uint8_t mode = s.table[kOperatingMode.address];
  for (size_t k = 0; k < n_touched; ++k) {
    const TouchedItem& t = touched[k];
    if (t.seen != (1 << t.item.size) - 1) return kDataLengthError;  // part of an item [P2]
    std::uint32_t raw = 0;
    for (int b = t.item.size - 1; b >= 0; --b) raw = (raw << 8) | t.bytes[static_cast<size_t>(b)];
    std::int64_t v = raw;
    if (t.item.is_signed) {
      if (t.item.size == 2) v = static_cast<std::int16_t>(raw);
      if (t.item.size == 4) v = static_cast<std::int32_t>(raw);
    }
    const std::uint16_t a = t.item.address;
    if (a == kTorqueEnable.address && v == 1 && s.table[kHardwareErrorStatus.address])
      return kResultFail;  // torque cannot come on while a hardware error is latched
    if (v < t.item.min || v > t.item.max) return kDataRangeError;
    // Items whose e-manual lists separate values (Operating Mode (11): 0, 1, 3, 4, 5, 16 [XM]
    // [XL]; the XL330's Protocol Type (13): 2, 20, 21, 22 [XL]): the others are refused.
    if (t.item.values != 0 && (v < 0 || v > 31 || !((t.item.values >> v) & 1u)))
      return kDataRangeError;
    if (is_goal_item(a) && s.table[kBusWatchdog.address] == 0xFF) return kDataRangeError;  // [BW]
    auto limit = [&](Item item) {
      return static_cast<std::int64_t>(static_cast<std::int32_t>(get(s, item.address, item.size)));
    };
    if (a == kGoalPosition.address) {
      if (mode == kPositionMode && (v < limit(kMinPositionLimit) || v > limit(kMaxPositionLimit)))
        return kDataLimitError;
      // Extended (4) and current-based (5) position: −1,048,575 ~ 1,048,575 [GP], the item's
      // Data Range above.
    }
    if (a == kGoalPwm.address && std::abs(v) > limit(kPwmLimit)) return kDataLimitError;
    if (a == kGoalCurrent.address && std::abs(v) > limit(kCurrentLimit)) return kDataLimitError;
    if (a == kGoalVelocity.address && std::abs(v) > limit(kVelocityLimit)) return kDataLimitError;
  }
  const std::uint8_t mode_before = s.table[kOperatingMode.address];
  const bool torque_before = torque;
  for (size_t i = 0; i < data.size(); ++i) s.table[target[i]] = data[i];
  if (s.table[kOperatingMode.address] != mode_before) reset_for_mode(s);
  // Torque on in Position Control Mode resets Present Position into one turn, Homing Offset +
  // 0..4,095 [XM "Present Position"]; the goal register keeps its ticks, so a servo that was
  // beyond that turn drives the arm a turn away.
  if (!torque_before && s.table[kTorqueEnable.address] && mode == kPositionMode) {
    const auto homing = static_cast<std::int32_t>(get(s, kHomingOffset.address, 4));
    const auto present = static_cast<std::int32_t>(get(s, kPresentPosition.address, 4));
    const auto turns = static_cast<std::int64_t>(std::floor((present - homing) / 4096.0));
    s.turn_offset_ticks += turns * 4096;
    set(s, kPresentPosition.address, 4, static_cast<std::uint32_t>(present - turns * 4096));
  }
  // An ID change takes effect at once: the servo answers on the new ID from the next packet.
  s.id = s.table[kId.address];
  return kNoError;
}

std::vector<Bytes> VirtualBus::handle(const Packet& in) {
  std::vector<Bytes> out;
  for (Reply& r : handle_timed(in)) out.push_back(std::move(r.bytes));
  return out;
}

std::vector<VirtualBus::Reply> VirtualBus::handle_timed(const Packet& in) {
  std::vector<Reply> out;
  const double now = plant_.time_s();
  const bool broadcast = in.id == kBroadcastId;
  ++stats_.packets_by_instruction[instruction_name(in.instruction)];
  auto touch = [&](Servo& s) { s.last_instruction_s = now; };
  // The servo `id` names, if it is on the bus and at the line's speed.
  auto addressed = [&](std::uint8_t id) -> Servo* {
    Servo* s = find(id);
    if (!s || !hears(*s)) return nullptr;
    touch(*s);
    return s;
  };
  // A write to one servo, counted: refused goals per joint, errors per kind.
  auto write_counted = [&](Servo& s, std::uint16_t a, std::span<const std::uint8_t> data) {
    const std::uint8_t err = write(s, a, data);
    count_error(err);
    auto overlaps = [&](Item item) {
      return a < item.address + item.size && a + data.size() > item.address;
    };
    if (err != kNoError && (overlaps(kGoalPwm) || overlaps(kGoalCurrent) ||
                            overlaps(kGoalVelocity) || overlaps(kGoalPosition)))
      ++stats_.refused_goal_writes[static_cast<size_t>(s.joint)];
    return err;
  };
  switch (in.instruction) {
    case kPing: {
      // Ping answers whatever the Status Return Level, and even a broadcast [P2 "Ping"].
      for (Servo& s : servos_) {
        if (!broadcast && s.id != in.id) continue;
        if (!hears(s)) continue;
        touch(s);
        Bytes p;
        append_u16(p, static_cast<std::uint16_t>(get(s, kModelNumber.address, 2)));
        p.push_back(s.table[kFirmwareVersion.address]);
        answer(s, kPing, kNoError, p, out);
      }
      break;
    }
    case kRead: {
      Servo* s = addressed(in.id);
      if (!s) break;
      if (in.params.size() != 4) {  // (malformed: the e-manual is silent; refused)
        count_error(kInstructionError);
        answer(*s, kRead, kInstructionError, {}, out);
        break;
      }
      Bytes data;
      if (!read(*s, u16_at(in.params, 0), u16_at(in.params, 2), data)) {
        count_error(kDataRangeError);
        answer(*s, kRead, kDataRangeError, {}, out);
        break;
      }
      answer(*s, kRead, kNoError, data, out);
      break;
    }
    case kWrite:
    case kRegWrite: {
      if (in.params.size() < 3) break;
      const std::uint16_t a = u16_at(in.params, 0);
      const std::span<const std::uint8_t> data(in.params.data() + 2, in.params.size() - 2);
      for (Servo& s : servos_) {
        if (!broadcast && s.id != in.id) continue;
        if (!hears(s)) continue;
        touch(s);
        const std::uint8_t id_before = s.id;
        std::uint8_t err = kNoError;
        if (in.instruction == kWrite) {
          err = write_counted(s, a, data);
        } else {
          // Reg Write [P2 "Reg Write"]: held, Registered Instruction = 1; checked at Action.
          s.registered.assign(in.params.begin(), in.params.end());
          s.table[kRegisteredInstruction.address] = 1;
        }
        if (broadcast) continue;  // no status to a broadcast Write [P2 "Packet ID"]
        // (The status of an ID change: the e-manual does not say which ID it carries; the one
        // the client addressed is the one it waits for.)
        const std::uint8_t id_after = s.id;
        s.id = id_before;
        answer(s, in.instruction, err, {}, out);
        s.id = id_after;
      }
      break;
    }
    case kAction: {
      for (Servo& s : servos_) {
        if (!broadcast && s.id != in.id) continue;
        if (!hears(s)) continue;
        touch(s);
        std::uint8_t err = kInstructionError;  // Action without Reg Write [P2 "Error"]
        if (s.registered.size() >= 3) {
          const Bytes reg = std::move(s.registered);
          s.registered.clear();
          s.table[kRegisteredInstruction.address] = 0;
          err = write_counted(s, u16_at(reg, 0),
                              std::span<const std::uint8_t>(reg.data() + 2, reg.size() - 2));
        } else {
          count_error(err);
        }
        if (!broadcast) answer(s, kAction, err, {}, out);
      }
      break;
    }
    case kFactoryReset: {
      const std::uint8_t option = in.params.size() == 1 ? in.params[0] : 0;
      // A broadcast Reset All is not executed (X-series firmware 42+) [P2 "Factory Reset"].
      if (broadcast && option == kResetAll) break;
      for (Servo& s : servos_) {
        if (!broadcast && s.id != in.id) continue;
        if (!hears(s)) continue;
        touch(s);
        std::uint8_t err = kNoError;
        if (option != kResetAll && option != kResetAllButId && option != kResetAllButIdAndBaud)
          err = kDataRangeError;
        // Torque on: the e-manual is silent; a reset rewrites EEPROM, which is locked while
        // torque is on, so it is refused as a write to EEPROM would be (Access Error).
        else if (s.table[kTorqueEnable.address])
          err = kAccessError;
        count_error(err);
        if (!broadcast) answer(s, kFactoryReset, err, {}, out);  // answers, then resets
        if (err == kNoError) {
          factory_reset(s, option);
          plant_.set_torque_enabled(s.joint, false);
        }
      }
      break;
    }
    case kReboot: {
      Servo* s = addressed(in.id);
      if (!s) break;
      answer(*s, kReboot, kNoError, {}, out);  // answers, then restarts
      reset_ram(*s);
      plant_.set_torque_enabled(s->joint, false);
      break;
    }
    case kClear: {
      // Clear [P2 "Clear"]: P1 0x01 and the fixed 44 58 4C 22 bring Present Position back
      // within one turn (0 ~ 4,095); only when the servo is still (Result Fail otherwise).
      Servo* s = addressed(in.id);
      if (!s) break;
      const Bytes fixed{0x01, 0x44, 0x58, 0x4C, 0x22};
      std::uint8_t err = kNoError;
      if (in.params != fixed) {
        err = kDataRangeError;  // reserved options (the e-manual names no error for them)
      } else if (s->table[kMoving.address]) {
        err = kResultFail;
      } else {
        const auto present = static_cast<std::int32_t>(get(*s, kPresentPosition.address, 4));
        const std::int64_t turns = static_cast<std::int64_t>(std::floor(present / 4096.0));
        s->turn_offset_ticks += turns * 4096;
        set(*s, kPresentPosition.address, 4, static_cast<std::uint32_t>(present - turns * 4096));
        const auto goal = static_cast<std::int32_t>(get(*s, kGoalPosition.address, 4));
        set(*s, kGoalPosition.address, 4, static_cast<std::uint32_t>(goal - turns * 4096));
      }
      count_error(err);
      answer(*s, kClear, err, {}, out);
      break;
    }
    case kSyncRead: {
      // Sync Read [P2]: ID 0xFE, address, length, IDs; each listed servo answers in turn.
      if (!broadcast || in.params.size() < 5) break;
      const std::uint16_t a = u16_at(in.params, 0), len = u16_at(in.params, 2);
      Bytes data;
      for (size_t k = 4; k < in.params.size(); ++k) {
        Servo* s = addressed(in.params[k]);
        if (!s) continue;
        if (!read(*s, a, len, data)) {
          count_error(kDataRangeError);
          answer(*s, kSyncRead, kDataRangeError, {}, out);
        } else {
          answer(*s, kSyncRead, kNoError, data, out);
        }
      }
      break;
    }
    case kBulkRead: {
      // Bulk Read [P2]: ID 0xFE, then per servo ID, address, length; one status each, in the
      // packet's order. "The same ID cannot be used multiple times": such a packet is ignored.
      if (!broadcast || in.params.empty() || in.params.size() % 5 != 0) break;
      bool duplicate = false;
      for (size_t k = 0; k < in.params.size(); k += 5)
        for (size_t m = k + 5; m < in.params.size(); m += 5)
          duplicate |= in.params[k] == in.params[m];
      if (duplicate) break;
      Bytes data;
      for (size_t k = 0; k < in.params.size(); k += 5) {
        Servo* s = addressed(in.params[k]);
        if (!s) continue;
        if (!read(*s, u16_at(in.params, k + 1), u16_at(in.params, k + 3), data)) {
          count_error(kDataRangeError);
          answer(*s, kBulkRead, kDataRangeError, {}, out);
        } else {
          answer(*s, kBulkRead, kNoError, data, out);
        }
      }
      break;
    }
    case kSyncWrite: {
      // Sync Write [P2]: ID 0xFE, address, length, then per servo ID and data; no status, so
      // a refused write is silent (counted in the stats). A packet whose length does not
      // split into whole entries is ignored.
      if (!broadcast || in.params.size() < 4) break;
      const std::uint16_t a = u16_at(in.params, 0), len = u16_at(in.params, 2);
      if (len == 0 || (in.params.size() - 4) % (1u + len) != 0) break;
      for (size_t k = 4; k + len < in.params.size(); k += 1 + len) {
        Servo* s = addressed(in.params[k]);
        if (!s) continue;
        write_counted(*s, a, std::span<const std::uint8_t>(in.params.data() + k + 1, len));
      }
      break;
    }
    case kBulkWrite: {
      // Bulk Write [P2]: ID 0xFE, then per servo ID, address, length, data; no status; the
      // same ID twice makes the packet invalid (ignored).
      if (!broadcast) break;
      struct Entry {
        std::uint8_t id;
        std::uint16_t address;
        size_t offset, length;
      };
      std::vector<Entry> entries;
      size_t k = 0;
      bool ok = true;
      while (ok && k < in.params.size()) {
        if (k + 5 > in.params.size()) {
          ok = false;
          break;
        }
        const Entry e{in.params[k], u16_at(in.params, k + 1), k + 5, u16_at(in.params, k + 3)};
        if (e.offset + e.length > in.params.size()) ok = false;
        for (const Entry& o : entries) ok = ok && o.id != e.id;
        entries.push_back(e);
        k = e.offset + e.length;
      }
      if (!ok) break;
      for (const Entry& e : entries) {
        Servo* s = addressed(e.id);
        if (!s) continue;
        write_counted(*s, e.address,
                      std::span<const std::uint8_t>(in.params.data() + e.offset, e.length));
      }
      break;
    }
    case kFastSyncRead: {
      // Fast Sync Read [FSR]: the Sync Read's parameters, and one status packet for all the
      // listed servos: FF FF FD 00, ID 0xFE, LEN = 1 + N(L + 4), INST 0x55, then per servo in
      // the packet's order its error, ID, L data bytes and 2 CRC bytes — the last servo's CRC
      // is the packet's (each CRC here is the CRC of the packet up to that slot). No byte
      // stuffing: the slots are read by position. Each servo appends its slot to the previous
      // one's; a servo that does not answer (absent, silent, Status Return Level 0) breaks the
      // chain: the packet ends there, short of its LEN, and the client's time-out drops it.
      // A servo that cannot read the range answers Data Range Error with L zero bytes.
      if (!broadcast || in.params.size() < 5) break;
      const std::uint16_t a = u16_at(in.params, 0), len = u16_at(in.params, 2);
      const size_t n = in.params.size() - 4;
      const size_t total_len = 1 + n * (len + 4u);
      if (len == 0 || total_len > kMaxPacketLength) break;
      Bytes packet{0xFF,
                   0xFF,
                   0xFD,
                   0x00,
                   kBroadcastId,
                   static_cast<std::uint8_t>(total_len & 0xFF),
                   static_cast<std::uint8_t>(total_len >> 8),
                   kStatus};
      std::uint8_t first_delay = 0;
      size_t answered = 0;
      Bytes data;
      for (size_t k = 4; k < in.params.size(); ++k) {
        Servo* s = addressed(in.params[k]);
        if (!s || !lets_out(*s, kFastSyncRead)) break;
        std::uint8_t err = kNoError;
        if (!read(*s, a, len, data)) {
          count_error(kDataRangeError);
          err = kDataRangeError;
          data.assign(len, 0);
        }
        packet.push_back(static_cast<std::uint8_t>(err | alert_bit(*s)));
        packet.push_back(s->id);
        packet.insert(packet.end(), data.begin(), data.end());
        const std::uint16_t crc = crc16(packet);
        packet.push_back(static_cast<std::uint8_t>(crc & 0xFF));
        packet.push_back(static_cast<std::uint8_t>(crc >> 8));
        if (answered++ == 0) first_delay = s->table[kReturnDelayTime.address];
      }
      if (answered == 0) break;
      if (answered == n) corrupt_maybe(packet);
      out.push_back(Reply{std::move(packet), first_delay});
      break;
    }
    default: {
      // Undefined here: Instruction Error (0x02) [P2 "Error"].
      Servo* s = broadcast ? nullptr : addressed(in.id);
      if (s) {
        count_error(kInstructionError);
        answer(*s, in.instruction, kInstructionError, {}, out);
      }
    }
  }
  return out;
}

std::string VirtualBus::stats_json() const {
  nlohmann::json j;
  j["packets_by_instruction"] = stats_.packets_by_instruction;
  j["errors_by_kind"] = stats_.errors_by_kind;
  nlohmann::json refused = nlohmann::json::object();
  const auto& robot = model_.robot();
  for (size_t k = 0; k < stats_.refused_goal_writes.size(); ++k)
    refused[robot.arm.joints[k].name] = stats_.refused_goal_writes[k];
  j["refused_goal_writes"] = refused;
  j["replies_dropped"] = stats_.replies_dropped;
  j["replies_corrupted"] = stats_.replies_corrupted;
  j["baud_mismatches"] = stats_.baud_mismatches;
  j["inter_byte_timeouts"] = stats_.inter_byte_timeouts;
  j["status_suppressed"] = stats_.status_suppressed;
  j["time_s"] = plant_.time_s();
  return j.dump(2) + "\n";
}

// The line in real time: each instruction is taken to end one line time after it was read
// (the pty delivers at once what a wire carries at 10/baud s a byte), each servo answers
// after its Return Delay Time and the replies before it, the client sees a reply once its
// last byte is in (and, with a USB latency, at the adapter timer's next tick). A partial
// packet followed by a silence of inter_byte_timeout_s is dropped. The speed is the one the
// client set on the pty: on Linux the master's termios is the slave's (verified with
// tcgetattr on both ends), so a servo at another Baud Rate does not hear the client.
double VirtualBus::reply_hold_s() const {
  const double t = plant_.time_s();
  return options_.extra_latency_s +
         (t >= options_.burst_from_s && t < options_.burst_to_s ? options_.burst_latency_s : 0.0);
}

void VirtualBus::serve(int fd, const std::atomic<bool>& stop) {
  StreamParser parser;
  std::array<std::uint8_t, 512> buffer{};
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const int line_baud_before = line_baud_;       // restored at the end: handle() after serve()
  std::deque<std::pair<double, Bytes>> pending;  // due time [s], bytes
  double last_byte_s = 0.0, line_free_s = 0.0;
  Packet packet;
  while (!stop.load()) {
    double wait_s = 1e-3;
    if (!pending.empty()) wait_s = std::clamp(pending.front().first - wall(), 0.0, 1e-3);
    pollfd p{fd, POLLIN, 0};
    timespec ts{0, static_cast<long>(wait_s * 1e9)};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    double now = wall();
    // The speed in bps as the kernel holds it (termios2: 4,500,000 has no Bxxx constant).
    int baud = line_speed_bps(fd);
    if (baud == 0) {
      baud = options_.baud;  // not a terminal: every servo hears
    } else if (!xseries::baud_index_of(baud)) {
      baud = -1;  // a speed no X-series servo runs at: nobody hears
    }
    set_line_baud(baud);
    const int timing_baud = baud > 0 ? baud : options_.baud;
    if (r > 0 && (p.revents & POLLIN)) {
      const ssize_t n = ::read(fd, buffer.data(), buffer.size());
      if (n > 0) {
        parser.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<size_t>(n)));
        last_byte_s = now;
      }
    }
    advance_to(now);
    while (parser.next(packet)) {
      if (packet.is_status()) continue;  // our own echo cannot happen on a pty; ignore
      std::vector<Reply> replies = handle_timed(packet);
      const double latency = reply_hold_s();
      // The injected latency holds a reply before the client sees it; it does not occupy the
      // line (which would pile every later reply up behind it).
      double end = std::max(now + line_time_s(timing_baud, 10 + packet.params.size()), line_free_s);
      for (Reply& reply : replies) {
        end = reply_end_s(timing_baud, reply.bytes.size(), reply.return_delay_time, end);
        pending.emplace_back(usb_delivery_s(end + latency, options_.usb_latency_s),
                             std::move(reply.bytes));
      }
      line_free_s = end;
    }
    if (parser.has_partial() && now - last_byte_s > inter_byte_timeout_s(timing_baud)) {
      parser.reset();
      ++stats_.inter_byte_timeouts;
    }
    now = wall();
    while (!pending.empty() && pending.front().first <= now) {
      const Bytes& reply = pending.front().second;
      size_t done = 0;
      while (done < reply.size() && !stop.load()) {
        const ssize_t w = ::write(fd, reply.data() + done, reply.size() - done);
        if (w > 0)
          done += static_cast<size_t>(w);
        else
          std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      pending.pop_front();
    }
  }
  line_baud_ = line_baud_before;
}

}  // namespace smc::dxl
