// The servos of a robot on a Dynamixel bus, as the runtime and the recorder use them: checked
// (they answer, their model, position mode), configured (firmware gains from the robot file,
// watchdog), read (present velocity, position and PWM in one Sync Read) and commanded (goal
// positions in one Sync Write). Set-up transactions are retried: a lost reply is not a fault.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "smc/deploy/bus_budget.h"
#include "smc/deploy/stopped_error.h"
#include "smc/dxl/bus_client.h"
#include "smc/plant/log.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/types.h"

namespace smc::deploy {

// Checks --port and --baud as the runtime and the recorder take them (smc::InputError naming
// the option).
void validate_port_options(const std::string& port, int baud);

// After validate_port_options: refuses (smc::InputError naming --baud) a rate one of the
// robot's servos does not have (4.5 Mbps on an XL330: xseries::max_baud_index).
void check_baud_of_servos(const plant::RobotDescription& robot, int baud);

// Log metadata of how the logged radians map to each servo's ticks: `zero_ticks.<joint>` and
// `direction.<joint>` (docs/robot-files.md, "Calibration").
void add_calibration_metadata(plant::ServoLog& log, const plant::RobotDescription& robot);

// What check() reads from each servo's control table before anything moves.
struct ServoSettings {
  int operating_mode = 3;                // Operating Mode (11): 3 position, 4 extended position
  int drive_mode = 0;                    // Drive Mode (10); bit 0 = reverse
  std::int64_t min_ticks = 0;            // the goal range the firmware accepts [ticks]: Min/Max
  std::int64_t max_ticks = 4095;         // Position Limit (52/48) in mode 3, ±1,048,575 in mode 4
  int return_delay_us = 0;               // Return Delay Time (9) × 2 µs
  std::int64_t homing_offset_ticks = 0;  // Homing Offset (20), read in mode 3
};

// What a stop could confirm, servo by servo. A Write instruction's status packet is its
// acknowledgement; a servo that did not answer (or a port that failed) confirmed nothing, and
// then the Bus Watchdog armed before the run is what stops it.
struct StopReport {
  struct Servo {
    std::uint8_t id = 0;
    bool torque_off_acknowledged = false;  // Torque Enable (64) = 0 written, status without error
    bool watchdog_disarmed_acknowledged = false;  // Bus Watchdog (98) = 0 likewise
    bool watchdog_armed_acknowledged = false;     // start()'s Bus Watchdog write, likewise
  };
  bool torque_off = false;  // torque off was asked for (else: hold the last goal, torque on)
  std::vector<Servo> servos;
  int watchdog_ms = 0;     // the Bus Watchdog start() armed [ms] (0: none)
  std::string port_error;  // the port's first error during the stop (empty: none)

  // Every servo acknowledged every write the stop asked for.
  bool all_acknowledged() const;
  // What was confirmed, for the user: "torque off and watchdog disarmed, acknowledged by
  // servos ID 1, 2, 3", or which servos did not and what stops them.
  std::string describe() const;
};

class ServoBus {
 public:
  // Opens the port (throws std::runtime_error naming it).
  ServoBus(const std::string& port, int baud, const plant::RobotDescription& robot);
  // Talks through `transport` (which must outlive it), named `port` in messages: a simulated
  // line for lockstep runs (dxl/simulated_line.h).
  ServoBus(dxl::Transport& transport, const std::string& port,
           const plant::RobotDescription& robot);

  // Pings every servo, checks its model and operating mode (3 or 4) and reads its settings
  // (limits, Return Delay Time); throws std::runtime_error naming the servo and joint. Nothing
  // moves.
  void check();
  // After check(): refuses (std::runtime_error naming the joint, the registers and their
  // values) a joint whose positions lowest_rad..highest_rad map outside its servo's goal range.
  void check_range(int joint, double lowest_rad, double highest_rad) const;
  // After check(): whether torque on at `position_rad` keeps `joint`'s Present Position. In
  // Operating Mode 3 the servo resets it into one turn when torque comes on [XM] (Homing
  // Offset + 0..4095): beyond that turn the servo would drive the arm a turn away. Always
  // true in mode 4.
  bool torque_on_keeps_position(int joint, double position_rad) const;
  // After check(): where `joint` may be when its torque comes back on [rad], lowest first: its
  // goal range (Min/Max Position Limit in mode 3) within the turn torque on resets to.
  std::pair<double, double> torque_on_range_rad(int joint) const;
  const std::vector<ServoSettings>& settings() const { return settings_; }
  // After check(): the bus budget of one period of `period_s` with these servos' Return Delay
  // Times and the adapter's latency timer (bus_budget.h: check_period_fits, which throws
  // std::runtime_error when it does not fit and appends advice to `warnings`).
  BusBudget check_period_fits(double period_s, std::vector<std::string>& warnings) const;
  // Torque off, firmware P/I/D gains from the robot file, watchdog off.
  void configure();
  // Goal = present position, torque on, watchdog armed (×20 ms, 0 = off). Until then the
  // time-outs allow for a loaded machine (25 ms of slack); from then on, for the loop (3 ms).
  void start(const plant::JointVectord& hold, int watchdog_20ms);
  // After start(): Torque Enable (64) of `joint`'s servo, an acknowledged write (throws
  // std::runtime_error naming the servo if it does not acknowledge). The goals keep being
  // written with torque off (RAM items [XM]); torque on drives to the last one. In Operating
  // Mode 3 a servo resets its Present Position into one turn when torque comes on [XM]: check
  // torque_on_keeps_position() for the arm's positions first.
  void set_torque(int joint, bool on);
  // Hold the last goal (or torque off), disarm the watchdog: every servo, even if one fails or
  // the port does. Never throws for the bus: the report says what each servo acknowledged.
  StopReport stop(bool torque_off);

  struct State {
    plant::JointVectord position_rad, velocity_rad_s, duty;  // (n)
    std::vector<int> missing;                                // consecutive missed replies per servo
    bool alert = false;  // a servo reported a latched hardware error
  };
  // Sync Read of present PWM, load, velocity and position; missing replies keep the previous
  // values and count in `missing`. Allocation free once `state` has been read into.
  void read(State& state);
  // Read with Fast Sync Read (0x8A) instead: one status for all the servos (X-series firmware
  // that supports it: docs/deploy.md, "Fast Sync Read"); a servo that misses its slot loses
  // the period's reading of every servo. Also changes check_period_fits' budget.
  void set_fast_sync_read(bool on) { fast_sync_read_ = on; }
  bool fast_sync_read() const { return fast_sync_read_; }
  // Sync Write of goal positions [rad] (rounded to ticks, clamped into each servo's goal range
  // so that the firmware never refuses one silently: clamped_goals() counts those, which the
  // checks before the run keep at 0). Allocation free.
  void write_goals(const plant::JointVectord& goal_rad);
  long clamped_goals() const { return clamped_goals_; }
  // Reads the Hardware Error Status of every servo: "servo ID 3: hardware error status 0x20".
  std::string hardware_errors();

  const std::vector<std::uint8_t>& ids() const { return ids_; }
  int timeouts() const { return bus_.timeouts(); }
  dxl::Transport& transport() { return *port_; }
  int crc_errors() const { return bus_.crc_errors(); }

 private:
  ServoBus(std::unique_ptr<dxl::SerialPort> owned, const std::string& port,
           const plant::RobotDescription& robot, dxl::Transport* transport = nullptr);
  std::optional<std::uint32_t> read_item(std::uint8_t id, dxl::xseries::Item item);
  std::optional<std::uint8_t> write_item(std::uint8_t id, dxl::xseries::Item item, std::uint32_t v);
  void must_write(int joint, dxl::xseries::Item item, std::uint32_t v, const char* what);

  const plant::RobotDescription& robot_;
  std::string port_name_;
  int baud_;
  std::unique_ptr<dxl::SerialPort> owned_port_;  // when the bus opened the port itself
  dxl::Transport* port_;
  dxl::BusClient bus_;
  std::vector<std::uint8_t> ids_;
  std::vector<std::string> names_;
  std::vector<ServoSettings> settings_;  // per servo, read by check()
  double usb_latency_s_ = 0.0;  // the adapter's latency timer (sysfs), read once at opening
  double loop_margin_s_ = 0.0;  // the time-outs' margin from start() on (set-up's is wider)
  long clamped_goals_ = 0;
  bool fast_sync_read_ = false;
  int watchdog_20ms_ = 0;                // armed by start() ...
  std::vector<bool> watchdog_armed_;     // ... and acknowledged, per servo
  std::vector<dxl::SyncReply> replies_;  // the loop's Sync Read buffers, reused every period
  dxl::Bytes goal_data_;                 // the loop's Sync Write data, reused every period
};

// Switches the servos off when a run ends by an exception. Armed before torque is switched on:
// switch_off() (or the destructor, while still armed) turns torque off and disarms the watchdog
// of every servo, keeping what it could confirm in report() (the exception in flight is the one
// to report);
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
  // What switch_off() could confirm (empty before it ran).
  const std::string& report() const { return report_; }

 private:
  ServoBus* servos_;
  std::string report_;
};

}  // namespace smc::deploy
