// A batch job end to end (tune/job.h) and the summary of `smc tune --json`
// (tune/batch_summary.h): the fingerprint that names checkpoints, the refusal of a bad job,
// the exported gain file, and the JSON round trip with exactly the keys the file has.
#include "smc/tune/job.h"

#include <gtest/gtest.h>

#include <sys/stat.h>
#include <map>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/control/gains_file.h"
#include "smc/identify/identification_file.h"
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

// The shipped gain files name the checkpoints of the shipped batch; a robot without
// identifications adds nothing to the fingerprint prepare_job gives the checkpoint.
TEST(JobFingerprint, TheShippedGainFilesStillNameTheirBatchesFingerprints) {
  const std::string batch = std::string(SMC_SOURCE_DIR) + "/tune/batches/cool3.yaml";
  const auto jobs = load_batch(batch);
  ASSERT_EQ(jobs.size(), 6u);
  for (size_t i = 0; i < jobs.size(); ++i) {
    const control::GainFile shipped = control::load_gain_file(
        std::string(SMC_SOURCE_DIR) + "/tune/gains/" + jobs[i].name + ".gains.yaml");
    EXPECT_EQ(job_fingerprint(jobs[i]), shipped.provenance.at("batch_fingerprint")) << jobs[i].name;
    EXPECT_EQ(prepare_job(jobs[i], i, batch, 1).fingerprint, job_fingerprint(jobs[i]))
        << jobs[i].name;
  }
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
  // Scenario progress inside each evaluation: (what, done, total), done counting 1..total.
  std::map<std::string, std::pair<size_t, size_t>> last;  // what -> (done, total)
  std::map<std::string, size_t> scenario_calls;
  bool in_order = true;
  const JobResult r =
      run_job(jobs[0], prepare_job(jobs[0], 0, batch.string(), 1),
              {.out_dir = out.string(),
               .tool = "smc test",
               .progress = [&](const TuneProgress&) { ++calls; },
               .scenarios =
                   [&](const char* what, size_t done, size_t total) {
                     auto& [d, t] = last[what];
                     in_order = in_order && done == (d % total) + 1 && (t == 0 || t == total);
                     d = done;
                     t = total;
                     ++scenario_calls[what];
                   }});
  EXPECT_EQ(calls, r.tuning.evaluations);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(last["training"].second, 1u);  // the small batch's one training scenario
  // A point the tuner asks twice is not simulated again: at most one call per evaluation.
  EXPECT_GE(scenario_calls["training"], 2u);
  EXPECT_LE(scenario_calls["training"], static_cast<size_t>(r.tuning.evaluations));
  // Held out (1 scenario) and out of distribution (8 by default): each gain set once.
  for (const char* gains : {"default gains", "tuned gains", "kinematic"}) {
    EXPECT_EQ(scenario_calls[std::string("held out, ") + gains], 1u) << gains;
    EXPECT_EQ(scenario_calls[std::string("out of distribution, ") + gains], 8u) << gains;
  }
  EXPECT_EQ(scenario_calls.size(), 7u);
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
  // Run again on the same checkpoint (a resumed batch that had finished): every evaluation
  // comes from the checkpoint and the gain file is left as it was, date included.
  const std::string before = read_file(s.gains_file);
  const auto inode = [&] {
    struct stat st {};
    ::stat(s.gains_file.c_str(), &st);
    return st.st_ino;
  };
  const auto inode_before = inode();
  const JobResult again = run_job(jobs[0], prepare_job(jobs[0], 0, batch.string(), 1),
                                  {.out_dir = out.string(), .tool = "smc test", .progress = {}});
  EXPECT_EQ(again.tuning.best_gains, r.tuning.best_gains);
  EXPECT_GT(again.tuning.from_checkpoint, 0);
  EXPECT_EQ(read_file(s.gains_file), before);
  EXPECT_EQ(inode(), inode_before);  // not even rewritten with the same bytes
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

// pendulum1's files in `dir`, the joint naming `identification.yaml` (written here with
// identify's writer: read delay `read_delay_s`, corr(α, β) 0.9); returns the robot file.
fs::path identified_pendulum(const fs::path& dir, double read_delay_s) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto files = plant::preset_files("pendulum1");
  std::ofstream(dir / files->urdf_file_name) << files->urdf;
  std::string yaml = files->yaml;
  const std::string joint = "pendulum: {servo: XL330-M288, id: 1";
  yaml.replace(yaml.find(joint), joint.size(), joint + ", identification: identification.yaml");
  std::ofstream(dir / "robot.yaml") << yaml;
  identify::IdentificationFile id;
  id.model = identify::ServoModelKind::kStribeck;
  id.joint = "pendulum";
  id.parameters = {{"torque_constant_nm_per_a", "N·m/A", 0.22, 0.004, ""},
                   {"resistance_ohm", "Ω", 1.2, 0.035, ""},
                   {"armature_kg_m2", "kg·m²", 0.002, 2e-5, ""},
                   {"coulomb_nm", "N·m", 0.007, 3e-4, ""},
                   {"static_nm", "N·m", 0.01, 3e-4, ""},
                   {"stribeck_velocity_rad_s", "rad/s", 0.005, 0.0, "lower"},
                   {"viscous_nm_s_per_rad", "N·m·s/rad", 0.004, 1e-4, ""},
                   {"read_delay_s", "s", read_delay_s, 3e-4, ""}};
  id.derived =
      identify::DerivedConstants{{0.22 * 0.22 / 1.2, 0.0008}, {0.22 / 1.2, 0.003}, 0.9, {}};
  id.logs_hash = "fnv1a64:00000000000000aa";
  id.tool = "test";
  identify::write_identification_file((dir / "identification.yaml").string(), id);
  return dir / "robot.yaml";
}

// A robot whose joint carries an identification: the scenarios draw that joint's α and β
// from it, the assumed latency is its read delay unless the job states one, and the gain file
// records the robot's and the identification's hashes, which `gains check` compares.
TEST(RunJob, ARobotWithIdentificationsFeedsTheJob) {
  const fs::path dir = fs::temp_directory_path() / "smc_job_test_identified";
  const fs::path robot = identified_pendulum(dir, 0.003);
  std::string text = kSmallBatch;
  text.replace(text.find("robot: pendulum1"), 16, "robot: robot.yaml");
  const fs::path batch = dir / "batch.yaml";
  std::ofstream(batch) << text;
  const auto jobs = load_batch(batch.string());
  EXPECT_FALSE(jobs[0].assumed_latency_given);
  const PreparedJob p = prepare_job(jobs[0], 0, batch.string(), 1);
  EXPECT_DOUBLE_EQ(p.assumed_latency_s, 0.003);
  ASSERT_TRUE(p.identified_read_delay_s);
  EXPECT_NE(p.fingerprint, job_fingerprint(jobs[0]));  // the identifications are inputs too
  // The joint model the scenarios were drawn with.
  ScenarioSpec spec;
  EXPECT_TRUE(apply_robot_identifications(p.robot, spec));
  ASSERT_EQ(spec.identified_spread.size(), 1u);
  ASSERT_TRUE(spec.identified_spread[0]);
  EXPECT_DOUBLE_EQ(spec.identified_spread[0]->torque_per_volt_rel_std, 0.003 / (0.22 / 1.2));
  EXPECT_DOUBLE_EQ(spec.identified_spread[0]->back_emf_damping_rel_std,
                   0.0008 / (0.22 * 0.22 / 1.2));
  EXPECT_DOUBLE_EQ(spec.identified_spread[0]->correlation, 0.9);
  ScenarioSpec unidentified;
  EXPECT_FALSE(apply_robot_identifications(plant::load_robot("pendulum1"), unidentified));
  EXPECT_TRUE(unidentified.identified_spread.empty());

  const fs::path out = dir / "out";
  const JobResult r =
      run_job(jobs[0], p, {.out_dir = out.string(), .tool = "smc test", .progress = {}});
  const control::GainFile f = control::load_gain_file(r.summary.gains_file);
  EXPECT_DOUBLE_EQ(*f.lookahead_s, 0.004);                   // 3 ms + half the 2 ms period
  EXPECT_DOUBLE_EQ(f.gains.at("tde_delay_s").at(0), 0.004);  // 3 ms + one firmware tick
  EXPECT_EQ(f.provenance.at("identified_read_delay_s"), "0.003");
  EXPECT_EQ(f.provenance.at("robot_hash"), p.robot.content_hash);
  EXPECT_EQ(
      f.provenance.at("identification_hash.pendulum"),
      identify::read_identification_file((dir / "identification.yaml").string()).content_hash);
  EXPECT_EQ(f.provenance.at("batch_fingerprint"), p.fingerprint);
  EXPECT_TRUE(control::check_gain_file_inputs(f, plant::load_robot(robot.string())));

  // The identification changes: refused, naming the gain file, the field and the file.
  const std::string id_text = read_file((dir / "identification.yaml").string());
  std::ofstream(dir / "identification.yaml") << id_text << "# edited\n";
  try {
    control::check_gain_file_inputs(f, plant::load_robot(robot.string()));
    FAIL() << "a changed identification was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), r.summary.gains_file);
    EXPECT_EQ(e.field(), "provenance.identification_hash.pendulum");
    EXPECT_NE(std::string(e.what()).find((dir / "identification.yaml").string() + " now hashes to"),
              std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "identification.yaml") << id_text;
  // The robot file changes (here its URDF): refused naming robot_hash.
  std::ofstream(dir / "pendulum1.urdf", std::ios::app) << "\n";
  try {
    control::check_gain_file_inputs(f, plant::load_robot(robot.string()));
    FAIL() << "a changed robot was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "provenance.robot_hash");
    EXPECT_NE(std::string(e.what()).find(robot.string() + " (with its URDF) now hashes to"),
              std::string::npos)
        << e.what();
  }
  // A gain file without robot_hash (the shipped ones) is not checked.
  EXPECT_FALSE(control::check_gain_file_inputs(
      control::load_gain_file(std::string(SMC_SOURCE_DIR) +
                              "/tune/gains/cool3-abnftsmc.gains.yaml"),
      plant::load_robot("cool3")));

  // An explicit assumed_latency_s still wins.
  text.replace(text.find("    controller: tdc\n"), 20,
               "    controller: tdc\n    assumed_latency_s: 0.002\n");
  std::ofstream(batch) << text;
  const auto stated = load_batch(batch.string());
  EXPECT_DOUBLE_EQ(prepare_job(stated[0], 0, batch.string(), 1).assumed_latency_s, 0.002);
  fs::remove_all(dir);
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
            (std::vector<std::string>{
                "communication_rounds", "communication_s", "default_cost", "evaluations",
                "holdout_default_cost", "holdout_tuned_cost", "jobs", "ranks", "round_messages_s",
                "round_tasks", "rounds_s", "threads_per_rank", "tuned_cost", "wall_time_s"}));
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

// --robot and --job (and smc.tune's robot= and job=): every job's robot replaced, one job kept,
// an unknown job refused naming the option and the batch's jobs.
TEST(SelectJobs, RobotReplacedOneJobKeptUnknownOneNamed) {
  const std::string batch = std::string(SMC_SOURCE_DIR) + "/tune/batches/cool3.yaml";
  const std::vector<TuneJob> all = load_batch(batch);
  ASSERT_GE(all.size(), 2u);
  EXPECT_EQ(select_jobs(all, "", "", batch, "--job").size(), all.size());
  const std::vector<TuneJob> one = select_jobs(all, "arm6", all[1].name, batch, "--job");
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].name, all[1].name);
  EXPECT_EQ(one[0].robot, "arm6");
  try {
    select_jobs(all, "", "nope", batch, "job");
    ADD_FAILURE() << "an unknown job was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "job");
    EXPECT_NE(std::string(e.what()).find("'nope': no such job in " + batch +
                                         " (its jobs: " + all[0].name + ", "),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace smc::tune
