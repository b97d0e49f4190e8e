// A serial line to the servos: a USB-serial adapter (or a pseudo-terminal for the virtual bus)
// in raw 8N1 mode, with time-outs.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "smc/dxl/transport.h"

namespace smc::dxl {

class SerialPort : public Transport {
 public:
  // Opens `path` raw, 8N1, no flow control, at `baud` (57,600 to 4,000,000 and the standard
  // rates below). Requests the driver's low-latency mode where it has one (FTDI adapters
  // otherwise buffer 16 ms). Throws std::runtime_error naming the path and the reason.
  SerialPort(const std::string& path, int baud);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  void write_all(std::span<const std::uint8_t> bytes) override;
  size_t read_some(std::span<std::uint8_t> buffer, double timeout_s) override;
  void drain_input() override;
  int baud() const override { return baud_; }
  // CLOCK_MONOTONIC (std::chrono::steady_clock on Linux) [s].
  double now_s() const override;
  // clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): an absolute deadline, resumed after a
  // signal.
  void sleep_until_s(double t_s) override;

  // Time the line needs to carry `bytes` at `baud` (10 bits a byte) [s].
  static double transfer_time_s(int baud, size_t bytes) {
    return static_cast<double>(bytes) * 10.0 / baud;
  }
  // True when `baud` is a rate this class can set.
  static bool supported_baud(int baud);

 private:
  std::string path_;
  int fd_ = -1;
  int baud_ = 0;
};

// A pseudo-terminal: `master_fd` is the device side (the virtual bus), `slave_path` what a
// client opens as its serial port. The caller closes master_fd.
struct Pty {
  int master_fd = -1;
  std::string slave_path;
};
Pty open_pty();

}  // namespace smc::dxl
