// The parameter tables: starting values inside the bounds, unique names, and the reported
// estimates map back onto the fitted parametrisation; the fit options name a bad field.
#include "smc/identify/parameters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "smc/identify/servo_fit.h"
#include "smc/identify/stiffness.h"

namespace smc::identify {
namespace {

TEST(ParameterSpecs, StartInsideTheBoundsWithUniqueNames) {
  for (const ServoModelKind k : {ServoModelKind::kStribeck, ServoModelKind::kTransferFunction}) {
    std::set<std::string_view> names, reported;
    for (const ParameterSpec& s : parameter_specs(k)) {
      EXPECT_LE(s.lower, s.initial) << s.name;
      EXPECT_LE(s.initial, s.upper) << s.name;
      EXPECT_TRUE(names.insert(s.name).second) << s.name;
      EXPECT_TRUE(reported.insert(s.reported_name).second) << s.reported_name;
      EXPECT_FALSE(s.unit.empty());
    }
    EXPECT_EQ(initial_parameters(k).size(), parameter_specs(k).size());
  }
  EXPECT_EQ(parameter_specs(ServoModelKind::kCoulombViscous).size(), 12u);
  EXPECT_EQ(parameter_specs(ServoModelKind::kTransferFunction).size(), 5u);
}

TEST(ParameterSpecs, ReportedEstimatesMapBackToTheFittedParameters) {
  // k_t = β/α, R = β/α², τ_s = τ_c + Δ: fitted_parameters inverts the reporting.
  ServoFitResult r;
  r.model = ServoModelKind::kLoadDependent;
  const double kt = 0.22, res = 1.2, tc = 0.007, ts = 0.013;
  for (const ParameterSpec& s : parameter_specs(r.model)) {
    double v = s.initial;
    if (s.reported_name == "torque_constant_nm_per_a") v = kt;
    if (s.reported_name == "resistance_ohm") v = res;
    if (s.reported_name == "coulomb_nm") v = tc;
    if (s.reported_name == "static_nm") v = ts;
    r.parameters.push_back(
        {std::string(s.reported_name), std::string(s.reported_unit), v, 0.0, "", 0.0});
  }
  const std::vector<double> p = fitted_parameters(r);
  EXPECT_NEAR(p[0], kt / res, 1e-15);
  EXPECT_NEAR(p[1], kt * kt / res, 1e-15);
  EXPECT_DOUBLE_EQ(p[3], tc);
  EXPECT_NEAR(p[4], ts - tc, 1e-15);
  EXPECT_DOUBLE_EQ(p[9], parameter_specs(r.model)[9].initial);
}

TEST(ServoFitOptionsTest, ValidateNamesTheField) {
  const auto message = [](auto change) {
    ServoFitOptions o;
    change(o);
    try {
      o.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message([](ServoFitOptions&) {}), "accepted");
  EXPECT_EQ(message([](ServoFitOptions& o) { o.huber_scale_rad = 0; }),
            "ServoFitOptions.huber_scale_rad = 0, expected > 0 rad");
  EXPECT_EQ(message([](ServoFitOptions& o) { o.num_threads = 0; }),
            "ServoFitOptions.num_threads = 0, expected 1..256");
  EXPECT_EQ(message([](ServoFitOptions& o) { o.initial_position_bound_rad = -1; }),
            "ServoFitOptions.initial_position_bound_rad = -1, expected 0..1 rad");
  EXPECT_EQ(message([](ServoFitOptions& o) { o.function_tolerance = 2; }),
            "ServoFitOptions.function_tolerance = 2, expected 0..1");
}

TEST(StiffnessTable, SpecEquationFourPerDistinctGain) {
  ServoFitResult r;
  r.model = ServoModelKind::kStribeck;
  r.torque_per_volt_nm_per_v = 0.18;
  r.torque_per_volt_stddev = 0.003;
  std::vector<FitLog> logs(3);
  logs[0].kp = 100;
  logs[0].supply_v = {7.3};
  logs[1].kp = 200;
  logs[1].supply_v = {7.4};
  logs[2].kp = 100;
  logs[2].supply_v = {9.0};
  ServoFitOptions o;
  o.p_divisor = 128;
  const std::vector<StiffnessEntry> k = stiffness_table(r, logs, o);
  ASSERT_EQ(k.size(), 2u);
  const double expected = 0.18 * 7.3 * 100 * (4096 / (2 * std::numbers::pi)) / (128 * 885.0);
  EXPECT_NEAR(k[0].value_nm_per_rad, expected, 1e-12);
  EXPECT_NEAR(k[0].stddev_nm_per_rad / k[0].value_nm_per_rad, 0.003 / 0.18, 1e-12);
  EXPECT_EQ(k[1].kp, 200);
  EXPECT_EQ(k[1].vin_v, 7.4);
}

}  // namespace
}  // namespace smc::identify
