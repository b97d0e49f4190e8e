// The deployment loop's wall-clock timing (what the lockstep tests leave out): the runtime
// drives the virtual bus on a pseudo-terminal in real time for 2 s of multi-sine after the 2 s
// move, and reports the loop period's p50/p99 and the overruns as counters, with normal
// scheduling and with SCHED_FIFO + locked memory (the second falls back to normal scheduling
// where the system refuses it: the counter `fifo` says which it got). Also the cost of one
// period's bus round trip (Sync Read + Sync Write) over the pseudo-terminal.
//   build/release/bench/deploy_bench
#include <benchmark/benchmark.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "smc/control/gains_file.h"
#include "smc/deploy/realtime.h"
#include "smc/deploy/runtime.h"
#include "smc/deploy/servo_bus.h"
#include "smc/dxl/serial_port.h"
#include "smc/dxl/virtual_bus.h"

namespace {

const std::string kGains = std::string(SMC_SOURCE_DIR) + "/tune/gains/cool3-abnftsmc.gains.yaml";

struct Bus {
  Bus()
      : robot(smc::plant::load_robot("cool3")),
        model(robot,
              [] {
                smc::plant::PlantOptions o;
                o.bus_latency_s = 0.0;
                return o;
              }()),
        bus(model, {}),
        pty(smc::dxl::open_pty()) {
    server = std::thread([this] { bus.serve(pty.master_fd, stop); });
  }
  ~Bus() {
    stop = true;
    server.join();
    ::close(pty.master_fd);
  }
  smc::plant::RobotDescription robot;
  smc::plant::PlantModel model;
  smc::dxl::VirtualBus bus;
  smc::dxl::Pty pty;
  std::atomic<bool> stop{false};
  std::thread server;
};

void BM_DeployLoopWallClock(benchmark::State& state) {
  const bool realtime = state.range(0) != 0;
  const smc::control::GainFile gains = smc::control::load_gain_file(kGains);
  bool fifo = false;
  if (realtime) {
    fifo = smc::deploy::enter_realtime({}).fifo;
  }
  smc::deploy::DeploySummary s;
  for (auto _ : state) {
    Bus bus;
    smc::deploy::DeployOptions o;
    o.port = bus.pty.slave_path;
    o.duration_s = 2.0;
    o.timeout_budget = 25;
    const std::atomic<bool> stop{false};
    s = smc::deploy::run_deploy(gains, bus.robot, o, stop);
  }
  if (realtime) {  // back to normal scheduling for the benchmarks after this one
    sched_param p{};
    sched_setscheduler(0, SCHED_OTHER, &p);
  }
  state.counters["p50_ms"] = s.period_p50_ms;
  state.counters["p99_ms"] = s.period_p99_ms;
  state.counters["overruns"] = s.overruns;
  state.counters["periods"] = s.periods;
  state.counters["timeouts"] = s.timeouts;
  state.counters["rms_mrad"] = 1e3 * s.rms_error_rad;
  state.counters["fifo"] = fifo ? 1 : 0;
}
BENCHMARK(BM_DeployLoopWallClock)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);

void BM_BusRoundTrip(benchmark::State& state) {
  Bus bus;
  smc::deploy::ServoBus servos(bus.pty.slave_path, 1000000, bus.robot);
  servos.check();
  smc::deploy::ServoBus::State reading;
  servos.read(reading);
  const smc::plant::JointVectord goal = reading.position_rad;
  for (auto _ : state) {
    servos.read(reading);
    servos.write_goals(goal);
  }
  state.counters["timeouts"] = servos.timeouts();
}
BENCHMARK(BM_BusRoundTrip)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
