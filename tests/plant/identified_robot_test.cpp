// Robot files that name identification files: the identified k_t, R, armature and friction
// replace the servo's model for the plant, the converter (K_s, B_e of SPEC eq. 4) and the
// controllers' nominal model; what is refused; and the robot's content hash. The
// identification files are written with identify's own writer, so these tests also check that
// plant's reader of them agrees with identify.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/control/controller.h"
#include "smc/control/converter.h"
#include "smc/identify/identification_file.h"
#include "smc/plant/plant.h"
#include "smc/plant/robot_description.h"

namespace smc {
namespace {

namespace fs = std::filesystem;

// A fresh folder holding cool3's URDF and robot YAML (written by each test).
class IdentifiedRobot : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("smc_identified_robot_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    files_ = *plant::preset_files("cool3");
    std::ofstream(dir_ / files_.urdf_file_name) << files_.urdf;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // cool3's YAML with `servo_line` appended to the servo type and `joints` replacing the
  // joints block.
  std::string robot_yaml(const std::string& servo_extra, const std::string& joints) const {
    std::string y = files_.yaml;
    const std::string fw =
        "    firmware: {p_gain_raw: 800, p_divisor: 128, pwm_limit_raw: 885, "
        "rate_hz: 1000}\n";
    const size_t at = y.find(fw);
    EXPECT_NE(at, std::string::npos);
    y.insert(at + fw.size(), servo_extra);
    y = y.substr(0, y.find("joints:\n"));
    return y + "joints:\n" + joints;
  }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }

  // An identification of the physical model with these values (a stddev on each, the
  // Stribeck velocity at its lower bound as `smc identify` reports it).
  static identify::IdentificationFile identification(double kt, double r, double armature,
                                                     double coulomb, double read_delay_s) {
    identify::IdentificationFile f;
    f.model = identify::ServoModelKind::kStribeck;
    f.joint = "shoulder";
    auto p = [&](const char* name, double value, const char* unit) {
      f.parameters.push_back({name, unit, value, 0.01 * value, "", 0.0});
    };
    p("torque_constant_nm_per_a", kt, "N·m/A");
    p("resistance_ohm", r, "Ω");
    p("armature_kg_m2", armature, "kg·m²");
    p("coulomb_nm", coulomb, "N·m");
    p("static_nm", 1.5 * coulomb, "N·m");
    f.parameters.push_back({"stribeck_velocity_rad_s", "rad/s", 0.005, 0.0, "lower"});
    p("viscous_nm_s_per_rad", 0.021, "N·m·s/rad");
    p("position_offset_rad", 0.001, "rad");
    p("read_delay_s", read_delay_s, "s");
    f.derived = identify::DerivedConstants{
        {kt * kt / r, 0.02 * kt * kt / r}, {kt / r, 0.01 * kt / r}, 0.8, {}};
    f.logs_hash = "fnv1a64:0000000000000001";
    f.tool = "test";
    return f;
  }

  fs::path dir_;
  plant::PresetFiles files_;
};

TEST_F(IdentifiedRobot, JointAndServoTypeIdentificationsReplaceTheServoModel) {
  identify::write_identification_file((dir_ / "type.yaml").string(),
                                      identification(1.5, 4.0, 0.007, 0.07, 0.001));
  identify::write_identification_file((dir_ / "shoulder.yaml").string(),
                                      identification(1.6, 4.4, 0.0065, 0.06, 0.003));
  const std::string path =
      write("robot.yaml", robot_yaml("    identification: type.yaml\n",
                                     "  base_yaw: {servo: XM430-W350, id: 1}\n"
                                     "  shoulder: {servo: XM430-W350, id: 2, identification: "
                                     "shoulder.yaml}\n"
                                     "  elbow: {servo: XM430-W350, id: 3, zero_ticks: 2000}\n"));
  const plant::RobotDescription robot = plant::load_robot(path);
  const plant::MotorParams<double>& base = robot.servos[0].servo.motor;
  const plant::MotorParams<double>& shoulder = robot.servos[1].servo.motor;
  const plant::MotorParams<double>& elbow = robot.servos[2].servo.motor;
  // The joint's identification wins over its servo type's; the others take the type's.
  EXPECT_DOUBLE_EQ(base.torque_constant_nm_per_a, 1.5);
  EXPECT_DOUBLE_EQ(elbow.resistance_ohm, 4.0);
  EXPECT_DOUBLE_EQ(shoulder.torque_constant_nm_per_a, 1.6);
  EXPECT_DOUBLE_EQ(shoulder.resistance_ohm, 4.4);
  EXPECT_DOUBLE_EQ(shoulder.armature_kg_m2, 0.0065);
  EXPECT_DOUBLE_EQ(robot.arm.joints[1].armature_kg_m2, 0.0065);
  EXPECT_DOUBLE_EQ(robot.arm.joints[0].armature_kg_m2, 0.007);
  EXPECT_DOUBLE_EQ(shoulder.friction.coulomb_nm, 0.06);
  EXPECT_DOUBLE_EQ(shoulder.friction.static_nm, 0.09);
  EXPECT_DOUBLE_EQ(shoulder.friction.viscous_nm_s_per_rad, 0.021);
  // A parameter on its bound is still a value: it is used.
  EXPECT_DOUBLE_EQ(shoulder.friction.stribeck_velocity_rad_s, 0.005);
  // Fields the identification has no say in stay the robot file's.
  EXPECT_EQ(robot.servos[2].zero_ticks, 2000);
  EXPECT_DOUBLE_EQ(robot.servos[1].servo.supply_voltage_v, 12.0);
  // What was used, recorded per joint: path, identify's content hash, read delay.
  ASSERT_TRUE(robot.servos[1].identification);
  ASSERT_TRUE(robot.servos[0].identification);
  EXPECT_EQ(robot.servos[1].identification->path, (dir_ / "shoulder.yaml").string());
  EXPECT_EQ(robot.servos[1].identification->content_hash,
            identify::read_identification_file((dir_ / "shoulder.yaml").string()).content_hash);
  EXPECT_EQ(robot.servos[0].identification->content_hash,
            identify::read_identification_file((dir_ / "type.yaml").string()).content_hash);
  EXPECT_DOUBLE_EQ(robot.servos[1].identification->read_delay_s, 0.003);
  EXPECT_DOUBLE_EQ(robot.servos[2].identification->read_delay_s, 0.001);
  EXPECT_DOUBLE_EQ(*robot.largest_identified_read_delay_s(), 0.003);
  EXPECT_FALSE(plant::load_robot("cool3").largest_identified_read_delay_s());
}

TEST_F(IdentifiedRobot, PlantConverterAndControllerSeeTheIdentifiedValues) {
  identify::write_identification_file((dir_ / "shoulder.yaml").string(),
                                      identification(1.6, 4.4, 0.0065, 0.06, 0.003));
  const std::string path = write("robot.yaml", robot_yaml("",
                                                          "  base_yaw: {servo: XM430-W350, id: 1}\n"
                                                          "  shoulder: {servo: XM430-W350, id: 2, "
                                                          "identification: shoulder.yaml}\n"
                                                          "  elbow: {servo: XM430-W350, id: 3}\n"));
  const plant::RobotDescription identified = plant::load_robot(path);
  const plant::RobotDescription datasheet = plant::load_robot("cool3");
  // The same change made by hand, as the reference.
  plant::RobotDescription by_hand = datasheet;
  plant::MotorParams<double>& m = by_hand.servos[1].servo.motor;
  m.torque_constant_nm_per_a = 1.6;
  m.resistance_ohm = 4.4;
  m.armature_kg_m2 = 0.0065;
  by_hand.arm.joints[1].armature_kg_m2 = 0.0065;
  m.friction = {0.06, 0.09, 0.005, 0.021};

  // The converter: B_e = k_t²/R and K_s from the identified k_t and R (SPEC eq. 4).
  const control::ConverterParams conv =
      control::make_converter(identified, control::ConverterKind::kDynamic, 0.003);
  const control::ConverterParams conv_sheet =
      control::make_converter(datasheet, control::ConverterKind::kDynamic, 0.003);
  EXPECT_NEAR(conv.joints[1].damping_nm_s_per_rad, 1.6 * 1.6 / 4.4, 1e-12);
  EXPECT_NEAR(conv.joints[0].damping_nm_s_per_rad, 1.78 * 1.78 / 5.2, 1e-12);
  EXPECT_DOUBLE_EQ(conv.joints[1].stiffness_nm_per_rad,
                   plant::stiffness_nm_per_rad(by_hand.servos[1].servo));
  EXPECT_NE(conv.joints[1].stiffness_nm_per_rad, conv_sheet.joints[1].stiffness_nm_per_rad);
  EXPECT_DOUBLE_EQ(conv.joints[2].stiffness_nm_per_rad, conv_sheet.joints[2].stiffness_nm_per_rad);

  // The controllers' nominal model: the TDE inertia M̄ of the defaults comes from the mass
  // matrix with the identified armature.
  const auto m_bar = control::default_gains("abnftsmc", identified).at("m_bar");
  const auto m_bar_hand = control::default_gains("abnftsmc", by_hand).at("m_bar");
  const auto m_bar_sheet = control::default_gains("abnftsmc", datasheet).at("m_bar");
  EXPECT_DOUBLE_EQ(m_bar[1], m_bar_hand[1]);
  EXPECT_NEAR(m_bar_sheet[1] - m_bar[1], 0.15 * (0.008 - 0.0065), 1e-12);

  // The plant: the same motor torques as the hand-made model, not the datasheet's.
  auto run = [](const plant::RobotDescription& r) {
    const plant::PlantModel model(r);
    plant::Plant p(model);
    plant::JointVectord goal = p.position_rad();
    goal[1] += 0.05;
    p.set_goal_positions(goal);
    p.advance_to(0.05);
    return plant::JointVectord(p.motor_torque_nm());
  };
  const plant::JointVectord tau = run(identified);
  EXPECT_EQ(tau, run(by_hand));
  EXPECT_GT(std::abs(tau[1] - run(datasheet)[1]), 1e-6);
}

TEST_F(IdentifiedRobot, RefusesWhatCannotBeAServoModel) {
  auto refusal = [&](const std::string& joints) {
    const std::string path = write("robot.yaml", robot_yaml("", joints));
    try {
      plant::load_robot(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  const std::string others =
      "  base_yaw: {servo: XM430-W350, id: 1}\n  elbow: {servo: XM430-W350, id: 3}\n";
  // A missing file: the robot file, the line of the field and the field.
  const std::string missing =
      others + "  shoulder: {servo: XM430-W350, id: 2, identification: none.yaml}\n";
  const std::string text = robot_yaml("", missing);
  const auto line = 1 + std::count(text.begin(), text.begin() + text.find("  shoulder:"), '\n');
  EXPECT_EQ(refusal(missing).rfind(
                fmt::format("{}:{}: joints.shoulder.identification: {}: "
                            "cannot read",
                            (dir_ / "robot.yaml").string(), line, (dir_ / "none.yaml").string()),
                0),
            0u)
      << refusal(missing);
  // A transfer-function identification has no physical parameters.
  identify::IdentificationFile tf;
  tf.model = identify::ServoModelKind::kTransferFunction;
  tf.parameters = {{"omega_n", "rad/s", 12.0, 1.0, ""}, {"delay", "s", 0.004, 0.001, ""}};
  identify::write_identification_file((dir_ / "tf.yaml").string(), tf);
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: tf.yaml}\n")
                .find("joints.shoulder.identification: " + (dir_ / "tf.yaml").string() +
                      ": line 2: model transfer-function has no physical parameters"),
            std::string::npos);
  // Non-positive values where they must be positive.
  identify::write_identification_file((dir_ / "neg.yaml").string(),
                                      identification(1.6, -4.4, 0.0065, 0.06, 0.003));
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: neg.yaml}\n")
                .find(": parameters.resistance_ohm.value = -4.4, expected > 0"),
            std::string::npos);
  identify::write_identification_file((dir_ / "zero.yaml").string(),
                                      identification(0.0, 4.4, 0.0065, 0.06, 0.003));
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: zero.yaml}\n")
                .find("parameters.torque_constant_nm_per_a.value = 0, expected > 0"),
            std::string::npos);
  // Values beyond the robot file's own plausible ranges, and a negative deviation.
  identify::write_identification_file((dir_ / "huge.yaml").string(),
                                      identification(1e6, 4.4, 0.0065, 0.06, 0.003));
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: huge.yaml}\n")
                .find("parameters.torque_constant_nm_per_a.value = 1000000, expected 0 .. 10 "
                      "(the robot file's range)"),
            std::string::npos);
  identify::write_identification_file((dir_ / "late.yaml").string(),
                                      identification(1.6, 4.4, 0.0065, 0.06, 1e6));
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: late.yaml}\n")
                .find("parameters.read_delay_s.value = 1000000, expected 0 .. 1"),
            std::string::npos);
  {
    identify::write_identification_file((dir_ / "sd.yaml").string(),
                                        identification(1.6, 4.4, 0.0065, 0.06, 0.003));
    std::string sd = read_file((dir_ / "sd.yaml").string());
    const size_t at = sd.find("stddev: ", sd.find("coulomb_nm"));
    ASSERT_NE(at, std::string::npos);
    sd.replace(at, sd.find_first_of(",}", at) - at, "stddev: -5");
    std::ofstream((dir_ / "sd.yaml").string()) << sd;
    EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: sd.yaml}\n")
                  .find("parameters.coulomb_nm.stddev: '-5', expected a deviation >= 0"),
              std::string::npos)
        << refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: sd.yaml}\n");
  }
  // Not an identification at all (a robot file).
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: robot.yaml}\n")
                .find("not an identification result"),
            std::string::npos);
  // One entry giving a value and the identification that sets it.
  identify::write_identification_file((dir_ / "ok.yaml").string(),
                                      identification(1.6, 4.4, 0.0065, 0.06, 0.003));
  EXPECT_NE(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: ok.yaml, "
                             "resistance_ohm: 5}\n")
                .find("joints.shoulder.resistance_ohm: given together with "
                      "joints.shoulder.identification"),
            std::string::npos);
  EXPECT_EQ(refusal(others + "  shoulder: {servo: XM430-W350, id: 2, identification: ok.yaml}\n"),
            "(accepted)");
}

TEST_F(IdentifiedRobot, TheContentHashCoversTheYamlAndTheUrdf) {
  const std::string path = write("robot.yaml", files_.yaml);
  const plant::RobotDescription a = plant::load_robot(path);
  EXPECT_EQ(a.content_hash, fnv1a64_label(fnv1a64(files_.urdf, fnv1a64(files_.yaml))));
  // The preset is the same bytes.
  EXPECT_EQ(plant::load_robot("cool3").content_hash, a.content_hash);
  std::ofstream(dir_ / files_.urdf_file_name) << files_.urdf << "\n";
  EXPECT_NE(plant::load_robot(path).content_hash, a.content_hash);
  write("robot.yaml", files_.yaml + "\n");
  EXPECT_NE(plant::load_robot(path).content_hash, a.content_hash);
}

}  // namespace
}  // namespace smc
