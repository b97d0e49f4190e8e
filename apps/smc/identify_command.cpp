// `smc identify`: servo transfer functions and physical servo models from recorded logs
// (SPEC §5), with held-out validation; writes an identification YAML, plots and a JSON summary.
// The front end: options, the calls into smc::identify, the plots and the printing.
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/io_guard.h"
#include "smc/identify/fit_trace.h"
#include "smc/identify/identify_run.h"
#include "smc/identify/identify_summary.h"
#include "smc/identify/log_io.h"
#include "smc/identify/model_selection.h"
#include "smc/identify/whole_arm.h"
#include "smc/report/plot.h"

namespace smc::app {

namespace {
// CLI11's Range and PositiveNumber let NaN through (every comparison with it is false).
const CLI::Validator kFiniteNumber(
    [](std::string& v) -> std::string {
      double x = 0.0;
      return CLI::detail::lexical_cast(v, x) && !std::isfinite(x) ? v + ": expected a finite number"
                                                                  : "";
    },
    "");

// A replica count: 0 (none) or 2..max; one replica has no spread.
CLI::Validator replica_count(int max) {
  return CLI::Range(0, max) &
         CLI::Validator(
             [max](std::string& v) -> std::string {
               double n = 0.0;  // as the range reads it ("01" is 1 too)
               return CLI::detail::lexical_cast(v, n) && n == 1.0
                          ? fmt::format("1: one replica has no spread, expected 0 (none) or 2..{}",
                                        max)
                          : "";
             },
             "N");
}
}  // namespace
namespace {

struct IdentifyArgs {
  std::vector<std::string> logs, holdout;  // training and held-out log files
  std::string model = "load-dependent";
  std::string joint = "pendulum";
  std::string robot;  // set: the load is this arm's joint, not a pendulum
  double resample_s = 0.005;
  double p_divisor = 256.0;
  bool robust = false;                            // --robust: --loss huber
  std::vector<std::string> losses = {"squares"};  // losses to try
  double coverage = 0.99;
  std::vector<double> segments_s = {0.0, 1.0};  // segment lengths to try (0: whole logs)
  std::string out = "identify-out", json;
  bool quiet = false;
  bool whole_arm = false;     // --whole-arm: every joint and the payload at once
  int max_iterations = 60;    // --whole-arm: Levenberg–Marquardt iterations at most
  bool hold_payload = false;  // --whole-arm: keep the robot file's payload
  bool fit_offsets = false;   // --whole-arm: each joint's encoder offset (calibration error)
  double function_tolerance = identify::WholeArmOptions{}.function_tolerance;  // --whole-arm
  double prior_spread = 0.0;  // --whole-arm: priors on the robot file's values (fraction)
  double prior_noise_rad = 0.0005;
  std::string ticks = "staircase";  // --whole-arm: how the rollout takes the firmware's ticks
  // --whole-arm: readings in whole ticks after this noise [rad] ("0": continuous; "fit": fitted)
  std::string reading_noise = "fit";
  double deviation_window_s = 0.5;
  int simulated_deviations = identify::WholeArmOptions{}.simulated_deviation_replicas;
  int bootstrap = 0;  // --whole-arm: deviations from this many bootstrap replicas (0: none)
  std::vector<std::string> single_joint_options;  // given options that --whole-arm refuses
  std::vector<std::string> whole_arm_options;     // given options that need --whole-arm
};

identify::FitLog load(const std::string& path, const IdentifyArgs& a,
                      const std::optional<plant::RobotDescription>& robot) {
  const plant::ServoLog log = read_resampled_log(path, a.resample_s, "identify", a.quiet);
  if (robot) return identify::make_arm_fit_log(log, path, a.joint, *robot);
  return identify::make_fit_log(log, path, a.joint);
}

// OUT/<stem>.fit.csv (read by `smc report`) and a PNG of it: goal, measured, the model's free
// rollout and the 95% band (parameter uncertainty widened by the cross-validated model error).
void write_fit(const identify::FitLog& log, const identify::ServoFitResult& fit,
               const identify::ServoFitOptions& o, const std::string& stem_path,
               const std::string& title) {
  const std::string data = stem_path + ".fit.csv", png = stem_path + ".png";
  write_file_atomic(data,
                    identify::format_fit_trace(log, identify::simulate_fit(fit, log, o),
                                               identify::prediction_band(fit, log, o), title));
  std::string error;
  if (!report::plot_fit_trace(data, png, title, error) &&
      error.rfind("gnuplot not found", 0) != 0) {
    std::fprintf(stderr, "smc identify: %s: %s\n", png.c_str(), error.c_str());
  }
}

// One plot name per log: the file's stem, or where two logs share one (kp100/log.csv,
// kp200/log.csv) the parent folder and the stem ("kp100-log"), else a number appended.
std::vector<std::string> unique_stems(const std::vector<std::string>& paths) {
  namespace fs = std::filesystem;
  std::map<std::string, int> count;
  for (const auto& p : paths) ++count[fs::path(p).stem().string()];
  std::vector<std::string> out;
  std::set<std::string> used;
  for (const auto& p : paths) {
    const fs::path path(p);
    std::string s = path.stem().string();
    if (count[s] > 1) {
      const std::string parent = fs::absolute(path).parent_path().filename().string();
      if (!parent.empty()) s = parent + "-" + s;
    }
    const std::string base = s;
    for (int n = 2; !used.insert(s).second; ++n) s = fmt::format("{}-{}", base, n);
    out.push_back(s);
  }
  return out;
}

// `smc identify --robot R --whole-arm`: every joint's servo and the payload at once
// (identify/whole_arm.h); OUT/<joint>.identification.yaml per joint, OUT/whole-arm.yaml and
// OUT/<log>.fit.csv per log.
int run_whole_arm(const IdentifyArgs& a) {
  const auto require = [](bool ok, const char* option, const std::string& expected) {
    if (!ok) throw InputError(option, "", expected);
  };
  require(!a.robot.empty(), "--robot", "--whole-arm needs the arm: a preset or robot YAML");
  if (!a.single_joint_options.empty()) {
    throw InputError(a.single_joint_options.front(), "",
                     "an option of the one-joint fit; --whole-arm fits every joint of --robot "
                     "with the stribeck model on the logs as given (leave it out)");
  }
  require(a.resample_s > 0.0 && a.resample_s <= 0.1, "--resample",
          fmt::format("{} s, expected 0 < period <= 0.1 s", a.resample_s));
  require(a.max_iterations >= 1 && a.max_iterations <= 1000, "--iterations",
          fmt::format("{}, expected 1..1000", a.max_iterations));
  {
    std::vector<InputPath> logs;
    for (const auto& p : a.logs) logs.push_back({"--logs", p});
    for (const auto& p : a.holdout) logs.push_back({"--holdout", p});
    check_distinct_inputs(logs);
  }
  const plant::RobotDescription robot = load_robot(a.robot);
  const auto read = [&](const std::string& path) {
    return read_resampled_log(path, a.resample_s, "identify", a.quiet);
  };
  std::vector<plant::ServoLog> train, holdout;
  for (const auto& p : a.logs) train.push_back(read(p));
  for (const auto& p : a.holdout) holdout.push_back(read(p));
  identify::WholeArmOptions o;
  o.max_iterations = a.max_iterations;
  o.function_tolerance = a.function_tolerance;
  o.fit_payload = !a.hold_payload;
  o.fit_position_offsets = a.fit_offsets;
  o.prior_relative_spread = a.prior_spread;
  o.prior_noise_rad = a.prior_noise_rad;
  o.deviation_window_s = a.deviation_window_s;
  o.simulated_deviation_replicas = a.simulated_deviations;
  o.ticks = identify::parse_tick_model(a.ticks);
  identify::set_reading_noise(o, a.reading_noise);  // checked by the option's validator
  if (!a.quiet) {
    double seconds = 0.0;
    for (const plant::ServoLog& l : train) {
      if (l.size() > 1) seconds += l.time_s.back() - l.time_s.front();
    }
    std::fprintf(stderr,
                 "identify --whole-arm: %d joints of %s, %zu training logs (%.1f s), %zu held "
                 "out; Levenberg–Marquardt, at most %d iterations ...\n",
                 robot.arm.dof(), robot.source.c_str(), train.size(), seconds, holdout.size(),
                 o.max_iterations);
  }
  identify::WholeArmFit fit = identify::fit_whole_arm(robot, train, a.logs, o);
  if (a.bootstrap > 0) {
    if (!a.quiet) {
      std::fprintf(stderr,
                   "identify --whole-arm: fitted in %.1f s; %d bootstrap replicas (about %.0f s "
                   "more) ...\n",
                   fit.fit_time_s, a.bootstrap, a.bootstrap * fit.fit_time_s);
    }
    identify::WholeArmBootstrapOptions bo;
    bo.replicas = a.bootstrap;
    identify::bootstrap_whole_arm(
        fit, robot, train, a.logs, o, bo, [&](int done, int total, double fit_s) {
          if (a.quiet) return;
          std::fprintf(stderr, "  bootstrap replica %d of %d: %s\n", done, total,
                       fit_s > 0.0 ? fmt::format("fitted in {:.1f} s", fit_s).c_str()
                                   : "could not be fitted");
        });
  }
  std::vector<identify::WholeArmTrace> train_traces, holdout_traces;
  for (size_t i = 0; i < train.size(); ++i)
    train_traces.push_back(identify::whole_arm_trace(fit, robot, train[i], a.logs[i], o));
  for (size_t i = 0; i < holdout.size(); ++i)
    holdout_traces.push_back(identify::whole_arm_trace(fit, robot, holdout[i], a.holdout[i], o));
  std::vector<std::string> all = a.logs;
  all.insert(all.end(), a.holdout.begin(), a.holdout.end());
  const std::string hash = identify::identification_logs_hash(all);
  const std::string tool = "smc identify --whole-arm " SMC_VERSION;
  const std::vector<identify::IdentificationFile> files = identify::whole_arm_identification_files(
      fit, robot, train_traces, holdout_traces, hash, tool);
  namespace fs = std::filesystem;
  fs::create_directories(a.out);
  std::vector<std::string> names;
  for (const identify::IdentificationFile& f : files) {
    names.push_back(f.joint + ".identification.yaml");
    identify::write_identification_file((fs::path(a.out) / names.back()).string(), f);
  }
  write_file_atomic((fs::path(a.out) / "whole-arm.yaml").string(),
                    identify::format_whole_arm_summary(fit, robot, train_traces, holdout_traces,
                                                       names, hash, tool));
  // A replicas file of an earlier run in the same directory would not be this fit's.
  const fs::path replicas = fs::path(a.out) / "bootstrap-replicas.csv";
  if (!fit.bootstrap_estimates.empty()) {
    write_file_atomic(replicas.string(), identify::format_bootstrap_replicas(fit));
  } else {
    std::error_code ignored;
    fs::remove(replicas, ignored);
  }
  std::vector<std::string> paths = a.logs;
  paths.insert(paths.end(), a.holdout.begin(), a.holdout.end());
  const std::vector<std::string> stems = unique_stems(paths);
  size_t k = 0;
  for (const auto* set : {&train_traces, &holdout_traces}) {
    for (const identify::WholeArmTrace& t : *set) {
      write_file_atomic((fs::path(a.out) / (stems[k++] + ".fit.csv")).string(),
                        identify::format_whole_arm_trace(t));
    }
  }
  if (!a.json.empty()) {
    std::vector<std::string> paths_out;
    for (const std::string& name : names) paths_out.push_back((fs::path(a.out) / name).string());
    write_file_atomic(
        a.json,
        identify::whole_arm_json(fit, train_traces, holdout_traces, paths_out).dump(2) + "\n");
  }
  if (a.quiet) return 0;
  std::fputs(identify::format_whole_arm_text(fit, train_traces, holdout_traces, &robot).c_str(),
             stdout);
  std::printf(
      "  written: %s/<joint>.identification.yaml (name one in the robot file's "
      "joints.<joint>.identification), %s/whole-arm.yaml, one fit trace per log\n",
      a.out.c_str(), a.out.c_str());
  if (!fit.bootstrap_estimates.empty())
    std::printf("  written: %s/bootstrap-replicas.csv (each replica's estimates)\n", a.out.c_str());
  if (!fit.converged) {
    std::fprintf(stderr, "identify --whole-arm: the solver stopped before converging (%s)\n",
                 fit.ceres_report.c_str());
  }
  return 0;
}

int run_identify(const IdentifyArgs& a) {
  if (a.whole_arm) return run_whole_arm(a);
  if (!a.whole_arm_options.empty()) {
    throw InputError(a.whole_arm_options.front(), "",
                     "an option of --whole-arm (add it, or leave this out)");
  }
  const auto require = [](bool ok, const char* option, const std::string& expected) {
    if (!ok) throw InputError(option, "", expected);
  };
  require(!a.logs.empty(), "--logs", "at least one training log is required");
  for (const double seg : a.segments_s) {
    require(seg >= 0.0 && seg <= 3600.0, "--segment",
            fmt::format("{} s, expected 0 (off) or a positive length", seg));
  }
  require(!a.segments_s.empty(), "--segment", "expected at least one length");
  std::vector<bool> losses;
  for (const std::string& l : a.robust ? std::vector<std::string>{"huber"} : a.losses) {
    require(l == "squares" || l == "huber", "--loss",
            fmt::format("'{}', expected squares or huber", l));
    losses.push_back(l == "huber");
  }
  require(!losses.empty(), "--loss", "expected squares, huber or both");
  require(a.coverage > 0.5 && a.coverage < 1.0, "--coverage",
          fmt::format("{}, expected 0.5 < coverage < 1", a.coverage));
  require(a.p_divisor > 0.0 && std::isfinite(a.p_divisor), "--p-divisor",
          fmt::format("{}, expected > 0", a.p_divisor));
  require(a.resample_s > 0.0 && a.resample_s <= 0.1, "--resample",
          fmt::format("{} s, expected 0 < period <= 0.1 s", a.resample_s));
  identify::IdentifyRunOptions run;
  try {
    run.models = identify::candidate_models(a.model);
  } catch (const std::invalid_argument& e) {
    throw InputError("--model", "", e.what());
  }
  {
    // A log both trained on and held out would make the held-out score a training score.
    std::vector<InputPath> logs;
    for (const auto& p : a.logs) logs.push_back({"--logs", p});
    for (const auto& p : a.holdout) logs.push_back({"--holdout", p});
    check_distinct_inputs(logs);
  }
  std::optional<plant::RobotDescription> robot;
  if (!a.robot.empty()) robot = load_robot(a.robot);
  std::vector<identify::FitLog> train, holdout;
  for (const auto& p : a.logs) train.push_back(load(p, a, robot));
  for (const auto& p : a.holdout) holdout.push_back(load(p, a, robot));
  std::vector<std::string> all = a.logs;
  all.insert(all.end(), a.holdout.begin(), a.holdout.end());
  run.fit.p_divisor = a.p_divisor;
  if (robot) identify::use_robot_servo(*robot, a.joint, run.fit);
  run.robust_losses = losses;
  run.segments_s = a.segments_s;
  run.coverage = a.coverage;
  const identify::CvPlan plan = identify::plan_cross_validation(train);
  if (!a.quiet) {
    std::fprintf(stderr, "identify: %zu training logs, cross-validation %s (%zu folds)%s\n",
                 train.size(), plan.scheme.c_str(), plan.folds.size(),
                 plan.folds.empty() ? ": the choice falls back to the training MAE" : "");
  }
  const auto progress = [&](const identify::IdentifyCandidate& c,
                            const identify::ServoFitResult* r) {
    if (a.quiet) return;
    if (!r) {
      std::fprintf(stderr, "identify: %s: %zu fold fits, then all %zu logs ...\n",
                   c.label().c_str(), plan.folds.size(), train.size());
    } else {
      const std::string cv = c.cv.available()
                                 ? fmt::format("CV MAE {:5.1f} mrad", 1e3 * c.cv.mae_rad)
                                 : std::string("no CV (one log)");
      std::printf("  %-40s train MAE %5.1f mrad, %s, fit %.2f s\n", c.label().c_str(),
                  1e3 * r->train_mae_rad, cv.c_str(), r->fit_time_s);
    }
  };
  const identify::IdentifyRunResult result =
      identify::run_identification(train, holdout, run, progress);
  const identify::ServoFitResult& best = result.best();
  namespace fs = std::filesystem;
  fs::create_directories(a.out);
  const identify::IdentificationFile file = identify::make_identification_file(
      result, a.joint, identify::identification_logs_hash(all), "smc identify " SMC_VERSION);
  identify::write_identification_file((fs::path(a.out) / "identification.yaml").string(), file);
  std::vector<const identify::FitLog*> fitted;
  for (const auto* set : {&train, &holdout}) {
    for (const identify::FitLog& l : *set) fitted.push_back(&l);
  }
  std::vector<std::string> names;
  for (const identify::FitLog* l : fitted) names.push_back(l->name);
  const std::vector<std::string> stems = unique_stems(names);
  for (size_t i = 0; i < fitted.size(); ++i) {
    const identify::FitLog& l = *fitted[i];
    write_fit(l, best, result.best_options(), (fs::path(a.out) / stems[i]).string(),
              fmt::format("{} (kp {}): measured vs {} model", stems[i], l.kp,
                          identify::model_name(best.model)));
  }
  if (!a.json.empty()) {
    const nlohmann::json summary = identify::make_identify_summary(result, file, a.out);
    write_file_atomic(a.json, summary.dump(2) + "\n");
  }
  if (a.quiet) return 0;
  std::fputs(identify::format_identification_text(file).c_str(), stdout);
  std::printf("  written: %s/identification.yaml and one plot per log\n", a.out.c_str());
  return 0;
}

}  // namespace

Runner add_identify_command(CLI::App& app) {
  auto args = std::make_shared<IdentifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "identify",
      "Fit a servo model to recorded logs by output error (Ceres): the physical model of SPEC "
      "eq. (3) with a pendulum load, or the transfer function of eq. (5). Writes "
      "OUT/identification.yaml, and per log OUT/<log>.fit.csv (measured, model, 95% band: the "
      "parameter uncertainty widened by the model error measured in cross-validation) and a "
      "plot.");
  sub->add_option("--logs", args->logs, "Training logs (SPEC §7 CSV or the shared JSON format)")
      ->required();
  sub->add_option("--holdout", args->holdout, "Held-out logs, scored but not fitted");
  sub->add_option(
         "--model", args->model,
         "coulomb-viscous | stribeck | load-dependent | load-stiction | load-asymmetric | "
         "transfer-function, several separated by commas, or all (each "
         "cross-validated on the training logs — leave-one-gain-out, else leave-one-log-out — "
         "and the lowest CV MAE kept; the held-out logs are scored once, after the choice)")
      ->capture_default_str();
  sub->add_option("--joint", args->joint, "Joint to identify (column suffix)")
      ->capture_default_str();
  sub->add_option("--robot", args->robot,
                  "The load is this arm's joint (preset or robot YAML; the log has every joint's "
                  "position) instead of the pendulum of the log's metadata");
  sub->add_option("--resample", args->resample_s, "Resample the logs to this period [s]")
      ->capture_default_str();
  sub->add_option("--p-divisor", args->p_divisor,
                  "Firmware P-gain divisor D_kp (256 XL330, 128 manual)")
      ->capture_default_str();
  sub->add_flag("--robust", args->robust, "Huber loss instead of least squares (--loss huber)");
  sub->add_option("--loss", args->losses,
                  "squares | huber | squares,huber (both tried, cross-validation chooses)")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--segment", args->segments_s,
                  "Fit each training log in segments of this length [s], each with its own "
                  "initial state (0 = whole logs); several (0,2) are each tried and "
                  "cross-validation chooses")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--coverage", args->coverage, "Share of samples the friction bound (2) covers")
      ->capture_default_str();
  output_dir(
      sub->add_option("--out", args->out, "Output directory"), args->out,
      {"identification.yaml", "*.identification.yaml", "whole-arm.yaml", "*.fit.csv", "*.png"})
      ->capture_default_str();
  output_file(sub->add_option("--json", args->json, "Also write a JSON summary to this file"),
              args->json);
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  sub->add_flag("--whole-arm", args->whole_arm,
                "With --robot: fit every joint's servo (k_t, R, armature, friction), the payload's "
                "mass and centre of mass and the read delay at once, through the arm's full "
                "rigid-body dynamics, to every joint's logged position (docs/identify.md, "
                "\"Whole arm\"). Writes OUT/<joint>.identification.yaml per joint and "
                "OUT/whole-arm.yaml");
  sub->add_option("--iterations", args->max_iterations,
                  "--whole-arm: Levenberg–Marquardt iterations at most")
      ->capture_default_str();
  sub->add_option("--function-tolerance", args->function_tolerance,
                  "--whole-arm: Levenberg–Marquardt stops when an iteration lowers the cost by "
                  "less than this fraction of it (the bootstrap's replicas too)")
      ->check(kFiniteNumber & CLI::Validator(
                                  [](std::string& v) -> std::string {
                                    double x = 0.0;
                                    return CLI::detail::lexical_cast(v, x) && x >= 1e-12 &&
                                                   x <= 1e-2
                                               ? ""
                                               : v + ": expected a fraction in 1e-12..0.01";
                                  },
                                  "in 1e-12..0.01"))
      ->capture_default_str();
  sub->add_flag("--hold-payload", args->hold_payload,
                "--whole-arm: keep the robot file's payload instead of fitting it");
  sub->add_flag("--fit-offsets", args->fit_offsets,
                "--whole-arm: also fit each joint's encoder offset, the calibration error between "
                "its reading and its angle in the robot's kinematics (a horn off its mark: a "
                "degree biases every other estimate), and print the zero_ticks it asks for; a "
                "joint whose angle nothing in the dynamics depends on (a vertical first axis) "
                "is held (docs/identify.md, \"Calibration offsets\")");
  sub->add_option("--prior-spread", args->prior_spread,
                  "--whole-arm: Gaussian priors on the robot file's servo values and payload, "
                  "this fraction of each value its standard deviation (0.2 = ±20%); for what "
                  "the logs cannot separate (docs/identify.md, \"Whole arm\"). 0: none")
      ->check(kFiniteNumber & CLI::Range(0.0, 10.0))
      ->capture_default_str();
  sub->add_option("--prior-noise", args->prior_noise_rad,
                  "--whole-arm: the position noise the priors are weighed against [rad]")
      ->check(kFiniteNumber & CLI::PositiveNumber)
      ->capture_default_str();
  sub->add_option("--ticks", args->ticks,
                  "--whole-arm: how the rollout takes the firmware's whole ticks: staircase "
                  "(goals in whole ticks, the encoder through a smooth staircase, the expected "
                  "reading at the readings' noise when they are whole ticks: the firmware's "
                  "dead band, differentiable), goals (goals in whole ticks, the "
                  "encoder continuous) or none (both as real numbers); docs/identify.md, "
                  "\"Whole arm\", compares them")
      ->check(CLI::IsMember({"staircase", "goals", "none"}))
      ->capture_default_str();
  sub->add_option("--reading-noise", args->reading_noise,
                  "--whole-arm: the logged positions are whole ticks of the position plus "
                  "Gaussian noise, and the fit compares them with their expected value; fit: "
                  "that noise's standard deviation fitted with the rest (0.05 to 1 tick); RAD > "
                  "0: given [rad] (at least 0.05 tick); 0: the readings compared as continuous "
                  "positions (the default before). docs/identify.md, \"Whole arm\"")
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            identify::WholeArmOptions scratch;
            try {
              identify::set_reading_noise(scratch, v);
            } catch (const std::invalid_argument& e) {
              return e.what();
            }
            return "";
          },
          "RAD|fit"))
      ->capture_default_str();
  sub->add_option("--deviation-window", args->deviation_window_s,
                  "--whole-arm: the residuals' sandwich (the deviations with --simulated-"
                  "deviations 0 or where the replicas are declined, and the offsets' score test) "
                  "takes the residuals' score in windows of this length [s]: correlations within "
                  "a window count, across windows not (docs/identify.md, \"Whole arm\")")
      ->check(kFiniteNumber & CLI::Range(0.005, 60.0))
      ->capture_default_str();
  sub->add_option("--simulated-deviations", args->simulated_deviations,
                  "--whole-arm: the linearised deviations from N replicas of the training logs "
                  "made by the fit's own model at the solution, with the fitted noise in its "
                  "firmware's encoder (as a real servo's firmware reads it), each a Gauss-Newton "
                  "step from the solution (no refit: N rollouts, seconds), instead of the "
                  "residuals' windows (docs/identify.md, \"Simulated deviations\"). 0: the "
                  "residuals' sandwich (docs/identify.md, \"Which deviations by default\")")
      ->check(replica_count(10000))
      ->capture_default_str();
  sub->add_option("--bootstrap", args->bootstrap,
                  "--whole-arm: the deviations from N parametric-bootstrap replicas: the fitted "
                  "arm run again on the training logs' goals with the fitted noise in its "
                  "encoders (as a real servo's firmware reads it), each replica fitted as the "
                  "logs were; N fits more (8 to 16: a spread of 8 is uncertain by ±25%). "
                  "Catches what the noise does through the firmware, which the linearised "
                  "deviations miss (docs/identify.md, \"Whole arm\"). 0: the linearised ones")
      ->check(replica_count(200))
      ->capture_default_str();
  return [args, sub] {
    for (const char* o :
         {"--model", "--joint", "--segment", "--loss", "--robust", "--coverage", "--p-divisor"}) {
      if (sub->count(o) > 0) args->single_joint_options.push_back(o);
    }
    for (const char* o : {"--iterations", "--function-tolerance", "--hold-payload", "--fit-offsets",
                          "--prior-spread", "--prior-noise", "--ticks", "--reading-noise",
                          "--deviation-window", "--simulated-deviations", "--bootstrap"}) {
      if (sub->count(o) > 0) args->whole_arm_options.push_back(o);
    }
    return run_identify(*args);
  };
}

}  // namespace smc::app
