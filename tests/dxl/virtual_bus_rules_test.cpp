// The virtual bus against the ROBOTIS e-manual: every number below is the e-manual's
// (ROBOTIS-GIT/emanual docs/en/dxl/x/xm430-w350.md and the _includes it names; for the XL330
// tests docs/en/dxl/x/xl330-m288.md and docs/en/dxl/x/xl330-m077.md; docs/en/dxl/protocol2.md
// for packets and errors), typed in by hand, not read from control_table.h, so that a wrong
// table there fails here.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "smc/dxl/control_table.h"
#include "smc/dxl/line_timing.h"
#include "smc/dxl/serial_port.h"
#include "smc/dxl/virtual_bus.h"

namespace smc::dxl {
namespace {

namespace x = xseries;

plant::PlantModel model_of(plant::RobotDescription robot) {
  plant::PlantOptions o;
  o.bus_latency_s = 0.0;
  return plant::PlantModel(std::move(robot), o);
}

plant::PlantModel cool3_model() {
  return model_of(plant::load_robot("cool3"));
}

// pendulum1 (one XL330-M288, ID 1), or the same rig with another servo model's name.
plant::PlantModel pendulum_model(const std::string& servo_model = "XL330-M288") {
  plant::RobotDescription robot = plant::load_robot("pendulum1");
  robot.servos[0].servo.model_name = servo_model;
  return model_of(std::move(robot));
}

Packet parse(const Bytes& bytes) {
  StreamParser p;
  p.feed(bytes);
  auto packet = p.next();
  EXPECT_TRUE(packet);
  return packet.value_or(Packet{});
}

Bytes le(std::uint32_t v, int size) {
  Bytes b;
  for (int i = 0; i < size; ++i) b.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
  return b;
}

// A bus and the one-line transactions the tests need.
struct Bench {
  explicit Bench(VirtualBusOptions o = {}) : model(cool3_model()), bus(model, o) {}
  Bench(plant::PlantModel m, VirtualBusOptions o) : model(std::move(m)), bus(model, o) {}
  std::vector<Bytes> send(const Bytes& instruction) { return bus.handle(parse(instruction)); }
  // The error code of a Write's status (0xEE when there is no status).
  std::uint8_t write(std::uint8_t id, std::uint16_t address, std::uint32_t v, int size) {
    const auto r = send(dxl::write(id, address, le(v, size)));
    return r.empty() ? 0xEE : parse(r[0]).error_code();
  }
  std::uint8_t write(std::uint8_t id, x::Item item, std::uint32_t v) {
    return write(id, item.address, v, item.size);
  }
  // A read of one item as an unsigned value (−1 when there is no status or an error).
  std::int64_t read(std::uint8_t id, std::uint16_t address, int size) {
    const auto r = send(dxl::read(id, address, static_cast<std::uint16_t>(size)));
    if (r.empty()) return -1;
    const Packet p = parse(r[0]);
    if (p.error_code() != 0 || p.params.size() != static_cast<size_t>(size)) return -1;
    std::int64_t v = 0;
    for (int i = size - 1; i >= 0; --i) v = (v << 8) | p.params[static_cast<size_t>(i)];
    return v;
  }
  std::int64_t read(std::uint8_t id, x::Item item) { return read(id, item.address, item.size); }
  plant::PlantModel model;
  VirtualBus bus;
};

TEST(VirtualBusRules, FactoryDefaultsAreTheXm430W350InitialValues) {
  Bench b;
  ASSERT_EQ(parse(b.send(factory_reset(1, kResetAll))[0]).error_code(), kNoError);
  // EEPROM area, "Initial Value" column [XM430-W350 control table].
  EXPECT_EQ(b.read(1, 0, 2), 1020);    // Model Number
  EXPECT_EQ(b.read(1, 7, 1), 1);       // ID
  EXPECT_EQ(b.read(1, 8, 1), 1);       // Baud Rate 1 = 57,600 bps
  EXPECT_EQ(b.read(1, 9, 1), 250);     // Return Delay Time 250 × 2 µs = 500 µs
  EXPECT_EQ(b.read(1, 10, 1), 0);      // Drive Mode
  EXPECT_EQ(b.read(1, 11, 1), 3);      // Operating Mode 3 = position
  EXPECT_EQ(b.read(1, 12, 1), 255);    // Secondary ID
  EXPECT_EQ(b.read(1, 13, 1), 2);      // Protocol Type
  EXPECT_EQ(b.read(1, 20, 4), 0);      // Homing Offset
  EXPECT_EQ(b.read(1, 24, 4), 10);     // Moving Threshold
  EXPECT_EQ(b.read(1, 31, 1), 80);     // Temperature Limit [°C]
  EXPECT_EQ(b.read(1, 32, 2), 160);    // Max Voltage Limit [0.1 V]
  EXPECT_EQ(b.read(1, 34, 2), 95);     // Min Voltage Limit
  EXPECT_EQ(b.read(1, 36, 2), 885);    // PWM Limit
  EXPECT_EQ(b.read(1, 38, 2), 1193);   // Current Limit
  EXPECT_EQ(b.read(1, 40, 4), 32767);  // Acceleration Limit
  EXPECT_EQ(b.read(1, 44, 4), 350);    // Velocity Limit
  EXPECT_EQ(b.read(1, 48, 4), 4095);   // Max Position Limit
  EXPECT_EQ(b.read(1, 52, 4), 0);      // Min Position Limit
  EXPECT_EQ(b.read(1, 63, 1), 52);     // Shutdown
  // RAM area.
  EXPECT_EQ(b.read(1, 64, 1), 0);     // Torque Enable
  EXPECT_EQ(b.read(1, 65, 1), 0);     // LED
  EXPECT_EQ(b.read(1, 68, 1), 2);     // Status Return Level
  EXPECT_EQ(b.read(1, 69, 1), 0);     // Registered Instruction
  EXPECT_EQ(b.read(1, 70, 1), 0);     // Hardware Error Status
  EXPECT_EQ(b.read(1, 76, 2), 1920);  // Velocity I Gain
  EXPECT_EQ(b.read(1, 78, 2), 100);   // Velocity P Gain
  EXPECT_EQ(b.read(1, 80, 2), 0);     // Position D Gain
  EXPECT_EQ(b.read(1, 82, 2), 0);     // Position I Gain
  EXPECT_EQ(b.read(1, 84, 2), 800);   // Position P Gain
  EXPECT_EQ(b.read(1, 98, 1), 0);     // Bus Watchdog
  EXPECT_EQ(b.read(1, 108, 4), 0);    // Profile Acceleration
  EXPECT_EQ(b.read(1, 112, 4), 0);    // Profile Velocity
  // Indirect Address n: 224 + n − 1 (n ≤ 28), 634 + n − 29 (n ≥ 29); the table ends at 661.
  EXPECT_EQ(b.read(1, 168, 2), 224);
  EXPECT_EQ(b.read(1, 222, 2), 251);
  EXPECT_EQ(b.read(1, 578, 2), 634);
  EXPECT_EQ(b.read(1, 632, 2), 661);
  EXPECT_EQ(parse(b.send(dxl::read(1, 661, 1))[0]).error_code(), kNoError);
  EXPECT_EQ(parse(b.send(dxl::read(1, 661, 2))[0]).error_code(), kDataRangeError);
}

TEST(VirtualBusRules, TheDeploymentsConfigurationAndTheFactorysAreOptions) {
  VirtualBusOptions factory;
  factory.baud = 57600;
  factory.return_delay_us = 500;
  Bench b(factory);
  EXPECT_EQ(b.read(2, x::kBaudRate), 1);
  EXPECT_EQ(b.read(2, x::kReturnDelayTime), 250);
  Bench d;  // VirtualBusOptions{}: what docs/deploy.md configures, 1 Mbps and no delay
  EXPECT_EQ(d.read(2, x::kBaudRate), 3);
  EXPECT_EQ(d.read(2, x::kReturnDelayTime), 0);
  VirtualBusOptions bad;
  bad.baud = 250000;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
  bad.baud = 57600;
  bad.return_delay_us = 3;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(VirtualBusRules, ReadOnlyItemsAndLockedEepromGiveAccessError) {
  Bench b;
  EXPECT_EQ(b.write(1, x::kRealtimeTick, 5), kAccessError);
  EXPECT_EQ(b.write(1, x::kPresentPosition, 5), kAccessError);
  EXPECT_EQ(b.write(1, x::kPresentCurrent, 5), kAccessError);
  EXPECT_EQ(b.write(1, x::kModelNumber, 5), kAccessError);
  EXPECT_EQ(b.write(1, x::kHardwareErrorStatus, 0), kAccessError);
  EXPECT_EQ(b.write(1, x::kRegisteredInstruction, 0), kAccessError);
  EXPECT_EQ(b.write(1, 14, 0, 1), kAccessError);  // reserved: not defined
  // EEPROM with torque on (ROM lock), then off again.
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 1), kNoError);
  EXPECT_EQ(b.write(1, x::kMaxPositionLimit, 3000), kAccessError);
  EXPECT_EQ(b.write(1, x::kReturnDelayTime, 0), kAccessError);
  EXPECT_EQ(b.read(1, x::kMaxPositionLimit), 4095);
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 0), kNoError);
  EXPECT_EQ(b.write(1, x::kMaxPositionLimit, 3000), kNoError);
}

TEST(VirtualBusRules, GoalPositionOutsideThePositionLimitsIsADataLimitError) {
  Bench b;
  const std::int64_t before = b.read(1, x::kGoalPosition);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 4096), kDataLimitError);  // 0 ~ 4,095 in mode 3
  EXPECT_EQ(b.write(1, x::kGoalPosition, static_cast<std::uint32_t>(-1)), kDataLimitError);
  EXPECT_EQ(b.read(1, x::kGoalPosition), before);  // not applied
  EXPECT_EQ(b.write(1, x::kGoalPosition, 4095), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 0), kNoError);
  ASSERT_EQ(b.write(1, x::kMaxPositionLimit, 3000), kNoError);
  ASSERT_EQ(b.write(1, x::kMinPositionLimit, 1000), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 3001), kDataLimitError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 999), kDataLimitError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 2000), kNoError);
  // Extended position (mode 4): −1,048,575 ~ 1,048,575, the limits do not apply.
  ASSERT_EQ(b.write(1, x::kOperatingMode, 4), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 1'048'575), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, static_cast<std::uint32_t>(-1'048'575)), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 1'048'576), kDataRangeError);
  EXPECT_EQ(b.read(1, x::kGoalPosition), static_cast<std::uint32_t>(-1'048'575));
  // Goal PWM beyond PWM Limit (885 here from the robot file's configuration).
  EXPECT_EQ(b.write(1, x::kGoalPwm, 886), kDataRangeError);
  ASSERT_EQ(b.write(1, x::kPwmLimit, 500), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalPwm, 501), kDataLimitError);
  EXPECT_EQ(b.write(1, x::kGoalPwm, 500), kNoError);
}

TEST(VirtualBusRules, AWriteShorterThanTheItemIsADataLengthError) {
  Bench b;
  const std::int64_t before = b.read(1, x::kGoalPosition);
  // "ex: when you attempt to only use 2 bytes of a item that has been defined as 4 bytes"
  EXPECT_EQ(b.write(1, x::kGoalPosition.address, 2100, 2), kDataLengthError);
  EXPECT_EQ(b.write(1, x::kGoalPosition.address + 2, 0, 2), kDataLengthError);
  EXPECT_EQ(b.write(1, x::kPositionPGain.address, 5, 1), kDataLengthError);
  EXPECT_EQ(b.read(1, x::kGoalPosition), before);
  // Two whole items in one write are fine (Position I and P Gain, 82..85).
  EXPECT_EQ(b.write(1, x::kPositionIGain.address, 0x0320'0000u, 4), kNoError);
  EXPECT_EQ(b.read(1, x::kPositionPGain), 800);
}

TEST(VirtualBusRules, ValuesOutsideTheRangeAreADataRangeError) {
  Bench b;
  EXPECT_EQ(b.write(1, x::kTorqueEnable, 2), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kOperatingMode, 7), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kOperatingMode, 2), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kId, 253), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kBaudRate, 8), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kStatusReturnLevel, 3), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kReturnDelayTime, 255), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kBusWatchdog, 128), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kMaxVoltageLimit, 161), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kVelocityLimit, 1024), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kOperatingMode, 16), kNoError);  // PWM mode exists
  EXPECT_EQ(b.read(1, x::kTorqueEnable), 0);
  const auto& s = b.bus.stats();
  EXPECT_EQ(s.errors_by_kind.at("data range error"), 10);
}

TEST(VirtualBusRules, IndirectAddressNMapsIndirectDataNToItsByte) {
  Bench b;
  // [Indirect Address] Example 1: LED (65) at Indirect Data 1 (224).
  ASSERT_EQ(b.write(1, 168, 65, 2), kNoError);
  ASSERT_EQ(b.write(1, 224, 1, 1), kNoError);
  EXPECT_EQ(b.read(1, x::kLed), 1);
  ASSERT_EQ(b.write(1, 224, 0, 1), kNoError);
  EXPECT_EQ(b.read(1, x::kLed), 0);
  // Example 2: Goal Position (116..119) at Indirect Data 2..5 (225..228), written as 4 bytes.
  for (int k = 0; k < 4; ++k)
    ASSERT_EQ(b.write(1, static_cast<std::uint16_t>(170 + 2 * k), 116u + k, 2), kNoError);
  EXPECT_EQ(b.write(1, 225, 1024, 4), kNoError);
  EXPECT_EQ(b.read(1, x::kGoalPosition), 1024);
  EXPECT_EQ(b.read(1, 225, 4), 1024);
  // The item's properties come along: a part of Goal Position, or a read-only target.
  EXPECT_EQ(b.write(1, 225, 7, 1), kDataLengthError);
  ASSERT_EQ(b.write(1, 578, 132, 2), kNoError);  // Indirect Address 29 → Present Position
  EXPECT_EQ(b.write(1, 634, 0, 1), kAccessError);
  // Only RAM (64 ~ 661) can be assigned.
  EXPECT_EQ(b.write(1, 168, 11, 2), kDataRangeError);
  EXPECT_EQ(b.write(1, 168, 662, 2), kDataRangeError);
}

TEST(VirtualBusRules, ARefusedGoalInASyncWriteIsSilentButCounted) {
  Bench b;
  const Bytes ids{1, 2, 3};
  Bytes goals;
  for (const std::uint32_t g : {2048u, 5000u, 2100u}) append_u32(goals, g);
  EXPECT_TRUE(b.send(sync_write(x::kGoalPosition.address, 4, ids, goals)).empty());
  EXPECT_EQ(b.read(1, x::kGoalPosition), 2048);
  EXPECT_NE(b.read(2, x::kGoalPosition), 5000);
  EXPECT_EQ(b.read(3, x::kGoalPosition), 2100);
  const auto& s = b.bus.stats();
  EXPECT_EQ(s.refused_goal_writes, (std::vector<int>{0, 1, 0}));
  EXPECT_EQ(s.errors_by_kind.at("data limit error"), 1);
  EXPECT_EQ(s.packets_by_instruction.at("sync_write"), 1);
  EXPECT_NE(b.bus.stats_json().find("\"refused_goal_writes\""), std::string::npos);
}

TEST(VirtualBusRules, AnExpiredBusWatchdogRefusesGoalsUntilItIsWrittenZero) {
  Bench b;
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 1), kNoError);
  ASSERT_EQ(b.write(1, x::kBusWatchdog, 5), kNoError);  // 5 × 20 ms
  b.bus.advance_to(0.05);
  EXPECT_EQ(b.read(1, x::kBusWatchdog), 5);     // not yet (and the read feeds it)
  b.bus.advance_to(0.2);                        // 150 ms of silence
  EXPECT_EQ(b.read(1, x::kBusWatchdog), 0xFF);  // −1: Bus Watchdog Error
  // "the Status Packet will send the Data Range Error" [Bus Watchdog]
  EXPECT_EQ(b.write(1, x::kGoalPosition, 2100), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kGoalPwm, 10), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kLed, 1), kNoError);          // other items still take writes
  EXPECT_EQ(b.write(1, x::kBusWatchdog, 0), kNoError);  // clears the error
  EXPECT_EQ(b.read(1, x::kBusWatchdog), 0);
  EXPECT_EQ(b.write(1, x::kGoalPosition, 2100), kNoError);
}

TEST(VirtualBusRules, StatusReturnLevelDecidesWhatIsAnswered) {
  Bench b;
  // The write that sets level 1 is itself not answered: the new level applies to its own
  // status (the e-manual is silent; a client must not count on that status).
  EXPECT_EQ(b.write(1, x::kStatusReturnLevel, 1), 0xEE);
  EXPECT_TRUE(b.send(dxl::write(1, x::kLed.address, Bytes{1})).empty());
  EXPECT_EQ(b.read(1, x::kLed), 1);  // Read answered at level 1
  EXPECT_EQ(b.send(sync_read(x::kLed.address, 1, Bytes{1})).size(), 1u);
  EXPECT_EQ(b.send(ping(1)).size(), 1u);
  EXPECT_TRUE(b.send(reboot(1)).empty());  // reboot: level back to 2
  EXPECT_EQ(b.write(1, x::kStatusReturnLevel, 0), 0xEE);
  EXPECT_TRUE(b.send(dxl::read(1, x::kLed.address, 1)).empty());
  EXPECT_EQ(b.send(ping(1)).size(), 1u);  // Ping always
  EXPECT_EQ(b.bus.stats().status_suppressed, 5);
}

TEST(VirtualBusRules, AnIdChangeTakesEffectAtOnce) {
  Bench b;
  EXPECT_EQ(b.write(1, x::kId, 10), kNoError);
  EXPECT_TRUE(b.send(ping(1)).empty());
  const auto r = b.send(ping(10));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(parse(r[0]).id, 10);
}

TEST(VirtualBusRules, ABaudRateChangeTakesEffectAtOnce) {
  Bench b;
  b.bus.set_line_baud(1'000'000);
  EXPECT_EQ(b.write(1, x::kBaudRate, 1), kNoError);  // answered at the old speed
  EXPECT_TRUE(b.send(ping(1)).empty());
  EXPECT_EQ(b.bus.stats().baud_mismatches, 1);
  b.bus.set_line_baud(57600);
  EXPECT_EQ(b.send(ping(1)).size(), 1u);
  EXPECT_TRUE(b.send(ping(2)).empty());  // servo 2 is still at 1 Mbps
}

TEST(VirtualBusRules, RebootResetsRamAndKeepsEeprom) {
  Bench b;
  ASSERT_EQ(b.write(1, x::kReturnDelayTime, 10), kNoError);
  ASSERT_EQ(b.write(1, x::kLed, 1), kNoError);
  ASSERT_EQ(b.write(1, x::kPositionPGain, 500), kNoError);
  ASSERT_EQ(b.write(1, x::kBusWatchdog, 10), kNoError);
  ASSERT_EQ(b.write(1, 168, 65, 2), kNoError);
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 1), kNoError);
  // Reboot's status packet, e-manual example: FF FF FD 00 01 04 00 55 00 A1 0C.
  EXPECT_EQ(hex(reboot(1)), "FF FF FD 00 01 03 00 08 2F 4E");
  EXPECT_EQ(hex(b.send(reboot(1))[0]), "FF FF FD 00 01 04 00 55 00 A1 0C");
  EXPECT_EQ(b.read(1, x::kTorqueEnable), 0);
  EXPECT_EQ(b.read(1, x::kLed), 0);
  EXPECT_EQ(b.read(1, x::kPositionPGain), 800);
  EXPECT_EQ(b.read(1, x::kBusWatchdog), 0);
  EXPECT_EQ(b.read(1, 168, 2), 224);
  EXPECT_EQ(b.read(1, x::kReturnDelayTime), 10);  // EEPROM kept
  EXPECT_EQ(b.read(1, x::kGoalPosition), b.read(1, x::kPresentPosition));
  // Goal PWM and Goal Current come up at PWM Limit and Current Limit.
  EXPECT_EQ(b.read(1, x::kGoalPwm), b.read(1, x::kPwmLimit));
  EXPECT_EQ(b.read(1, x::kGoalCurrent), 1193);
}

TEST(VirtualBusRules, AnOperatingModeChangeResetsProfilesAndGoalLimits) {
  Bench b;
  ASSERT_EQ(b.write(1, x::kPwmLimit, 500), kNoError);
  ASSERT_EQ(b.write(1, x::kProfileVelocity, 100), kNoError);
  ASSERT_EQ(b.write(1, x::kGoalPwm, 20), kNoError);
  ASSERT_EQ(b.write(1, x::kOperatingMode, 4), kNoError);
  // [Operating Mode] note: Profile Velocity/Acceleration to 0, Goal PWM/Current to the limits.
  EXPECT_EQ(b.read(1, x::kProfileVelocity), 0);
  EXPECT_EQ(b.read(1, x::kGoalPwm), 500);
  EXPECT_EQ(b.read(1, x::kGoalCurrent), 1193);
}

TEST(VirtualBusRules, FactoryResetHonoursItsOption) {
  // The e-manual's example packet and its answer, byte for byte.
  EXPECT_EQ(hex(factory_reset(1, kResetAllButId)), "FF FF FD 00 01 04 00 06 01 A1 E6");
  Bench b;
  EXPECT_EQ(hex(b.send(factory_reset(1, kResetAllButId))[0]), "FF FF FD 00 01 04 00 55 00 A1 0C");
  // 0x01: all but the ID (2 stays 2), the speed back to 57,600 (index 1).
  ASSERT_EQ(b.write(2, x::kReturnDelayTime, 3), kNoError);
  EXPECT_EQ(parse(b.send(factory_reset(2, kResetAllButId))[0]).error_code(), kNoError);
  EXPECT_EQ(b.read(2, x::kId), 2);
  EXPECT_EQ(b.read(2, x::kBaudRate), 1);
  EXPECT_EQ(b.read(2, x::kReturnDelayTime), 250);
  // 0x02: the ID and the speed kept.
  EXPECT_EQ(b.read(3, x::kBaudRate), 3);
  EXPECT_EQ(parse(b.send(factory_reset(3, kResetAllButIdAndBaud))[0]).error_code(), kNoError);
  EXPECT_EQ(b.read(3, x::kId), 3);
  EXPECT_EQ(b.read(3, x::kBaudRate), 3);
  // 0xFF to the broadcast ID is not executed; an unknown option is refused.
  ASSERT_EQ(b.write(3, x::kReturnDelayTime, 7), kNoError);
  EXPECT_TRUE(b.send(factory_reset(kBroadcastId, kResetAll)).empty());
  EXPECT_EQ(b.read(3, x::kReturnDelayTime), 7);
  EXPECT_EQ(parse(b.send(factory_reset(3, 0x03))[0]).error_code(), kDataRangeError);
  // 0xFF: the ID too.
  EXPECT_EQ(parse(b.send(factory_reset(3, kResetAll))[0]).error_code(), kNoError);
  EXPECT_TRUE(b.send(ping(3)).empty());
}

TEST(VirtualBusRules, ClearBringsThePresentPositionWithinOneTurn) {
  EXPECT_EQ(hex(clear_multi_turn(1)), "FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC");
  Bench b;
  // Two turns of Homing Offset put the base yaw (still, no gravity) at about 2048 + 8192.
  ASSERT_EQ(b.write(1, x::kHomingOffset, 8192), kNoError);
  b.bus.advance_to(0.01);
  const std::int64_t before = b.read(1, x::kPresentPosition);
  ASSERT_NEAR(static_cast<double>(before), 2048 + 8192, 20);
  EXPECT_EQ(hex(b.send(clear_multi_turn(1))[0]), "FF FF FD 00 01 04 00 55 00 A1 0C");
  b.bus.advance_to(0.02);
  EXPECT_EQ(b.read(1, x::kPresentPosition), before - 8192);
  // Wrong fixed bytes are refused; a moving servo answers Result Fail (the shoulder falls).
  EXPECT_EQ(parse(b.send(encode_instruction(1, kClear, Bytes{0x01, 0, 0, 0, 0}))[0]).error_code(),
            kDataRangeError);
  b.bus.advance_to(0.3);
  EXPECT_EQ(parse(b.send(clear_multi_turn(2))[0]).error_code(), kResultFail);
}

// [XM "Present Position"]: with torque off Present Position is continuous over turns; torque
// on in Position Control Mode resets it into one turn (Homing Offset + 0..4,095), the goal
// register keeping its ticks. The base yaw, still, with its encoder's zero a turn and a bit up.
TEST(VirtualBusRules, TorqueOnInPositionModeBringsThePresentPositionIntoOneTurn) {
  plant::RobotDescription robot = plant::load_robot("cool3");
  robot.servos[0].zero_ticks = 5000;
  Bench b(model_of(robot), {});
  b.bus.advance_to(0.01);
  const std::int64_t before = b.read(1, x::kPresentPosition);
  ASSERT_NEAR(static_cast<double>(before), 5000, 20);
  ASSERT_EQ(b.write(1, x::kGoalPosition, 904), kNoError);
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 1), kNoError);
  b.bus.advance_to(0.02);
  const std::int64_t after = b.read(1, x::kPresentPosition);
  EXPECT_NEAR(static_cast<double>(after), static_cast<double>(before - 4096), 3);
  // Off and on again changes nothing more: it is inside the turn now.
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 0), kNoError);
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 1), kNoError);
  b.bus.advance_to(0.03);
  EXPECT_NEAR(static_cast<double>(b.read(1, x::kPresentPosition)), static_cast<double>(after), 3);
  // In extended position mode (4) torque on keeps the count.
  plant::RobotDescription extended = plant::load_robot("cool3");
  extended.servos[0].zero_ticks = 5000;
  Bench e(model_of(extended), {});
  ASSERT_EQ(e.write(1, x::kOperatingMode, 4), kNoError);
  e.bus.advance_to(0.01);
  ASSERT_EQ(e.write(1, x::kGoalPosition, 5000), kNoError);
  ASSERT_EQ(e.write(1, x::kTorqueEnable, 1), kNoError);
  e.bus.advance_to(0.02);
  EXPECT_NEAR(static_cast<double>(e.read(1, x::kPresentPosition)), 5000, 20);
}

TEST(VirtualBusRules, RegWriteWaitsForAction) {
  // The e-manual's examples (Goal Velocity 200 to ID 1; Action to ID 1).
  EXPECT_EQ(hex(reg_write(1, 104, le(200, 4))), "FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E");
  EXPECT_EQ(hex(action(1)), "FF FF FD 00 01 03 00 05 02 CE");
  Bench b;
  EXPECT_EQ(parse(b.send(action(1))[0]).error_code(), kInstructionError);  // nothing registered
  EXPECT_EQ(hex(b.send(reg_write(1, x::kGoalPosition.address, le(2100, 4)))[0]),
            "FF FF FD 00 01 04 00 55 00 A1 0C");
  EXPECT_EQ(b.read(1, x::kRegisteredInstruction), 1);
  EXPECT_NE(b.read(1, x::kGoalPosition), 2100);
  EXPECT_EQ(parse(b.send(action(1))[0]).error_code(), kNoError);
  EXPECT_EQ(b.read(1, x::kGoalPosition), 2100);
  EXPECT_EQ(b.read(1, x::kRegisteredInstruction), 0);
  // The write is checked when it executes.
  b.send(reg_write(1, x::kGoalPosition.address, le(9000, 4)));
  EXPECT_EQ(parse(b.send(action(1))[0]).error_code(), kDataLimitError);
}

TEST(VirtualBusRules, BulkReadAndBulkWriteAsTheProtocolPageShows) {
  const BulkReadEntry reads[] = {{1, 144, 2}, {2, 146, 1}};
  EXPECT_EQ(hex(bulk_read(reads)), "FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05");
  const BulkWriteEntry example[] = {{1, 32, Bytes{0xA0, 0x00}}, {2, 31, Bytes{0x50}}};
  EXPECT_EQ(hex(bulk_write(example)),
            "FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68");
  Bench b;
  const auto r = b.send(bulk_read(reads));
  ASSERT_EQ(r.size(), 2u);
  const Packet voltage = parse(r[0]), temperature = parse(r[1]);
  EXPECT_EQ(voltage.id, 1);
  ASSERT_EQ(voltage.params.size(), 2u);
  EXPECT_EQ(voltage.params[0] | (voltage.params[1] << 8),
            std::lround(b.model.robot().servos[0].servo.supply_voltage_v * 10));
  EXPECT_EQ(temperature.id, 2);
  EXPECT_EQ(temperature.params.size(), 1u);
  const BulkWriteEntry writes[] = {{1, 32, Bytes{150, 0}}, {2, 31, Bytes{70}}};
  EXPECT_TRUE(b.send(bulk_write(writes)).empty());
  EXPECT_EQ(b.read(1, x::kMaxVoltageLimit), 150);
  EXPECT_EQ(b.read(2, x::kTemperatureLimit), 70);
  // "The same ID cannot be used multiple times": such a packet is ignored.
  const BulkReadEntry twice[] = {{1, 144, 2}, {1, 146, 1}};
  EXPECT_TRUE(b.send(bulk_read(twice)).empty());
}

// Fast Sync Read (0x8A): the byte positions ROBOTIS's own clients read — DynamixelSDK's
// GroupFastSyncRead::rxPacket takes servo i's error at 8 + i(L + 4) and its data from
// 10 + i(L + 4); Dynamixel2Arduino expects N(L + 4) − 3 parameter bytes and checks one CRC
// over the whole packet — typed in here, not taken from the bus's code.
TEST(VirtualBusRules, FastSyncReadAnswersWithOnePacketOfSlots) {
  Bench b;
  const std::uint8_t ids[] = {1, 2, 3};
  const Bytes instruction = fast_sync_read(132, 4, ids);  // Present Position of IDs 1..3
  // The instruction is Sync Read's with INST 0x8A: LEN = 3 + 4 + 3.
  EXPECT_EQ(hex(Bytes(instruction.begin(), instruction.begin() + 8)), "FF FF FD 00 FE 0A 00 8A");
  const auto r = b.send(instruction);
  ASSERT_EQ(r.size(), 1u);
  const Bytes& p = r[0];
  const size_t n = 3, len = 4;
  ASSERT_EQ(p.size(), 8 + n * (len + 4));
  EXPECT_EQ(hex(Bytes(p.begin(), p.begin() + 8)), "FF FF FD 00 FE 19 00 55");  // LEN 25
  for (size_t i = 0; i < n; ++i) {
    const size_t at = 8 + i * (len + 4);
    EXPECT_EQ(p[at], 0) << "error of servo " << i;
    EXPECT_EQ(p[at + 1], ids[i]);
    std::int64_t v = 0;
    for (int k = 3; k >= 0; --k) v = (v << 8) | p[at + 2 + static_cast<size_t>(k)];
    EXPECT_EQ(v, b.read(ids[i], x::kPresentPosition)) << "servo " << i;  // the same reading
  }
  // One CRC over the whole packet (the last slot's CRC bytes are the packet's).
  const std::uint16_t crc = crc16(std::span<const std::uint8_t>(p.data(), p.size() - 2));
  EXPECT_EQ(p[p.size() - 2], crc & 0xFF);
  EXPECT_EQ(p[p.size() - 1], crc >> 8);
  // The parser takes it as one status of ID 0xFE with N(L + 4) − 3 parameter bytes.
  StreamParser parser;
  parser.set_unstuffing(false);
  parser.feed(p);
  const auto status = parser.next();
  ASSERT_TRUE(status);
  EXPECT_EQ(status->id, kBroadcastId);
  EXPECT_EQ(status->params.size(), n * (len + 4) - 3);
  // A servo that cannot read the range answers Data Range Error in its slot.
  const auto beyond = b.send(fast_sync_read(660, 4, ids));
  ASSERT_EQ(beyond.size(), 1u);
  EXPECT_EQ(beyond[0][8], kDataRangeError);
}

TEST(VirtualBusRules, AServoMissingFromAFastSyncReadBreaksTheChain) {
  Bench b;
  // ID 9 is not on the bus: servo 1 sends the header and its slot, nothing follows; the
  // packet is shorter than its LEN and never parses.
  const std::uint8_t with_gap[] = {1, 9, 3};
  const auto r = b.send(fast_sync_read(132, 4, with_gap));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].size(), 8u + 8u);
  StreamParser parser;
  parser.set_unstuffing(false);
  parser.feed(r[0]);
  EXPECT_FALSE(parser.next());
  // The first servo silent (Status Return Level 0): no byte at all.
  ASSERT_EQ(b.write(1, x::kStatusReturnLevel, 0), 0xEE);  // level 0 does not answer a write
  const std::uint8_t ids[] = {1, 2, 3};
  EXPECT_TRUE(b.send(fast_sync_read(132, 4, ids)).empty());
}

TEST(StreamParser, WithoutUnstuffingKeepsTheBytesAsSent) {
  // A Fast Sync Read slot whose data happen to read FF FF FD FD keeps all four bytes.
  Bytes p{0xFF, 0xFF, 0xFD, 0x00, 0xFE, 0x00, 0x00, 0x55, 0x00, 0x01, 0xFF, 0xFF, 0xFD, 0xFD};
  const size_t len = p.size() - 7 + 2;
  p[5] = static_cast<std::uint8_t>(len);
  const std::uint16_t crc = crc16(p);
  p.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  p.push_back(static_cast<std::uint8_t>(crc >> 8));
  StreamParser raw, stuffed;
  raw.set_unstuffing(false);
  raw.feed(p);
  stuffed.feed(p);
  const auto a = raw.next(), b = stuffed.next();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(hex(a->params), "01 FF FF FD FD");
  EXPECT_EQ(hex(b->params), "01 FF FF FD");  // what unstuffing would have made of it
}

TEST(VirtualBusRules, PresentCurrentIsTheMotorModelsInTheXm430Unit) {
  Bench b;
  ASSERT_EQ(b.write(2, x::kTorqueEnable, 1), kNoError);
  ASSERT_EQ(b.write(2, x::kGoalPosition, 2048 + 600), kNoError);
  b.bus.advance_to(0.05);
  const plant::ServoModel& sm = b.model.robot().servos[1].servo;
  const plant::Measurement& m = b.bus.plant().measurement();
  const double i_a =
      (m.duty[1] * sm.supply_voltage_v - sm.motor.torque_constant_nm_per_a * m.velocity_rad_s[1]) /
      sm.motor.resistance_ohm;
  const auto raw = static_cast<std::int16_t>(b.read(2, x::kPresentCurrent));
  EXPECT_NEAR(raw * 0.00269, b.model.robot().servos[1].direction * i_a, 0.00269);  // 2.69 mA
  EXPECT_GT(std::abs(raw), 10);
  EXPECT_EQ(b.read(2, x::kPresentTemperature), 25);  // ambient after 50 ms
}

// The XL330-M288 has a control table of its own [xl330-m288.md, "Control Table of EEPROM
// Area" and "Control Table of RAM Area": the Initial Value column].
TEST(VirtualBusRules, FactoryDefaultsAreTheXl330M288InitialValues) {
  Bench b(pendulum_model(), {});
  ASSERT_EQ(parse(b.send(factory_reset(1, kResetAll))[0]).error_code(), kNoError);
  EXPECT_EQ(b.read(1, 0, 2), 1200);   // Model Number
  EXPECT_EQ(b.read(1, 7, 1), 1);      // ID
  EXPECT_EQ(b.read(1, 8, 1), 1);      // Baud Rate 1 = 57,600 bps
  EXPECT_EQ(b.read(1, 9, 1), 250);    // Return Delay Time
  EXPECT_EQ(b.read(1, 10, 1), 0);     // Drive Mode
  EXPECT_EQ(b.read(1, 11, 1), 3);     // Operating Mode 3 = position
  EXPECT_EQ(b.read(1, 12, 1), 255);   // Secondary ID
  EXPECT_EQ(b.read(1, 13, 1), 2);     // Protocol Type 2 = Protocol 2.0
  EXPECT_EQ(b.read(1, 20, 4), 0);     // Homing Offset
  EXPECT_EQ(b.read(1, 24, 4), 10);    // Moving Threshold
  EXPECT_EQ(b.read(1, 31, 1), 70);    // Temperature Limit [°C] (XM430: 80)
  EXPECT_EQ(b.read(1, 32, 2), 70);    // Max Voltage Limit [0.1 V] (XM430: 160)
  EXPECT_EQ(b.read(1, 34, 2), 35);    // Min Voltage Limit (XM430: 95)
  EXPECT_EQ(b.read(1, 36, 2), 885);   // PWM Limit
  EXPECT_EQ(b.read(1, 38, 2), 1750);  // Current Limit [about 1 mA] (XM430: 1193 × 2.69 mA)
  EXPECT_EQ(b.read(1, 40, 4), 0);     // no Acceleration Limit: reserved bytes read 0
  EXPECT_EQ(b.read(1, 44, 4), 445);   // Velocity Limit (XM430: 350)
  EXPECT_EQ(b.read(1, 48, 4), 4095);  // Max Position Limit
  EXPECT_EQ(b.read(1, 52, 4), 0);     // Min Position Limit
  EXPECT_EQ(b.read(1, 60, 1), 0);     // Startup Configuration (XL330 only)
  EXPECT_EQ(b.read(1, 62, 1), 140);   // PWM Slope (XL330 only)
  EXPECT_EQ(b.read(1, 63, 1), 53);    // Shutdown 0x35 (XM430: 52)
  // RAM area.
  EXPECT_EQ(b.read(1, 64, 1), 0);      // Torque Enable
  EXPECT_EQ(b.read(1, 65, 1), 0);      // LED
  EXPECT_EQ(b.read(1, 68, 1), 2);      // Status Return Level
  EXPECT_EQ(b.read(1, 69, 1), 0);      // Registered Instruction
  EXPECT_EQ(b.read(1, 70, 1), 0);      // Hardware Error Status
  EXPECT_EQ(b.read(1, 76, 2), 1600);   // Velocity I Gain (XM430: 1920)
  EXPECT_EQ(b.read(1, 78, 2), 180);    // Velocity P Gain (XM430: 100)
  EXPECT_EQ(b.read(1, 80, 2), 0);      // Position D Gain
  EXPECT_EQ(b.read(1, 82, 2), 0);      // Position I Gain
  EXPECT_EQ(b.read(1, 84, 2), 400);    // Position P Gain (XM430: 800)
  EXPECT_EQ(b.read(1, 88, 2), 0);      // Feedforward 2nd Gain
  EXPECT_EQ(b.read(1, 90, 2), 0);      // Feedforward 1st Gain
  EXPECT_EQ(b.read(1, 98, 1), 0);      // Bus Watchdog
  EXPECT_EQ(b.read(1, 102, 2), 1750);  // Goal Current: Current Limit (opmode_six_2's note)
  EXPECT_EQ(b.read(1, 108, 4), 0);     // Profile Acceleration
  EXPECT_EQ(b.read(1, 112, 4), 0);     // Profile Velocity
  EXPECT_EQ(b.read(1, 147, 1), 0);     // Backup Ready (XL330 only): no backup
  // Indirect Address 1..20 at 168..206 hold 208..227; Indirect Data 1..20 at 208..227; the
  // table ends at 227.
  EXPECT_EQ(b.read(1, 168, 2), 208);
  EXPECT_EQ(b.read(1, 170, 2), 209);
  EXPECT_EQ(b.read(1, 206, 2), 227);
  EXPECT_EQ(parse(b.send(dxl::read(1, 227, 1))[0]).error_code(), kNoError);
  EXPECT_EQ(parse(b.send(dxl::read(1, 227, 2))[0]).error_code(), kDataRangeError);
  EXPECT_EQ(parse(b.send(dxl::read(1, 578, 2))[0]).error_code(), kDataRangeError);
  // A reboot brings RAM back to the same values.
  ASSERT_EQ(b.write(1, 78, 50, 2), kNoError);
  ASSERT_EQ(b.write(1, 62, 200, 1), kNoError);  // PWM Slope: EEPROM, kept
  b.send(dxl::reboot(1));
  EXPECT_EQ(b.read(1, 78, 2), 180);
  EXPECT_EQ(b.read(1, 62, 1), 200);
}

// The XL330-M077 [xl330-m077.md]: the M288's table but these Initial Values.
TEST(VirtualBusRules, FactoryDefaultsAreTheXl330M077InitialValues) {
  Bench b(pendulum_model("XL330-M077"), {});
  ASSERT_EQ(parse(b.send(factory_reset(1, kResetAll))[0]).error_code(), kNoError);
  EXPECT_EQ(b.read(1, 0, 2), 1190);   // Model Number
  EXPECT_EQ(b.read(1, 44, 4), 1620);  // Velocity Limit
  EXPECT_EQ(b.read(1, 76, 2), 400);   // Velocity I Gain
  EXPECT_EQ(b.read(1, 78, 2), 40);    // Velocity P Gain
  EXPECT_EQ(b.read(1, 82, 2), 400);   // Position I Gain
  EXPECT_EQ(b.read(1, 84, 2), 400);   // Position P Gain
  EXPECT_EQ(b.read(1, 38, 2), 1750);  // Current Limit
  EXPECT_EQ(b.read(1, 31, 1), 70);    // Temperature Limit
  EXPECT_EQ(b.read(1, 63, 1), 53);    // Shutdown
  EXPECT_EQ(b.read(1, 206, 2), 227);  // Indirect Address 20
}

// The XL330's Range column [xl330-m288.md] and the errors of a write outside it [P2 "Error"].
TEST(VirtualBusRules, TheXl330RefusesValuesOutsideItsOwnRanges) {
  Bench b(pendulum_model(), {});
  // Wider than the XM430's: Velocity Limit 0 ~ 2,047 (XM430 0 ~ 1,023), Current Limit
  // 0 ~ 1,750 (XM430 0 ~ 1,193).
  EXPECT_EQ(b.write(1, x::kVelocityLimit, 2047), kNoError);
  EXPECT_EQ(b.write(1, x::kVelocityLimit, 2048), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kCurrentLimit, 1750), kNoError);
  EXPECT_EQ(b.write(1, x::kCurrentLimit, 1751), kDataRangeError);
  // Narrower: voltage limits 31 ~ 70 (3.1 ~ 7.0 V), Baud Rate 0 ~ 6, Drive Mode 0 ~ 5.
  EXPECT_EQ(b.write(1, x::kMaxVoltageLimit, 71), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kMinVoltageLimit, 30), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kMinVoltageLimit, 31), kNoError);
  EXPECT_EQ(b.write(1, x::kMaxVoltageLimit, 95), kDataRangeError);  // the XM430's minimum
  EXPECT_EQ(b.write(1, x::kBaudRate, 7), kDataRangeError);          // no 4.5 Mbps
  EXPECT_EQ(b.write(1, x::kBaudRate, 6), kNoError);  // 4 Mbps (the line hears every speed)
  EXPECT_EQ(b.write(1, x::kDriveMode, 6), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kDriveMode, 5), kNoError);
  EXPECT_EQ(b.write(1, x::kTemperatureLimit, 101), kDataRangeError);
  // Protocol Type: 2, 20 (S.BUS), 21 (iBUS), 22 (RC-PWM) [protocolversion]; no Protocol 1.0.
  EXPECT_EQ(b.write(1, x::kProtocolType, 1), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kProtocolType, 3), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kProtocolType, 22), kNoError);
  EXPECT_EQ(b.write(1, x::kProtocolType, 2), kNoError);
  // The XL330's own items: Startup Configuration "3" (bits 0, 1), PWM Slope 1 ~ 255, Backup
  // Ready read-only.
  EXPECT_EQ(b.write(1, x::kStartupConfiguration, 4), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kStartupConfiguration, 3), kNoError);
  EXPECT_EQ(b.write(1, x::kPwmSlope, 0), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kPwmSlope, 255), kNoError);
  EXPECT_EQ(b.write(1, x::kBackupReady, 1), kAccessError);
  // Items it lacks: Acceleration Limit (40), the XM430's Indirect items 21..56.
  EXPECT_EQ(b.write(1, x::kAccelerationLimit, 100), kAccessError);
  EXPECT_EQ(b.write(1, 578, 634, 2), kAccessError);  // XM430 Indirect Address 29: beyond 227
  // Operating Mode: 0, 1, 3, 4, 5 (current-based position), 16 [opmode_six_2].
  EXPECT_EQ(b.write(1, x::kOperatingMode, 2), kDataRangeError);
  EXPECT_EQ(b.write(1, x::kOperatingMode, 5), kNoError);
  EXPECT_EQ(b.write(1, x::kOperatingMode, 16), kNoError);
  EXPECT_EQ(b.write(1, x::kOperatingMode, 3), kNoError);
  // Indirect Address n: 64 ~ 227.
  EXPECT_EQ(b.write(1, 168, 228, 2), kDataRangeError);
  EXPECT_EQ(b.write(1, 168, 63, 2), kDataRangeError);
  EXPECT_EQ(b.write(1, 168, 65, 2), kNoError);  // LED at Indirect Data 1 (208)
  EXPECT_EQ(b.write(1, 208, 1, 1), kNoError);
  EXPECT_EQ(b.read(1, x::kLed), 1);
}

// Goals against the XL330's limits [xl330-m288.md: Goal Current ± Current Limit(38), Goal
// Velocity ± Velocity Limit(44)] → Data Limit Error; beyond the item's range → Data Range Error.
TEST(VirtualBusRules, TheXl330GoalsAreBoundByItsOwnLimits) {
  Bench b(pendulum_model(), {});
  ASSERT_EQ(parse(b.send(factory_reset(1, kResetAll))[0]).error_code(), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalCurrent, 1750), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalCurrent, static_cast<std::uint32_t>(-1750) & 0xFFFF), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalCurrent, 1751), kDataRangeError);
  ASSERT_EQ(b.write(1, x::kCurrentLimit, 1000), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalCurrent, 1001), kDataLimitError);
  EXPECT_EQ(b.write(1, x::kGoalVelocity, 445), kNoError);  // factory Velocity Limit
  EXPECT_EQ(b.write(1, x::kGoalVelocity, 446), kDataLimitError);
  ASSERT_EQ(b.write(1, x::kVelocityLimit, 2047), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalVelocity, 2047), kNoError);
  EXPECT_EQ(b.write(1, x::kGoalVelocity, 2048), kDataRangeError);
  // Goal Position: 0 ~ 4,095 in mode 3 as for every X series [goal_position_2].
  EXPECT_EQ(b.write(1, x::kGoalPosition, 4096), kDataLimitError);
}

TEST(VirtualBusRules, PresentCurrentOfTheXl330IsInMilliamperes) {
  Bench b(pendulum_model(), {});
  ASSERT_EQ(b.write(1, x::kTorqueEnable, 1), kNoError);
  ASSERT_EQ(b.write(1, x::kGoalPosition, 2048 + 600), kNoError);
  b.bus.advance_to(0.05);
  const plant::ServoModel& sm = b.model.robot().servos[0].servo;
  const plant::Measurement& m = b.bus.plant().measurement();
  const double i_a =
      (m.duty[0] * sm.supply_voltage_v - sm.motor.torque_constant_nm_per_a * m.velocity_rad_s[0]) /
      sm.motor.resistance_ohm;
  const auto raw = static_cast<std::int16_t>(b.read(1, x::kPresentCurrent));
  EXPECT_NEAR(raw * 0.001, b.model.robot().servos[0].direction * i_a, 0.001);  // about 1 mA
  EXPECT_GT(std::abs(raw), 10);
}

TEST(LineTiming, BytesReturnDelayAndUsbLatency) {
  EXPECT_DOUBLE_EQ(line_time_s(57600, 14), 140.0 / 57600);  // 10 bits a byte
  EXPECT_DOUBLE_EQ(line_time_s(1'000'000, 10), 1e-4);
  EXPECT_DOUBLE_EQ(return_delay_s(250), 500e-6);  // factory: 500 µs
  EXPECT_DOUBLE_EQ(reply_end_s(57600, 14, 250, 1.0), 1.0 + 500e-6 + 140.0 / 57600);
  EXPECT_DOUBLE_EQ(usb_delivery_s(0.0031, 0.016), 0.016);
  EXPECT_DOUBLE_EQ(usb_delivery_s(0.0031, 0.0), 0.0031);
  EXPECT_GE(inter_byte_timeout_s(1'000'000), 2e-3);
  EXPECT_EQ(x::baud_of_index(1), 57600);
  EXPECT_EQ(x::baud_of_index(7), 4'500'000);
  EXPECT_EQ(x::baud_index_of(1'000'000), 3);
}

// The pty, at 57,600 bps with the factory's 500 µs: a Ping's answer comes no earlier than the
// instruction's and the status's line time plus the return delay.
TEST(VirtualBusLine, RepliesTakeTheirLineTimeAndReturnDelay) {
  VirtualBusOptions o;
  o.baud = 57600;
  o.return_delay_us = 500;
  Bench b(o);
  const Pty pty = open_pty();
  std::atomic<bool> stop{false};
  std::thread server([&] { b.bus.serve(pty.master_fd, stop); });
  double elapsed = -1;
  {
    SerialPort port(pty.slave_path, 57600);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto t0 = std::chrono::steady_clock::now();
    port.write_all(ping(3));
    StreamParser parser;
    Bytes buffer(256);
    for (int i = 0; i < 100 && elapsed < 0; ++i) {
      parser.feed(std::span<const std::uint8_t>(buffer.data(), port.read_some(buffer, 0.005)));
      if (parser.next())
        elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
  }
  stop = true;
  server.join();
  ::close(pty.master_fd);
  ASSERT_GT(elapsed, 0.0);
  EXPECT_GE(elapsed, line_time_s(57600, 10) + 500e-6 + line_time_s(57600, 14) - 1e-4);
  EXPECT_LT(elapsed, 0.05);
}

// --usb-latency: replies reach the client on the latency timer's grid (here 30 ms, so that the
// wait is much longer than what the machine adds).
TEST(VirtualBusLine, AUsbLatencyTimerHoldsReplies) {
  VirtualBusOptions o;
  o.usb_latency_s = 0.030;
  Bench b(o);
  const Pty pty = open_pty();
  std::atomic<bool> stop{false};
  std::thread server([&] { b.bus.serve(pty.master_fd, stop); });
  std::vector<double> at;  // [s] when each reply was complete, on this thread's clock
  {
    SerialPort port(pty.slave_path, 1'000'000);
    StreamParser parser;
    Bytes buffer(256);
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 3; ++k) {
      port.write_all(ping(1));
      bool got = false;
      for (int i = 0; i < 40 && !got; ++i) {
        parser.feed(std::span<const std::uint8_t>(buffer.data(), port.read_some(buffer, 0.005)));
        got = parser.next().has_value();
      }
      ASSERT_TRUE(got);
      at.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  stop = true;
  server.join();
  ::close(pty.master_fd);
  // Back-to-back Pings: each reply waits for the next tick, so they come about 30 ms apart
  // (without the timer: well under a millisecond each).
  EXPECT_GT(at[1] - at[0], 0.020);
  EXPECT_GT(at[2] - at[1], 0.020);
}

// A header claiming LEN = 4000 does not make the bus deaf: after the silence the partial
// packet is dropped and the next Ping is answered. A client at another speed is not heard.
TEST(VirtualBusLine, AnInterByteTimeoutResynchronisesAndAWrongBaudIsNotHeard) {
  Bench b;  // 1 Mbps
  const Pty pty = open_pty();
  std::atomic<bool> stop{false};
  std::thread server([&] { b.bus.serve(pty.master_fd, stop); });
  auto ping_answered = [&](int baud, bool garbage_first) {
    SerialPort port(pty.slave_path, baud);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (garbage_first) {
      port.write_all(Bytes{0xFF, 0xFF, 0xFD, 0x00, 0x01, 0xA0, 0x0F, 0x02, 0x00});
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    port.write_all(ping(1));
    StreamParser parser;
    Bytes buffer(256);
    for (int i = 0; i < 20; ++i) {
      parser.feed(std::span<const std::uint8_t>(buffer.data(), port.read_some(buffer, 0.005)));
      if (parser.next()) return true;
    }
    return false;
  };
  EXPECT_TRUE(ping_answered(1'000'000, true));
  EXPECT_FALSE(ping_answered(57600, false));
  stop = true;
  server.join();
  ::close(pty.master_fd);
  EXPECT_GE(b.bus.stats().inter_byte_timeouts, 1);
  EXPECT_GE(b.bus.stats().baud_mismatches, 1);
}

}  // namespace
}  // namespace smc::dxl
