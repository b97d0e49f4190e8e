// The bus client against a scripted transport: a reply that arrives after its transaction
// timed out must not be taken for the answer to the next one (a status packet does not say
// which instruction it answers).
#include "smc/dxl/bus_client.h"

#include <gtest/gtest.h>

#include <deque>
#include <utility>

#include "smc/dxl/control_table.h"

namespace smc::dxl {
namespace {

// Replies scripted per instruction: (delay after the write [s], bytes), on a simulated clock.
class ScriptedLine final : public Transport {
 public:
  std::deque<std::pair<double, Bytes>> script;  // one entry consumed per write
  void write_all(std::span<const std::uint8_t>) override {
    if (script.empty()) return;
    pending_.push_back({now_ + script.front().first, script.front().second});
    script.pop_front();
  }
  size_t read_some(std::span<std::uint8_t> buffer, double timeout_s) override {
    const double until = now_ + timeout_s;
    double next = until;
    for (const auto& p : pending_) next = std::min(next, p.first);
    now_ = std::max(now_, next);
    size_t n = 0;
    for (auto it = pending_.begin(); it != pending_.end();) {
      if (it->first <= now_ && n + it->second.size() <= buffer.size()) {
        std::copy(it->second.begin(), it->second.end(), buffer.begin() + static_cast<long>(n));
        n += it->second.size();
        it = pending_.erase(it);
      } else {
        ++it;
      }
    }
    return n;
  }
  void drain_input() override {
    for (auto it = pending_.begin(); it != pending_.end();) {
      it = it->first <= now_ ? pending_.erase(it) : std::next(it);
    }
  }
  int baud() const override { return 1000000; }
  double now_s() const override { return now_; }
  void sleep_until_s(double t) override { now_ = std::max(now_, t); }

 private:
  double now_ = 0.0;
  std::deque<std::pair<double, Bytes>> pending_;  // (arrival time, bytes)
};

Bytes u32(std::uint32_t v) {
  return {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
          static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)};
}

TEST(BusClient, ALateReplyIsNotTakenForTheNextTransactionsAnswer) {
  namespace x = xseries;
  ScriptedLine line;
  BusClient bus(line, 0.003);
  bus.set_reply_delays(0.0, 0.0);
  // Max Position Limit (4095) answers 4 ms late — after the client's time-out (~3 ms) — and
  // the Min Position Limit read asked next (0) takes 2 ms: without care the late 4095 arrives
  // first and passes for the Min.
  line.script.push_back({0.004, encode_status(1, 0, u32(4095))});
  line.script.push_back({0.002, encode_status(1, 0, u32(0))});
  EXPECT_FALSE(bus.read(1, x::kMaxPositionLimit));   // timed out
  EXPECT_EQ(bus.read(1, x::kMinPositionLimit), 0u);  // not the late 4095
  EXPECT_EQ(bus.timeouts(), 1);
}

}  // namespace
}  // namespace smc::dxl
