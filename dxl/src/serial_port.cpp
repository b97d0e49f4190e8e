#include "smc/dxl/serial_port.h"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <utility>

namespace smc::dxl {
namespace {

speed_t speed_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 576000:
      return B576000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 1152000:
      return B1152000;
    case 1500000:
      return B1500000;
    case 2000000:
      return B2000000;
    case 2500000:
      return B2500000;
    case 3000000:
      return B3000000;
    case 3500000:
      return B3500000;
    case 4000000:
      return B4000000;
    default:
      return 0;
  }
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what + ": " + std::strerror(errno));
}

// Raw 8N1, no flow control, reads return what is there.
void make_raw(int fd, speed_t speed, const std::string& path) {
  termios t{};
  if (::tcgetattr(fd, &t) != 0) fail(path, "not a serial port (tcgetattr)");
  ::cfmakeraw(&t);
  t.c_cflag |= CLOCAL | CREAD;
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  if (speed != 0 && (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0)) {
    fail(path, "cannot set the baud rate");
  }
  if (::tcsetattr(fd, TCSANOW, &t) != 0) fail(path, "cannot configure the port (tcsetattr)");
}

}  // namespace

bool SerialPort::supported_baud(int baud) {
  return speed_constant(baud) != 0;
}

SerialPort::SerialPort(const std::string& path, int baud) : path_(path), baud_(baud) {
  const speed_t speed = speed_constant(baud);
  if (speed == 0) {
    throw std::runtime_error(path + ": unsupported baud rate " + std::to_string(baud) +
                             " (57600, 115200, 1000000, 2000000, 3000000, 4000000, ...)");
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) fail(path, "cannot open the serial port");
  try {
    make_raw(fd_, speed, path);
  } catch (...) {
    ::close(fd_);
    throw;
  }
  // Best effort: asks the USB-serial driver for its low-latency mode (a pseudo-terminal and
  // some drivers refuse it; nothing depends on it).
  serial_struct s{};
  if (::ioctl(fd_, TIOCGSERIAL, &s) == 0) {
    s.flags |= ASYNC_LOW_LATENCY;
    (void)::ioctl(fd_, TIOCSSERIAL, &s);
  }
}

SerialPort::~SerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

void SerialPort::write_all(std::span<const std::uint8_t> bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<size_t>(n);
    } else if (n < 0 && errno != EAGAIN && errno != EINTR) {
      fail(path_, "write failed");
    } else {
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 10);
    }
  }
}

size_t SerialPort::read_some(std::span<std::uint8_t> buffer, double timeout_s) {
  pollfd p{fd_, POLLIN, 0};
  const int ms = static_cast<int>(std::ceil(std::max(0.0, timeout_s) * 1000.0));
  const int r = ::poll(&p, 1, ms);
  if (r < 0 && errno != EINTR) fail(path_, "poll failed");
  if (r <= 0) return 0;
  const ssize_t n = ::read(fd_, buffer.data(), buffer.size());
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return 0;
    fail(path_, "read failed");
  }
  return static_cast<size_t>(n);
}

void SerialPort::drain_input() {
  ::tcflush(fd_, TCIFLUSH);
}

double SerialPort::now_s() const {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void SerialPort::sleep_until_s(double t_s) {
  if (!(t_s > 0.0)) return;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_s);
  ts.tv_nsec = static_cast<long>((t_s - static_cast<double>(ts.tv_sec)) * 1e9);
  if (ts.tv_nsec >= 1000000000L) {
    ts.tv_sec += 1;
    ts.tv_nsec -= 1000000000L;
  }
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

Pty open_pty() {
  Pty pty;
  pty.master_fd = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (pty.master_fd < 0) fail("/dev/ptmx", "cannot open a pseudo-terminal");
  if (::grantpt(pty.master_fd) != 0 || ::unlockpt(pty.master_fd) != 0) {
    ::close(pty.master_fd);
    fail("/dev/ptmx", "cannot unlock the pseudo-terminal");
  }
  char name[128];
  if (::ptsname_r(pty.master_fd, name, sizeof name) != 0) {
    ::close(pty.master_fd);
    fail("/dev/ptmx", "ptsname failed");
  }
  pty.slave_path = name;
  make_raw(pty.master_fd, 0, pty.slave_path);
  ::fcntl(pty.master_fd, F_SETFL, ::fcntl(pty.master_fd, F_GETFL) | O_NONBLOCK);
  return pty;
}

}  // namespace smc::dxl
