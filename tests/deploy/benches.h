// Benches for the deployment tests: the virtual bus serving a simulated arm on a
// pseudo-terminal in real time (PtyBench), or on one simulated clock with the client
// (LockstepBench).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <functional>
#include <thread>

#include "smc/dxl/control_table.h"
#include "smc/dxl/serial_port.h"
#include "smc/dxl/simulated_line.h"
#include "smc/dxl/virtual_bus.h"
#include "smc/plant/plant.h"

namespace smc::deploy::test {

// The virtual bus on a pseudo-terminal, serving `robot` in real time.
struct PtyBench {
  // `prepare` runs on the bus before it starts serving (what a previous user left behind).
  explicit PtyBench(const plant::RobotDescription& robot, dxl::VirtualBusOptions faults = {},
                    const std::function<void(dxl::VirtualBus&)>& prepare = {})
      : model(robot,
              [] {
                plant::PlantOptions o;
                o.bus_latency_s = 0.0;
                return o;
              }()),
        bus(model, faults),
        pty(dxl::open_pty()) {
    if (prepare) prepare(bus);
    server = std::thread([this] { bus.serve(pty.master_fd, stop); });
  }
  ~PtyBench() {
    halt();
    ::close(pty.master_fd);
  }
  // Stops serving, so that the test can query the bus itself.
  void halt() {
    stop = true;
    if (server.joinable()) server.join();
  }
  // One byte of a servo's control table, read as the runtime would (after halt()).
  std::uint8_t table_byte(std::uint8_t id, dxl::xseries::Item item) {
    dxl::StreamParser in;
    in.feed(dxl::read(id, item.address, 1));
    dxl::StreamParser out;
    for (const dxl::Bytes& reply : bus.handle(*in.next())) out.feed(reply);
    const auto status = out.next();
    EXPECT_TRUE(status && status->params.size() == 1);
    return status && status->params.size() == 1 ? status->params[0] : 0xEE;
  }
  // After halt(): torque off and the watchdog disarmed on every servo of the plant.
  void expect_switched_off() {
    bus.advance_to(bus.time_s() + 0.002);  // the table's torque enable reaches the plant
    const plant::RobotDescription& robot = model.robot();
    for (int j = 0; j < robot.arm.dof(); ++j) {
      const auto id = static_cast<std::uint8_t>(robot.servos[j].bus_id);
      EXPECT_FALSE(bus.plant().torque_enabled(j)) << "joint " << j;
      EXPECT_EQ(table_byte(id, dxl::xseries::kTorqueEnable), 0) << "servo ID " << int(id);
      EXPECT_EQ(table_byte(id, dxl::xseries::kBusWatchdog), 0) << "servo ID " << int(id);
    }
  }
  plant::PlantModel model;
  dxl::VirtualBus bus;
  dxl::Pty pty;
  std::atomic<bool> stop{false};
  std::thread server;
};

// Lockstep: a virtual bus and the runtime (or the recorder) on one simulated clock
// (dxl::SimulatedLine at 1 Mbps): deterministic, independent of the machine's load. The
// plant has no bus latency of its own: the line is the latency.
struct LockstepBench {
  explicit LockstepBench(const plant::RobotDescription& robot,
                         dxl::VirtualBusOptions bus_options = {})
      : model(robot,
              [] {
                plant::PlantOptions o;
                o.bus_latency_s = 0.0;
                return o;
              }()),
        bus(model, bus_options),
        line(bus, 1000000) {}
  plant::PlantModel model;
  dxl::VirtualBus bus;
  dxl::SimulatedLine line;
};

}  // namespace smc::deploy::test
