#include "smc/deploy/bus_budget.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "smc/dxl/protocol.h"

namespace smc::deploy {

int sync_write_bytes(int servos, int data_bytes) {
  return 10 + 4 + servos * (1 + data_bytes);
}

int sync_read_bytes(int servos) {
  return 10 + 4 + servos;
}

int status_bytes(int data_bytes) {
  return 11 + data_bytes;
}

int write_bytes(int data_bytes) {
  return 10 + 2 + data_bytes;
}

double torque_switch_s(const BusBudget& budget, int servos) {
  if (budget.baud <= 0 || servos <= 0) return 0.0;
  const double return_delay_s = budget.fast_sync_read || budget.servos == 0
                                    ? budget.first_return_delay_s
                                    : budget.return_delays_s / static_cast<double>(budget.servos);
  const double one = (write_bytes(1) + status_bytes(0)) * 10.0 / budget.baud + return_delay_s +
                     budget.usb_latency_s;
  return servos * one;
}

namespace {
constexpr int kReadBytes = 12;  // present PWM, load, velocity and position, per servo

// Bytes the servos answer one period's read with: a status each, or one Fast Sync Read status.
int read_reply_bytes(int servos, bool fast_sync_read) {
  return fast_sync_read ? static_cast<int>(dxl::fast_sync_read_status_bytes(
                              static_cast<size_t>(servos), kReadBytes))
                        : servos * status_bytes(kReadBytes);
}
}  // namespace

BusBudget period_budget(int baud, const std::vector<int>& return_delay_us, double usb_latency_s,
                        bool fast_sync_read) {
  BusBudget b;
  b.baud = baud;
  b.servos = static_cast<int>(return_delay_us.size());
  b.fast_sync_read = fast_sync_read;
  const int replies = read_reply_bytes(b.servos, fast_sync_read);
  b.bytes = sync_write_bytes(b.servos, 4) + sync_read_bytes(b.servos) + replies;
  b.line_s = b.bytes * 10.0 / baud;
  if (!return_delay_us.empty()) b.first_return_delay_s = return_delay_us.front() * 1e-6;
  if (fast_sync_read) {
    b.return_delays_s = b.first_return_delay_s;
  } else {
    for (const int us : return_delay_us) b.return_delays_s += us * 1e-6;
  }
  b.usb_latency_s = usb_latency_s;
  b.total_s = b.line_s + b.return_delays_s + b.usb_latency_s;
  return b;
}

std::optional<std::string> budget_refusal(const BusBudget& b, double period_s) {
  if (b.total_s <= kBusShareOfPeriod * period_s) return std::nullopt;
  std::string parts = fmt::format("{} bytes on the line: {:.2f} ms", b.bytes, 1e3 * b.line_s);
  if (b.return_delays_s > 0.0) {
    parts += fmt::format(", Return Delay Times: {:.2f} ms", 1e3 * b.return_delays_s);
  }
  if (b.usb_latency_s > 0.0) {
    parts += fmt::format(", the adapter's latency timer: {:.1f} ms", 1e3 * b.usb_latency_s);
  }
  // The changes that make it fit, tried in this order until it does.
  std::vector<std::string> fixes;
  double line_s = b.line_s, delays_s = b.return_delays_s, usb_s = b.usb_latency_s;
  const double budget_s = kBusShareOfPeriod * period_s;
  if (b.baud < 1000000 && line_s + delays_s + usb_s > budget_s) {
    line_s = b.bytes * 10.0 / 1e6;
    fixes.push_back("use 1,000,000 baud (the servos' Baud Rate (8) = 3, set with torque off)");
  }
  if (delays_s > 0.0 && line_s + delays_s + usb_s > budget_s) {
    delays_s = 0.0;
    fixes.push_back("set the servos' Return Delay Time (9) to 0 with torque off");
  }
  if (usb_s > 0.001 && line_s + delays_s + usb_s > budget_s) {
    usb_s = 0.001;
    fixes.push_back("lower the adapter's latency timer to 1 ms");
  }
  std::string advice;
  for (size_t k = 0; k < fixes.size(); ++k) {
    advice += (k == 0 ? "" : (k + 1 == fixes.size() ? " and " : ", ")) + fixes[k];
  }
  advice = line_s + delays_s + usb_s <= budget_s
               ? advice + ", or use a longer control period"
               : (advice.empty() ? "" : advice + ", and ") + "use a longer control period";
  if (!b.fast_sync_read) {  // the same bus read with Fast Sync Read
    const int fast_bytes =
        b.bytes - read_reply_bytes(b.servos, false) + read_reply_bytes(b.servos, true);
    const double fast_s = fast_bytes * 10.0 / b.baud + b.first_return_delay_s + b.usb_latency_s;
    if (fast_s <= budget_s) {
      advice += fmt::format(
          "; or read with --fast-sync-read ({:.1f} ms: one reply, one Return Delay Time; "
          "servo firmware that has Fast Sync Read)",
          1e3 * fast_s);
    }
  }
  return fmt::format(
      "{} servos at {} baud need about {:.1f} ms per period ({}); the gain file asks {:.1f} ms "
      "and the bus may take {:.0f}% of it: {}",
      b.servos, b.baud, 1e3 * b.total_s, parts, 1e3 * period_s, 100 * kBusShareOfPeriod, advice);
}

std::optional<double> usb_latency_timer_s(const std::string& port) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path device = fs::canonical(port, ec);
  if (ec) return std::nullopt;
  const fs::path timer =
      fs::path("/sys/bus/usb-serial/devices") / device.filename() / "latency_timer";
  std::ifstream in(timer);
  double ms = 0.0;
  if (!(in >> ms) || ms < 0.0) return std::nullopt;
  return ms * 1e-3;
}

std::string latency_timer_advice(const std::string& port, double latency_s) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const std::string tty = fs::canonical(port, ec).filename().string();
  return fmt::format(
      "{}: the USB adapter's latency timer is {:.0f} ms, so each reply can wait that long; "
      "set it to 1 ms: echo 1 | sudo tee /sys/bus/usb-serial/devices/{}/latency_timer (or a "
      "udev rule: ATTR{{latency_timer}}=\"1\")",
      port, 1e3 * latency_s, tty.empty() ? "ttyUSB0" : tty);
}

BusBudget check_period_fits(const std::string& port, int baud,
                            const std::vector<int>& return_delay_us, double usb_latency_s,
                            double period_s, std::vector<std::string>& warnings,
                            bool fast_sync_read) {
  const BusBudget budget = period_budget(baud, return_delay_us, usb_latency_s, fast_sync_read);
  const bool slow_adapter = usb_latency_s > 0.001;
  if (const auto refusal = budget_refusal(budget, period_s)) {
    throw std::runtime_error(
        *refusal + (slow_adapter ? ". " + latency_timer_advice(port, usb_latency_s) : ""));
  }
  if (slow_adapter) warnings.push_back(latency_timer_advice(port, usb_latency_s));
  return budget;
}

}  // namespace smc::deploy
