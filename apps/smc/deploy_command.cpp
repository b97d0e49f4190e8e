// `smc deploy`: drive servos over Dynamixel Protocol 2.0 with a gain file.
#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "io_options.h"
#include "scenario.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/control/gain_screen.h"
#include "smc/deploy/realtime.h"
#include "smc/deploy/recorder.h"
#include "smc/deploy/runtime.h"
#include "smc/plant/log.h"

namespace smc::app {
namespace {

std::atomic<bool> g_deploy_stop{false};
void on_deploy_signal(int) {
  g_deploy_stop = true;
}

struct DeployArgs {
  std::string gains;
  std::string robot;
  std::string out = "deploy-out";
  std::string json;
  std::string on_stop = "hold";
  deploy::DeployOptions options;
  TrajectoryArgs path = [] {
    TrajectoryArgs t;
    t.duration_s = 5.0;
    return t;
  }();
  bool realtime = false;
  deploy::RealtimeRequest rt;
  bool ignore_screen = false;
};

// Runs the runtime or the recorder and turns its failures into what the user sees: exit 3
// after torque went on (the servos were told to switch off: the message says what they
// confirmed, and the log up to the error is kept through `keep_log`), 2 when nothing was moved,
// 0 on success. Input errors propagate (main prints them, exit 2).
template <class F, class K>
int on_the_bus(F&& run, K&& keep_log) {
  try {
    run();
    return 0;
  } catch (const InputError&) {
    throw;
  } catch (const deploy::StoppedError& e) {
    std::fprintf(stderr, "smc: error: %s (stopped: %s)\n", e.what(), e.shutdown().c_str());
    if (e.log() && e.log()->size() > 0) {
      try {
        const std::string path = keep_log(*e.log());
        std::fprintf(stderr, "smc: the log up to the error (%zu samples, marked cut short): %s\n",
                     e.log()->size(), path.c_str());
      } catch (const std::exception& w) {
        std::fprintf(stderr, "smc: error: the log up to the error was not written: %s\n", w.what());
      }
    }
    return 3;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "smc: error: %s (nothing was moved)\n", e.what());
    return 2;
  }
}

int run_deploy_command(const DeployArgs& a) {
  const control::GainFile gains = control::load_gain_file(a.gains);
  if (!gains.has_checksum) {
    throw InputError(a.gains, "checksum",
                     "no checksum line: only a complete, checked gain file is deployed");
  }
  const plant::RobotDescription robot = gain_file_robot(gains, a.robot);
  control::check_gain_file(gains, robot);
  control::check_gain_file_inputs(gains, robot);  // the robot and identifications tuned with
  deploy::DeployOptions o = a.options;
  if (a.on_stop == "hold") {
    o.on_stop = deploy::OnStop::kHold;
  } else if (a.on_stop == "torque-off") {
    o.on_stop = deploy::OnStop::kTorqueOff;
  } else {
    throw InputError("--on-stop", "", "'" + a.on_stop + "', expected hold or torque-off");
  }
  // The built-in multi-sine (its options checked by DeployOptions), or any trajectory of
  // `smc simulate`'s forms.
  o.duration_s = a.path.duration_s;
  o.amplitude_rad = a.path.amplitude_rad;
  o.frequencies_hz = a.path.frequencies_hz;
  if (a.path.trajectory != "multisine" || !a.path.move_joints.empty()) {
    o.trajectory = build_trajectory(a.path, robot);
  }
  o.validate();
  if (a.realtime) a.rt.validate();
  {
    // In-range gains can still be unstable together: screened on the nominal model first.
    const control::GainScreenLimits limits;
    const control::GainScreen screen = control::screen_gains(gains, robot, limits);
    std::printf("deploy: closed-loop screen: %s\n", screen.describe(limits).c_str());
    if (!screen.passed) {
      const std::string why = screen.failure_text();
      if (!a.ignore_screen) {
        throw InputError(a.gains, "gains",
                         "fails the closed-loop screen on " + robot.name +
                             "'s nominal model: " + why +
                             " (nothing was moved; `smc gains check` shows the figures; "
                             "--ignore-screen deploys it anyway)");
      }
      std::fprintf(stderr,
                   "smc: warning: %s fails the closed-loop screen (%s): deployed "
                   "anyway (--ignore-screen)\n",
                   a.gains.c_str(), why.c_str());
    }
  }
  std::signal(SIGINT, on_deploy_signal);
  std::signal(SIGTERM, on_deploy_signal);
  std::printf("deploy: %s (%s) on %s via %s at %d bps\n", a.gains.c_str(), gains.controller.c_str(),
              robot.source.c_str(), o.port.c_str(), o.baud);
  if (a.realtime) {
    const deploy::RealtimeResult rt = deploy::enter_realtime(a.rt);
    for (const std::string& r : rt.refusals) std::fprintf(stderr, "smc: warning: %s\n", r.c_str());
    std::printf("deploy: real time: %s\n", rt.describe(a.rt).c_str());
  }
  const std::string log_path = (std::filesystem::path(a.out) / "deploy.csv").string();
  const auto keep_log = [&](const plant::ServoLog& log) {
    std::filesystem::create_directories(a.out);
    plant::write_log_csv(log_path, log);
    return log_path;
  };
  deploy::DeploySummary s;
  if (const int rc =
          on_the_bus([&] { s = deploy::run_deploy(gains, robot, o, g_deploy_stop); }, keep_log))
    return rc;
  keep_log(s.log);
  s.log_path = log_path;
  const nlohmann::json j = s;
  if (!a.json.empty()) write_file_atomic(a.json, j.dump(2) + "\n");
  const std::string rms =
      std::isfinite(s.rms_error_rad)
          ? fmt::format("{:.2f} mrad", 1e3 * s.rms_error_rad)
          : std::string("not measured (the run stopped before the reference left the start)");
  std::printf(
      "deploy: %s after %d periods; RMS error %s; loop period p50 %.3f ms, p99 %.3f "
      "ms, %d overruns; %d time-outs, %d CRC errors; log %s\n",
      s.stop_message.c_str(), s.periods, rms.c_str(), s.period_p50_ms, s.period_p99_ms, s.overruns,
      s.timeouts, s.crc_errors, log_path.c_str());
  std::printf("deploy: the bus needed about %.2f ms of each %.2f ms period\n",
              1e3 * s.bus_budget.total_s, 1e3 * gains.control_period_s);
  std::printf("deploy: stop: %s\n", s.shutdown.c_str());
  for (const std::string& w : s.warnings) std::fprintf(stderr, "smc: warning: %s\n", w.c_str());
  return deploy::ended_normally(s.stop_reason) ? 0 : 3;
}

struct RecordArgs {
  std::string robot = "cool3";
  std::string out = "record.csv";
  deploy::RecorderOptions options;
  std::vector<std::string> torque_off;
};

int run_record_command(RecordArgs& a) {
  a.options.torque_off = parse_torque_off(a.torque_off);
  const plant::RobotDescription robot = load_robot(a.robot);
  a.options.validate();
  std::signal(SIGINT, on_deploy_signal);
  std::signal(SIGTERM, on_deploy_signal);
  const auto keep_log = [&](const plant::ServoLog& log) {
    plant::write_log_csv(a.out, log);
    return a.out;
  };
  deploy::RecordSummary rec;
  if (const int rc =
          on_the_bus([&] { rec = deploy::run_record(robot, a.options, g_deploy_stop); }, keep_log))
    return rc;
  const plant::ServoLog& log = rec.log;
  const bool complete = rec.stop_reason == deploy::StopReason::kCompleted;
  plant::write_log_csv(a.out, log);
  std::printf(
      "record: %s on %s, %zu samples -> %s%s%s\n",
      a.options.trajectory.empty() ? a.options.excitation.c_str() : a.options.trajectory.c_str(),
      robot.source.c_str(), log.size(), a.out.c_str(),
      complete ? "" : "; stopped early: ", complete ? "" : rec.stop_message.c_str());
  std::printf("record: stop: %s\n", rec.shutdown.c_str());
  for (const std::string& w : rec.warnings) std::fprintf(stderr, "smc: warning: %s\n", w.c_str());
  return complete ? 0 : 3;  // an incomplete recording is not what was asked for
}

}  // namespace

Runner add_record_command(CLI::App& app) {
  auto args = std::make_shared<RecordArgs>();
  CLI::App* sub = app.add_subcommand(
      "record",
      "Record excitation trajectories in kinematic mode (goal = trajectory) over Dynamixel "
      "Protocol 2.0 and write a log ready for `smc identify` (SPEC §7 CSV with metadata).");
  sub->add_option("--port", args->options.port,
                  "Serial port (or a virtual-bus link), locked for the run: a second master on it "
                  "is refused")
      ->required();
  sub->add_option("--robot", args->robot, "Preset or robot YAML")->capture_default_str();
  sub->add_option("--excitation", args->options.excitation, "multisine | chirp | steps")
      ->capture_default_str();
  sub->add_option("--trajectory", args->options.trajectory,
                  "Run this goal trajectory CSV (t, q_cmd.<joint>... [rad], e.g. `smc excite`'s) "
                  "instead of --excitation; the arm first moves to its first sample");
  sub->add_option("--joints", args->options.joints, "Move only these joints (the others hold home)")
      ->delimiter(',');
  sub->add_option("--duration", args->options.duration_s, "Excitation duration [s]")
      ->capture_default_str();
  sub->add_option("--amplitude", args->options.amplitude_rad, "Amplitude around home [rad]")
      ->capture_default_str();
  sub->add_option("--frequencies", args->options.frequencies_hz, "Multi-sine frequencies [Hz]")
      ->delimiter(',');
  sub->add_option("--hold", args->options.hold_s, "Steps: time per step [s]")
      ->capture_default_str();
  sub->add_option("--baud", args->options.baud,
                  "The servos' Baud Rate [bps]: 9600, 57600, 115200, 1000000, 2000000, 3000000, "
                  "4000000 or 4500000 (the X series' eight)")
      ->capture_default_str();
  sub->add_option("--sample-period", args->options.sample_period_s, "Read/write period [s]")
      ->capture_default_str();
  sub->add_option("--torque-off", args->torque_off,
                  "Torque off during START:END [s] of the excitation, every servo's or with "
                  "START:END:JOINT,... those joints' (repeatable; the arm falls freely, a joint "
                  "without a gravity load coasts: it separates back-EMF from viscous friction "
                  "for `smc identify --whole-arm`, as `smc excite --torque-off` designs). A joint "
                  "about to pass its limits is caught (torque on where it is) and the recording "
                  "stops");
  sub->add_option(
         "--torque-on-blend", args->options.torque_on_blend_s,
         "After each --torque-off interval, blend the goals from where the joint is to the "
         "excitation's over this long [s] (0: at once: the servo drives "
         "back at up to full PWM from wherever the joint coasted; docs/deploy.md); the "
         "log records the goals written")
      ->capture_default_str();
  output_file(sub->add_option("--out", args->out, "Output log (CSV)"), args->out)
      ->capture_default_str();
  return [args] { return run_record_command(*args); };
}

Runner add_deploy_command(CLI::App& app) {
  auto args = std::make_shared<DeployArgs>();
  CLI::App* sub = app.add_subcommand(
      "deploy",
      "Drive servos over Dynamixel Protocol 2.0 with a gain file: check and configure every "
      "servo, move to home, run a multi-sine at the file's control period, stop safely on "
      "faults or Ctrl-C. Writes OUT/deploy.csv (SPEC §7) and --json a summary.");
  sub->add_option("--gains", args->gains, "Gain file (from smc tune)")->required();
  sub->add_option("--port", args->options.port,
                  "Serial port (or a virtual-bus link), locked for the run: a second master on it "
                  "is refused")
      ->required();
  sub->add_option("--robot", args->robot, "Robot (default: the gain file's provenance.robot)");
  sub->add_option("--baud", args->options.baud,
                  "The servos' Baud Rate [bps]: 9600, 57600, 115200, 1000000, 2000000, 3000000, "
                  "4000000 or 4500000 (the X series' eight)")
      ->capture_default_str();
  add_trajectory_options(sub, args->path);
  CLI::Option* realtime = sub->add_flag(
      "--realtime", args->realtime,
      "Ask for SCHED_FIFO, locked memory (and --cpu); the run goes on without what the "
      "system refuses");
  sub->add_option("--rt-priority", args->rt.priority, "SCHED_FIFO priority with --realtime")
      ->capture_default_str()
      ->needs(realtime);
  sub->add_option("--cpu", args->rt.cpu, "Pin the loop to this CPU with --realtime (-1: any)")
      ->capture_default_str()
      ->needs(realtime);
  sub->add_option("--timeout-budget", args->options.timeout_budget,
                  "Consecutive missed replies of one servo before stopping")
      ->capture_default_str();
  sub->add_option("--watchdog", args->options.watchdog_20ms, "Bus watchdog [×20 ms], 0 = off")
      ->capture_default_str();
  sub->add_option("--on-stop", args->on_stop, "hold | torque-off")->capture_default_str();
  sub->add_flag("--ignore-screen", args->ignore_screen,
                "Deploy a gain file even if it fails the closed-loop screen of `smc gains "
                "check` (saturated PWM, goals swinging, large error on the nominal model)");
  sub->add_flag("--fast-sync-read", args->options.fast_sync_read,
                "Read the servos with Fast Sync Read (0x8A): one reply for all, shorter on the "
                "line; needs firmware that has it (docs/deploy.md)");
  output_dir(sub->add_option("--out", args->out, "Output directory"), args->out, {"deploy.csv"})
      ->capture_default_str();
  output_file(sub->add_option("--json", args->json, "Also write a JSON summary to this file"),
              args->json);
  return [args] { return run_deploy_command(*args); };
}

}  // namespace smc::app
