// `smc virtual-bus`: a virtual Dynamixel bus on a pseudo-terminal, one X-series servo per joint
// of a simulated arm, for running the deployment runtime (or any Protocol 2.0 client) without
// hardware.
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <thread>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/deploy/servo_bus.h"
#include "smc/dxl/bus_link.h"
#include "smc/dxl/control_table.h"
#include "smc/dxl/serial_port.h"
#include "smc/dxl/virtual_bus.h"

namespace smc::app {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

struct BusArgs {
  std::string robot = "cool3";
  std::string link = "/tmp/smc-virtual-bus";
  double duration_s = 0.0;
  dxl::VirtualBusOptions faults;
  std::string overload;  // JOINT:TIME
  std::string json;      // the bus's counters, written at exit
};

int run_bus(const BusArgs& a) {
  const plant::RobotDescription robot = load_robot(a.robot);
  dxl::VirtualBusOptions options = a.faults;
  if (!dxl::xseries::baud_index_of(options.baud)) {
    throw InputError("--baud", "",
                     fmt::format("{}, expected an X-series Baud Rate: {}", options.baud,
                                 dxl::xseries::kBaudRatesText));
  }
  deploy::check_baud_of_servos(robot, options.baud);
  if (options.return_delay_us < 0 || options.return_delay_us > 508 ||
      options.return_delay_us % 2 != 0) {
    throw InputError("--return-delay-us", "",
                     fmt::format("{}, expected an even number 0..508 (Return Delay Time is in "
                                 "2 µs units, 0..254)",
                                 options.return_delay_us));
  }
  if (!(options.usb_latency_s >= 0.0 && options.usb_latency_s < 1.0)) {
    throw InputError("--usb-latency", "",
                     fmt::format("{} s, expected 0 <= latency < 1", options.usb_latency_s));
  }
  if (!(a.duration_s >= 0.0 && std::isfinite(a.duration_s))) {
    throw InputError("--duration", "",
                     fmt::format("{} s, expected > 0 (or 0: until Ctrl-C)", a.duration_s));
  }
  if (!a.overload.empty()) {
    const auto colon = a.overload.find(':');
    const std::string joint = a.overload.substr(0, colon);
    options.overload_joint = robot.arm.joint_index(joint);
    if (colon == std::string::npos || options.overload_joint < 0) {
      throw InputError("--overload", "",
                       "'" + a.overload + "', expected JOINT:TIME with a joint of " + robot.name);
    }
    const std::string time = a.overload.substr(colon + 1);
    size_t used = 0;
    try {
      options.overload_at_s = std::stod(time, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != time.size() || !std::isfinite(options.overload_at_s) ||
        options.overload_at_s < 0.0) {
      throw InputError("--overload", "",
                       "'" + a.overload + "', expected JOINT:TIME with TIME >= 0 s");
    }
  }
  auto probability = [](const char* option, double p) {
    if (!(p >= 0.0 && p <= 1.0)) throw InputError(option, "", fmt::format("{}, expected 0..1", p));
  };
  probability("--drop", options.drop_reply_probability);
  probability("--corrupt", options.corrupt_probability);
  if (!(options.extra_latency_s >= 0.0 && options.extra_latency_s < 1.0)) {
    throw InputError("--extra-latency", "",
                     fmt::format("{} s, expected 0 <= latency < 1", options.extra_latency_s));
  }
  // Only a link an earlier run left behind is replaced, never a file, a directory or the link
  // of a bus that still runs (docs/deploy.md, "A stale virtual-bus link").
  const dxl::LinkCheck link = dxl::check_bus_link(a.link);
  if (link.state == dxl::LinkState::kNotALink) {
    throw InputError("--link", "",
                     a.link + " exists and is not a link to a pseudo-terminal: not replaced");
  }
  if (link.state == dxl::LinkState::kLive) {
    throw InputError("--link", "",
                     a.link + " -> " + link.target +
                         " is served by a virtual bus that is still running: stop it, or "
                         "choose another --link");
  }
  plant::PlantOptions po;
  po.bus_latency_s = 0.0;  // the serial line is the latency
  const plant::PlantModel model(robot, po);
  dxl::VirtualBus bus(model, options);
  const dxl::Pty pty = dxl::open_pty();
  const dxl::BusLinkMark mark(pty.slave_path);  // a live bus's, to the next start
  std::error_code ec;
  if (link.state == dxl::LinkState::kStale) {
    std::printf("virtual-bus: replacing the stale link %s -> %s (its virtual bus is gone)\n",
                a.link.c_str(), link.target.c_str());
    std::filesystem::remove(a.link, ec);
  }
  std::filesystem::create_symlink(pty.slave_path, a.link, ec);
  if (ec) throw InputError("--link", "", a.link + ": cannot create the link: " + ec.message());
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::printf("virtual-bus: %s, %d servos (IDs", robot.source.c_str(), robot.arm.dof());
  for (const auto& s : robot.servos) std::printf(" %d", s.bus_id);
  std::printf(") at %d bps, return delay %d us, on %s -> %s; Ctrl-C stops\n", options.baud,
              options.return_delay_us, a.link.c_str(), pty.slave_path.c_str());
  std::fflush(stdout);
  std::thread stopper;
  if (a.duration_s > 0.0) {
    stopper = std::thread([&] {
      const auto end =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(a.duration_s);
      while (!g_stop && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      g_stop = true;
    });
  }
  bus.serve(pty.master_fd, g_stop);
  if (stopper.joinable()) stopper.join();
  ::close(pty.master_fd);
  if (std::filesystem::read_symlink(a.link, ec) == pty.slave_path)
    std::filesystem::remove(a.link, ec);
  int refused = 0;
  for (const int r : bus.stats().refused_goal_writes) refused += r;
  std::printf(
      "virtual-bus: stopped at %.2f s; %d replies dropped, %d corrupted, %d goal writes refused, "
      "%d instructions at another baud\n",
      bus.time_s(), bus.replies_dropped(), bus.replies_corrupted(), refused,
      bus.stats().baud_mismatches);
  if (!a.json.empty()) write_file_atomic(a.json, bus.stats_json());
  return 0;
}

}  // namespace

Runner add_bus_command(CLI::App& app) {
  auto args = std::make_shared<BusArgs>();
  CLI::App* sub = app.add_subcommand(
      "virtual-bus",
      "Serve a virtual Dynamixel Protocol 2.0 bus on a pseudo-terminal: one X-series servo per "
      "joint of a simulated arm, moving in real time (fault injection optional).");
  sub->add_option("--robot", args->robot, "Preset or robot YAML")->capture_default_str();
  sub->add_option("--link", args->link,
                  "Symlink to the pseudo-terminal (the port clients open); an existing file is "
                  "not replaced, nor the link of a bus still running, only a stale link a "
                  "killed run left")
      ->capture_default_str();
  sub->add_option("--duration", args->duration_s, "Stop after this long [s] (0: until Ctrl-C)")
      ->capture_default_str();
  sub->add_option("--drop", args->faults.drop_reply_probability, "Probability of dropping a reply")
      ->capture_default_str();
  sub->add_option("--corrupt", args->faults.corrupt_probability, "Probability of a corrupted CRC")
      ->capture_default_str();
  sub->add_option("--extra-latency", args->faults.extra_latency_s, "Delay before every reply [s]")
      ->capture_default_str();
  sub->add_option("--overload", args->overload, "Latch an overload error: JOINT:TIME [s]");
  sub->add_option("--seed", args->faults.seed, "Fault-injection seed")->capture_default_str();
  // The servos as a user configured them (EEPROM): the factory's values by default.
  args->faults.baud = 57600;
  args->faults.return_delay_us = 500;
  sub->add_option("--baud", args->faults.baud,
                  "The servos' Baud Rate [bps] (factory 57600): 9600, 57600, 115200, 1000000, "
                  "2000000, 3000000, 4000000 or 4500000; a client at another speed is not "
                  "answered")
      ->capture_default_str();
  sub->add_option("--return-delay-us", args->faults.return_delay_us,
                  "The servos' Return Delay Time [us], even, 0..508 (factory 500)")
      ->capture_default_str();
  sub->add_option("--usb-latency", args->faults.usb_latency_s,
                  "Emulate a USB adapter's latency timer: replies reach the client in chunks at "
                  "most every S [s] (FTDI default 0.016; 0: off)")
      ->capture_default_str();
  output_file(sub->add_option(
                  "--json", args->json,
                  "Write the bus's counters at exit (atomically): packets by instruction, errors "
                  "by kind, refused goal writes by joint, replies dropped/corrupted, baud "
                  "mismatches"),
              args->json);
  return [args] { return run_bus(*args); };
}

}  // namespace smc::app
