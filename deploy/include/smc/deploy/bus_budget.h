// The time one control period needs on the bus, computed before the loop starts, so that a
// period the line cannot carry is refused with its numbers instead of failing as time-outs.
// Per period the runtime sends one Sync Write of goal positions and one Sync Read of present
// PWM, load, velocity and position, and every servo answers the Sync Read in turn, each after
// its Return Delay Time (Protocol 2.0 packet layout: ROBOTIS e-manual, "Protocol 2.0",
// https://emanual.robotis.com/docs/en/dxl/protocol2/; 8N1 framing: 10 bits a byte).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace smc::deploy {

struct BusBudget {
  int baud = 0;
  int servos = 0;
  int bytes = 0;                      // every byte of one period, both directions
  double line_s = 0.0;                // those bytes on the line: bytes · 10 / baud [s]
  double return_delays_s = 0.0;       // Σ Return Delay Time of the servos [s]
  double usb_latency_s = 0.0;         // an adapter's latency timer, once per Sync Read [s]
  double total_s = 0.0;               // the sum [s]
  bool fast_sync_read = false;        // read with Fast Sync Read (one status for all the servos)
  double first_return_delay_s = 0.0;  // the first servo's Return Delay Time [s]
};

// Bytes of a Sync Write of `data_bytes` to each of `servos` servos: header, ID, length,
// instruction, CRC (10), address and length (4), and ID + data per servo.
int sync_write_bytes(int servos, int data_bytes);
// Bytes of a Sync Read instruction to `servos` servos: 10 + 4 + one ID each.
int sync_read_bytes(int servos);
// Bytes of one status packet carrying `data_bytes`: header, ID, length, instruction, error,
// CRC (11) and the data.
int status_bytes(int data_bytes);
// Bytes of a Write instruction of `data_bytes`: header, ID, length, instruction, CRC (10),
// address (2) and the data.
int write_bytes(int data_bytes);

// The time `smc record --torque-off` adds to the sample that switches `servos` servos: one
// acknowledged Write of Torque Enable (64, one byte) each, the instruction and its status on
// the line at `baud`, the servo's Return Delay Time (here the average of `budget`'s) and the
// adapter's latency timer once per status [s].
double torque_switch_s(const BusBudget& budget, int servos);

// The budget of one period of the runtime: goals (4 bytes a servo) written, 12 bytes a servo
// read (docs/deploy.md), at `baud`, with each servo's Return Delay Time [µs] and an adapter
// latency timer [s] (0 for none). With `fast_sync_read` the read is one Fast Sync Read status
// (8 + N · 16 bytes) after the first servo's Return Delay Time only.
BusBudget period_budget(int baud, const std::vector<int>& return_delay_us, double usb_latency_s,
                        bool fast_sync_read = false);

// The fraction of the control period the bus may take; the rest is the computation's and the
// scheduler's.
inline constexpr double kBusShareOfPeriod = 0.8;

// The refusal when `budget` does not fit in kBusShareOfPeriod of `period_s` ("3 servos at
// 57,600 baud need about 20.0 ms per period (...); the gain file asks 2.0 ms: ..."), saying
// when Fast Sync Read would make it fit as it is, or nullopt when it fits.
std::optional<std::string> budget_refusal(const BusBudget& budget, double period_s);

// The latency timer of a USB serial adapter behind `port` (Linux sysfs
// /sys/bus/usb-serial/devices/<tty>/latency_timer, in ms; symbolic links followed), or nullopt
// when the port is not such an adapter (a pseudo-terminal, a native UART) or it is unreadable.
std::optional<double> usb_latency_timer_s(const std::string& port);

// The time-outs' margin for scheduling slack at set-up (dxl::BusClient::set_margin_s) [s]:
// before anything moves a late answer costs nothing, and a loaded machine can keep either end
// of the line from running for tens of milliseconds. The loop keeps the client's 3 ms, which
// its period bounds. (A servo that never answers then costs set-up 10 to 22 of them.)
inline constexpr double kSetupMargin_s = 0.025;

// What to tell a user whose adapter's latency timer is above 1 ms: the command that sets it.
std::string latency_timer_advice(const std::string& port, double latency_s);

// The check made after reading the servos' settings (ServoBus::check_period_fits): the budget
// of a period on `port` at `baud` with the adapter's latency timer `usb_latency_s` (0: none);
// throws std::runtime_error with budget_refusal's sentence (and the latency advice) when it
// does not fit `period_s`; otherwise returns it, appending the latency advice to `warnings`
// when the timer is above 1 ms.
BusBudget check_period_fits(const std::string& port, int baud,
                            const std::vector<int>& return_delay_us, double usb_latency_s,
                            double period_s, std::vector<std::string>& warnings,
                            bool fast_sync_read = false);

}  // namespace smc::deploy
