#include "smc/tune/job.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/control/gains_file.h"
#include "smc/tune/distributed.h"

namespace smc::tune {
namespace {

namespace fs = std::filesystem;

// Now, or SOURCE_DATE_EPOCH when it is set (reproducible outputs: the same batch gives
// byte-identical gain files, e.g. with 1 and 3 MPI ranks).
std::string utc_date() {
  std::time_t now = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH"); epoch && *epoch) {
    char* end = nullptr;
    const long long v = std::strtoll(epoch, &end, 10);
    if (*end != '\0' || v < 0)
      throw InputError("SOURCE_DATE_EPOCH", "", fmt::format("'{}', expected seconds >= 0", epoch));
    now = static_cast<std::time_t>(v);
  }
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return buf;
}

}  // namespace

std::string job_fingerprint(const TuneJob& j, const std::string& inputs) {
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
  text += fmt::format("|per-dim {} {}|population {}", j.optimizer.global_evaluations_per_dimension,
                      j.optimizer.local_evaluations_per_dimension, j.optimizer.population);
  text += fmt::format("|latency {}|evaluation r{}", j.assumed_latency_s, kEvaluationRevision);
  // (Only when set: the fingerprints of batches with one local search are as before.)
  if (j.optimizer.local_starts != 1)
    text += fmt::format("|local starts {}", j.optimizer.local_starts);
  if (!inputs.empty()) text += "|inputs " + inputs;
  return fmt::format("{:016x}", fnv1a64(text)).substr(0, 10);
}

PreparedJob prepare_job(const TuneJob& job, std::size_t index, const std::string& batch_path,
                        int threads) {
  const std::string w = fmt::format("jobs[{}]", index);
  auto line = [&](const char* field) {
    const auto it = job.lines.find(field);
    return it == job.lines.end() ? job.line : it->second;
  };
  PreparedJob p;
  try {
    p.robot = plant::load_robot(job.robot);
  } catch (const InputError& e) {
    throw InputError(batch_path, line("robot"), w + ".robot", e.what());
  }
  ScenarioSpec spec = job.scenarios;
  const int n = p.robot.arm.dof();
  if (!job.identification.empty())
    p.identification = apply_identification(job.identification, spec, n);
  // The robot's identifications: their joint models of k_t/R and k_t²/R (where the job names
  // no identification of its own) and, unless the job states one, the assumed latency.
  const bool identified_robot = apply_robot_identifications(p.robot, spec);
  p.assumed_latency_s = job.assumed_latency_s;
  if (const auto delay = p.robot.largest_identified_read_delay_s()) {
    p.identified_read_delay_s = delay;
    if (!job.assumed_latency_given) {
      if (*delay > 0.045) {
        throw InputError(batch_path, job.line, w + ".assumed_latency_s",
                         fmt::format("not given, and the largest identified read delay of {}, "
                                     "{} s, is beyond 0.045 s: state assumed_latency_s",
                                     p.robot.source, *delay));
      }
      p.assumed_latency_s = *delay;
    }
  }
  // What the job's own fields do not name but its evaluations depend on (empty without
  // identifications, so the fingerprints of batches without them are as before).
  std::string inputs;
  if (identified_robot) {
    inputs = fmt::format("robot {} assumed latency {}", p.robot.content_hash, p.assumed_latency_s);
    for (const plant::JointServo& js : p.robot.servos) {
      if (js.identification)
        inputs += fmt::format(" {} {}", js.joint_name, js.identification->content_hash);
    }
  }
  if (!spec.identified_spread.empty()) inputs += " joint draw of k_t/R, k_t²/R";
  p.fingerprint = job_fingerprint(job, inputs);
  try {
    p.space = std::make_unique<Parametrization>(job.controller, p.robot, p.assumed_latency_s);
    // The search starts from the default gains: they must make a valid controller.
    control::make_controller(job.controller, p.robot, p.space->gains(p.space->default_point()),
                             job.control_period_s);
  } catch (const std::invalid_argument& e) {
    throw InputError(batch_path, line("controller"), w + ".controller", e.what());
  }
  try {
    const double latency_s = p.assumed_latency_s;
    const auto train = draw_scenarios(spec, n, job.train_scenarios, job.scenario_seed);
    p.holdout =
        draw_scenarios(spec, n, std::max(1, job.holdout_scenarios), job.scenario_seed + 7919);
    p.train_eval = std::make_unique<Evaluator>(p.robot, job.controller, train, job.weights,
                                               job.control_period_s, threads, latency_s);
    p.holdout_eval = std::make_unique<Evaluator>(p.robot, job.controller, p.holdout, job.weights,
                                                 job.control_period_s, threads, latency_s);
    p.kinematic = std::make_unique<Evaluator>(p.robot, "kinematic", p.holdout, job.weights,
                                              job.control_period_s, threads, latency_s);
    p.ood = draw_ood_scenarios(spec, job.ood, n, job.scenario_seed + 104729);
    if (!p.ood.empty()) {
      p.ood_eval = std::make_unique<Evaluator>(p.robot, job.controller, p.ood, job.weights,
                                               job.control_period_s, threads, latency_s);
      p.ood_kinematic = std::make_unique<Evaluator>(p.robot, "kinematic", p.ood, job.weights,
                                                    job.control_period_s, threads, latency_s);
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(batch_path, job.line, w, e.what());
  }
  return p;
}

JobResult run_job(const TuneJob& job, const PreparedJob& prepared, const JobRunOptions& options) {
  const Parametrization& space = *prepared.space;
  TuneOptions tuner_options = job.optimizer;
  fs::create_directories(options.out_dir);
  const std::string fingerprint = prepared.fingerprint;
  tuner_options.checkpoint_path =
      (fs::path(options.out_dir) / (job.name + "." + fingerprint + ".checkpoint.jsonl")).string();
  JobResult r;
  const auto scenarios = [&options](std::string what) -> ScenarioProgress {
    if (!options.scenarios) return {};
    return [&options, what = std::move(what)](std::size_t done, std::size_t total) {
      options.scenarios(what.c_str(), done, total);
    };
  };
  if (options.ranks) {
    const ScenarioProgress training = scenarios("training");
    const BatchObjective evaluate = [&](const std::vector<std::vector<double>>& points) {
      return options.ranks->evaluate(EvaluatorId::kTraining, points, training);
    };
    r.tuning = tune(space, evaluate, tuner_options, options.progress);
  } else {
    r.tuning =
        tune(space, *prepared.train_eval, tuner_options, options.progress, scenarios("training"));
  }
  const TuneSummary& s = r.tuning;
  const control::GainSet defaults = space.gains(space.default_point());
  // The default and tuned gains, and kinematic control, on one held-out set.
  struct Scores {
    Evaluation default_gains, tuned, kinematic;
  };
  const auto score = [&](const std::string& set, const Evaluator& controller,
                         const Evaluator& kinematic, EvaluatorId controller_id,
                         EvaluatorId kinematic_id) {
    if (options.ranks) {
      // Both gain sets in one round, then kinematic control (no gains).
      const auto gains = options.ranks->evaluate(
          controller_id, {space.default_point(), s.best_point}, scenarios(set + ", gains"));
      return Scores{gains[0], gains[1],
                    options.ranks->evaluate(kinematic_id, {{}}, scenarios(set + ", kinematic"))[0]};
    }
    return Scores{controller.evaluate(defaults, scenarios(set + ", default gains")),
                  controller.evaluate(s.best_gains, scenarios(set + ", tuned gains")),
                  kinematic.evaluate({}, scenarios(set + ", kinematic"))};
  };
  const Scores held_out = score("held out", *prepared.holdout_eval, *prepared.kinematic,
                                EvaluatorId::kHeldOut, EvaluatorId::kKinematic);
  const Evaluation& hold_default = held_out.default_gains;
  const Evaluation& hold_tuned = held_out.tuned;
  const Evaluation& hold_kinematic = held_out.kinematic;

  control::GainFile f;
  f.controller = job.controller;
  f.control_period_s = job.control_period_s;
  for (const auto& j : prepared.robot.arm.joints) f.joint_names.push_back(j.name);
  f.gains = s.best_gains;
  f.converter_kind = control::ConverterKind::kDynamic;
  f.lookahead_s = control::lookahead_rule_s(prepared.assumed_latency_s, job.control_period_s);
  f.provenance = {{"robot", job.robot},
                  {"job", job.name},
                  {"batch_fingerprint", fingerprint},
                  {"tuning_cost", fmt::format("{:.6g}", s.best_cost)},
                  {"default_cost", fmt::format("{:.6g}", s.default_cost)},
                  {"holdout_cost", fmt::format("{:.6g}", hold_tuned.cost)},
                  {"evaluations", std::to_string(s.evaluations)},
                  {"tool", options.tool},
                  {"date", utc_date()}};
  // What the gains are valid with: the robot's bytes and each joint's identification
  // (`smc gains check` and `smc deploy` compare them with the files as they are then).
  f.provenance["robot_hash"] = prepared.robot.content_hash;
  for (const plant::JointServo& js : prepared.robot.servos) {
    if (js.identification)
      f.provenance[control::identification_hash_key(js.joint_name)] =
          js.identification->content_hash;
  }
  if (prepared.identified_read_delay_s) {
    f.provenance["identified_read_delay_s"] =
        fmt::format("{:.6g}", *prepared.identified_read_delay_s);
  }
  const IdentificationProvenance& identification = prepared.identification;
  if (!identification.identification_hash.empty()) {
    f.provenance["identification_hash"] = identification.identification_hash;
    f.provenance["logs_hash"] = identification.logs_hash;
  }
  const std::string gains_path = (fs::path(options.out_dir) / (job.name + ".gains.yaml")).string();
  // A resumed job that finished before leaves its gain file as it is: the same gains and
  // provenance, written on another date, would otherwise look like a new result.
  bool unchanged = false;
  if (fs::is_regular_file(gains_path)) {
    try {
      const std::string before = read_file(gains_path);
      const control::GainFile old = control::parse_gain_file(before, gains_path);
      const auto date = old.provenance.find("date");
      if (date != old.provenance.end()) {
        control::GainFile same = f;
        same.provenance["date"] = date->second;
        unchanged = control::format_gain_file(same) == before;
      }
    } catch (const std::exception&) {
      // not a gain file of ours any more: replaced below
    }
  }
  if (!unchanged) write_file_atomic(gains_path, control::format_gain_file(f));

  JobSummary& j = r.summary;
  j.name = job.name;
  j.controller = job.controller;
  j.default_cost = s.default_cost;
  j.tuned_cost = s.best_cost;
  j.holdout_default_cost = hold_default.cost;
  j.holdout_tuned_cost = hold_tuned.cost;
  j.holdout_default_rms_error_rad = hold_default.rms_error_rad;
  j.holdout_tuned_rms_error_rad = hold_tuned.rms_error_rad;
  j.holdout_kinematic_rms_error_rad = hold_kinematic.rms_error_rad;
  if (prepared.ood_eval) {
    const Scores ood = score("out of distribution", *prepared.ood_eval, *prepared.ood_kinematic,
                             EvaluatorId::kOod, EvaluatorId::kOodKinematic);
    const Evaluation& ood_default = ood.default_gains;
    const Evaluation& ood_tuned = ood.tuned;
    const Evaluation& ood_kinematic = ood.kinematic;
    j.ood_default_cost = ood_default.cost;
    j.ood_tuned_cost = ood_tuned.cost;
    j.ood_default_rms_error_rad = ood_default.rms_error_rad;
    j.ood_tuned_rms_error_rad = ood_tuned.rms_error_rad;
    j.ood_kinematic_rms_error_rad = ood_kinematic.rms_error_rad;
  }
  j.evaluations = s.evaluations;
  j.evaluations_from_checkpoint = s.from_checkpoint;
  j.wall_time_s = s.wall_time_s;
  j.termination = s.termination;
  j.gains_file = gains_path;
  j.gains = s.best_gains;
  r.holdout_scenarios = prepared.holdout.size();
  return r;
}

}  // namespace smc::tune
