// A batch job end to end (tune/job.h) and the summary of `smc tune --json`
// (tune/batch_summary.h): the fingerprint that names checkpoints, the refusal of a bad job,
// the exported gain file, and the JSON round trip with exactly the keys the file has.
#include "smc/tune/job.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smc/common/error.h"
#include "smc/control/gains_file.h"
#include "smc/tune/batch.h"
#include "smc/tune/batch_summary.h"

namespace smc::tune {
namespace {

namespace fs = std::filesystem;

fs::path write_batch(const std::string& name, const std::string& text) {
  const fs::path path = fs::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

const char* kSmallBatch =
    "schema: smc-batch/1\njobs:\n"
    "  - name: small\n    robot: pendulum1\n    controller: tdc\n"
    "    scenarios: {train: 1, holdout: 1, seed: 3, duration_s: 0.5, amplitude_rad: 0.2}\n"
    "    optimizer: {global: GN_CRS2_LM, global_evaluations: 3, local: LN_BOBYQA, "
    "local_evaluations: 2, seed: 2}\n";

TEST(JobFingerprint, KnownAnswerForTheQuickBatch) {
  // The shipped quick batch's checkpoint name at evaluation revision 3
  // (quick.2f1710651c.checkpoint.jsonl; 1939d9e2f5 at revision 1, before the aligned TDE).
  const auto jobs = load_batch(std::string(SMC_SOURCE_DIR) + "/tune/batches/quick.yaml");
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(job_fingerprint(jobs[0]), "2f1710651c");
}

TEST(JobFingerprint, ChangesWithWhatDeterminesTheEvaluations) {
  const auto jobs = load_batch(std::string(SMC_SOURCE_DIR) + "/tune/batches/quick.yaml");
  TuneJob other = jobs[0];
  other.optimizer.seed += 1;
  EXPECT_NE(job_fingerprint(other), job_fingerprint(jobs[0]));
  other = jobs[0];
  other.scenarios.latency_max_s *= 2.0;
  EXPECT_NE(job_fingerprint(other), job_fingerprint(jobs[0]));
  other = jobs[0];
  other.assumed_latency_s = 0.003;
  EXPECT_NE(job_fingerprint(other), job_fingerprint(jobs[0]));
  other = jobs[0];
  other.name = "renamed";  // the name is in the checkpoint's file name, not its fingerprint
  EXPECT_EQ(job_fingerprint(other), job_fingerprint(jobs[0]));
}

TEST(PrepareJob, RefusesAnUnknownRobotNamingTheBatchAndField) {
  const fs::path batch = write_batch(
      "smc_job_test_bad.yaml",
      "schema: smc-batch/1\njobs:\n  - {name: a, robot: no_such_robot, controller: tdc}\n");
  const auto jobs = load_batch(batch.string());
  try {
    prepare_job(jobs[0], 0, batch.string(), 1);
    FAIL() << "an unknown robot was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), batch.string());
    EXPECT_EQ(e.field(), "jobs[0].robot");
    EXPECT_NE(std::string(e.what()).find("no_such_robot"), std::string::npos);
  }
}

TEST(RunJob, ExportsTheTunedGainsWithProvenance) {
  const fs::path batch = write_batch("smc_job_test_small.yaml", kSmallBatch);
  const fs::path out = fs::temp_directory_path() / "smc_job_test_out";
  fs::remove_all(out);
  const auto jobs = load_batch(batch.string());
  int calls = 0;
  const JobResult r =
      run_job(jobs[0], prepare_job(jobs[0], 0, batch.string(), 1),
              {.out_dir = out.string(), .tool = "smc test", .progress = [&](const TuneProgress&) {
                 ++calls;
               }});
  EXPECT_EQ(calls, r.tuning.evaluations);
  EXPECT_EQ(r.holdout_scenarios, 1u);
  const JobSummary& s = r.summary;
  EXPECT_EQ(s.name, "small");
  EXPECT_EQ(s.controller, "tdc");
  EXPECT_EQ(s.tuned_cost, r.tuning.best_cost);
  EXPECT_LE(s.tuned_cost, s.default_cost);
  EXPECT_EQ(s.gains, r.tuning.best_gains);
  EXPECT_GT(s.holdout_kinematic_rms_error_rad, 0.0);
  // The out-of-distribution set (8 scenarios by default) is scored too.
  EXPECT_EQ(r.summary.ood_tuned_cost, r.summary.ood_tuned_cost);  // not NaN
  EXPECT_GT(s.ood_kinematic_rms_error_rad, 0.0);
  EXPECT_GT(s.ood_tuned_rms_error_rad, 0.0);
  EXPECT_EQ(s.gains_file, (out / "small.gains.yaml").string());
  EXPECT_TRUE(fs::exists(out / ("small." + job_fingerprint(jobs[0]) + ".checkpoint.jsonl")));
  const control::GainFile f = control::load_gain_file(s.gains_file);
  EXPECT_TRUE(f.has_checksum);
  EXPECT_EQ(f.controller, "tdc");
  EXPECT_EQ(f.gains, s.gains);
  EXPECT_EQ(f.provenance.at("batch_fingerprint"), job_fingerprint(jobs[0]));
  EXPECT_EQ(f.provenance.at("tool"), "smc test");
  EXPECT_EQ(f.provenance.at("evaluations"), std::to_string(s.evaluations));
  EXPECT_FALSE(f.provenance.count("identification_hash"));
  // What the controller and converter were told: the assumed 2 ms, not a scenario's latency.
  ASSERT_TRUE(f.lookahead_s);
  EXPECT_DOUBLE_EQ(*f.lookahead_s, 0.003);
  EXPECT_DOUBLE_EQ(f.gains.at("tde_delay_s").at(0), 0.003);  // 2 ms + one 1 ms firmware tick
  fs::remove_all(out);
}

TEST(RunJob, TheAssumedLatencyIsWhatTheGainFileStates) {
  std::string text = kSmallBatch;
  text.replace(text.find("    controller: tdc\n"), 20,
               "    controller: tdc\n    assumed_latency_s: 0.004\n");
  const fs::path batch = write_batch("smc_job_test_latency.yaml", text);
  const fs::path out = fs::temp_directory_path() / "smc_job_test_latency_out";
  fs::remove_all(out);
  const auto jobs = load_batch(batch.string());
  ASSERT_EQ(jobs[0].assumed_latency_s, 0.004);
  const auto base = load_batch(write_batch("smc_job_test_small2.yaml", kSmallBatch).string());
  EXPECT_NE(job_fingerprint(jobs[0]), job_fingerprint(base[0]));
  const JobResult r = run_job(jobs[0], prepare_job(jobs[0], 0, batch.string(), 1),
                              {.out_dir = out.string(), .tool = "smc test", .progress = {}});
  const control::GainFile f = control::load_gain_file(r.summary.gains_file);
  ASSERT_TRUE(f.lookahead_s);
  EXPECT_DOUBLE_EQ(*f.lookahead_s, 0.005);                   // 4 ms + half the 2 ms period
  EXPECT_DOUBLE_EQ(f.gains.at("tde_delay_s").at(0), 0.005);  // 4 ms + one firmware tick
  fs::remove_all(out);
  // Out of range: refused naming the field.
  std::string bad = kSmallBatch;
  bad.replace(bad.find("    controller: tdc\n"), 20,
              "    controller: tdc\n    assumed_latency_s: -0.001\n");
  try {
    load_batch(write_batch("smc_job_test_latency_bad.yaml", bad).string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "jobs[0].assumed_latency_s");
  }
}

JobSummary example_job(const std::string& name) {
  JobSummary j;
  j.name = name;
  j.controller = "abnftsmc";
  j.default_cost = 0.0158;
  j.tuned_cost = 0.0068;
  j.holdout_default_cost = 0.053;
  j.holdout_tuned_cost = 0.040;
  j.holdout_default_rms_error_rad = 0.0165;
  j.holdout_tuned_rms_error_rad = 0.0189;
  j.holdout_kinematic_rms_error_rad = 0.1167;
  j.evaluations = 15;
  j.evaluations_from_checkpoint = 1;
  j.wall_time_s = 0.33;
  j.termination = "global: evaluation budget reached";
  j.gains_file = "out/tune/" + name + ".gains.yaml";
  j.gains = {{"gamma1", {1.95}}, {"m_bar", {0.005, 0.008, 0.002}}};
  return j;
}

// Equal as written (a NaN is written as null, so two NaNs compare equal here).
bool same(const JobSummary& a, const JobSummary& b) {
  return nlohmann::json(a).dump() == nlohmann::json(b).dump();
}

TEST(BatchSummary, JsonHasExactlyTheKeysOfTuneJson) {
  BatchSummary one{{example_job("quick")}, 0.58};
  const nlohmann::json j = one;
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.push_back(k);
  // A batch of one job repeats its costs and evaluations at the top level.
  EXPECT_EQ(keys,
            (std::vector<std::string>{"default_cost", "evaluations", "holdout_default_cost",
                                      "holdout_tuned_cost", "jobs", "tuned_cost", "wall_time_s"}));
  keys.clear();
  for (const auto& [k, v] : j["jobs"][0].items()) keys.push_back(k);
  EXPECT_EQ(keys, (std::vector<std::string>{"controller",
                                            "default_cost",
                                            "evaluations",
                                            "evaluations_from_checkpoint",
                                            "gains",
                                            "gains_file",
                                            "holdout_default_cost",
                                            "holdout_default_rms_error_rad",
                                            "holdout_kinematic_rms_error_rad",
                                            "holdout_tuned_cost",
                                            "holdout_tuned_rms_error_rad",
                                            "name",
                                            "ood_default_cost",
                                            "ood_default_rms_error_rad",
                                            "ood_kinematic_rms_error_rad",
                                            "ood_tuned_cost",
                                            "ood_tuned_rms_error_rad",
                                            "termination",
                                            "tuned_cost",
                                            "wall_time_s"}));
  EXPECT_EQ(j["evaluations"], 15);
  EXPECT_EQ(j["jobs"][0]["gains"]["m_bar"][1], 0.008);
  BatchSummary two{{example_job("a"), example_job("b")}, 1.5};
  EXPECT_FALSE(nlohmann::json(two).contains("tuned_cost"));
}

TEST(BatchSummary, RoundTrip) {
  BatchSummary s{{example_job("a"), example_job("b")}, 1.5};
  s.jobs[1].holdout_tuned_cost = NAN;  // written as null, read back as NaN
  s.jobs[1].gains.clear();             // no "gains" key
  const nlohmann::json j = nlohmann::json::parse(nlohmann::json(s).dump(2));
  EXPECT_TRUE(j["jobs"][1]["holdout_tuned_cost"].is_null());
  EXPECT_FALSE(j["jobs"][1].contains("gains"));
  const BatchSummary back = j.get<BatchSummary>();
  ASSERT_EQ(back.jobs.size(), 2u);
  EXPECT_TRUE(same(back.jobs[0], s.jobs[0]));
  EXPECT_TRUE(same(back.jobs[1], s.jobs[1]));
  EXPECT_TRUE(std::isnan(back.jobs[1].holdout_tuned_cost));
  EXPECT_EQ(back.wall_time_s, 1.5);
  EXPECT_EQ(nlohmann::json(back).dump(2), j.dump(2));
}

TEST(BatchSummary, MissingKeyIsNamed) {
  nlohmann::json j = BatchSummary{{example_job("a")}, 1.0};
  j["jobs"][0].erase("tuned_cost");
  try {
    (void)j.get<BatchSummary>();
    FAIL() << "a job without tuned_cost was accepted";
  } catch (const nlohmann::json::exception& e) {
    EXPECT_NE(std::string(e.what()).find("tuned_cost"), std::string::npos);
  }
}

}  // namespace
}  // namespace smc::tune
