// Timing of a Dynamixel bus as pure functions of the configuration, so that the virtual bus's
// serve() and a simulated-clock transport compute the same instants.
//
// A byte is 10 bits on the line (8N1: start, 8 data, stop); a servo starts its status packet
// Return Delay Time × 2 µs after the instruction's last byte (e-manual,
// _includes/en/dxl/control_table_return_delay_time.md: "0 ~ 254, 2 µs"); a USB adapter holds
// received bytes until its latency timer expires (FTDI: 16 ms by default, 1 ms when set low;
// e-manual control_table_baudrate_2 notes it for U2D2), modelled as deliveries on a grid.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace smc::dxl {

// [s] that `bytes` take on the line at `baud` bps (8N1).
inline double line_time_s(int baud, std::size_t bytes) {
  return 10.0 * static_cast<double>(bytes) / static_cast<double>(baud);
}

// [s] a servo waits after an instruction before its status packet (Return Delay Time, 2 µs).
inline double return_delay_s(std::uint8_t return_delay_time) {
  return 2e-6 * return_delay_time;
}

// [s] of silence after which a partial packet is dropped and the receiver looks for a new
// header. The e-manual gives no figure; 10 byte times, and at least 2 ms (what a loaded
// Linux client can pause inside one write), is the conservative choice here.
inline double inter_byte_timeout_s(int baud) {
  const double ten_bytes = line_time_s(baud, 10);
  return ten_bytes > 2e-3 ? ten_bytes : 2e-3;
}

// [s] when the host sees a reply whose last byte arrived at `ready_s`, through an adapter whose
// latency timer is `usb_latency_s` (0: at once): the next tick of the timer's grid.
inline double usb_delivery_s(double ready_s, double usb_latency_s) {
  if (!(usb_latency_s > 0.0)) return ready_s;
  return std::ceil(ready_s / usb_latency_s) * usb_latency_s;
}

// [s] when a status packet of `reply_bytes` has arrived completely: the servo starts its
// Return Delay Time after `previous_end_s` — the end of the instruction for the first servo
// that answers, the end of the previous status for the next one of a Sync/Bulk Read (each
// waits for the line to be free) — and sends at `baud`.
inline double reply_end_s(int baud, std::size_t reply_bytes, std::uint8_t return_delay_time,
                          double previous_end_s) {
  return previous_end_s + return_delay_s(return_delay_time) + line_time_s(baud, reply_bytes);
}

}  // namespace smc::dxl
