// The identification file (smc-identification/1): write → read gives the same content, the
// text is stable, and bad files are refused naming file, line and field.
#include "smc/identify/identification_file.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>

#include "smc/common/error.h"

namespace smc::identify {
namespace {

ServoFitResult physical_result() {
  ServoFitResult r;
  r.model = ServoModelKind::kLoadDependent;
  for (const ParameterSpec& s : parameter_specs(r.model)) {
    r.parameters.push_back({std::string(s.reported_name), std::string(s.reported_unit),
                            0.5 * (s.lower + s.upper) + 1e-3, 0.01 * s.upper, "", 0.0});
  }
  // A parameter on its bound: written and read back without a deviation.
  r.parameters.back().value = 0.0;
  r.parameters.back().stddev = 0.0;
  r.parameters.back().at_bound = "lower";
  r.parameters.front().cv_stddev = 0.0125;
  r.torque_per_volt_back_emf_correlation = 0.58331338602882477;
  r.cost = 6.3733003361472278;
  r.iterations = 32;
  r.fit_time_s = 1.0113695629999999;
  r.train = {{"logs/a.json", 0.037340761236369625, 0.04, 0.99983411149698986},
             {"logs/b.json", 0.02, 0.03, 0.5}};
  r.holdout = {{"logs/c.json", 0.032311268927448733, 0.035, 0.9}};
  r.train_mae_rad = 0.028823856141580409;
  r.holdout_mae_rad = 0.032311268927448733;
  r.torque_per_volt_nm_per_v = 0.18387649346524612;
  r.torque_per_volt_stddev = 0.0030126838705928712;
  r.back_emf_damping_nm_s_per_rad = 0.040292422828407649;
  r.back_emf_damping_stddev = 0.00068890805987286861;
  return r;
}

IdentificationFile physical_file() {
  FrictionBound b;
  b.v0_nm = 0.40041834607618343;
  b.v1_nm_per_rad = 0.4096;
  b.v2_nm_s2_per_rad2 = 0.01024;
  b.coverage_target = 0.99;
  b.coverage_achieved = 0.99007625613705208;
  const std::vector<StiffnessEntry> k = {{100, 7.3, 0.38622992240417475, 0.0063280990171118278},
                                         {200, 7.3, 0.77245984480834951, 0.012656198034223656}};
  IdentificationFile f = make_identification_file(physical_result(), "pendulum", k, b,
                                                  "fnv1a64:99fc611ef1a969a6", "smc identify 0.1.0");
  f.cv_scheme = "leave-one-gain-out";
  f.cv_mae_rad = 0.036711;
  f.covariance_inflation = 5.97;
  f.prediction_band = PredictionBandSummary{0.95, 0.0553, 2.0, 0.908, 0.953};
  return f;
}

TEST(IdentificationFile, WriteThenReadGivesTheSameContent) {
  const IdentificationFile f = physical_file();
  const std::string text = format_identification_file(f);
  const IdentificationFile back = parse_identification_file(text, "id.yaml");
  EXPECT_EQ(back, f);
  EXPECT_EQ(format_identification_file(back), text);
  EXPECT_EQ(back.source, "id.yaml");
  EXPECT_EQ(back.content_hash.rfind("fnv1a64:", 0), 0u);
  EXPECT_GT(back.parameter_lines.at("resistance_ohm"), 0);
  ASSERT_NE(back.find_parameter("torque_constant_nm_per_a"), nullptr);
  EXPECT_EQ(back.find_parameter("no_such"), nullptr);
}

TEST(IdentificationFile, TransferFunctionHasNoDerivedBlockAndRoundTrips) {
  ServoFitResult r;
  r.model = ServoModelKind::kTransferFunction;
  for (const ParameterSpec& s : parameter_specs(r.model)) {
    r.parameters.push_back({std::string(s.reported_name), std::string(s.reported_unit), s.initial,
                            0.1 * s.upper, "", 0.0});
  }
  r.train = {{"x.csv", 0.1, 0.2, 0.3}};
  const IdentificationFile f =
      make_identification_file(r, "elbow", {}, std::nullopt, "fnv1a64:0", "smc identify 0.1.0");
  const std::string text = format_identification_file(f);
  EXPECT_EQ(text.find("derived"), std::string::npos);
  EXPECT_EQ(text.find("friction_bound"), std::string::npos);
  EXPECT_EQ(parse_identification_file(text, "tf.yaml"), f);
}

TEST(IdentificationFile, StringsThatLookLikeOtherTypesRoundTrip) {
  for (const std::string joint : {"null", "~", "true", "123", "a: b", "- x", "", "#c", "ü"}) {
    IdentificationFile f = physical_file();
    f.joint = joint;
    f.logs[0].name = joint;
    const IdentificationFile back = parse_identification_file(format_identification_file(f), "s");
    EXPECT_EQ(back, f) << joint;
  }
}

TEST(IdentificationFile, WritesAtomicallyAndReadsFromAPath) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("smc-id-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "identification.yaml").string();
  write_identification_file(path, physical_file());
  EXPECT_EQ(read_identification_file(path), physical_file());
  std::filesystem::remove_all(dir);
}

void expect_refused(const std::string& text, const std::string& message) {
  try {
    parse_identification_file(text, "id.yaml");
    FAIL() << "accepted:\n" << text;
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), message) << text;
  }
}

TEST(IdentificationFile, RefusesBadFilesNamingFileLineAndField) {
  expect_refused("schema: [", "id.yaml:1: malformed YAML: end of sequence flow not found");
  expect_refused("schema: smc-gains/1\n",
                 "id.yaml:1: schema: expected an identification result (schema "
                 "smc-identification/1)");
  expect_refused("model: stribeck\n",
                 "id.yaml: schema: expected an identification result (schema "
                 "smc-identification/1)");
  const std::string head = "schema: smc-identification/1\nmodel: stribeck\n";
  expect_refused("schema: smc-identification/1\n", "id.yaml:1: model: missing required field");
  expect_refused("schema: smc-identification/1\nmodel: magic\n",
                 "id.yaml:2: model: unknown model 'magic' (one of: coulomb-viscous, stribeck, "
                 "load-dependent, transfer-function, load-stiction, load-asymmetric)");
  expect_refused(head + "parameters:\n  resistance_ohm: {value: abc, stddev: 1}\n",
                 "id.yaml:4: parameters.resistance_ohm.value: expected a number");
  expect_refused(head + "parameters:\n  resistance_ohm: {value: .nan, stddev: 1}\n",
                 "id.yaml:4: parameters.resistance_ohm.value: not finite");
  expect_refused(head + "parameters:\n  resistance_ohm: {value: 1}\n",
                 "id.yaml:4: parameters.resistance_ohm: missing stddev (or at_bound)");
  expect_refused(head + "parameters:\n  resistance_ohm: {stddev: 1}\n",
                 "id.yaml:4: parameters.resistance_ohm: missing value");
  expect_refused(head + "parameters:\n  resistance_ohm: {value: 1, stddev: 0.1, at_bound: lower}\n",
                 "id.yaml:4: parameters.resistance_ohm.stddev: a parameter at a bound has none");
  expect_refused(head + "parameters:\n  resistance_ohm: {value: 1, at_bound: middle}\n",
                 "id.yaml:4: parameters.resistance_ohm.at_bound: expected lower, upper or held");
  expect_refused(head + "parameters:\n  resistance_ohm: {value: 1, stddev: -0.1}\n",
                 "id.yaml:4: parameters.resistance_ohm.stddev: expected >= 0");
  expect_refused(head + "derived: {torque_per_volt_back_emf_correlation: 1.5}\n",
                 "id.yaml:3: derived.torque_per_volt_back_emf_correlation: expected -1..1");
  expect_refused(head + "parameters: 3\n", "id.yaml:3: parameters: expected a mapping");
  expect_refused(head + "provenance: {logs_hash: [a]}\n",
                 "id.yaml:3: provenance.logs_hash: expected a string");
  expect_refused(head + "metrics: {iterations: 1.5}\n",
                 "id.yaml:3: metrics.iterations: expected a whole number >= 0");
  expect_refused(head + "logs: {a: 1}\n", "id.yaml:3: logs: expected a list");
  // Bytes that would not write back as they were read (found by fuzz_identification_yaml).
  expect_refused(head + "provenance: {tool: \"smc \\x12\"}\n",
                 "id.yaml:3: provenance.tool: expected printable UTF-8 text (a control "
                 "character or a broken byte sequence)");
  expect_refused(head + "provenance: {tool: smc \xff}\n",
                 "id.yaml:3: provenance.tool: expected printable UTF-8 text (a control "
                 "character or a broken byte sequence)");
}

// The parts of a refusal, for callers that point an editor at the line.
TEST(IdentificationFile, RefusalCarriesFileLineAndFieldApart) {
  try {
    parse_identification_file(
        "schema: smc-identification/1\nmodel: stribeck\nparameters:\n"
        "  resistance_ohm: {value: abc, stddev: 1}\n",
        "id.yaml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "id.yaml");
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "parameters.resistance_ohm.value");
  }
}

TEST(IdentificationFile, LogsHashCoversEveryFileInOrder) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("smc-id-hash-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string a = (dir / "a").string(), b = (dir / "b").string();
  std::ofstream(a) << "first";
  std::ofstream(b) << "second";
  const std::string ab = identification_logs_hash({a, b});
  EXPECT_EQ(ab.rfind("fnv1a64:", 0), 0u);
  EXPECT_NE(ab, identification_logs_hash({b, a}));
  EXPECT_NE(ab, identification_logs_hash({a}));
  EXPECT_THROW(identification_logs_hash({(dir / "missing").string()}), InputError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace smc::identify
