// The kernel's termios2 interface (TCGETS2/TCSETS2 with BOTHER): any baud rate in bps, for the
// X-series' 4,500,000 that has no Bxxx constant. In its own translation unit because
// <asm/termbits.h> and <termios.h> define the same names.
#pragma once

namespace smc::dxl::detail {

// Sets the line's input and output speed to `bps` (BOTHER); false with errno on failure.
bool set_speed_bps(int fd, int bps);
// The line's output speed [bps] as the kernel holds it (a Bxxx constant or BOTHER alike); 0
// when `fd` is not a terminal.
int speed_bps(int fd);

}  // namespace smc::dxl::detail
