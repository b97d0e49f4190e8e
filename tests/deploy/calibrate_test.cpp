// Calibration: against the virtual bus, whose servos carry a known calibration, a robot file
// with the default zero_ticks measures the true ones; the robot file's text gets the new
// zero_ticks and nothing else changes, in flow and block style, comments included; what
// cannot be edited safely is refused with file, line and field.
#include "smc/deploy/calibrate.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <random>
#include <thread>

#include "benches.h"
#include "smc/common/error.h"
#include "smc/dxl/control_table.h"
#include "smc/dxl/serial_port.h"
#include "smc/dxl/virtual_bus.h"

namespace smc::deploy {
namespace {

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test setup: '" << from << "' not in the text";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

const std::string& cool3_urdf() {
  static const std::string urdf = plant::preset_files("cool3")->urdf;
  return urdf;
}

plant::RobotDescription load(const std::string& yaml, const std::string& source = "r.yaml") {
  return plant::load_robot_text(yaml, source, cool3_urdf(), "cool3.urdf");
}

// cool3 with its joints in `joints` (the text after "joints:\n") and `gravity` (a YAML list).
std::string cool3_yaml(const std::string& joints, const std::string& gravity = "[0, 0, -9.81]") {
  std::string yaml = plant::preset_files("cool3")->yaml;
  yaml = replace(yaml, "gravity_m_s2: [0, 0, -9.81]", "gravity_m_s2: " + gravity);
  yaml = replace(yaml, "home_rad: {shoulder: 0.6, elbow: 0.9}",
                 "home_rad: {base_yaw: 0.3, shoulder: 0.6, elbow: 0.9}");
  return yaml.substr(0, yaml.find("joints:\n")) + "joints:\n" + joints;
}

// The true calibration (the virtual bus's servos) and what the user's file says before
// calibrating: the default zero_ticks, the mirrored shoulder already marked.
const std::string kTrueJoints =
    "  base_yaw: {servo: XM430-W350, id: 1, zero_ticks: 2500}\n"
    "  shoulder: {servo: XM430-W350, id: 2, zero_ticks: 2300, direction: -1}\n"
    "  elbow: {servo: XM430-W350, id: 3, zero_ticks: 1800}\n";
const std::string kUncalibratedJoints =
    "  base_yaw: {servo: XM430-W350, id: 1}\n"
    "  shoulder: {servo: XM430-W350, id: 2, direction: -1}\n"
    "  elbow: {servo: XM430-W350, id: 3}\n";

// The virtual bus on a pseudo-terminal, serving `robot` in real time.
struct Bench : test::PtyBench {
  explicit Bench(const plant::RobotDescription& robot,
                 const std::function<void(dxl::VirtualBus&)>& prepare = {})
      : PtyBench(robot, {}, prepare) {}
};

void send(dxl::VirtualBus& bus, const dxl::Bytes& instruction) {
  dxl::StreamParser parser;
  parser.feed(instruction);
  bus.handle(*parser.next());
}

// Goal = the true ticks of home, torque on: the arm held at home by its servos.
void hold_home(dxl::VirtualBus& bus, const plant::RobotDescription& truth) {
  for (int j = 0; j < truth.arm.dof(); ++j) {
    const auto id = static_cast<std::uint8_t>(truth.servos[j].bus_id);
    dxl::Bytes goal;
    dxl::append_u32(goal, static_cast<std::uint32_t>(truth.servos[j].ticks_of(truth.home_rad[j])));
    send(bus, dxl::write(id, dxl::xseries::kGoalPosition.address, goal));
    send(bus, dxl::write(id, dxl::xseries::kTorqueEnable.address, dxl::Bytes{1}));
  }
}

CalibrationOptions fast() {
  CalibrationOptions o;
  o.settle_s = 0.05;
  o.read_interval_s = 0.01;
  return o;
}

TEST(Calibrate, ZeroTicksAtHomeAreTheInverseOfTicksOf) {
  plant::JointServo s;
  s.zero_ticks = 1800;
  for (const int direction : {1, -1}) {
    s.direction = direction;
    for (const double q : {-2.0, -0.3, 0.0, 0.9, 3.0}) {
      EXPECT_EQ(zero_ticks_at(s, q, static_cast<int>(s.ticks_of(q))), 1800) << q;
    }
  }
}

// Known truth: the bus's servos read the arm with zero_ticks 2500 / 2300 (mirrored) / 1800;
// the arm rests at home (gravity off, torque off, at rest since power-up); the file with the
// default 2048 measures the true zero_ticks, and the rewritten file reads home as home.
TEST(Calibrate, MeasuresTheTrueZeroTicksOnTheVirtualBus) {
  const plant::RobotDescription truth = load(cool3_yaml(kTrueJoints, "[0, 0, 0]"), "truth.yaml");
  const std::string user_yaml = cool3_yaml(kUncalibratedJoints, "[0, 0, 0]");
  const plant::RobotDescription user = load(user_yaml);
  ASSERT_EQ(user.servos[2].zero_ticks, 2048);
  Bench bench(truth);
  const CalibrationReading r = read_calibration(bench.pty.slave_path, 1000000, user, fast());
  ASSERT_EQ(r.joints.size(), 3u);
  const int expected[] = {2500, 2300, 1800};
  for (int j = 0; j < 3; ++j) {
    const JointCalibration& c = r.joints[j];
    EXPECT_EQ(c.bus_id, j + 1);
    EXPECT_NEAR(c.zero_ticks, expected[j], 2) << c.joint;
    EXPECT_NEAR(c.present_ticks, static_cast<double>(truth.servos[j].ticks_of(truth.home_rad[j])),
                2)
        << c.joint;
    EXPECT_LE(c.spread_ticks, 1) << c.joint;
    EXPECT_EQ(c.old_zero_ticks, 2048);
    EXPECT_EQ(c.direction, j == 1 ? -1 : 1);
    EXPECT_DOUBLE_EQ(c.home_rad, truth.home_rad[j]);
  }
  bench.halt();
  for (int j = 0; j < 3; ++j) EXPECT_FALSE(bench.bus.plant().torque_enabled(j));

  const plant::RobotDescription calibrated =
      load(set_zero_ticks(user_yaml, "r.yaml", r.zero_ticks_by_joint()));
  for (int j = 0; j < 3; ++j) {
    EXPECT_NEAR(calibrated.servos[j].zero_ticks, expected[j], 2);
    EXPECT_NEAR(calibrated.servos[j].rad_of(r.joints[j].present_ticks), truth.home_rad[j],
                1e-12 + 2 * truth.servos[j].servo.rad_per_tick());
  }
}

// Held at home by its servos, the arm falls under gravity once calibration switches torque
// off: the reads spread, and the calibration is refused.
TEST(Calibrate, RefusesAnArmThatMoves) {
  const plant::RobotDescription truth = load(cool3_yaml(kTrueJoints), "truth.yaml");
  const plant::RobotDescription user = load(cool3_yaml(kUncalibratedJoints));
  Bench bench(truth, [&](dxl::VirtualBus& bus) { hold_home(bus, truth); });
  try {
    read_calibration(bench.pty.slave_path, 1000000, user, fast());
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("joint shoulder (servo ID 2) moved"), std::string::npos) << what;
    EXPECT_NE(what.find("hold the arm still"), std::string::npos) << what;
  }
  bench.halt();
  for (int j = 0; j < 3; ++j) EXPECT_FALSE(bench.bus.plant().torque_enabled(j));
}

// A servo that does not answer: refused naming joint and ID before anything is written (the
// others keep their torque on).
TEST(Calibrate, RefusesAMissingServoBeforeWritingAnything) {
  const plant::RobotDescription truth = load(cool3_yaml(kTrueJoints), "truth.yaml");
  const plant::RobotDescription user =
      load(cool3_yaml(replace(kUncalibratedJoints, "id: 3", "id: 9")));
  Bench bench(truth, [&](dxl::VirtualBus& bus) { hold_home(bus, truth); });
  try {
    read_calibration(bench.pty.slave_path, 1000000, user, fast());
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("servo ID 9 (joint elbow) does not answer"),
              std::string::npos)
        << e.what();
  }
  bench.halt();
  bench.bus.advance_to(bench.bus.time_s() + 0.002);
  for (int j = 0; j < 3; ++j) EXPECT_TRUE(bench.bus.plant().torque_enabled(j)) << j;
}

TEST(Calibrate, OptionsAreChecked) {
  CalibrationOptions o;
  o.reads = 1;
  EXPECT_THROW(o.validate(), InputError);
  o = {};
  o.read_interval_s = -1;
  EXPECT_THROW(o.validate(), InputError);
  EXPECT_THROW(read_calibration("/dev/no-such-port", 1000000, load(cool3_yaml(kTrueJoints))),
               std::runtime_error);
}

// ---------------------------------------------------------------- the robot file's text

// Everything but zero_ticks loads the same.
void expect_same_but_zero_ticks(const plant::RobotDescription& a,
                                const plant::RobotDescription& b) {
  ASSERT_EQ(a.arm.dof(), b.arm.dof());
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.home_rad, b.home_rad);
  EXPECT_EQ(a.arm.gravity_m_s2, b.arm.gravity_m_s2);
  ASSERT_EQ(a.payload.has_value(), b.payload.has_value());
  if (a.payload) {
    EXPECT_EQ(a.payload->inertia.mass_kg, b.payload->inertia.mass_kg);
  }
  for (int j = 0; j < a.arm.dof(); ++j) {
    const plant::JointServo &x = a.servos[j], &y = b.servos[j];
    EXPECT_EQ(x.joint_name, y.joint_name);
    EXPECT_EQ(x.bus_id, y.bus_id);
    EXPECT_EQ(x.direction, y.direction);
    EXPECT_EQ(x.servo.model_name, y.servo.model_name);
    EXPECT_EQ(x.servo.firmware.p_gain_raw, y.servo.firmware.p_gain_raw);
    EXPECT_EQ(x.servo.motor.resistance_ohm, y.servo.motor.resistance_ohm);
    EXPECT_EQ(x.servo.ticks_per_turn, y.servo.ticks_per_turn);
  }
}

const std::vector<std::pair<std::string, int>> kNewZeros = {
    {"base_yaw", 2100}, {"shoulder", 2301}, {"elbow", 1799}};

void expect_zeros(const plant::RobotDescription& r) {
  EXPECT_EQ(r.servos[0].zero_ticks, 2100);
  EXPECT_EQ(r.servos[1].zero_ticks, 2301);
  EXPECT_EQ(r.servos[2].zero_ticks, 1799);
}

TEST(SetZeroTicks, FlowEntriesGetTheFieldAndNothingElseChanges) {
  const std::string before = cool3_yaml(
      "  base_yaw: {servo: XM430-W350, id: 1}   # the base {yaw}, id: 1\n"
      "  shoulder: {servo: XM430-W350, id: 2, direction: -1, firmware: {p_gain_raw: 900}}\n"
      "  elbow: {servo: XM430-W350,\n"
      "          id: 3}\n");
  const std::string after = set_zero_ticks(before, "r.yaml", kNewZeros);
  std::string expected = before;
  expected = replace(expected, "id: 1}", "id: 1, zero_ticks: 2100}");
  expected = replace(expected, "{p_gain_raw: 900}}", "{p_gain_raw: 900}, zero_ticks: 2301}");
  expected = replace(expected, "id: 3}", "id: 3, zero_ticks: 1799}");
  EXPECT_EQ(after, expected);
  expect_zeros(load(after));
  expect_same_but_zero_ticks(load(before), load(after));
}

TEST(SetZeroTicks, BlockEntriesGetALineAndCommentsStay) {
  std::string before = cool3_yaml(
      "  base_yaw:\n"
      "    servo: XM430-W350   # base\n"
      "    id: 1\n"
      "  # the shoulder is mounted mirrored\n"
      "  shoulder:\n"
      "    servo: XM430-W350\n"
      "    direction: -1\n"
      "    firmware:\n"
      "      p_gain_raw: 900\n"
      "\n"
      "  elbow:\n"
      "    servo: XM430-W350\n"
      "    id: 3\n"
      "# the end of the joints\n"
      "payload_note_is_not_a_field: 0\n");
  // The shoulder's id after its firmware block; a top-level key after the joints (the test
  // removes it before loading: it is there to end the joints).
  before = replace(before, "      p_gain_raw: 900\n", "      p_gain_raw: 900\n    id: 2\n");
  const std::string after = set_zero_ticks(before, "r.yaml", kNewZeros);
  std::string expected = before;
  expected = replace(expected, "    id: 1\n", "    id: 1\n    zero_ticks: 2100\n");
  expected = replace(expected, "    id: 2\n", "    id: 2\n    zero_ticks: 2301\n");
  expected = replace(expected, "    id: 3\n", "    id: 3\n    zero_ticks: 1799\n");
  EXPECT_EQ(after, expected);
  const std::string tail = "payload_note_is_not_a_field: 0\n";
  const plant::RobotDescription a = load(replace(before, tail, ""));
  const plant::RobotDescription b = load(replace(after, tail, ""));
  expect_zeros(b);
  expect_same_but_zero_ticks(a, b);
}

TEST(SetZeroTicks, ExistingValuesAreReplacedInPlace) {
  const std::string before = cool3_yaml(
      "  base_yaw: {servo: XM430-W350, id: 1, zero_ticks: 1873, direction: 1}\n"
      "  shoulder:\n"
      "    servo: XM430-W350\n"
      "    zero_ticks: -40   # measured in 2025\n"
      "    id: 2\n"
      "  elbow: {servo: XM430-W350, id: 3, zero_ticks: 2048}");  // no newline at the end
  const std::string after = set_zero_ticks(before, "r.yaml", kNewZeros);
  std::string expected = before;
  expected = replace(expected, "zero_ticks: 1873,", "zero_ticks: 2100,");
  expected = replace(expected, "zero_ticks: -40   #", "zero_ticks: 2301   #");
  expected = replace(expected, "zero_ticks: 2048}", "zero_ticks: 1799}");
  EXPECT_EQ(after, expected);
  expect_zeros(load(after));
  expect_same_but_zero_ticks(load(before), load(after));
}

TEST(SetZeroTicks, ABlockEntryAtTheEndOfAFileWithoutANewline) {
  const std::string before = cool3_yaml(
      "  base_yaw: {servo: XM430-W350, id: 1}\n"
      "  shoulder: {servo: XM430-W350, id: 2}\n"
      "  elbow:\n"
      "    servo: XM430-W350\n"
      "    id: 3");
  const std::string after = set_zero_ticks(before, "r.yaml", {{"elbow", 1799}});
  EXPECT_EQ(after, before + "\n    zero_ticks: 1799");
  EXPECT_EQ(load(after).servos[2].zero_ticks, 1799);
  EXPECT_EQ(load(after).servos[1].zero_ticks, 2048);
}

// A seeded sweep over layouts a person could write: each joint flow or block (keys in any
// order, a nested firmware override, comments on lines and between them, blank lines, other
// indentations, a flow entry broken over two lines), with or without a zero_ticks already, LF
// or CRLF. Every one is edited (none refused), loads with the new zero_ticks and everything
// else the same, and keeps every comment.
TEST(SetZeroTicks, RandomLayoutsAreEditedAndNothingElseChanges) {
  std::mt19937 rng(20261217);
  auto coin = [&](double p) { return std::uniform_real_distribution<double>(0, 1)(rng) < p; };
  auto pick = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  auto spaces = [&](int lo, int hi) { return std::string(static_cast<size_t>(pick(lo, hi)), ' '); };
  const std::vector<std::string> names = {"base_yaw", "shoulder", "elbow"};
  int edited = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::string joints;
    std::vector<int> old_zero(3, 2048);
    for (int j = 0; j < 3; ++j) {
      if (coin(0.3)) joints += spaces(0, 4) + "# about " + names[j] + "\n";
      if (coin(0.2)) joints += "\n";
      std::vector<std::pair<std::string, std::string>> fields = {{"servo", "XM430-W350"},
                                                                 {"id", std::to_string(j + 1)}};
      if (coin(0.5)) {
        old_zero[j] = pick(-3000, 6000);
        fields.emplace_back("zero_ticks", std::to_string(old_zero[j]));
      }
      if (coin(0.4)) fields.emplace_back("direction", coin(0.5) ? "-1" : "1");
      const bool firmware = coin(0.3);
      std::shuffle(fields.begin(), fields.end(), rng);
      if (coin(0.5)) {  // flow
        std::string entry = "  " + names[j] + ":" + spaces(1, 2) + "{" + spaces(0, 1);
        for (size_t f = 0; f < fields.size(); ++f) {
          if (f > 0) entry += "," + (coin(0.15) ? "\n" + spaces(4, 8) : spaces(1, 2));
          entry += fields[f].first + ":" + spaces(1, 2) + fields[f].second;
        }
        if (firmware) entry += ", firmware: {p_gain_raw: " + std::to_string(pick(100, 900)) + "}";
        entry += spaces(0, 1) + "}" + (coin(0.3) ? spaces(1, 3) + "# {not: a, field}" : "");
        joints += entry + "\n";
      } else {  // block
        const std::string indent = std::string(static_cast<size_t>(pick(3, 6)), ' ');
        joints += "  " + names[j] + ":" + (coin(0.2) ? "  # block" : "") + "\n";
        for (const auto& [key, value] : fields) {
          if (coin(0.15)) joints += spaces(0, 6) + "# between\n";
          joints += indent + key + ":" + spaces(1, 2) + value +
                    (coin(0.3) ? spaces(1, 3) + "# " + key : "") + "\n";
        }
        if (firmware) {
          joints += indent + "firmware:\n" + indent +
                    "  p_gain_raw: " + std::to_string(pick(100, 900)) + "\n";
        }
        if (coin(0.2)) joints += "\n";
      }
    }
    if (coin(0.3)) joints += "# after the joints\n";
    std::string before = cool3_yaml(joints);
    if (coin(0.1) && before.back() == '\n') before.pop_back();
    if (coin(0.2)) {  // CRLF line ends
      std::string crlf;
      for (const char c : before) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
      before = crlf;
    }
    std::vector<std::pair<std::string, int>> zeros;
    std::vector<int> expected = old_zero;
    for (int j = 0; j < 3; ++j) {
      if (coin(0.7) || (j == 2 && zeros.empty())) {
        expected[j] = pick(-5000, 9000);
        zeros.emplace_back(names[j], expected[j]);
      }
    }
    SCOPED_TRACE("layout:\n" + before);
    plant::RobotDescription a;
    try {
      a = load(before);
    } catch (const InputError& e) {
      ADD_FAILURE() << "test setup: the layout does not load: " << e.what();
      break;
    }
    std::string after;
    try {
      after = set_zero_ticks(before, "r.yaml", zeros);
    } catch (const InputError& e) {
      ADD_FAILURE() << "refused: " << e.what();
      continue;
    }
    SCOPED_TRACE("edited:\n" + after);
    const plant::RobotDescription b = load(after);
    for (int j = 0; j < 3; ++j) EXPECT_EQ(b.servos[j].zero_ticks, expected[j]) << names[j];
    expect_same_but_zero_ticks(a, b);
    EXPECT_EQ(std::count(before.begin(), before.end(), '#'),
              std::count(after.begin(), after.end(), '#'));
    ++edited;
    if (HasFailure()) break;  // one layout's messages are enough
  }
  EXPECT_EQ(edited, 400);
}

// Line and field of the refusal ("" when not expected to fail).
std::string refusal(const std::string& yaml, const std::vector<std::pair<std::string, int>>& z) {
  try {
    set_zero_ticks(yaml, "r.yaml", z);
  } catch (const InputError& e) {
    EXPECT_EQ(e.source(), "r.yaml");
    return std::to_string(e.line()) + " " + e.field();
  }
  return "";
}

TEST(SetZeroTicks, RefusesWhatItCannotEditSafely) {
  const std::string flow = cool3_yaml(kUncalibratedJoints);
  const int joints_line =
      1 + static_cast<int>(std::count(flow.begin(), flow.begin() + flow.find("joints:"), '\n'));
  EXPECT_EQ(refusal(flow, {{"wrist", 1}}), std::to_string(joints_line) + " joints.wrist");
  EXPECT_EQ(refusal(replace(flow, "id: 3}", "id: 3, zero_ticks: \"1873\"}"), {{"elbow", 1}}),
            std::to_string(joints_line + 3) + " joints.elbow.zero_ticks");
  EXPECT_EQ(refusal(replace(flow, "id: 3}", "id: 3, zero_ticks: [1]}"), {{"elbow", 1}}),
            std::to_string(joints_line + 3) + " joints.elbow.zero_ticks");
  EXPECT_EQ(
      refusal(replace(flow, "  elbow: {servo: XM430-W350, id: 3}", "  elbow: 3"), {{"elbow", 1}}),
      std::to_string(joints_line + 3) + " joints.elbow");
  // An alias shares its entry with another joint: editing one would edit both.
  const std::string aliased = replace(replace(flow, "  base_yaw: {", "  base_yaw: &xm {"),
                                      "  elbow: {servo: XM430-W350, id: 3}", "  elbow: *xm");
  EXPECT_EQ(refusal(aliased, {{"elbow", 1}}), std::to_string(joints_line + 3) + " joints.elbow");
  EXPECT_EQ(refusal("joints: [1, 2]\n", {{"elbow", 1}}), "1 joints");
  EXPECT_EQ(refusal("joints: {elbow: {id: 3}\n", {{"elbow", 1}}).substr(0, 2), "2 ");
}

}  // namespace
}  // namespace smc::deploy
