#include "smc/tune/batch_summary.h"

#include <nlohmann/json.hpp>

namespace smc::tune {
namespace {

using nlohmann::json;

// A required number; null (how a non-finite number is written) reads as NaN.
double number(const json& j, const char* key) {
  const json& v = j.at(key);
  return v.is_null() ? NAN : v.get<double>();
}

}  // namespace

void to_json(json& j, const JobSummary& s) {
  j = json::object();
  j["name"] = s.name;
  j["controller"] = s.controller;
  j["default_cost"] = s.default_cost;
  j["tuned_cost"] = s.tuned_cost;
  j["holdout_default_cost"] = s.holdout_default_cost;
  j["holdout_tuned_cost"] = s.holdout_tuned_cost;
  j["holdout_default_rms_error_rad"] = s.holdout_default_rms_error_rad;
  j["holdout_tuned_rms_error_rad"] = s.holdout_tuned_rms_error_rad;
  j["holdout_kinematic_rms_error_rad"] = s.holdout_kinematic_rms_error_rad;
  j["ood_default_cost"] = s.ood_default_cost;
  j["ood_tuned_cost"] = s.ood_tuned_cost;
  j["ood_default_rms_error_rad"] = s.ood_default_rms_error_rad;
  j["ood_tuned_rms_error_rad"] = s.ood_tuned_rms_error_rad;
  j["ood_kinematic_rms_error_rad"] = s.ood_kinematic_rms_error_rad;
  j["evaluations"] = s.evaluations;
  j["evaluations_from_checkpoint"] = s.evaluations_from_checkpoint;
  j["wall_time_s"] = s.wall_time_s;
  j["termination"] = s.termination;
  j["gains_file"] = s.gains_file;
  for (const auto& [name, values] : s.gains) j["gains"][name] = values;
}

void from_json(const json& j, JobSummary& s) {
  s.name = j.at("name").get<std::string>();
  s.controller = j.at("controller").get<std::string>();
  s.default_cost = number(j, "default_cost");
  s.tuned_cost = number(j, "tuned_cost");
  s.holdout_default_cost = number(j, "holdout_default_cost");
  s.holdout_tuned_cost = number(j, "holdout_tuned_cost");
  s.holdout_default_rms_error_rad = number(j, "holdout_default_rms_error_rad");
  s.holdout_tuned_rms_error_rad = number(j, "holdout_tuned_rms_error_rad");
  s.holdout_kinematic_rms_error_rad = number(j, "holdout_kinematic_rms_error_rad");
  // (Absent from summaries written before the out-of-distribution set: NaN.)
  auto optional_number = [&](const char* key) { return j.contains(key) ? number(j, key) : NAN; };
  s.ood_default_cost = optional_number("ood_default_cost");
  s.ood_tuned_cost = optional_number("ood_tuned_cost");
  s.ood_default_rms_error_rad = optional_number("ood_default_rms_error_rad");
  s.ood_tuned_rms_error_rad = optional_number("ood_tuned_rms_error_rad");
  s.ood_kinematic_rms_error_rad = optional_number("ood_kinematic_rms_error_rad");
  s.evaluations = j.at("evaluations").get<int>();
  s.evaluations_from_checkpoint = j.at("evaluations_from_checkpoint").get<int>();
  s.wall_time_s = number(j, "wall_time_s");
  s.termination = j.at("termination").get<std::string>();
  s.gains_file = j.at("gains_file").get<std::string>();
  s.gains.clear();
  if (j.contains("gains")) s.gains = j.at("gains").get<control::GainSet>();
}

void to_json(json& j, const BatchSummary& s) {
  j = json::object();
  for (const JobSummary& job : s.jobs) j["jobs"].push_back(job);
  j["wall_time_s"] = s.wall_time_s;
  j["ranks"] = s.ranks;
  j["threads_per_rank"] = s.threads_per_rank;
  j["communication_s"] = s.communication_s;
  j["communication_rounds"] = s.communication_rounds;
  j["round_messages_s"] = s.round_messages_s;
  j["round_tasks"] = s.round_tasks;
  j["rounds_s"] = s.rounds_s;
  if (s.jobs.size() == 1) {
    for (const char* k : {"default_cost", "tuned_cost", "holdout_default_cost",
                          "holdout_tuned_cost", "evaluations"}) {
      j[k] = j["jobs"][0][k];
    }
  }
}

void from_json(const json& j, BatchSummary& s) {
  s.jobs.clear();
  if (j.contains("jobs") && !j.at("jobs").is_null())
    s.jobs = j.at("jobs").get<std::vector<JobSummary>>();
  s.wall_time_s = number(j, "wall_time_s");
  // (Absent from summaries written before the MPI runs: one process.)
  s.ranks = j.contains("ranks") ? j.at("ranks").get<int>() : 1;
  s.threads_per_rank = j.contains("threads_per_rank") ? j.at("threads_per_rank").get<int>() : 1;
  s.communication_s = j.contains("communication_s") ? number(j, "communication_s") : 0.0;
  s.communication_rounds =
      j.contains("communication_rounds") ? j.at("communication_rounds").get<long long>() : 0;
  s.round_messages_s = j.contains("round_messages_s") ? number(j, "round_messages_s") : 0.0;
  s.rounds_s = j.contains("rounds_s") ? number(j, "rounds_s") : 0.0;
  s.round_tasks.clear();
  if (j.contains("round_tasks"))
    s.round_tasks = j.at("round_tasks").get<std::vector<std::pair<long long, long long>>>();
}

}  // namespace smc::tune
