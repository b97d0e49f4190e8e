// The link `smc virtual-bus` makes to its pseudo-terminal (the path clients open as their
// serial port), and how the next start tells a link a killed bus left behind from one a live
// bus serves.
//
// A live virtual bus marks its pseudo-terminal: it holds the client side open with an
// open-file-description write lock (fcntl F_OFD_SETLK), which is independent of the flock
// that clients take (serial_port.h) and survives nothing — a SIGKILL closes it with the
// process. A link to a /dev/pts entry that is gone, or that nobody marks, is stale.
#pragma once

#include <string>

namespace smc::dxl {

// What is at the path a virtual bus is asked to link to.
enum class LinkState {
  kAbsent,    // nothing: make the link
  kStale,     // a symlink to a /dev/pts entry that is gone or no virtual bus marks: replace it
  kLive,      // a symlink to the pseudo-terminal of a live virtual bus: refuse
  kNotALink,  // a file, a directory, a symlink elsewhere: never replaced
};
struct LinkCheck {
  LinkState state = LinkState::kAbsent;
  std::string target;  // the symlink's target (empty when it is not a symlink)
};
// Looks at `link` without changing anything.
LinkCheck check_bus_link(const std::string& link);

// Marks the pseudo-terminal `slave_path` as a live virtual bus's for this object's lifetime
// (see above). Throws std::runtime_error naming the path when it cannot.
class BusLinkMark {
 public:
  explicit BusLinkMark(const std::string& slave_path);
  ~BusLinkMark();
  BusLinkMark(const BusLinkMark&) = delete;
  BusLinkMark& operator=(const BusLinkMark&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace smc::dxl
