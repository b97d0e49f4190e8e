// The serial port over a pseudo-terminal: raw bytes both ways, time-outs, refused paths and
// rates, the X-series' eight Baud Rates (4.5 Mbps included), one master per port.
#include "smc/dxl/serial_port.h"

#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <chrono>

#include "smc/dxl/protocol.h"

namespace smc::dxl {
namespace {

TEST(SerialPort, CarriesPacketsOverAPseudoTerminal) {
  const Pty pty = open_pty();
  SerialPort port(pty.slave_path, 1000000);
  const Bytes packet = ping(1);
  port.write_all(packet);
  // The device side sees exactly the packet.
  Bytes got(64);
  pollfd p{pty.master_fd, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  const ssize_t n = ::read(pty.master_fd, got.data(), got.size());
  ASSERT_EQ(n, static_cast<ssize_t>(packet.size()));
  got.resize(static_cast<size_t>(n));
  EXPECT_EQ(got, packet);
  // And the answer comes back through read_some.
  const Bytes status = encode_status(1, 0, Bytes{0x06, 0x04, 0x26});
  ASSERT_EQ(::write(pty.master_fd, status.data(), status.size()),
            static_cast<ssize_t>(status.size()));
  Bytes buffer(64);
  StreamParser parser;
  for (int i = 0; i < 10 && !parser.has_partial(); ++i) {
    const size_t k = port.read_some(buffer, 0.5);
    parser.feed(std::span<const std::uint8_t>(buffer.data(), k));
  }
  const auto reply = parser.next();
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->params, (Bytes{0x06, 0x04, 0x26}));
  ::close(pty.master_fd);
}

TEST(SerialPort, ReadTimesOut) {
  const Pty pty = open_pty();
  SerialPort port(pty.slave_path, 57600);
  Bytes buffer(16);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(port.read_some(buffer, 0.05), 0u);
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.04);
  ::close(pty.master_fd);
}

TEST(SerialPort, RefusesMissingPortsAndOddRates) {
  try {
    SerialPort port("/dev/does-not-exist", 57600);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/does-not-exist: cannot open the serial port"),
              std::string::npos);
  }
  EXPECT_THROW(SerialPort("/dev/null", 12345), std::runtime_error);
  EXPECT_THROW(SerialPort("/dev/null", 57600), std::runtime_error);  // not a tty
  EXPECT_TRUE(SerialPort::supported_baud(4000000));
  EXPECT_NEAR(SerialPort::transfer_time_s(1000000, 10), 1e-4, 1e-12);
}

// The e-manual's Baud Rate (8) table, exactly: the eight speeds and nothing else (230,400,
// 250,000, 500,000, 1,500,000 are common UART rates the X series does not have).
TEST(SerialPort, AcceptsExactlyTheXSeriesBaudRates) {
  for (const int bps : {9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000})
    EXPECT_TRUE(SerialPort::supported_baud(bps)) << bps;
  for (const int bps : {0, 19200, 38400, 230400, 250000, 460800, 500000, 921600, 1500000, 5000000})
    EXPECT_FALSE(SerialPort::supported_baud(bps)) << bps;
  const Pty pty = open_pty();
  try {
    SerialPort port(pty.slave_path, 250000);
    ADD_FAILURE() << "250000 bps accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("4000000 or 4500000"), std::string::npos) << e.what();
  }
  ::close(pty.master_fd);
}

// 4,500,000 bps has no Bxxx constant: it is set through termios2 (BOTHER), and the device
// side of the pseudo-terminal reads it back.
TEST(SerialPort, SetsFourAndAHalfMegabaud) {
  const Pty pty = open_pty();
  {
    SerialPort port(pty.slave_path, 4500000);
    EXPECT_EQ(line_speed_bps(pty.master_fd), 4500000);
  }
  SerialPort port(pty.slave_path, 1000000);
  EXPECT_EQ(line_speed_bps(pty.master_fd), 1000000);
  EXPECT_EQ(line_speed_bps(-1), 0);
  ::close(pty.master_fd);
}

// One master per bus: a second opener of the same port is refused with a message naming the
// port and the holder (here this very process); the first keeps working, and once it is
// closed the port opens again.
TEST(SerialPort, ASecondOpenerIsRefusedAndTheFirstStillWorks) {
  const Pty pty = open_pty();
  {
    SerialPort first(pty.slave_path, 1000000);
    try {
      SerialPort second(pty.slave_path, 1000000);
      ADD_FAILURE() << "the second opener was not refused";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(pty.slave_path + ": another process holds the port (PID " +
                          std::to_string(::getpid())),
                std::string::npos)
          << what;
      EXPECT_NE(what.find("one master per bus"), std::string::npos) << what;
    }
    const Bytes packet = ping(1);
    first.write_all(packet);
    Bytes got(64);
    pollfd p{pty.master_fd, POLLIN, 0};
    ASSERT_EQ(::poll(&p, 1, 1000), 1);
    EXPECT_EQ(::read(pty.master_fd, got.data(), got.size()), static_cast<ssize_t>(packet.size()));
  }
  EXPECT_NO_THROW(SerialPort(pty.slave_path, 1000000));
  ::close(pty.master_fd);
}

}  // namespace
}  // namespace smc::dxl
