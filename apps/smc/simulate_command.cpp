// `smc simulate`: a goal-position trajectory open loop on a simulated arm, or with
// `--controller` the closed loop of a controller and converter; writes a log (CSV), a JSON
// summary and (closed loop) a PNG plot. `smc compare`: several controllers on one scenario.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.h"
#include "scenario.h"
#include "smc/common/atomic_file.h"
#include "smc/common/csv.h"
#include "smc/common/error.h"
#include "smc/control/abnftsmc.h"
#include "smc/control/closed_loop.h"
#include "smc/control/control_period.h"
#include "smc/control/gain_screen.h"
#include "smc/control/gains_file.h"
#include "smc/control/run_summary.h"
#include "smc/plant/log.h"
#include "smc/plant/recorder.h"
#include "smc/report/plot.h"

namespace smc::app {
namespace {

using plant::JointVectord;

constexpr double kClosedLoopPayloadScale = 1.5;
const char* kPayloadNote =
    "Default 1 open loop; 1.5 with --controller (an unmodelled +50% payload)";

struct SimulateArgs {
  ScenarioArgs scenario;
  double sample_period_s = 0.005;
  std::vector<std::string> torque_off;
  double torque_on_blend_s = 0.0;
  std::string out = "simulate.csv";
  std::string json;
  bool quiet = false;
  std::string controller;
  std::string gains_file;
  std::string converter = "dynamic";
  double control_period_s = 0.002;
  bool control_period_given = false;  // --control-period on the command line
  std::string plot;
};

// ---------------------------------------------------------------- open loop

int run_open_loop(const SimulateArgs& a) {
  // At most 10 kHz: the firmware runs at 1 kHz, faster rows only cost memory.
  if (!(a.sample_period_s >= 1e-4 && a.sample_period_s <= 1.0)) {
    throw InputError("--sample-period", "",
                     fmt::format("{} s, expected 0.0001 <= period <= 1 s", a.sample_period_s));
  }
  const SimulationSetup sc = build_setup(a.scenario, 1.0);
  const plant::RobotDescription& robot = sc.actual;
  const plant::PlantModel model(robot, sc.plant);
  const auto wall0 = std::chrono::steady_clock::now();
  plant::OpenLoopOptions record;
  record.sample_period_s = a.sample_period_s;
  record.torque_off = parse_torque_off(a.torque_off);
  record.torque_on_blend_s = a.torque_on_blend_s;
  plant::ServoLog log = plant::record_open_loop(model, *sc.trajectory, record);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  // A simulation that blew up (a very heavy or stiff arm at a long physics step) is not a log:
  // nothing is written, and the message says what to change.
  if (const std::string diverged = plant::open_loop_divergence(log, model.physics_step_s());
      !diverged.empty()) {
    std::fprintf(stderr, "smc: error: %s (--substeps); nothing written\n", diverged.c_str());
    return 3;
  }
  log.metadata["source"] = "smc simulate";
  log.metadata["trajectory"] = a.scenario.path.trajectory;
  plant::write_log_csv(a.out, log);

  plant::OpenLoopSummary summary = plant::summarize_open_loop(log, robot);
  summary.robot = robot.source;
  summary.trajectory = a.scenario.path.trajectory;
  summary.duration_s = sc.trajectory->duration_s();
  summary.physics_step_s = model.physics_step_s();
  summary.wall_time_s = wall_s;
  summary.log = a.out;
  if (!a.json.empty()) write_file_atomic(a.json, nlohmann::json(summary).dump(2) + "\n");
  if (!a.quiet) {
    std::printf("simulate: %s, %s, %.2f s simulated (physics step %.3g ms) in %.3f s wall\n",
                robot.source.c_str(), a.scenario.path.trajectory.c_str(),
                sc.trajectory->duration_s(), model.physics_step_s() * 1e3, wall_s);
    std::printf("  %-14s %14s %14s %12s\n", "joint", "rms q-goal", "max q-goal", "pwm sat");
    for (const plant::OpenLoopJointSummary& jj : summary.joints) {
      std::printf("  %-14s %10.4f rad %10.4f rad %11.1f%%\n", jj.name.c_str(),
                  jj.rms_goal_error_rad, jj.max_goal_error_rad, 100.0 * jj.pwm_saturation_fraction);
    }
    std::printf("  log: %s%s%s\n", a.out.c_str(),
                a.json.empty() ? "" : ", summary: ", a.json.c_str());
  }
  return 0;
}

// ---------------------------------------------------------------- closed loop

struct LoopSetup {
  control::GainSet gains;
  std::string gains_source;               // gain file, or empty for the defaults
  std::map<std::string, int> gain_lines;  // lines of the gains in that file
  double control_period_s;
  control::ConverterKind converter;
  double lookahead_s;
};

// `period_given`: the command line stated `control_period_s` (simulate's --control-period;
// compare's, which the whole table shares): a gain file tuned for another period is refused,
// not run at its own period or at this one.
LoopSetup loop_setup(const std::string& controller, const std::string& gains_file,
                     const std::string& converter, double control_period_s, bool period_given,
                     const plant::RobotDescription& nominal) {
  LoopSetup s;
  s.control_period_s = control_period_s;
  std::optional<double> lookahead;
  if (const std::string p = control::control_period_problem(control_period_s);
      gains_file.empty() && !p.empty()) {
    throw InputError("--control-period", "", p);
  }
  if (converter == "static") {
    s.converter = control::ConverterKind::kStatic;
  } else if (converter == "dynamic") {
    s.converter = control::ConverterKind::kDynamic;
  } else {
    throw InputError("--converter", "", "'" + converter + "', expected static or dynamic");
  }
  if (!gains_file.empty()) {
    const control::GainFile f = control::load_gain_file(gains_file);
    if (f.controller != controller) {
      throw InputError(gains_file, "controller",
                       "the file is for '" + f.controller + "', not '" + controller + "'");
    }
    if (!f.joint_names.empty()) {
      std::vector<std::string> names;
      for (const auto& j : nominal.arm.joints) names.push_back(j.name);
      if (f.joint_names != names) {
        throw InputError(
            gains_file, "joints",
            fmt::format("{} joints listed, the robot has {} (names must match in order)",
                        f.joint_names.size(), names.size()));
      }
    }
    if (period_given && f.control_period_s != control_period_s) {
      throw InputError("--control-period", "",
                       fmt::format("{} s, but {} states {} s: gains are tuned for their period; "
                                   "give the file's period (or another file)",
                                   control_period_s, gains_file, f.control_period_s));
    }
    s.gains = f.gains;
    s.gains_source = f.source;
    s.gain_lines = f.gain_lines;
    s.control_period_s = f.control_period_s;
    if (f.converter_kind) s.converter = *f.converter_kind;
    lookahead = f.lookahead_s;
  }
  // Lookahead: what the gain file states, or the rule with the latency the toolkit assumes
  // (2 ms) — never the simulated plant's true latency (--latency), which a real arm hides.
  s.lookahead_s = lookahead
                      ? *lookahead
                      : control::lookahead_rule_s(control::kAssumedBusLatencyS, s.control_period_s);
  return s;
}

// A controller and its converter, checked: what run_loop() runs.
struct Loop {
  std::string name;
  LoopSetup setup;
  std::unique_ptr<control::Controller> controller;
  control::ConverterParams converter;
};

// Builds the controller and converter of `setup`; InputError naming the gain file's line or
// the option (`option`: the command's, --controller or --controllers, with the name).
Loop make_loop(const std::string& controller_name, const SimulationSetup& sc, LoopSetup setup,
               const std::string& option) {
  Loop loop;
  loop.name = controller_name;
  try {
    loop.controller =
        control::make_controller(controller_name, sc.nominal, setup.gains, setup.control_period_s);
  } catch (const control::GainError& e) {
    if (setup.gains_source.empty()) throw InputError(option, "", e.what());
    const auto line = setup.gain_lines.find(e.gain());
    throw InputError(setup.gains_source, line == setup.gain_lines.end() ? 0 : line->second,
                     "gains." + e.gain(), e.what());
  } catch (const std::invalid_argument& e) {
    throw InputError(option, "", e.what());
  }
  try {
    loop.converter = control::make_converter(sc.nominal, setup.converter, setup.lookahead_s);
  } catch (const std::invalid_argument& e) {
    // The converter is built from the robot's servos (a zero stiffness, ...) and, with a gain
    // file, its look-ahead: name the file it came from.
    throw InputError(setup.gains_source.empty() ? sc.nominal.source : setup.gains_source,
                     "converter", e.what());
  }
  loop.setup = std::move(setup);
  return loop;
}

control::ClosedLoopResult run_loop(Loop& loop, const SimulationSetup& sc,
                                   const plant::PlantModel& model) {
  if (const double bytes = control::closed_loop_record_bytes(sc.trajectory->duration_s(),
                                                             loop.setup.control_period_s);
      !(bytes <= control::kMaxClosedLoopRecordBytes)) {
    throw InputError("--duration", "",
                     fmt::format("{} s at a {} s control period: {:.0f} MB of records in "
                                 "memory, more than the {:.0f} MB a closed-loop run may hold",
                                 sc.trajectory->duration_s(), loop.setup.control_period_s,
                                 bytes / 1e6, control::kMaxClosedLoopRecordBytes / 1e6));
  }
  control::ClosedLoopOptions options;
  options.control_period_s = loop.setup.control_period_s;
  return control::run_closed_loop(model, *loop.controller, loop.converter, *sc.trajectory, options);
}

void write_closed_loop_csv(const std::string& path, const control::ClosedLoopResult& r,
                           const SimulationSetup& sc) {
  CsvTable t = control::closed_loop_table(r);
  t.metadata["robot"] = sc.nominal.source;
  write_file_atomic(path, format_csv(t));
}

void print_table_header() {
  std::printf("  %-16s %12s %12s %14s %12s %10s %10s\n", "controller", "rms err", "max err",
              "TV(goal)", "mean |tau|", "pwm sat", "conv sat");
}
void print_table_row(const control::ClosedLoopResult& r) {
  const auto& m = r.metrics;
  std::printf("  %-16s %8.2f mrad %8.2f mrad %9.3f rad/s %9.3f N·m %9.1f%% %9.1f%%%s\n",
              r.controller.c_str(), 1e3 * m.rms_error_rad, 1e3 * m.max_error_rad,
              m.tv_cmd_rad_per_s, m.mean_abs_torque_nm, 100 * m.pwm_saturation_fraction,
              100 * m.converter_saturation_fraction, m.diverged ? "  DIVERGED" : "");
}

int run_closed_loop_command(const SimulateArgs& a) {
  const SimulationSetup sc = build_setup(a.scenario, kClosedLoopPayloadScale);
  Loop loop = make_loop(a.controller, sc,
                        loop_setup(a.controller, a.gains_file, a.converter, a.control_period_s,
                                   a.control_period_given, sc.nominal),
                        "--controller " + a.controller);
  const LoopSetup& setup = loop.setup;
  const plant::PlantModel model(sc.actual, sc.plant);
  const auto wall0 = std::chrono::steady_clock::now();
  const control::ClosedLoopResult r = run_loop(loop, sc, model);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  write_closed_loop_csv(a.out, r, sc);
  control::SimulateSummary summary{
      control::summarize(r),
      sc.nominal.source,
      a.scenario.payload_scale.value_or(kClosedLoopPayloadScale),
      a.scenario.path.trajectory,
      setup.control_period_s,
      setup.converter == control::ConverterKind::kStatic ? "static" : "dynamic",
      setup.lookahead_s,
      wall_s,
      a.out,
      ""};
  std::string plot_error;
  if (!a.plot.empty()) {
    if (report::plot_closed_loop(r, a.plot, plot_error)) {
      summary.plot = a.plot;
    } else {
      std::fprintf(stderr, "smc: warning: %s\n", plot_error.c_str());
    }
  }
  if (!a.json.empty()) write_file_atomic(a.json, nlohmann::json(summary).dump(2) + "\n");
  // The closed-loop screen's limits on this run: gains that are unstable here are named before
  // anyone flies them (`smc deploy` screens the file itself on the nominal model).
  const control::GainScreen screen = control::judge_closed_loop(r, setup.control_period_s);
  if (!screen.passed && !r.metrics.diverged) {
    std::fprintf(stderr,
                 "smc: warning: this run is beyond the closed-loop screen's limits: %s (`smc "
                 "gains check` screens a gain file; `smc deploy` refuses one that fails)\n",
                 screen.failure_text().c_str());
  }
  if (!a.quiet) {
    std::printf("simulate: %s closed loop on %s (payload x%.2f), %s, %.2f s in %.2f s wall\n",
                r.controller.c_str(), sc.nominal.source.c_str(),
                a.scenario.payload_scale.value_or(kClosedLoopPayloadScale),
                a.scenario.path.trajectory.c_str(), sc.trajectory->duration_s(), wall_s);
    print_table_header();
    print_table_row(r);
    std::printf("  log: %s%s%s%s%s\n", a.out.c_str(),
                a.json.empty() ? "" : ", summary: ", a.json.c_str(),
                summary.plot.empty() ? "" : ", plot: ", summary.plot.c_str());
  }
  return r.metrics.diverged ? 3 : 0;
}

// ---------------------------------------------------------------- compare

struct CompareArgs {
  ScenarioArgs scenario;
  std::vector<std::string> controllers;
  std::vector<std::string> gains_files;
  std::string converter = "dynamic";
  double control_period_s = 0.002;
  std::string json;
  std::string out_dir;
};

int run_compare(const CompareArgs& a) {
  const SimulationSetup sc = build_setup(a.scenario, kClosedLoopPayloadScale);
  const plant::PlantModel model(sc.actual, sc.plant);
  const std::vector<std::string> names =
      a.controllers.empty() ? control::controller_names() : a.controllers;
  std::map<std::string, std::string> gains_for;  // controller -> gain file
  for (const std::string& path : a.gains_files) {
    const std::string controller = control::load_gain_file(path).controller;
    if (std::find(names.begin(), names.end(), controller) == names.end()) {
      throw InputError(path, "controller",
                       "the file is for '" + controller + "', which is not being compared");
    }
    if (!gains_for.emplace(controller, path).second) {
      throw InputError(path, "controller",
                       fmt::format("a second gain file for '{}' (the first: {})", controller,
                                   gains_for[controller]));
    }
  }
  // Every controller, its gains and converter checked before the first one runs.
  std::vector<Loop> loops;
  for (const std::string& name : names) {
    const auto file = gains_for.find(name);
    loops.push_back(make_loop(name, sc,
                              loop_setup(name, file == gains_for.end() ? "" : file->second,
                                         a.converter, a.control_period_s, true, sc.nominal),
                              "--controllers " + name));
  }
  std::printf("compare: %s (payload x%.2f), %s, %.2f s, control period %.1f ms, %s converter\n",
              sc.nominal.source.c_str(), a.scenario.payload_scale.value_or(kClosedLoopPayloadScale),
              a.scenario.path.trajectory.c_str(), sc.trajectory->duration_s(),
              1e3 * a.control_period_s, a.converter.c_str());
  print_table_header();
  control::CompareSummary all;
  for (Loop& loop : loops) {
    const std::string& name = loop.name;
    const control::ClosedLoopResult r = run_loop(loop, sc, model);
    print_table_row(r);
    control::RunSummary m = control::summarize(r);
    m.gains = loop.setup.gains_source.empty() ? "defaults" : loop.setup.gains_source;
    all.controllers.push_back(std::move(m));
    if (!a.out_dir.empty()) {
      std::filesystem::create_directories(a.out_dir);
      write_closed_loop_csv(a.out_dir + "/" + name + ".csv", r, sc);
      std::string error;
      if (!report::plot_closed_loop(r, a.out_dir + "/" + name + ".png", error)) {
        std::fprintf(stderr, "smc: warning: %s\n", error.c_str());
      }
    }
  }
  all.robot = sc.nominal.source;
  all.payload_scale = a.scenario.payload_scale.value_or(kClosedLoopPayloadScale);
  all.trajectory = a.scenario.path.trajectory;
  all.duration_s = sc.trajectory->duration_s();
  all.seed = static_cast<long long>(sc.plant.seed);
  all.latency_s = sc.plant.bus_latency_s;
  all.position_noise_rad = sc.plant.position_noise_rad;
  if (!a.json.empty()) write_file_atomic(a.json, nlohmann::json(all).dump(2) + "\n");
  return 0;
}

}  // namespace

Runner add_simulate_command(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand(
      "simulate",
      "Run a trajectory on a simulated arm (Bullet + servo firmware model): open loop (goal = "
      "trajectory) by default, or closed loop with --controller. Writes a log (CSV), --json a "
      "summary, --plot a PNG (closed loop).");
  add_scenario_options(sub, args->scenario, kPayloadNote);
  sub->add_option("--controller", args->controller,
                  "Close the loop: kinematic, pd-gravity, computed-torque, smc, tdc, ntsm-tde, "
                  "abnftsmc");
  sub->add_option("--gains", args->gains_file, "Gain file (YAML, schema smc-gains/1)");
  sub->add_option("--converter", args->converter, "Torque-to-position converter: static | dynamic")
      ->capture_default_str();
  CLI::Option* period = sub->add_option("--control-period", args->control_period_s,
                                        "Control period [s] (a gain file states its own)")
                            ->capture_default_str();
  output_file(
      sub->add_option("--plot", args->plot, "Closed loop: write a PNG plot here (needs gnuplot)"),
      args->plot);
  sub->add_option("--sample-period", args->sample_period_s,
                  "Open loop: host read/write period, one log row each [s]")
      ->capture_default_str();
  sub->add_option("--torque-off", args->torque_off,
                  "Open loop: torque off during START:END [s], every servo's, or with "
                  "START:END:JOINT,... those joints' (repeatable; the arm falls freely)");
  sub->add_option("--torque-on-blend", args->torque_on_blend_s,
                  "Open loop: after each --torque-off interval, blend the goals from where the "
                  "joint is to the trajectory's over this long [s] (0: at once, a full-PWM jolt "
                  "back; as `smc record --torque-on-blend`)")
      ->capture_default_str();
  output_file(sub->add_option("--out", args->out, "Output log (CSV)"), args->out)
      ->capture_default_str();
  output_file(sub->add_option("--json", args->json, "Also write a JSON summary to this file"),
              args->json);
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  return [args, period] {
    args->control_period_given = period->count() > 0;
    return args->controller.empty() ? run_open_loop(*args) : run_closed_loop_command(*args);
  };
}

Runner add_compare_command(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* sub = app.add_subcommand(
      "compare", "Run several controllers on the same closed-loop scenario and print the table");
  add_scenario_options(sub, args->scenario, "Default 1.5 (an unmodelled +50% payload)");
  sub->add_option("--controllers", args->controllers, "Controllers to compare (default: all)")
      ->delimiter(',');
  sub->add_option("--gains", args->gains_files,
                  "Gain files (smc-gains/1), each used for the controller it names; the others "
                  "run their default gains. Each must state --control-period's period")
      ->check(CLI::Validator(CLI::ExistingFile).description(""))
      ->type_name("FILE");
  sub->add_option("--converter", args->converter, "static | dynamic")->capture_default_str();
  sub->add_option("--control-period", args->control_period_s, "Control period [s]")
      ->capture_default_str();
  output_file(sub->add_option("--json", args->json, "Write all metrics as JSON"), args->json);
  output_dir(
      sub->add_option("--out-dir", args->out_dir, "Write each controller's log and plot here"),
      args->out_dir, {"*.csv", "*.png"});
  return [args] { return run_compare(*args); };
}

}  // namespace smc::app
