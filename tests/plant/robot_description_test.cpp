// Robot descriptions: the presets load as documented, fixed links and payloads merge, and
// every kind of bad input is refused with file, line, field and reason.
#include "smc/plant/robot_description.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>

#include "smc/common/error.h"

namespace smc::plant {
namespace {

TEST(Presets, LoadWithTheDocumentedShape) {
  EXPECT_EQ(preset_names(), (std::vector<std::string>{"pendulum1", "planar2", "cool3", "arm6"}));
  EXPECT_EQ(load_robot("pendulum1").arm.dof(), 1);
  EXPECT_EQ(load_robot("planar2").arm.dof(), 2);
  EXPECT_EQ(load_robot("arm6").arm.dof(), 6);
  const RobotDescription cool3 = load_robot("cool3");
  ASSERT_EQ(cool3.arm.dof(), 3);
  EXPECT_EQ(cool3.arm.joints[0].name, "base_yaw");
  EXPECT_EQ(cool3.servos[2].bus_id, 3);
  EXPECT_EQ(cool3.servos[1].servo.model_name, "XM430-W350");
  EXPECT_DOUBLE_EQ(cool3.arm.joints[1].armature_kg_m2, 0.008);
  // The fixed tool link (0.03 kg) is merged into the forearm (0.30 kg).
  EXPECT_NEAR(cool3.arm.joints[2].link.mass_kg, 0.33, 1e-12);
  ASSERT_TRUE(cool3.payload.has_value());
  EXPECT_NEAR(cool3.arm_with_payload().joints[2].link.mass_kg, 0.53, 1e-12);
  EXPECT_DOUBLE_EQ(cool3.home_rad[1], 0.6);
  const RobotDescription pendulum = load_robot("pendulum1");
  EXPECT_DOUBLE_EQ(pendulum.servos[0].servo.firmware.p_divisor, 256.0);
  EXPECT_DOUBLE_EQ(pendulum.servos[0].servo.supply_voltage_v, 7.4);
}

TEST(Presets, OverridesApplyToEveryJoint) {
  RobotDescription r = load_robot("cool3");
  RobotOverrides{100, 11.1, 1.5, std::nullopt}.apply(r);
  for (const auto& s : r.servos) {
    EXPECT_EQ(s.servo.firmware.p_gain_raw, 100);
    EXPECT_DOUBLE_EQ(s.servo.supply_voltage_v, 11.1);
  }
  EXPECT_NEAR(r.payload->inertia.mass_kg, 0.3, 1e-12);
  EXPECT_THROW((RobotOverrides{20000, {}, {}, {}}.apply(r)), InputError);
  EXPECT_THROW((RobotOverrides{{}, -1.0, {}, {}}.apply(r)), InputError);
}

TEST(Presets, LoadFromFilesWithARelativeUrdfPath) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "smc_robot_files";
  fs::create_directories(dir);
  const auto files = preset_files("planar2");
  ASSERT_TRUE(files);
  std::ofstream(dir / "planar2.yaml") << files->yaml;
  std::ofstream(dir / files->urdf_file_name) << files->urdf;
  const RobotDescription r = load_robot((dir / "planar2.yaml").string());
  EXPECT_EQ(r.arm.dof(), 2);
  EXPECT_EQ(r.source, (dir / "planar2.yaml").string());
  fs::remove_all(dir);
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "test setup: '" << from << "' not in the preset";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// Loads cool3 with edited YAML and/or URDF and returns the error message ("" if none).
std::string cool3_error(const std::string& yaml_from, const std::string& yaml_to,
                        const std::string& urdf_from = "", const std::string& urdf_to = "") {
  const auto files = preset_files("cool3");
  const std::string yaml =
      yaml_from.empty() ? files->yaml : replace(files->yaml, yaml_from, yaml_to);
  const std::string urdf =
      urdf_from.empty() ? files->urdf : replace(files->urdf, urdf_from, urdf_to);
  try {
    load_robot_text(yaml, "cool3.yaml", urdf, "cool3.urdf");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

// Malformed XML and numbers that are not numbers at their line, not in urdfdom's words.
TEST(BadRobot, MalformedUrdf) {
  EXPECT_CONTAINS(cool3_error("", "", "</robot>", ""),
                  "cool3.urdf:61: malformed XML: Error reading end tag.");
  EXPECT_CONTAINS(cool3_error("", "", "<child link=\"forearm\"/>",
                              "<child link=\"forearm\" link=\"forearm\"/>"),
                  "cool3.urdf:36: malformed XML");
  EXPECT_CONTAINS(cool3_error("", "", "<axis xyz=\"0 1 0\"/>\n    <limit lower=\"-2.5\"",
                              "<axis xyz=\"0 nan 0\"/>\n    <limit lower=\"-2.5\""),
                  "cool3.urdf:38: joint 'elbow' axis: xyz=\"0 nan 0\" is not a finite number");
  EXPECT_CONTAINS(
      cool3_error("", "", "upper=\"2.5\" effort=\"4.1\"", "upper=\"high\" effort=\"4.1\""),
      "joint 'elbow' limit: upper=\"high\" is not a finite number");
}

TEST(BadRobot, NegativeMassNamesLinkAndLine) {
  const std::string e = cool3_error("", "", "<mass value=\"0.30\"/>", "<mass value=\"-0.30\"/>");
  EXPECT_CONTAINS(e, "cool3.urdf:");
  EXPECT_CONTAINS(e, "link 'upper_arm' inertial mass: mass = -0.3");
}

TEST(BadRobot, NonPhysicalInertia) {
  EXPECT_CONTAINS(cool3_error("", "", "ixx=\"1.2e-4\"", "ixx=\"-1.2e-4\""),
                  "link 'turret' inertial inertia: principal moments");
  EXPECT_CONTAINS(cool3_error("", "", "izz=\"1.0e-4\"", "izz=\"9.0e-4\""), "triangle inequality");
}

TEST(BadRobot, UnsupportedJointType) {
  EXPECT_CONTAINS(
      cool3_error("", "", "name=\"elbow\" type=\"revolute\"", "name=\"elbow\" type=\"prismatic\""),
      "joint 'elbow' type: only revolute, continuous and fixed");
}

TEST(BadRobot, BadLimits) {
  EXPECT_CONTAINS(
      cool3_error("", "", "lower=\"-2.5\" upper=\"2.5\"", "lower=\"2.5\" upper=\"-2.5\""),
      "joint 'elbow' limit: lower = 2.5 rad, upper = -2.5 rad");
}

TEST(BadRobot, MalformedYaml) {
  EXPECT_CONTAINS(cool3_error("joints:", "joints: [unclosed"), "cool3.yaml:");
  EXPECT_CONTAINS(cool3_error("joints:", "joints: [unclosed"), "malformed YAML");
}

TEST(BadRobot, UnknownJoint) {
  const std::string e = cool3_error("elbow: {servo", "wrist: {servo");
  EXPECT_CONTAINS(e, "joints.wrist: unknown joint");
  EXPECT_CONTAINS(e, "cool3.yaml:2");  // a line number in the 20s
}

TEST(BadRobot, JointWithoutServo) {
  EXPECT_CONTAINS(cool3_error("  elbow: {servo: XM430-W350, id: 3}\n", ""),
                  "joints.elbow: joint has no servo");
}

TEST(BadRobot, MissingServoField) {
  EXPECT_CONTAINS(cool3_error("    resistance_ohm: 5.2\n", ""),
                  "servos.XM430-W350.resistance_ohm: missing required field");
  EXPECT_CONTAINS(cool3_error("static_nm: 0.12, ", ""),
                  "servos.XM430-W350.friction.static_nm: missing required field");
}

TEST(BadRobot, OutOfRangeAndMisspelledFields) {
  EXPECT_CONTAINS(cool3_error("resistance_ohm: 5.2", "resistance_ohm: -5.2"),
                  "servos.XM430-W350.resistance_ohm: resistance_ohm = -5.2 Ω, expected >= 0.001 Ω "
                  "and <= 1000 Ω");
  // Plausible ranges, not only signs (issue 15): a torque constant of 1e300 N·m/A, a
  // resistance of 1e-300 Ω.
  EXPECT_NE(std::string(cool3_error("resistance_ohm: 5.2", "resistance_ohm: 1e-300"))
                .find("expected >= 0.001 Ω and <= 1000 Ω"),
            std::string::npos);
  EXPECT_NE(
      std::string(cool3_error("torque_constant_nm_per_a: 1.78", "torque_constant_nm_per_a: 1e300"))
          .find("expected > 0 N·m/A and <= 10 N·m/A"),
      std::string::npos);
  EXPECT_CONTAINS(cool3_error("resistance_ohm: 5.2", "resistance_ohm: abc"),
                  "'abc' is not a number");
  EXPECT_CONTAINS(cool3_error("resistance_ohm: 5.2", "resistance_ohm: .nan"), "is not finite");
  EXPECT_CONTAINS(cool3_error("resistance_ohm: 5.2", "resistence_ohm: 5.2"),
                  "servos.XM430-W350.resistence_ohm: unknown field");
  EXPECT_CONTAINS(cool3_error("p_gain_raw: 800", "p_gain_raw: 800.5"), "not a whole number");
  EXPECT_CONTAINS(cool3_error("static_nm: 0.12", "static_nm: 0.01"), "expected τ_s >= τ_c");
  EXPECT_CONTAINS(cool3_error("{servo: XM430-W350, id: 3}", "{servo: XM430-W350, id: 2}"),
                  "joints.elbow.id: duplicate Dynamixel ID");
  EXPECT_CONTAINS(cool3_error("{servo: XM430-W350, id: 3}", "{servo: XM999, id: 3}"),
                  "unknown servo model 'XM999'");
  EXPECT_CONTAINS(cool3_error("schema: smc-robot/1", "schema: smc-robot/9"), "schema");
  EXPECT_CONTAINS(cool3_error("mass_kg: 0.2", "mass_kg: -0.2"), "payload.mass_kg");
  EXPECT_CONTAINS(cool3_error("link: forearm", "link: tool"), "payload.link");
  EXPECT_CONTAINS(cool3_error("elbow: 0.9}", "elbow: 2.9}"), "outside the joint limits");
}

TEST(BadRobot, PerJointOverridesAreValidatedToo) {
  EXPECT_CONTAINS(cool3_error("{servo: XM430-W350, id: 3}",
                              "{servo: XM430-W350, id: 3, firmware: {p_gain_raw: -4}}"),
                  "joints.elbow.firmware.p_gain_raw");
  EXPECT_EQ(cool3_error("{servo: XM430-W350, id: 3}",
                        "{servo: XM430-W350, id: 3, firmware: {p_gain_raw: 1200}}"),
            "");
}

TEST(BadRobot, MissingFiles) {
  try {
    load_robot("/nonexistent/robot.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_CONTAINS(e.what(), "/nonexistent/robot.yaml: neither a preset");
  }
  // A robot file whose URDF is missing: BadRobot.UrdfFieldNamedWhenEmptyOrMissing.
}

// The URDF's numbers held to plausible ranges (docs/robot-files.md), the figure and the likely
// slip named: a mass in grams, a length in millimetres, limits in degrees, an effort of 0.
TEST(BadRobot, ImplausibleUrdfNumbers) {
  EXPECT_CONTAINS(cool3_error("", "", "<mass value=\"0.30\"/>", "<mass value=\"1e300\"/>"),
                  "link 'upper_arm' inertial mass: mass = 1e+300, expected a finite value "
                  "0..1000 kg");
  EXPECT_CONTAINS(cool3_error("", "", "<origin xyz=\"0 0 0.20\" rpy=\"0 0 0\"/>",
                              "<origin xyz=\"0 0 200\" rpy=\"0 0 0\"/>"),
                  "joint 'elbow' origin: xyz = (0, 0, 200) m, expected within 100 m");
  EXPECT_CONTAINS(cool3_error("", "", "<origin xyz=\"0.005 0 0.10\" rpy=\"0 0 0\"/>",
                              "<origin xyz=\"5 0 1e300\" rpy=\"0 0 0\"/>"),
                  "link 'upper_arm' inertial origin: xyz = (5, 0, 1e+300) m");
  EXPECT_CONTAINS(
      cool3_error("", "", "ixx=\"1.05e-3\" iyy=\"1.05e-3\"", "ixx=\"1.05e5\" iyy=\"1.05e5\""),
      "link 'upper_arm' inertial inertia: largest principal moment 105000 kg·m², "
      "expected <= 1000 kg·m²");
  EXPECT_CONTAINS(
      cool3_error("", "", "lower=\"-2.5\" upper=\"2.5\"", "lower=\"-143\" upper=\"1e5\""),
      "joint 'elbow' limit: lower = -143 rad, upper = 100000 rad, expected within "
      "±12.566 rad");
  EXPECT_CONTAINS(cool3_error("", "", "upper=\"2.5\" effort=\"4.1\" velocity=\"4.8\"",
                              "upper=\"2.5\" effort=\"4.1\" velocity=\"-5\""),
                  "joint 'elbow' limit velocity: velocity = -5 rad/s, expected >= 0");
  EXPECT_CONTAINS(cool3_error("", "", "lower=\"-2.5\" upper=\"2.5\" effort=\"4.1\"",
                              "lower=\"-2.5\" upper=\"2.5\" effort=\"0\""),
                  "joint 'elbow' limit effort: effort = 0 N·m, expected 0 < effort <= 10000");
  EXPECT_EQ(cool3_error("", ""), "");  // the preset itself passes
}

// A second <mass> (or <limit>, ...) would be ignored by urdfdom: refused at its own line.
TEST(BadRobot, ASecondElementUrdfdomWouldIgnore) {
  const std::string two_masses = cool3_error("", "", "<mass value=\"0.30\"/>",
                                             "<mass value=\"0.30\"/>\n<mass value=\"3.0\"/>");
  EXPECT_CONTAINS(two_masses, "cool3.urdf:31: link 'upper_arm' inertial mass: a second <mass>");
  EXPECT_CONTAINS(cool3_error("", "", "<axis xyz=\"0 1 0\"/>\n    <limit lower=\"-2.5\"",
                              "<axis xyz=\"0 1 0\"/>\n    <limit lower=\"-1\" upper=\"1\" "
                              "effort=\"1\" velocity=\"1\"/>\n    <limit lower=\"-2.5\""),
                  "joint 'elbow' limit: a second <limit>");
}

// What the simulation does not model is kept as a note naming the line, not refused: a URDF
// from ROS often carries <dynamics> and <transmission>.
TEST(Urdf, IgnoredElementsBecomeNotes) {
  const auto files = preset_files("cool3");
  std::string urdf = replace(files->urdf, "<axis xyz=\"0 1 0\"/>\n    <limit lower=\"-2.5\"",
                             "<axis xyz=\"0 1 0\"/>\n    <dynamics damping=\"0.7\" "
                             "friction=\"0\"/>\n    <safety_controller k_velocity=\"1\"/>\n"
                             "    <limit lower=\"-2.5\"");
  urdf = replace(urdf, "</robot>",
                 "<transmission name=\"elbow_tr\"><type>x</type></transmission>\n</robot>");
  const RobotDescription r = load_robot_text(files->yaml, "cool3.yaml", urdf, "cool3.urdf");
  ASSERT_EQ(r.arm.notes.size(), 3u);
  EXPECT_CONTAINS(r.arm.notes[0],
                  "cool3.urdf:39: joint 'elbow' <dynamics damping=\"0.7\" "
                  "friction=\"0\"> ignored: a joint's friction is its servo's");
  EXPECT_CONTAINS(r.arm.notes[1], "cool3.urdf:40: joint 'elbow' <safety_controller> ignored");
  EXPECT_CONTAINS(r.arm.notes[2], "<transmission name=\"elbow_tr\"> ignored");
  // <dynamics> with zeros says nothing the simulation misses.
  const std::string zeros = replace(files->urdf, "<axis xyz=\"0 1 0\"/>",
                                    "<axis xyz=\"0 1 0\"/><dynamics damping=\"0\"/>");
  EXPECT_TRUE(load_robot_text(files->yaml, "cool3.yaml", zeros, "cool3.urdf").arm.notes.empty());
  EXPECT_TRUE(load_robot("cool3").arm.notes.empty());
}

// The robot file's `urdf:` field names itself when it is empty or its file cannot be read.
TEST(BadRobot, UrdfFieldNamedWhenEmptyOrMissing) {
  EXPECT_CONTAINS(cool3_error("urdf: cool3.urdf", "urdf: \"\""),
                  "cool3.yaml:5: urdf: expected the path of the URDF file");
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "smc_robot_urdf_field";
  fs::create_directories(dir);
  std::ofstream(dir / "r.yaml") << preset_files("cool3")->yaml;
  try {
    load_robot((dir / "r.yaml").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_CONTAINS(e.what(), "r.yaml:5: urdf: ");
    EXPECT_CONTAINS(e.what(), "cool3.urdf: cannot open file");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace smc::plant

namespace smc::plant {
namespace {

RobotDescription cool3_with(const std::string& from, const std::string& to) {
  const auto files = preset_files("cool3");
  std::string yaml = files->yaml;
  const auto pos = yaml.find(from);
  EXPECT_NE(pos, std::string::npos) << "test setup: '" << from << "' not in the preset";
  if (pos != std::string::npos) yaml.replace(pos, from.size(), to);
  return load_robot_text(yaml, "cool3.yaml", files->urdf, "cool3.urdf");
}

// The calibration maps joint angles to encoder ticks: by default 0 rad is tick 2048 (the
// centre of the X-series position range 0..4095), 4096 ticks a turn; a mirrored servo counts
// the other way. Numbers by hand: 0.2 rad = 0.2 · 4096 / 2π = 130.4 → 130 ticks.
TEST(Calibration, DefaultAndMirroredJointsMapToTheTicksByHand) {
  const RobotDescription robot =
      cool3_with("elbow: {servo: XM430-W350, id: 3",
                 "elbow: {servo: XM430-W350, id: 3, zero_ticks: 1000, direction: -1");
  const JointServo& base = robot.servos[0];
  const JointServo& elbow = robot.servos[2];
  EXPECT_EQ(base.zero_ticks, 2048);
  EXPECT_EQ(base.direction, 1);
  EXPECT_EQ(base.ticks_of(0.0), 2048);
  EXPECT_EQ(base.ticks_of(0.2), 2048 + 130);
  EXPECT_EQ(base.ticks_of(-0.2), 2048 - 130);
  EXPECT_EQ(elbow.zero_ticks, 1000);
  EXPECT_EQ(elbow.direction, -1);
  EXPECT_EQ(elbow.ticks_of(0.2), 1000 - 130);
  EXPECT_EQ(elbow.ticks_of(-0.2), 1000 + 130);
  // Back to radians, to the tick.
  const double tick = 2.0 * std::numbers::pi / 4096;
  for (const double q : {-2.0, -0.2, 0.0, 0.37, 2.4}) {
    EXPECT_NEAR(base.rad_of(static_cast<double>(base.ticks_of(q))), q, 0.5 * tick) << q;
    EXPECT_NEAR(elbow.rad_of(static_cast<double>(elbow.ticks_of(q))), q, 0.5 * tick) << q;
  }
  EXPECT_NEAR(elbow.rad_of(1000 - 1024), std::numbers::pi / 2, 1e-12);  // a quarter turn
}

TEST(Calibration, RefusedNamingTheField) {
  const auto error = [](const std::string& to) {
    try {
      cool3_with("elbow: {servo: XM430-W350, id: 3", to);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_CONTAINS(error("elbow: {servo: XM430-W350, id: 3, direction: 0"),
                  "joints.elbow.direction: expected 1 or -1");
  EXPECT_CONTAINS(error("elbow: {servo: XM430-W350, id: 3, zero_ticks: 2000000"),
                  "joints.elbow.zero_ticks: zero_ticks = 2000000 ticks");
  EXPECT_CONTAINS(error("elbow: {servo: XM430-W350, id: 3, zero_ticks: 20.5"),
                  "joints.elbow.zero_ticks: 20.5 is not a whole number");
}

}  // namespace
}  // namespace smc::plant
