#include "smc/dxl/serial_port.h"

#include <fcntl.h>
#include <linux/serial.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "smc/dxl/control_table.h"
#include "termios2.h"

namespace smc::dxl {
namespace {

// The termios constant of an X-series rate; 0 for 4,500,000, which has none (set with
// termios2: termios2.h).
speed_t speed_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 1000000:
      return B1000000;
    case 2000000:
      return B2000000;
    case 3000000:
      return B3000000;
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

// A Unix 98 pseudo-terminal's client side (/dev/pts/N): majors 136..143 (the kernel's
// devices.txt).
bool is_pty_slave(int fd) {
  struct stat st {};
  return ::fstat(fd, &st) == 0 && S_ISCHR(st.st_mode) && ::major(st.st_rdev) >= 136 &&
         ::major(st.st_rdev) <= 143;
}

[[noreturn]] void held(const std::string& path) {
  const std::string holder = port_holder(path);
  throw std::runtime_error(path + ": another process holds the port" +
                           (holder.empty() ? std::string() : " (" + holder + ")") +
                           ": one master per bus, a second smc deploy, record or calibrate on it "
                           "is refused; stop the other one first");
}

}  // namespace

int line_speed_bps(int fd) {
  return detail::speed_bps(fd);
}

std::string port_holder(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  // /proc/locks: "1: FLOCK  ADVISORY  WRITE 1234 00:05:93 0 EOF" (pid, MAJ:MIN:inode of the
  // file's file system in hex, hex, decimal).
  std::ifstream locks("/proc/locks");
  std::string line;
  const std::string key = [&] {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%02x:%02x:%llu", ::major(st.st_dev), ::minor(st.st_dev),
                  static_cast<unsigned long long>(st.st_ino));
    return std::string(buf);
  }();
  while (std::getline(locks, line)) {
    std::istringstream in(line);
    std::string index, kind, mode, type, id;
    long pid = 0;
    if (!(in >> index >> kind)) continue;
    if (kind == "->") in >> kind;  // a waiter
    if (kind != "FLOCK" || !(in >> mode >> type >> pid >> id) || id != key || pid <= 0) continue;
    std::ifstream cmdline("/proc/" + std::to_string(pid) + "/cmdline");
    std::string command, arg;
    while (std::getline(cmdline, arg, '\0')) command += (command.empty() ? "" : " ") + arg;
    std::replace(command.begin(), command.end(), '\n', ' ');
    if (command.size() > 120) command = command.substr(0, 117) + "...";
    return "PID " + std::to_string(pid) + (command.empty() ? "" : ": " + command);
  }
  return {};
}

bool SerialPort::supported_baud(int baud) {
  return xseries::baud_index_of(baud).has_value();
}

SerialPort::SerialPort(const std::string& path, int baud) : path_(path), baud_(baud) {
  if (!supported_baud(baud)) {
    throw std::runtime_error(path + ": " + std::to_string(baud) + " bps is not an X-series " +
                             "Baud Rate (" + std::string(xseries::kBaudRatesText) + ")");
  }
  fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0 && errno == EBUSY) held(path);  // TIOCEXCL of another opener
  if (fd_ < 0) fail(path, "cannot open the serial port");
  try {
    // One master per bus: flock covers every process that asks (ours, root included);
    // TIOCEXCL refuses any later open(2) by a process without CAP_SYS_ADMIN (a terminal
    // program, Dynamixel Wizard). Not on a pseudo-terminal: `smc virtual-bus` holds its client
    // side open (bus_link.h), so the flag would outlive a client killed without closing it.
    if (::isatty(fd_) == 0) fail(path, "not a serial port (isatty)");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      if (errno == EWOULDBLOCK) held(path);
      fail(path, "cannot lock the serial port (flock)");
    }
    if (!is_pty_slave(fd_)) (void)::ioctl(fd_, TIOCEXCL);
    const speed_t speed = speed_constant(baud);
    make_raw(fd_, speed, path);
    if (speed == 0 && !detail::set_speed_bps(fd_, baud)) {
      fail(path, "cannot set " + std::to_string(baud) + " bps (termios2)");
    }
    ::tcflush(fd_, TCIOFLUSH);  // what an earlier client left unread is not for this one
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
  if (fd_ < 0) return;
  if (!is_pty_slave(fd_)) (void)::ioctl(fd_, TIOCNXCL);
  ::close(fd_);  // releases the flock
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
