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
  // Opens `path` raw, 8N1, no flow control, at `baud` (one of the eight X-series Baud Rates,
  // xseries::baud_of_index; 4,500,000 through termios2). One master per bus: the port is
  // locked for this object's lifetime (flock, and TIOCEXCL on a real serial port), and a port
  // another opener holds is refused ("another process holds the port (PID 1234: smc deploy
  // ...)"). Requests the driver's low-latency mode where it has one (FTDI adapters otherwise
  // buffer 16 ms). Throws std::runtime_error naming the path and the reason.
  SerialPort(const std::string& path, int baud);
  // Closes the port, which releases the lock.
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
  // True when `baud` is an X-series Baud Rate (the rates this class sets).
  static bool supported_baud(int baud);

 private:
  std::string path_;
  int fd_ = -1;
  int baud_ = 0;
};

// The speed [bps] the terminal `fd` is set to, as the kernel holds it (termios2: also a rate
// without a Bxxx constant, 4,500,000); 0 when `fd` is not a terminal.
int line_speed_bps(int fd);

// Who holds the flock on `path`: "PID 1234: smc deploy --port /dev/ttyUSB0 ..." from
// /proc/locks and /proc/PID/cmdline; empty when nobody does or it cannot be told.
std::string port_holder(const std::string& path);

// A pseudo-terminal: `master_fd` is the device side (the virtual bus), `slave_path` what a
// client opens as its serial port. The caller closes master_fd.
struct Pty {
  int master_fd = -1;
  std::string slave_path;
};
Pty open_pty();

}  // namespace smc::dxl
