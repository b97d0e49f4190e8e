#include "termios2.h"

#include <asm/termbits.h>
#include <sys/ioctl.h>

namespace smc::dxl::detail {

bool set_speed_bps(int fd, int bps) {
  termios2 t{};
  if (::ioctl(fd, TCGETS2, &t) != 0) return false;
  t.c_cflag &= ~static_cast<tcflag_t>(CBAUD | (CBAUD << IBSHIFT));
  t.c_cflag |= BOTHER | (BOTHER << IBSHIFT);
  t.c_ispeed = static_cast<speed_t>(bps);
  t.c_ospeed = static_cast<speed_t>(bps);
  return ::ioctl(fd, TCSETS2, &t) == 0;
}

int speed_bps(int fd) {
  termios2 t{};
  if (::ioctl(fd, TCGETS2, &t) != 0) return 0;
  return static_cast<int>(t.c_ospeed);
}

}  // namespace smc::dxl::detail
