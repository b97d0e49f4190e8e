// `smc tune`: gain optimisation batches (SPEC §6) and `smc gains check|stamp` for gain files.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/control/abnftsmc.h"
#include "smc/control/gains_file.h"
#include "smc/tune/batch.h"

namespace smc::app {
namespace {

namespace fs = std::filesystem;

struct TuneArgs {
  std::string batch;
  std::string out = "tune-out";
  std::string json;
  int threads = 2;
  bool quiet = false;
};

// A fingerprint of everything that determines a job's evaluations: its checkpoint is only
// valid for the same job.
std::string job_fingerprint(const tune::TuneJob& j) {
  const auto& s = j.scenarios;
  std::string text = fmt::format(
      "{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}|{}",
      j.robot, j.controller, j.control_period_s, j.identification, j.train_scenarios,
      j.holdout_scenarios, j.scenario_seed, s.duration_s, s.amplitude_rad,
      fmt::join(s.frequencies_hz, ","), s.frequency_jitter, s.payload_scale_min,
      s.payload_scale_max, s.friction_scale_min, s.friction_scale_max, s.torque_constant_rel_std,
      s.resistance_rel_std, s.latency_min_s, s.latency_max_s, s.position_noise_rad, j.weights.rms,
      j.weights.max, j.weights.tv, j.weights.torque, j.weights.saturation, j.weights.divergence,
      j.optimizer.global_algorithm, j.optimizer.local_algorithm);
  text += fmt::format("|{}|{}|{}", j.optimizer.global_evaluations, j.optimizer.local_evaluations,
                      j.optimizer.seed);
  return fmt::format("{:016x}", fnv1a64(text)).substr(0, 10);
}

void plot_convergence(const std::vector<double>& history, const std::string& png,
                      const std::string& title) {
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0) return;
  const std::string data = png + ".dat", gp = png + ".gp", tmp = png + ".tmp.png";
  {
    std::ofstream out(data);
    for (size_t k = 0; k < history.size(); ++k) out << k + 1 << ' ' << history[k] << '\n';
  }
  std::ofstream(gp) << fmt::format(
      "set terminal pngcairo noenhanced size 800,420 font 'sans,9'\nset output '{}'\n"
      "set title '{}'\nset xlabel 'evaluation'\nset ylabel 'best cost J'\nset grid\nset logscale "
      "y\n"
      "plot '{}' u 1:2 w steps lw 2 notitle\n",
      tmp, title, data);
  std::error_code ec;
  if (std::system(fmt::format("gnuplot '{}' 2>/dev/null", gp).c_str()) == 0 && fs::exists(tmp)) {
    fs::rename(tmp, png, ec);
  }
  fs::remove(data, ec);
  fs::remove(gp, ec);
  fs::remove(tmp, ec);
}

std::string utc_date() {
  const std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

// What a job runs on: its robot, scenarios, search space and evaluators, every one checked.
struct PreparedJob {
  plant::RobotDescription robot;
  tune::IdentificationProvenance identification;
  std::vector<tune::Scenario> holdout;
  std::unique_ptr<tune::Parametrization> space;
  std::unique_ptr<tune::Evaluator> train_eval, holdout_eval, kinematic;
};

// Builds job `index` of the batch; InputError naming the batch, the job's line and field (or
// the identification file's).
PreparedJob prepare_job(const tune::TuneJob& job, size_t index, const TuneArgs& a) {
  const std::string w = fmt::format("jobs[{}]", index);
  auto line = [&](const char* field) {
    const auto it = job.lines.find(field);
    return it == job.lines.end() ? job.line : it->second;
  };
  PreparedJob p;
  try {
    p.robot = plant::load_robot(job.robot);
  } catch (const InputError& e) {
    throw InputError(a.batch, line("robot"), w + ".robot", e.what());
  }
  tune::ScenarioSpec spec = job.scenarios;
  if (!job.identification.empty())
    p.identification = tune::apply_identification(job.identification, spec);
  const int n = p.robot.arm.dof();
  try {
    p.space = std::make_unique<tune::Parametrization>(job.controller, p.robot);
    // The search starts from the default gains: they must make a valid controller.
    control::make_controller(job.controller, p.robot, p.space->gains(p.space->default_point()),
                             job.control_period_s);
  } catch (const std::invalid_argument& e) {
    throw InputError(a.batch, line("controller"), w + ".controller", e.what());
  }
  try {
    const auto train = tune::draw_scenarios(spec, n, job.train_scenarios, job.scenario_seed);
    p.holdout =
        tune::draw_scenarios(spec, n, std::max(1, job.holdout_scenarios), job.scenario_seed + 7919);
    p.train_eval = std::make_unique<tune::Evaluator>(p.robot, job.controller, train, job.weights,
                                                     job.control_period_s, a.threads);
    p.holdout_eval = std::make_unique<tune::Evaluator>(
        p.robot, job.controller, p.holdout, job.weights, job.control_period_s, a.threads);
    p.kinematic = std::make_unique<tune::Evaluator>(p.robot, "kinematic", p.holdout, job.weights,
                                                    job.control_period_s, a.threads);
  } catch (const std::invalid_argument& e) {
    throw InputError(a.batch, job.line, w, e.what());
  }
  return p;
}

nlohmann::json run_job(const tune::TuneJob& job, PreparedJob prepared, const TuneArgs& a) {
  const plant::RobotDescription& robot = prepared.robot;
  const tune::IdentificationProvenance& identification = prepared.identification;
  const std::vector<tune::Scenario>& holdout = prepared.holdout;
  const tune::Parametrization* space = prepared.space.get();
  const tune::Evaluator& train_eval = *prepared.train_eval;
  const tune::Evaluator& holdout_eval = *prepared.holdout_eval;
  tune::TuneOptions options = job.optimizer;
  fs::create_directories(a.out);
  options.checkpoint_path =
      (fs::path(a.out) / (job.name + "." + job_fingerprint(job) + ".checkpoint.jsonl")).string();
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  auto progress = [&](const tune::TuneProgress& p) {
    if (a.quiet) return;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta = p.evaluation > 0 ? elapsed / p.evaluation * (p.budget - p.evaluation) : 0.0;
    if (tty) {
      const int width = 30, filled = p.budget > 0 ? width * p.evaluation / p.budget : 0;
      std::fprintf(stderr, "\r  %s [%s%s] %d/%d best %.5g ETA %.0f s   ", job.name.c_str(),
                   std::string(static_cast<size_t>(std::min(filled, width)), '#').c_str(),
                   std::string(static_cast<size_t>(std::max(0, width - filled)), '.').c_str(),
                   p.evaluation, p.budget, p.best_cost, eta);
    } else if (p.evaluation % 10 == 0 || p.evaluation == 1) {
      std::fprintf(stderr, "  %s: evaluation %d/%d, best cost %.5g, ETA %.0f s\n", job.name.c_str(),
                   p.evaluation, p.budget, p.best_cost, eta);
    }
  };
  const tune::TuneSummary s = tune::tune(*space, train_eval, options, progress);
  if (tty) std::fprintf(stderr, "\n");
  const control::GainSet defaults = space->gains(space->default_point());
  const tune::Evaluation hold_default = holdout_eval.evaluate(defaults);
  const tune::Evaluation hold_tuned = holdout_eval.evaluate(s.best_gains);
  const tune::Evaluation hold_kinematic = prepared.kinematic->evaluate({});

  control::GainFile f;
  f.controller = job.controller;
  f.control_period_s = job.control_period_s;
  for (const auto& j : robot.arm.joints) f.joint_names.push_back(j.name);
  f.gains = s.best_gains;
  f.converter_kind = control::ConverterKind::kDynamic;
  f.lookahead_s = control::lookahead_rule_s(control::kAssumedBusLatencyS, job.control_period_s);
  f.provenance = {{"robot", job.robot},
                  {"job", job.name},
                  {"batch_fingerprint", job_fingerprint(job)},
                  {"tuning_cost", fmt::format("{:.6g}", s.best_cost)},
                  {"default_cost", fmt::format("{:.6g}", s.default_cost)},
                  {"holdout_cost", fmt::format("{:.6g}", hold_tuned.cost)},
                  {"evaluations", std::to_string(s.evaluations)},
                  {"tool", "smc " SMC_VERSION},
                  {"date", utc_date()}};
  if (!identification.identification_hash.empty()) {
    f.provenance["identification_hash"] = identification.identification_hash;
    f.provenance["logs_hash"] = identification.logs_hash;
  }
  const std::string gains_path = (fs::path(a.out) / (job.name + ".gains.yaml")).string();
  write_file_atomic(gains_path, control::format_gain_file(f));
  const std::string png = (fs::path(a.out) / (job.name + ".convergence.png")).string();
  plot_convergence(s.best_cost_history, png, job.name + ": best cost per evaluation");

  if (!a.quiet) {
    std::printf("  %s: %s\n", job.name.c_str(), s.brief().c_str());
    std::printf(
        "    held out (%zu scenarios): cost %.5g -> %.5g (%+.1f%%), RMS error %.2f -> %.2f mrad "
        "(kinematic %.2f mrad, ratio %.3f)\n",
        holdout.size(), hold_default.cost, hold_tuned.cost,
        100.0 * (hold_tuned.cost / hold_default.cost - 1.0), 1e3 * hold_default.rms_error_rad,
        1e3 * hold_tuned.rms_error_rad, 1e3 * hold_kinematic.rms_error_rad,
        hold_tuned.rms_error_rad / hold_kinematic.rms_error_rad);
    std::printf("    gains: %s\n", gains_path.c_str());
  }
  nlohmann::json j;
  j["name"] = job.name;
  j["controller"] = job.controller;
  j["default_cost"] = s.default_cost;
  j["tuned_cost"] = s.best_cost;
  j["holdout_default_cost"] = hold_default.cost;
  j["holdout_tuned_cost"] = hold_tuned.cost;
  j["holdout_default_rms_error_rad"] = hold_default.rms_error_rad;
  j["holdout_tuned_rms_error_rad"] = hold_tuned.rms_error_rad;
  j["holdout_kinematic_rms_error_rad"] = hold_kinematic.rms_error_rad;
  j["evaluations"] = s.evaluations;
  j["evaluations_from_checkpoint"] = s.from_checkpoint;
  j["wall_time_s"] = s.wall_time_s;
  j["termination"] = s.termination;
  j["gains_file"] = gains_path;
  for (const auto& [name, values] : s.best_gains) j["gains"][name] = values;
  return j;
}

int run_tune(const TuneArgs& a) {
  if (a.threads < 1 || a.threads > 64)
    throw InputError("--threads", "", fmt::format("{}, expected 1..64", a.threads));
  const std::vector<tune::TuneJob> jobs = tune::load_batch(a.batch);
  // Every job checked before the first runs, so that a bad job writes nothing; each is built
  // again when it runs (holding all jobs' simulated arms at once would cost memory).
  for (size_t i = 0; i < jobs.size(); ++i) prepare_job(jobs[i], i, a);
  check_output_dir("--out", a.out);
  check_output_file("--json", a.json);
  const auto t0 = std::chrono::steady_clock::now();
  nlohmann::json summary;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const tune::TuneJob& job = jobs[i];
    if (!a.quiet) {
      std::printf("tune: job %s (%s on %s, %d + %d scenarios, %d threads)\n", job.name.c_str(),
                  job.controller.c_str(), job.robot.c_str(), job.train_scenarios,
                  job.holdout_scenarios, a.threads);
    }
    summary["jobs"].push_back(run_job(job, prepare_job(job, i, a), a));
  }
  summary["wall_time_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (jobs.size() == 1) {
    for (const char* k : {"default_cost", "tuned_cost", "holdout_default_cost",
                          "holdout_tuned_cost", "evaluations"}) {
      summary[k] = summary["jobs"][0][k];
    }
  }
  if (!a.json.empty()) write_file_atomic(a.json, summary.dump(2) + "\n");
  return 0;
}

// ---------------------------------------------------------------- smc gains

struct GainsArgs {
  std::string file;
  std::string robot;
};

int run_gains_check(const GainsArgs& a) {
  const control::GainFile f = control::load_gain_file(a.file);
  if (!f.has_checksum) {
    throw InputError(a.file, "checksum",
                     "no checksum line (a truncated copy? files written by `smc tune` end with "
                     "one; after writing a file by hand, add it with `smc gains stamp`)");
  }
  const plant::RobotDescription robot = gain_file_robot(f, a.robot);
  control::check_gain_file(f, robot);
  std::printf(
      "gains check: %s is valid: %s for %s (%zu joints), control period %.4g s, checksum OK\n",
      a.file.c_str(), f.controller.c_str(), robot.name.c_str(), robot.arm.joints.size(),
      f.control_period_s);
  return 0;
}

int run_gains_stamp(const GainsArgs& a) {
  const std::string stamped = control::restamp_gain_file(read_file(a.file));
  control::parse_gain_file(stamped, a.file);  // still a valid gain file
  write_file_atomic(a.file, stamped);
  std::printf("gains stamp: %s: checksum %s\n", a.file.c_str(),
              control::gain_file_checksum(stamped).c_str());
  return 0;
}

}  // namespace

Runner add_tune_command(CLI::App& app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune",
      "Tune controller gains with NLopt against the simulated arm over perturbed scenarios "
      "(SPEC §6). Writes per job OUT/<job>.gains.yaml, a convergence plot and a checkpoint; a "
      "killed run restarted with the same batch and --out resumes from the checkpoint.");
  sub->add_option("--batch", args->batch, "Batch file (YAML, schema smc-batch/1)")->required();
  sub->add_option("--out", args->out, "Output directory")->capture_default_str();
  sub->add_option("--json", args->json, "Also write a JSON summary to this file");
  sub->add_option("--threads", args->threads, "Threads evaluating scenarios in parallel")
      ->capture_default_str();
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  return [args] { return run_tune(*args); };
}

Runner add_gains_command(CLI::App& app) {
  auto args = std::make_shared<GainsArgs>();
  CLI::App* sub = app.add_subcommand("gains", "Check or re-stamp a gain file");
  sub->require_subcommand(1);
  CLI::App* check = sub->add_subcommand(
      "check", "Validate every field, the checksum and SPEC §4's constraints against the robot");
  check->add_option("file", args->file, "Gain file")->required();
  check->add_option("--robot", args->robot, "Robot (default: the file's provenance.robot)");
  CLI::App* stamp = sub->add_subcommand(
      "stamp", "Recompute the checksum of a deliberately hand-edited gain file");
  stamp->add_option("file", args->file, "Gain file")->required();
  return
      [args, check] { return check->parsed() ? run_gains_check(*args) : run_gains_stamp(*args); };
}

}  // namespace smc::app
