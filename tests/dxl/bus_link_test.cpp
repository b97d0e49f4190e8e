// The virtual bus's link: what a start finds at the path and what it may replace. A link a
// killed bus left (its pseudo-terminal gone, or there but unmarked) is stale; the link of a
// live bus and anything that is not a link to a pseudo-terminal are not replaced.
#include "smc/dxl/bus_link.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "smc/dxl/serial_port.h"

namespace smc::dxl {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  TempDir() {
    char name[] = "/tmp/smc-bus-link-XXXXXX";
    path = ::mkdtemp(name);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string at(const std::string& name) const { return path + "/" + name; }
  std::string path;
};

TEST(BusLink, TellsAbsentStaleLiveAndForeignPathsApart) {
  const TempDir dir;
  EXPECT_EQ(check_bus_link(dir.at("bus")).state, LinkState::kAbsent);

  std::ofstream(dir.at("file")) << "a user's file\n";
  EXPECT_EQ(check_bus_link(dir.at("file")).state, LinkState::kNotALink);
  EXPECT_EQ(check_bus_link(dir.path).state, LinkState::kNotALink);
  fs::create_symlink(dir.at("file"), dir.at("elsewhere"));
  EXPECT_EQ(check_bus_link(dir.at("elsewhere")).state, LinkState::kNotALink);

  // A pseudo-terminal number that does not exist: what a SIGKILLed bus leaves.
  fs::create_symlink("/dev/pts/999999", dir.at("gone"));
  const LinkCheck gone = check_bus_link(dir.at("gone"));
  EXPECT_EQ(gone.state, LinkState::kStale);
  EXPECT_EQ(gone.target, "/dev/pts/999999");

  Pty pty = open_pty();
  fs::create_symlink(pty.slave_path, dir.at("bus"));
  EXPECT_EQ(check_bus_link(dir.at("bus")).state, LinkState::kStale);  // nobody marks it
  {
    const BusLinkMark mark(pty.slave_path);
    EXPECT_EQ(check_bus_link(dir.at("bus")).state, LinkState::kLive);
    // A client's flock on the same pseudo-terminal is independent of the mark.
    EXPECT_NO_THROW(SerialPort(dir.at("bus"), 1000000));
  }
  EXPECT_EQ(check_bus_link(dir.at("bus")).state, LinkState::kStale);  // the bus ended
  ::close(pty.master_fd);
  EXPECT_EQ(check_bus_link(dir.at("bus")).state, LinkState::kStale);  // and its pty is gone
}

}  // namespace
}  // namespace smc::dxl
