// The servos of a robot on a Dynamixel bus, as the runtime and the recorder use them: checked
// (they answer, their model, position mode), configured (firmware gains from the robot file,
// watchdog), read (present velocity, position and PWM in one Sync Read) and commanded (goal
// positions in one Sync Write). Set-up transactions are retried: a lost reply is not a fault.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "smc/deploy/stopped_error.h"
#include "smc/dxl/bus_client.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/types.h"

namespace smc::deploy {

// Checks --port and --baud as the runtime and the recorder take them (smc::InputError naming
// the option).
void validate_port_options(const std::string& port, int baud);

class ServoBus {
 public:
  // Opens the port (throws std::runtime_error naming it).
  ServoBus(const std::string& port, int baud, const plant::RobotDescription& robot);

  // Pings every servo and checks its model and operating mode; throws std::runtime_error
  // naming the servo and joint. Nothing moves.
  void check();
  // Torque off, firmware P/I/D gains from the robot file, watchdog off.
  void configure();
  // Goal = present position, torque on, watchdog armed (×20 ms, 0 = off).
  void start(const plant::JointVectord& hold, int watchdog_20ms);
  // Hold the last goal (or torque off), disarm the watchdog: every servo, even if one fails.
  void stop(bool torque_off);

  struct State {
    plant::JointVectord position_rad, velocity_rad_s, duty;  // (n)
    std::vector<int> missing;                                // consecutive missed replies per servo
    bool alert = false;  // a servo reported a latched hardware error
  };
  // Sync Read of present PWM, load, velocity and position; missing replies keep the previous
  // values and count in `missing`. Allocation free once `state` has been read into.
  void read(State& state);
  // Sync Write of goal positions [rad] (rounded to ticks). Allocation free.
  void write_goals(const plant::JointVectord& goal_rad);
  // Reads the Hardware Error Status of every servo: "servo ID 3: hardware error status 0x20".
  std::string hardware_errors();

  const std::vector<std::uint8_t>& ids() const { return ids_; }
  int timeouts() const { return bus_.timeouts(); }
  int crc_errors() const { return bus_.crc_errors(); }

 private:
  std::optional<std::uint32_t> read_item(std::uint8_t id, dxl::xseries::Item item);
  std::optional<std::uint8_t> write_item(std::uint8_t id, dxl::xseries::Item item, std::uint32_t v);
  void must_write(int joint, dxl::xseries::Item item, std::uint32_t v, const char* what);

  const plant::RobotDescription& robot_;
  std::string port_name_;
  int baud_;
  dxl::SerialPort port_;
  dxl::BusClient bus_;
  std::vector<std::uint8_t> ids_;
  std::vector<std::string> names_;
  std::vector<dxl::SyncReply> replies_;  // the loop's Sync Read buffers, reused every period
  dxl::Bytes goal_data_;                 // the loop's Sync Write data, reused every period
};

// Switches the servos off when a run ends by an exception. Armed before torque is switched on:
// switch_off() (or the destructor, while still armed) turns torque off and disarms the watchdog
// of every servo, swallowing bus errors (the exception in flight is the one to report);
// release() after a normal stop disarms the guard. Torque off rather than hold: after an error
// nothing keeps commanding the servos, so a held position would stay powered indefinitely.
class TorqueGuard {
 public:
  explicit TorqueGuard(ServoBus& servos) : servos_(&servos) {}
  ~TorqueGuard() { switch_off(); }
  TorqueGuard(const TorqueGuard&) = delete;
  TorqueGuard& operator=(const TorqueGuard&) = delete;
  void switch_off() noexcept;
  void release() { servos_ = nullptr; }

 private:
  ServoBus* servos_;
};

}  // namespace smc::deploy
