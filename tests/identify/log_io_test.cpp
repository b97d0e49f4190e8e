// Logs: the shared JSON format imports as it is, CSV logs round-trip, resampling, and every
// kind of bad or unidentifiable input is refused with file, line, column and reason.
#include "smc/identify/log_io.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "smc/common/error.h"
#include "smc/identify/servo_fit.h"

namespace smc::identify {
namespace {

std::string dataset(const std::string& kind, const std::string& name) {
  return std::string(SMC_SOURCE_DIR) + "/datasets/xl330-pendulum/" + kind + "/" + name + ".json";
}

TEST(PendulumJson, ImportsRawAndProcessedLogs) {
  const ServoLog p = import_pendulum_json(dataset("processed", "2026-01-15_10h28m17"));
  EXPECT_EQ(p.joint_names, std::vector<std::string>{"pendulum"});
  EXPECT_EQ(p.size(), 1201u);
  EXPECT_EQ(p.metadata.at("kp.pendulum"), "100");
  EXPECT_EQ(p.metadata.at("load_mass_kg"), "0.49");
  EXPECT_EQ(p.metadata.at("trajectory"), "lift_and_drop");
  size_t off = 0;
  for (const double e : p.joints[0].torque_enable) off += e < 0.5;
  EXPECT_GT(off, 100u);  // the torque-off segment is kept and marked
  const ServoLog raw = import_pendulum_json(dataset("raw", "2026-01-15_10h28m17"));
  EXPECT_EQ(raw.size(), 1510u);
  EXPECT_EQ(describe_resampling(p, 0.005), "");  // already every 5 ms
  const std::string note = describe_resampling(raw, 0.005);
  EXPECT_NE(note.find("1510 samples"), std::string::npos) << note;
  EXPECT_NE(note.find("every 5 ms by linear interpolation"), std::string::npos) << note;
  const ServoLog even = resample(raw, 0.005);
  for (size_t k = 1; k < even.size(); ++k)
    EXPECT_NEAR(even.time_s[k] - even.time_s[k - 1], 0.005, 1e-9);
  EXPECT_NO_THROW(make_fit_log(even, "raw", "pendulum"));
}

// A JSON log lacks channels a CSV may have (its velocity, ...): its CSV leaves them out and
// reads back with the same samples (it crashed before: every channel was written).
TEST(PendulumJson, ItsCsvLeavesOutTheChannelsItLacks) {
  const ServoLog p = read_log(dataset("processed", "2026-01-15_10h28m17"));
  const std::string text = plant::format_log_csv(p);
  const auto path = std::filesystem::temp_directory_path() / "smc_json_as_csv.csv";
  { std::ofstream(path) << text; }
  const ServoLog back = read_log(path.string());
  std::filesystem::remove(path);
  ASSERT_EQ(back.size(), p.size());
  EXPECT_EQ(back.joints[0].position_rad, p.joints[0].position_rad);
  EXPECT_EQ(back.joints[0].goal_rad, p.joints[0].goal_rad);
  EXPECT_EQ(back.joints[0].torque_enable, p.joints[0].torque_enable);
  ServoLog broken = p;
  broken.joints[0].goal_rad.pop_back();
  EXPECT_THROW(plant::format_log_csv(broken), std::invalid_argument);
}

// A log already on the grid comes back unchanged: every torque-off row where it was. Summing
// 5 ms 600 times lands just short of 3 s, and the resampling used to take the row before the
// change for the change's own there: torque off 5 ms late in the whole-arm fit (docs/identify.md,
// "Whole arm": what it did to the base's viscous friction).
TEST(Resample, ALogOnItsOwnGridKeepsItsTorqueOffRowsWhereTheyAre) {
  plant::ServoLog log;
  log.joint_names = {"j"};
  log.joints.resize(1);
  plant::JointChannels& c = log.joints[0];
  for (int k = 0; k <= 4000; ++k) {
    const double t = 0.005 * k;
    const bool off = (t >= 12.0 && t < 12.3) || (t >= 3.0 && t < 3.5) || (t >= 16.0 && t < 16.5);
    log.time_s.push_back(t);
    c.goal_rad.push_back(std::sin(t));
    c.position_rad.push_back(std::cos(t));
    c.torque_enable.push_back(off ? 0.0 : 1.0);
  }
  const plant::ServoLog r = resample(log, 0.005);
  ASSERT_EQ(r.size(), log.size());
  for (size_t k = 0; k < log.size(); ++k) {
    ASSERT_EQ(r.joints[0].torque_enable[k], c.torque_enable[k])
        << "row " << k << ", t " << log.time_s[k];
    ASSERT_NEAR(r.joints[0].position_rad[k], c.position_rad[k], 1e-12) << k;
    ASSERT_NEAR(r.time_s[k], log.time_s[k], 1e-12) << k;
  }
  // Onto a coarser grid: the state of the last sample at or before each point.
  const plant::ServoLog coarse = resample(log, 0.01);
  ASSERT_EQ(coarse.size(), 2001u);
  for (size_t k = 0; k < coarse.size(); ++k)
    ASSERT_EQ(coarse.joints[0].torque_enable[k], c.torque_enable[2 * k]) << k;
}

TEST(Resample, TheSamplesALogImpliesAreBoundedBeforeAnyIsMade) {
  ServoLog log;
  log.joint_names = {"pendulum"};
  log.joints.resize(1);
  for (const double t : {0.0, 5.0, 10000.0}) {  // milliseconds read as seconds
    log.time_s.push_back(t);
    log.joints[0].goal_rad.push_back(0.0);
    log.joints[0].position_rad.push_back(0.0);
  }
  try {
    resample(log, 0.005, "ms.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "ms.csv: t: 3 samples over 10000 s: 2000001 samples every 0.005 s, more than the "
              "2000000 a log may have (largest gap 9995 s after t = 5 s: timestamps in "
              "milliseconds, or a gap in the recording?)");
  }
  log.time_s.back() = 1e300;
  EXPECT_THROW(resample(log, 0.005, "far.csv"), InputError);
  log.time_s.back() = 9999.99;  // just under the limit: resampled
  EXPECT_NEAR(static_cast<double>(resample(log, 0.005).size()), 1999999.0, 2.0);
}

TEST(PendulumJson, AServoWithoutAFirmwareModelIsRefused) {
  ServoLog log = resample(import_pendulum_json(dataset("processed", "2026-01-15_10h28m17")), 0.005);
  EXPECT_NO_THROW(make_fit_log(log, "xl330", "pendulum"));  // "motor": "xl330"
  log.metadata["motor"] = "sts3250";
  try {
    make_fit_log(log, "feetech.json", "pendulum");
    FAIL() << "an STS3250 log was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("feetech.json: motor: 'sts3250' has no firmware model"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("xm430"), std::string::npos) << e.what();
  }
  // The recorder's servo.<joint> metadata: an X-series model passes, another maker's does not.
  log.metadata.erase("motor");
  log.metadata["servo.pendulum"] = "XM430-W350 id=2";
  EXPECT_NO_THROW(make_fit_log(log, "rec.csv", "pendulum"));
  log.metadata["servo.pendulum"] = "SCS0009 id=2";
  EXPECT_THROW(make_fit_log(log, "rec.csv", "pendulum"), InputError);
}

class BadLogs : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    // Unique per test and process: ctest runs the tests of this fixture in parallel processes.
    const auto path = std::filesystem::temp_directory_path() /
                      (std::string("smc_badlog_") +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" +
                       std::to_string(::getpid()) + "_" + std::to_string(count_++) + ".csv");
    std::ofstream(path) << text;
    paths_.push_back(path);
    return path.string();
  }
  std::string error(const std::string& text) {
    const std::string path = write(text);
    try {
      const ServoLog log = read_log_csv(path);
      make_fit_log(resample(log, 0.005), path, "pendulum");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  void TearDown() override {
    for (const auto& p : paths_) std::filesystem::remove(p);
  }
  std::vector<std::filesystem::path> paths_;
  int count_ = 0;
};

std::string good_log(int rows, double amplitude) {
  std::string s = "# kp.pendulum: 400\n# load_mass_kg: 0.49\n# load_length_m: 0.1\n# vin_v: 7.4\n";
  s += "t,q_cmd.pendulum,q.pendulum\n";
  for (int k = 0; k < rows; ++k) {
    s += std::to_string(0.005 * k) + "," + std::to_string(amplitude * std::sin(0.05 * k)) + "," +
         std::to_string(0.9 * amplitude * std::sin(0.05 * k - 0.1)) + "\n";
  }
  return s;
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

TEST_F(BadLogs, GoodLogIsAccepted) {
  EXPECT_EQ(error(good_log(100, 0.5)), "");
}

TEST_F(BadLogs, EmptyFile) {
  EXPECT_CONTAINS(error(""), "no header row");
}

TEST_F(BadLogs, MissingColumn) {
  EXPECT_CONTAINS(error("t,q_cmd.pendulum\n0,0\n"), "q.pendulum: missing position column");
  EXPECT_CONTAINS(error("q_cmd.pendulum,q.pendulum\n0,0\n"), ":1: t: missing time column");
  // The header's own line, after the metadata; and a metadata figure at its line.
  EXPECT_CONTAINS(error("# vin_v: 7.4\n# seed: 1\nq_cmd.pendulum,q.pendulum\n0,0\n"),
                  ":3: t: missing time column");
  EXPECT_CONTAINS(error("# seed: 1\n# bus_latency_s: 5\nt,q_cmd.pendulum,q.pendulum\n0,0,0\n"),
                  ":2: # bus_latency_s: 5 s, expected 0 s <= value <= 1 s");
}

TEST_F(BadLogs, NonMonotonicTime) {
  EXPECT_CONTAINS(error("t,q_cmd.pendulum,q.pendulum\n0,0,0\n0.01,0,0\n0.005,0,0\n"),
                  ":4: t: t = 0.005 s does not increase");
}

TEST_F(BadLogs, NanAndGarbage) {
  EXPECT_CONTAINS(error("t,q_cmd.pendulum,q.pendulum\n0,0,nan\n"),
                  ":2: q.pendulum: 'nan' is not finite");
  EXPECT_CONTAINS(error("t,q_cmd.pendulum,q.pendulum\n0,0,x\n"), "'x' is not a number");
}

TEST_F(BadLogs, WrongUnits) {
  EXPECT_CONTAINS(error("t,q_cmd.pendulum,q.pendulum\n0,0,2048\n"), "looks like degrees or ticks");
  EXPECT_CONTAINS(error("t,q_cmd.pendulum,q.pendulum,pwm.pendulum\n0,0,0,600\n"), "not raw PWM");
}

TEST_F(BadLogs, MismatchedJointNames) {
  std::string s = good_log(100, 0.5);
  for (auto pos = s.find(".pendulum"); pos != std::string::npos; pos = s.find(".pendulum", pos)) {
    s.replace(pos, 9, ".elbow");
  }
  EXPECT_CONTAINS(error(s), "joint 'pendulum' not in the log (it has: elbow)");
}

TEST_F(BadLogs, NoExcitation) {
  EXPECT_CONTAINS(error(good_log(100, 0.0)), "no excitation, nothing to identify");
}

TEST_F(BadLogs, TooShortAndMissingMetadata) {
  EXPECT_CONTAINS(error(good_log(5, 0.5)), "too few to identify");
  std::string s = good_log(100, 0.5);
  s.replace(s.find("# kp.pendulum: 400\n"), 19, "");
  EXPECT_CONTAINS(error(s), "missing metadata line '# kp.pendulum");
}

TEST(BadJson, MalformedAndMissingFields) {
  const auto path = std::filesystem::temp_directory_path() / "smc_bad.json";
  std::ofstream(path) << "{\"entries\": [ {\"timestamp\": 0 ";
  EXPECT_THROW(import_pendulum_json(path.string()), InputError);
  std::ofstream(path)
      << R"({"mass": 0.49, "length": 0.1, "kp": 100, "vin": 7.4, "entries": [{"timestamp": 0}]})";
  try {
    import_pendulum_json(path.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_CONTAINS(e.what(), "entries[0].goal_position: missing field");
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace smc::identify

namespace smc::identify {
namespace {

TEST(SplitLog, SegmentsCoverTheLogWithoutShortTail) {
  const ServoLog log =
      resample(import_pendulum_json(dataset("processed", "2026-01-15_10h28m17")), 0.005);
  const FitLog whole = make_fit_log(log, "x", "pendulum");
  const std::vector<FitLog> parts = split_log(whole, 2.0);
  ASSERT_EQ(parts.size(), 3u);
  size_t total = 0;
  for (const auto& p : parts) {
    EXPECT_GE(p.position_rad.size(), 400u);
    total += p.position_rad.size();
  }
  EXPECT_EQ(total, whole.position_rad.size());
  EXPECT_EQ(parts[1].position_rad.front(), whole.position_rad[400]);
  EXPECT_THROW(split_log(whole, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace smc::identify
