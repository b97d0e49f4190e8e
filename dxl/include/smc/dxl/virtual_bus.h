// A virtual servo bus: one X-series servo per joint of a simulated arm, answering Protocol
// 2.0 instructions as strictly as the ROBOTIS e-manual describes them — the whole control
// table of its model (xseries::model_table: the XL330-M288's and XL330-M077's own, the
// XM430-W350's 0..661 for the others; indirect items, factory values, R/RW, ranges, EEPROM
// locked with torque on),
// the status packet's error codes (Data Range, Length, Limit, Access, Instruction), Status
// Return Level, Bus Watchdog, Reg Write/Action, Bulk Read/Write, Factory Reset, Clear, ID and
// baud changes — while the Bullet plant moves in time. Fault injection for the runtime's
// tests: dropped replies, corrupted CRCs, a latched overload. docs/deploy.md, "The virtual
// bus: what it enforces", lists each rule with its e-manual page and its test.
//
// The core is free of I/O and of the wall clock (handle() turns an instruction into status
// packets, advance_to() moves plant time) so that it can be tested byte by byte and driven by
// a simulated clock; serve() runs it on a pseudo-terminal in real time, with the line timing
// of line_timing.h.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "smc/dxl/control_table.h"
#include "smc/dxl/protocol.h"
#include "smc/plant/plant.h"

namespace smc::dxl {

struct VirtualBusOptions {
  double drop_reply_probability = 0.0;  // each status packet is lost with this probability
  double corrupt_probability = 0.0;     // each status packet's CRC is corrupted
  double extra_latency_s = 0.0;         // delay before every reply
  int overload_joint = -1;              // joint whose servo latches an overload error ...
  double overload_at_s = 0.0;           // ... at this plant time [s]
  int silent_joint = -1;                // joint whose servo stops answering (a cable pulled) ...
  double silent_from_s = 0.0;           // ... from this plant time on [s]
  double burst_latency_s = 0.0;         // extra delay before every reply ...
  double burst_from_s = 0.0, burst_to_s = 0.0;  // ... during this plant-time window [s]
  int spike_joint = -1;             // joint whose Present Position reads `spike_rad` off ...
  double spike_at_s = 0.0;          // ... from this plant time ...
  double spike_duration_s = 0.002;  // ... for this long [s]
  double spike_rad = 0.5;
  std::uint64_t seed = 1;
  // Where the arm is at power-up [rad] (one per joint, inside the joint limits); empty: the
  // robot's home posture. It starts at rest with torque off.
  std::vector<double> initial_position_rad;
  // How the servos were configured before this run (EEPROM survives power cycles). The
  // struct's defaults are the deployment's (docs/deploy.md: 1 Mbps, no return delay, set once
  // in Dynamixel Wizard); `smc virtual-bus` defaults to the factory's (57,600 bps, 500 µs).
  int baud = 1'000'000;        // Baud Rate [bps], one of the eight X-series speeds
  int return_delay_us = 0;     // Return Delay Time [µs], even, 0..508 (factory 500)
  double usb_latency_s = 0.0;  // serve(): replies reach the client on a grid of this [s]

  void validate() const;  // throws std::invalid_argument naming the field
};

class VirtualBus {
 public:
  // The bus's arm is `model`'s robot and options (its servos are the bus's, IDs from the robot
  // file) with two changes that make it stand for a real arm on a real line: mechanical end
  // stops at the joint limits (PlantOptions::end_stops: with torque off the arm rests on them
  // instead of swinging through), and no bus latency of the plant's own (the serial line is
  // the latency).
  VirtualBus(const plant::PlantModel& model, const VirtualBusOptions& options);
  // The plant refers to the bus's own model: neither copied nor moved.
  VirtualBus(const VirtualBus&) = delete;
  VirtualBus& operator=(const VirtualBus&) = delete;

  // Moves the arm to plant time `t_s`, applying the goals and torque-enable written so far,
  // and refreshes the present values in the control tables.
  void advance_to(double t_s);
  double time_s() const { return plant_.time_s(); }

  // The status packets that answer `instruction` (none for broadcasts, a dropped reply, an
  // unknown ID, or what Status Return Level withholds), after fault injection.
  std::vector<Bytes> handle(const Packet& instruction);

  // The speed [bps] the line runs at (serve(): the pseudo-terminal's termios speed); a servo
  // whose Baud Rate differs does not hear the instructions (counted). 0: every servo hears;
  // −1: none (a speed no X-series servo runs at).
  void set_line_baud(int bps) { line_baud_ = bps; }

  // One status packet and what its timing depends on, in the order the servos answer.
  struct Reply {
    Bytes bytes;
    std::uint8_t return_delay_time;  // the servo's Return Delay Time (×2 µs)
  };
  // handle() with each reply's return delay (what serve() and a simulated clock schedule).
  std::vector<Reply> handle_timed(const Packet& instruction);
  // How long a reply sent now is held before the client sees it [s]: the injected extra and
  // burst latencies (a loaded host, a slow adapter). It does not occupy the line.
  double reply_hold_s() const;

  const plant::Plant& plant() const { return plant_; }
  int replies_dropped() const { return stats_.replies_dropped; }
  int replies_corrupted() const { return stats_.replies_corrupted; }

  // What the bus saw (`smc virtual-bus --json`).
  struct Stats {
    std::map<std::string, int> packets_by_instruction;  // "ping", "write", ... "unknown"
    std::map<std::string, int> errors_by_kind;          // "data limit error", ...
    std::vector<int> refused_goal_writes;               // (n_joints)
    int replies_dropped = 0, replies_corrupted = 0;
    int baud_mismatches = 0;      // instructions a servo did not hear (other baud)
    int inter_byte_timeouts = 0;  // partial packets dropped after a silence (serve())
    int status_suppressed = 0;    // statuses Status Return Level withheld
  };
  const Stats& stats() const { return stats_; }
  // The stats as JSON text.
  std::string stats_json() const;

  // Runs the bus on the pseudo-terminal master `fd` in real time until `stop` is set.
  void serve(int fd, const std::atomic<bool>& stop);

 private:
  struct Servo {
    std::uint8_t id;
    int joint;
    const xseries::ModelTable* model = nullptr;             // its model's items, ranges and units
    std::array<std::uint8_t, xseries::kTableSize> table{};  // (0 .. model->size − 1 used)
    double last_instruction_s = 0.0;
    Bytes registered;                    // a Reg Write's address (2) and data, until Action
    std::int64_t turn_offset_ticks = 0;  // Clear, torque on in mode 3: turns dropped [ticks]
    double temperature_c = 25.0;
  };
  Servo* find(std::uint8_t id);
  std::uint32_t get(const Servo& s, std::uint16_t address, std::uint8_t size) const;
  void set(Servo& s, std::uint16_t address, std::uint8_t size, std::uint32_t value);
  std::uint8_t write(Servo& s, std::uint16_t address, std::span<const std::uint8_t> data);
  bool read(const Servo& s, std::uint16_t address, std::uint16_t length, Bytes& out) const;
  std::uint16_t indirect_target(const Servo& s, std::uint16_t address) const;
  void reset_ram(Servo& s);
  void reset_for_mode(Servo& s);
  void factory_reset(Servo& s, std::uint8_t option);
  bool hears(const Servo& s);
  std::uint8_t status_return_level(const Servo& s) const;
  // Whether `s` sends a status for `instruction`: Status Return Level, then the faults
  // (silent servo, dropped reply); counts what it withholds.
  bool lets_out(const Servo& s, std::uint8_t instruction);
  std::uint8_t alert_bit(const Servo& s) const;
  void corrupt_maybe(Bytes& packet);  // fault injection: a bad CRC
  void answer(Servo& s, std::uint8_t instruction, std::uint8_t error,
              std::span<const std::uint8_t> params, std::vector<Reply>& out);
  void count_error(std::uint8_t error);

  // write()'s scratch (capacity reused): where each byte goes, the items it touches.
  struct TouchedItem {
    xseries::ItemInfo item;
    std::array<std::uint8_t, 4> bytes{};
    std::uint8_t seen = 0;  // bit mask of the item's bytes written
  };
  std::vector<std::uint16_t> write_targets_;
  std::vector<TouchedItem> write_items_;

  const plant::PlantModel model_;  // (before plant_, which refers to it)
  plant::Plant plant_;
  VirtualBusOptions options_;
  std::vector<Servo> servos_;
  std::mt19937_64 rng_;
  int line_baud_ = 0;
  Stats stats_;
};

}  // namespace smc::dxl
