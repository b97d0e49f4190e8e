// What a bus client talks through: bytes out, bytes in with a time-out, and the clock those
// time-outs and the control loop's deadlines are measured on. A serial port (serial_port.h)
// is one, on the machine's monotonic clock; a simulated line (simulated_line.h) is another,
// carrying bytes to a virtual bus in simulated time, so that a run is deterministic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace smc::dxl {

class Transport {
 public:
  virtual ~Transport() = default;
  // Writes every byte (throws std::runtime_error on failure).
  virtual void write_all(std::span<const std::uint8_t> bytes) = 0;
  // Waits up to `timeout_s` for bytes and returns how many were read into `buffer` (0: none).
  virtual size_t read_some(std::span<std::uint8_t> buffer, double timeout_s) = 0;
  // Discards whatever has been received and not read.
  virtual void drain_input() = 0;
  virtual int baud() const = 0;
  // The clock [s] (monotonic; its origin is arbitrary).
  virtual double now_s() const = 0;
  // Returns once now_s() >= t_s (an absolute deadline, so that periods do not drift).
  virtual void sleep_until_s(double t_s) = 0;
};

}  // namespace smc::dxl
