// The virtual servo bus: answers as X-series servos do (byte for byte for Ping), refuses
// EEPROM writes with torque on, moves the simulated arm to written goals, latches an overload
// with the Alert bit until a reboot, injects faults; and the same over a pseudo-terminal.
#include "smc/dxl/virtual_bus.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <thread>

#include "smc/dxl/control_table.h"
#include "smc/dxl/serial_port.h"

namespace smc::dxl {
namespace {

plant::PlantModel cool3_model() {
  plant::PlantOptions o;
  o.bus_latency_s = 0.0;
  return plant::PlantModel(plant::load_robot("cool3"), o);
}

Packet parse_one(const Bytes& bytes) {
  StreamParser p;
  p.feed(bytes);
  auto packet = p.next();
  EXPECT_TRUE(packet);
  return packet.value_or(Packet{});
}

Packet instruction(const Bytes& bytes) {
  return parse_one(bytes);
}

Bytes u32(std::uint32_t v) {
  Bytes b;
  append_u32(b, v);
  return b;
}

TEST(VirtualBus, PingAnswersAsAnXm430) {
  const auto model = cool3_model();
  VirtualBus bus(model, {});
  const auto replies = bus.handle(instruction(ping(2)));
  ASSERT_EQ(replies.size(), 1u);
  // Model 1020 (0x03FC), firmware 52 (0x34).
  EXPECT_EQ(hex(replies[0]).substr(0, 35), "FF FF FD 00 02 07 00 55 00 FC 03 34");
  EXPECT_TRUE(bus.handle(instruction(ping(9))).empty());              // nobody has ID 9
  EXPECT_EQ(bus.handle(instruction(ping(kBroadcastId))).size(), 3u);  // every servo answers
}

TEST(VirtualBus, EepromIsWritableOnlyWithTorqueOff) {
  const auto model = cool3_model();
  VirtualBus bus(model, {});
  EXPECT_EQ(
      parse_one(bus.handle(instruction(write(1, xseries::kOperatingMode.address, Bytes{3})))[0])
          .error,
      0);
  EXPECT_EQ(
      parse_one(bus.handle(instruction(write(1, xseries::kTorqueEnable.address, Bytes{1})))[0])
          .error,
      0);
  const Packet refused =
      parse_one(bus.handle(instruction(write(1, xseries::kOperatingMode.address, Bytes{3})))[0]);
  EXPECT_EQ(refused.error_code(), kAccessError);
  // Read-only items refuse writes; reads past the table (its last address is 661) are a range
  // error.
  EXPECT_EQ(
      parse_one(bus.handle(instruction(write(1, xseries::kPresentPosition.address, u32(5))))[0])
          .error_code(),
      kAccessError);
  EXPECT_EQ(parse_one(bus.handle(instruction(read(1, 655, 10)))[0]).error_code(), kDataRangeError);
  // Broadcast writes get no reply.
  EXPECT_TRUE(
      bus.handle(instruction(write(kBroadcastId, xseries::kLed.address, Bytes{1}))).empty());
}

TEST(VirtualBus, SyncWriteGoalsMoveTheArmAndSyncReadReportsIt) {
  const auto model = cool3_model();
  VirtualBus bus(model, {});
  const Bytes ids{1, 2, 3};
  const Bytes on{1, 1, 1};
  bus.handle(instruction(sync_write(xseries::kTorqueEnable.address, 1, ids, on)));
  // Goals in ticks: 0.2, 0.7, 1.0 rad (home is 0, 0.6, 0.9); 0 rad is tick 2048, the centre
  // of the X-series range 0..4095 (cool3's calibration is the default one).
  Bytes goals;
  for (const double q : {0.2, 0.7, 1.0})
    append_u32(goals, static_cast<std::uint32_t>(2048 + std::lround(q * 4096 / (2 * M_PI))));
  EXPECT_TRUE(
      bus.handle(instruction(sync_write(xseries::kGoalPosition.address, 4, ids, goals))).empty());
  bus.advance_to(2.0);
  const auto replies =
      bus.handle(instruction(sync_read(xseries::kPresentPosition.address, 4, ids)));
  ASSERT_EQ(replies.size(), 3u);
  const double targets[] = {0.2, 0.7, 1.0};
  for (int j = 0; j < 3; ++j) {
    const Packet p = parse_one(replies[j]);
    EXPECT_EQ(p.id, ids[j]);
    const double q = (read_i32(p.params, 0) - 2048) * 2 * M_PI / 4096;
    // What the servo reports is the simulated arm, to the tick ...
    EXPECT_NEAR(q, bus.plant().position_rad()[j], 2 * M_PI / 4096) << "joint " << j;
    // ... which went to the goal, less the sag of a P loop under gravity (K_s ≈ 19 N·m/rad).
    EXPECT_NEAR(q, targets[j], 0.12) << "joint " << j;
  }
}

TEST(VirtualBus, OverloadLatchesWithTheAlertBitUntilReboot) {
  const auto model = cool3_model();
  VirtualBusOptions o;
  o.overload_joint = 1;
  o.overload_at_s = 0.5;
  VirtualBus bus(model, o);
  bus.handle(instruction(write(2, xseries::kTorqueEnable.address, Bytes{1})));
  bus.advance_to(1.0);
  const Packet p =
      parse_one(bus.handle(instruction(read(2, xseries::kHardwareErrorStatus.address, 1)))[0]);
  EXPECT_TRUE(p.alert());
  EXPECT_EQ(p.params[0], xseries::kOverloadError);
  EXPECT_FALSE(bus.plant().torque_enabled(1));
  EXPECT_EQ(
      parse_one(bus.handle(instruction(write(2, xseries::kTorqueEnable.address, Bytes{1})))[0])
          .error_code(),
      kResultFail);
  bus.handle(instruction(reboot(2)));
  EXPECT_FALSE(parse_one(bus.handle(instruction(ping(2)))[0]).alert());
}

TEST(VirtualBus, FaultInjectionDropsAndCorruptsReplies) {
  const auto model = cool3_model();
  VirtualBusOptions o;
  o.drop_reply_probability = 0.2;
  o.corrupt_probability = 0.2;
  VirtualBus bus(model, o);
  int valid = 0, total = 0;
  for (int k = 0; k < 500; ++k) {
    for (const Bytes& r : bus.handle(instruction(ping(1)))) {
      StreamParser p;
      p.feed(r);
      valid += p.next() ? 1 : 0;
    }
    ++total;
  }
  EXPECT_NEAR(bus.replies_dropped() / 500.0, 0.2, 0.06);
  EXPECT_NEAR(bus.replies_corrupted() / 400.0, 0.2, 0.07);
  EXPECT_EQ(valid, total - bus.replies_dropped() - bus.replies_corrupted());
}

TEST(VirtualBus, ServesOverAPseudoTerminalInRealTime) {
  const auto model = cool3_model();
  VirtualBus bus(model, {});
  const Pty pty = open_pty();
  std::atomic<bool> stop{false};
  std::thread server([&] { bus.serve(pty.master_fd, stop); });
  {
    SerialPort port(pty.slave_path, 1000000);
    port.write_all(ping(3));
    StreamParser parser;
    Bytes buffer(256);
    std::optional<Packet> reply;
    for (int i = 0; i < 50 && !reply; ++i) {
      parser.feed(std::span<const std::uint8_t>(buffer.data(), port.read_some(buffer, 0.02)));
      reply = parser.next();
    }
    ASSERT_TRUE(reply);
    EXPECT_EQ(reply->id, 3);
    EXPECT_EQ(reply->params[0] | (reply->params[1] << 8), 1020);
  }
  stop = true;
  server.join();
  ::close(pty.master_fd);
}

}  // namespace
}  // namespace smc::dxl
