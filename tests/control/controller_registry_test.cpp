// The controller registry through its public functions (controller.h): the names, each gain
// table against the default gains, the constraint text of every gain against the refusal
// make_controller gives, and known refusal messages (docs/refused-input.md relies on them).
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "smc/control/controller.h"
#include "smc/plant/robot_description.h"

namespace smc::control {
namespace {

const plant::RobotDescription& cool3() {
  static const plant::RobotDescription robot = plant::load_robot("cool3");
  return robot;
}

// The message of the GainError make_controller throws ("" when it builds), with the gain the
// error names in `gain`.
std::string refusal(const std::string& controller, const GainSet& gains, std::string* gain) {
  try {
    make_controller(controller, cool3(), gains, 0.002);
  } catch (const GainError& e) {
    if (gain) *gain = e.gain();
    return e.what();
  }
  return "";
}

TEST(ControllerRegistry, ListsTheSevenControllersInOrder) {
  const std::vector<std::string> expected = {"kinematic", "pd-gravity", "computed-torque", "smc",
                                             "tdc",       "ntsm-tde",   "abnftsmc"};
  EXPECT_EQ(controller_names(), expected);
}

TEST(ControllerRegistry, GainTablesMatchTheDefaultGainsOfEveryPreset) {
  for (const std::string& robot_name : plant::preset_names()) {
    const plant::RobotDescription robot = plant::load_robot(robot_name);
    for (const std::string& name : controller_names()) {
      std::set<std::string> table, defaults;
      for (const GainInfo& g : gain_info(name)) {
        table.insert(g.name);
        EXPECT_FALSE(g.unit.empty()) << name << "." << g.name;
        EXPECT_FALSE(g.meaning.empty()) << name << "." << g.name;
        EXPECT_FALSE(g.constraint.empty()) << name << "." << g.name;
        EXPECT_EQ(g.one_value, g.name == "accel_filter_hz" || g.name == "tde_delay_s")
            << name << "." << g.name;
      }
      EXPECT_EQ(table.size(), gain_info(name).size()) << name << ": a gain listed twice";
      for (const auto& [gain, values] : default_gains(name, robot)) {
        defaults.insert(gain);
        EXPECT_TRUE(values.size() == 1 || values.size() == static_cast<size_t>(robot.arm.dof()))
            << name << "." << gain;
      }
      EXPECT_EQ(table, defaults) << name << " on " << robot_name;
      EXPECT_NO_THROW(make_controller(name, robot, {}, 0.002)) << name << " on " << robot_name;
    }
  }
}

// -1 violates every constraint of every gain table (> 0, >= 0, 1 < γ < 2, γ1 > γ2 = 1.5,
// K_max >= K_min = 20): the refusal must print the constraint gain_info() documents.
TEST(ControllerRegistry, RefusalsPrintTheDocumentedConstraint) {
  for (const std::string& name : controller_names()) {
    for (const GainInfo& g : gain_info(name)) {
      std::string gain;
      const std::string expected =
          g.one_value ? name + ": " + g.name + " = -1, expected " + g.constraint
                      : name + ": " + g.name + "[0] = -1, expected " + g.constraint;
      EXPECT_EQ(refusal(name, {{g.name, {-1.0}}}, &gain), expected);
      EXPECT_EQ(gain, g.name);
    }
  }
}

TEST(ControllerRegistry, ConstraintsOfSpecSection4AsDocumented) {
  std::map<std::string, std::string> constraint;
  for (const GainInfo& g : gain_info("abnftsmc")) constraint[g.name] = g.constraint;
  EXPECT_EQ(constraint["lambda1"], "> 0");
  EXPECT_EQ(constraint["lambda2"], "> 0");
  EXPECT_EQ(constraint["gamma1"], "gamma1 > gamma2");
  EXPECT_EQ(constraint["gamma2"], "1 < gamma2 < 2");
  EXPECT_EQ(constraint["k_r"], ">= 0");
  EXPECT_EQ(constraint["phi"], "> 0");
  EXPECT_EQ(constraint["rho"], ">= 0");
  EXPECT_EQ(constraint["epsilon"], ">= 0");
  EXPECT_EQ(constraint["sigma"], ">= 0");
  EXPECT_EQ(constraint["k_min"], ">= 0");
  EXPECT_EQ(constraint["k_max"], ">= k_min");
  EXPECT_EQ(constraint["m_bar"], "> 0");
  EXPECT_EQ(constraint["accel_filter_hz"], ">= 0");
}

TEST(ControllerRegistry, KnownRefusalMessages) {
  std::string gain;
  // Boundaries: the strict inequalities refuse their bound, the others accept it.
  EXPECT_EQ(refusal("smc", {{"lambda", {0.0}}}, &gain), "smc: lambda[0] = 0, expected > 0");
  EXPECT_EQ(refusal("smc", {{"k", {0.0}}}, &gain), "");
  EXPECT_EQ(refusal("ntsm-tde", {{"gamma", {2.0}}}, &gain),
            "ntsm-tde: gamma[0] = 2, expected 1 < gamma < 2");
  EXPECT_EQ(refusal("ntsm-tde", {{"gamma", {1.0}}}, &gain),
            "ntsm-tde: gamma[0] = 1, expected 1 < gamma < 2");
  EXPECT_EQ(refusal("abnftsmc", {{"gamma1", {1.5}}}, &gain),
            "abnftsmc: gamma1[0] = 1.5, expected gamma1 > gamma2");
  EXPECT_EQ(refusal("abnftsmc", {{"k_max", {20.0}}}, &gain), "");
  EXPECT_EQ(refusal("abnftsmc", {{"k_min", {50.0}}}, &gain),
            "abnftsmc: k_max[0] = 40, expected >= k_min");
  EXPECT_EQ(gain, "k_max");
  EXPECT_EQ(refusal("tdc", {{"accel_filter_hz", {0.0}}}, &gain), "");
  // Per joint: the joint named is the first that violates.
  EXPECT_EQ(refusal("tdc", {{"kd", {1.0, 2.0, -3.0}}}, &gain), "tdc: kd[2] = -3, expected >= 0");
  // Names, counts, finiteness, one-value gains.
  EXPECT_EQ(refusal("kinematic", {{"kp", {1.0}}}, &gain),
            "kinematic: unknown gain 'kp' (gains of kinematic: )");
  EXPECT_EQ(refusal("tdc", {{"zzz", {1.0}}}, &gain),
            "tdc: unknown gain 'zzz' (gains of tdc: accel_filter_hz, kd, kp, m_bar, tde_delay_s)");
  EXPECT_EQ(refusal("tdc", {{"kp", {1.0, 2.0}}}, &gain),
            "tdc: gain 'kp' has 2 values, expected 1 or 3 (one per joint)");
  EXPECT_EQ(refusal("tdc", {{"kp", {1.0, NAN, 3.0}}}, &gain), "tdc: gain 'kp'[1] is not finite");
  EXPECT_EQ(refusal("abnftsmc", {{"accel_filter_hz", {10.0, 20.0, 30.0}}}, &gain),
            "abnftsmc: gain 'accel_filter_hz' must be one value for all joints");
  // Several gains wrong: the one named is fixed per controller (the order refusals have
  // always had: abnftsmc joint by joint with γ2 first, the others gain by gain).
  EXPECT_EQ(refusal("smc", {{"lambda", {-1.0}}, {"k", {-1.0}}, {"phi", {-1.0}}}, &gain),
            "smc: phi[0] = -1, expected > 0");
  EXPECT_EQ(refusal("pd-gravity", {{"kp", {-1.0}}, {"kd", {-1.0}}}, &gain),
            "pd-gravity: kd[0] = -1, expected >= 0");
  EXPECT_EQ(refusal("abnftsmc", {{"m_bar", {-1.0, 1.0, 1.0}}, {"gamma2", {1.5, 2.5, 1.5}}}, &gain),
            "abnftsmc: m_bar[0] = -1, expected > 0");
  EXPECT_EQ(refusal("abnftsmc", {{"gamma2", {2.5}}}, &gain),
            "abnftsmc: gamma2[0] = 2.5, expected 1 < gamma2 < 2");
  EXPECT_EQ(refusal("tdc", {{"accel_filter_hz", {-1.0}}, {"kp", {-1.0}}}, &gain),
            "tdc: accel_filter_hz = -1, expected >= 0");
  // The TDE's loop delay: 0..0.05 s, and within the estimator's history at the period.
  EXPECT_EQ(refusal("tdc", {{"tde_delay_s", {-0.001}}}, &gain),
            "tdc: tde_delay_s = -0.001, expected 0 <= tde_delay_s <= 0.05");
  EXPECT_EQ(gain, "tde_delay_s");
  EXPECT_EQ(refusal("abnftsmc", {{"tde_delay_s", {0.06}}}, &gain),
            "abnftsmc: tde_delay_s = 0.06, expected 0 <= tde_delay_s <= 0.05");
  EXPECT_EQ(refusal("ntsm-tde", {{"tde_delay_s", {0.003, 0.004, 0.003}}}, &gain),
            "ntsm-tde: gain 'tde_delay_s' must be one value for all joints");
}

TEST(ControllerRegistry, UnknownControllerAndPeriod) {
  const std::string unknown =
      "unknown controller 'pid' (one of: kinematic, pd-gravity, computed-torque, smc, tdc, "
      "ntsm-tde, abnftsmc)";
  auto message = [](auto f) -> std::string {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message([] { gain_info("pid"); }), unknown);
  EXPECT_EQ(message([] { default_gains("pid", cool3()); }), unknown);
  EXPECT_EQ(message([] { make_controller("pid", cool3(), {}, 0.002); }), unknown);
  // The period is checked before the name.
  EXPECT_EQ(message([] { make_controller("pid", cool3(), {}, 0.2); }),
            "control period 0.2 s, expected 0.0001 <= period <= 0.1 s");
}

}  // namespace
}  // namespace smc::control
