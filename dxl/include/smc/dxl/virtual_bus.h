// A virtual servo bus: one X-series servo per joint of a simulated arm, answering Protocol
// 2.0 instructions as the real ones do — control table (EEPROM writable only with torque off),
// hardware error status with the Alert bit, bus watchdog — while the Bullet plant moves in
// time. Fault injection for the runtime's tests: dropped replies, corrupted CRCs, a latched
// overload.
//
// The core is free of I/O (handle() turns an instruction into status packets) so that it can
// be tested byte by byte; serve() runs it on a pseudo-terminal in real time.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "smc/dxl/protocol.h"
#include "smc/plant/plant.h"

namespace smc::dxl {

struct VirtualBusOptions {
  double drop_reply_probability = 0.0;  // each status packet is lost with this probability
  double corrupt_probability = 0.0;     // each status packet's CRC is corrupted
  double extra_latency_s = 0.0;         // delay before every reply (serve())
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

  void validate() const;  // throws std::invalid_argument naming the field
};

class VirtualBus {
 public:
  // The plant model must outlive the bus; its servos are the bus's, IDs from the robot file.
  // Give the model bus_latency_s = 0: the serial line itself is the latency.
  VirtualBus(const plant::PlantModel& model, const VirtualBusOptions& options);

  // Moves the arm to plant time `t_s`, applying the goals and torque-enable written so far,
  // and refreshes the present values in the control tables.
  void advance_to(double t_s);
  double time_s() const { return plant_.time_s(); }

  // The status packets that answer `instruction` (none for broadcasts, a dropped reply, or an
  // unknown ID), after fault injection.
  std::vector<Bytes> handle(const Packet& instruction);

  const plant::Plant& plant() const { return plant_; }
  // The Return Delay Time of servo `id` (its control table, 2 µs a unit) [s]; 0 for an
  // unknown ID.
  double return_delay_s(std::uint8_t id) const;
  int replies_dropped() const { return dropped_; }
  int replies_corrupted() const { return corrupted_; }

  // Runs the bus on the pseudo-terminal master `fd` in real time until `stop` is set.
  void serve(int fd, const std::atomic<bool>& stop);

 private:
  struct Servo {
    std::uint8_t id;
    int joint;
    std::array<std::uint8_t, 256> table{};
    double last_instruction_s = 0.0;
  };
  Servo* find(std::uint8_t id);
  std::uint32_t get(const Servo& s, std::uint16_t address, std::uint8_t size) const;
  void set(Servo& s, std::uint16_t address, std::uint8_t size, std::uint32_t value);
  std::uint8_t write(Servo& s, std::uint16_t address, std::span<const std::uint8_t> data);
  Bytes status(const Servo& s, std::uint8_t error, std::span<const std::uint8_t> params);
  void deliver(Bytes packet, std::vector<Bytes>& out);

  const plant::PlantModel* model_;
  plant::Plant plant_;
  VirtualBusOptions options_;
  std::vector<Servo> servos_;
  std::mt19937_64 rng_;
  int dropped_ = 0, corrupted_ = 0;
};

}  // namespace smc::dxl
