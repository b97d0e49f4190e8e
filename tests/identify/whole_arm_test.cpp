// The whole-arm fit (smc/identify/whole_arm.h) against known truth: logs of the Bullet plant
// (quantised, 2 ms late, 0.5 mrad of noise, as a real arm's) made with servo values and a
// payload that the robot file does not state (k_t +8%, R −5%, friction ×1.3, armature ×1.2,
// payload 0.26 kg instead of 0.2 kg, its centre of mass moved by 1.8 cm); held out: steps.
// The fit starts from the robot file's values. The 12 s fit below takes about 6 s in Release
// on this machine (scripts/whole-arm-validation.sh runs the 60 s study of docs/identify.md).
#include "smc/identify/whole_arm.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "smc/common/error.h"
#include "smc/identify/excitation_design.h"
#include "smc/identify/identification_file.h"
#include "smc/identify/log_io.h"
#include "smc/plant/plant.h"
#include "smc/plant/recorder.h"
#include "smc/plant/trajectory.h"

namespace smc::identify {
namespace {

plant::RobotDescription truth_robot() {
  plant::RobotDescription r = plant::load_robot("cool3");
  for (size_t j = 0; j < r.servos.size(); ++j) {
    plant::MotorParams<>& m = r.servos[j].servo.motor;
    m.torque_constant_nm_per_a *= 1.08;
    m.resistance_ohm *= 0.95;
    m.armature_kg_m2 *= 1.2;
    m.friction.coulomb_nm *= 1.3;
    m.friction.static_nm *= 1.3;
    m.friction.viscous_nm_s_per_rad *= 1.3;
    r.arm.joints[j].armature_kg_m2 = m.armature_kg_m2;
  }
  r.payload->inertia.mass_kg = 0.26;
  r.payload->inertia.com_m += Eigen::Vector3d(0.01, 0.0, 0.015);
  return r;
}

// `encoder_offset`: the plant's PlantOptions::encoder_offset_rad (a calibration error).
plant::ServoLog record(const plant::RobotDescription& truth, const std::string& kind,
                       std::vector<double> frequencies, unsigned seed, double duration_s,
                       std::vector<plant::TorqueOffInterval> torque_off = {},
                       std::vector<double> encoder_offset = {}, double noise_rad = 0.0005) {
  plant::PlantOptions po;
  po.bus_latency_s = 0.002;
  po.position_noise_rad = noise_rad;
  po.seed = seed;
  po.encoder_offset_rad = std::move(encoder_offset);
  const plant::PlantModel model(truth, po);
  plant::ExcitationSpec spec;
  spec.kind = kind;
  spec.center_rad = truth.home_rad;
  spec.amplitude_rad = plant::excitation_amplitudes(truth.arm, 0.45, {});
  spec.frequencies_hz = std::move(frequencies);
  spec.hold_s = 0.8;
  spec.duration_s = duration_s;
  plant::OpenLoopOptions oo;
  oo.torque_off = std::move(torque_off);
  return plant::record_open_loop(model, *plant::make_excitation(spec), oo);
}

// A 2 s log of the truth (torque off 0.2 s) and 4 iterations of the fit from the robot file.
struct ShortFit {
  plant::RobotDescription nominal = plant::load_robot("cool3");
  plant::ServoLog log;
  WholeArmOptions options;
  WholeArmFit fit;
};
ShortFit short_fit() {
  ShortFit f;
  f.log = record(truth_robot(), "multisine", {0.3, 0.7, 1.3}, 1, 2.0, {{1.2, 1.4}});
  f.options.max_iterations = 4;
  f.fit = fit_whole_arm(f.nominal, {f.log}, {"ms"}, f.options);
  return f;
}

// A robot's servo values and payload as a whole-arm fit would report them (for replicas made
// at a known truth).
WholeArmFit robot_as_fit(const plant::RobotDescription& robot) {
  WholeArmFit fit;
  for (size_t j = 0; j < robot.servos.size(); ++j) {
    const plant::MotorParams<>& m = robot.servos[j].servo.motor;
    WholeArmServo s;
    s.joint = robot.arm.joints[j].name;
    s.alpha_nm_per_v = m.torque_constant_nm_per_a / m.resistance_ohm;
    s.beta_nm_s_per_rad = m.torque_constant_nm_per_a * s.alpha_nm_per_v;
    s.armature_kg_m2 = m.armature_kg_m2;
    s.coulomb_nm = m.friction.coulomb_nm;
    s.static_excess_nm = m.friction.static_nm - m.friction.coulomb_nm;
    s.stribeck_velocity_rad_s = m.friction.stribeck_velocity_rad_s;
    s.viscous_nm_s_per_rad = m.friction.viscous_nm_s_per_rad;
    fit.servos.push_back(s);
  }
  fit.payload_fitted = robot.payload.has_value();
  if (robot.payload) {
    fit.payload_mass_kg = robot.payload->inertia.mass_kg;
    for (int k = 0; k < 3; ++k)
      fit.payload_com_m[static_cast<size_t>(k)] = robot.payload->inertia.com_m[k];
  }
  return fit;
}

double relative(double got, double want) {
  return std::abs(got / want - 1.0);
}

TEST(WholeArm, RecoversTheTorqueConstantsAndPredictsHeldOutStepsOfAKnownPlant) {
  const plant::RobotDescription truth = truth_robot();
  const plant::RobotDescription nominal = plant::load_robot("cool3");
  // Torque off for 0.3 s in the second log: the back-EMF damping β acts only while the motor
  // is driven, the viscous friction b always, which is what separates the two.
  const double d = 6.0;
  const std::vector<plant::ServoLog> logs = {
      record(truth, "multisine", {0.3, 0.7, 1.3}, 1, d),
      record(truth, "multisine", {0.2, 0.5, 1.1}, 2, d, {{0.6 * d, 0.6 * d + 0.3}})};
  WholeArmOptions o;
  const WholeArmFit fit = fit_whole_arm(nominal, logs, {"ms1", "ms2"}, o);
  std::printf("[ info ] %s; %.1f s, %d iterations; read delay %.2f ms\n", fit.ceres_report.c_str(),
              fit.fit_time_s, fit.iterations, 1e3 * fit.read_delay_s);
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    const WholeArmServo& s = fit.servos[j];
    const plant::MotorParams<>& m = truth.servos[j].servo.motor;
    std::printf(
        "[ info ] %s: k_t %.4f (true %.4f), R %.4f (%.4f), J_a %.3g (%.3g), tau_c %.4f (%.4f), "
        "tau_s-tau_c %.4f (%.4f), b %.4f (%.4f); train RMS %.3f mrad\n",
        s.joint.c_str(), s.torque_constant_nm_per_a(), m.torque_constant_nm_per_a,
        s.resistance_ohm(), m.resistance_ohm, s.armature_kg_m2, m.armature_kg_m2, s.coulomb_nm,
        m.friction.coulomb_nm, s.static_excess_nm, m.friction.static_nm - m.friction.coulomb_nm,
        s.viscous_nm_s_per_rad, m.friction.viscous_nm_s_per_rad, 1e3 * fit.train_rms_rad[0][j]);
  }
  std::printf("[ info ] payload %.4f kg (true 0.26, stddev %.2g), com (%.4f, %.4f, %.4f)\n",
              fit.payload_mass_kg, fit.payload_mass_stddev_kg, fit.payload_com_m[0],
              fit.payload_com_m[1], fit.payload_com_m[2]);
  const plant::ServoLog steps = record(truth, "steps", {}, 3, 6.0);
  const std::vector<double> held = whole_arm_rms_rad(fit, nominal, steps, "steps", o);
  for (size_t j = 0; j < held.size(); ++j)
    std::printf("[ info ] held-out steps, %s: RMS %.3f mrad\n", fit.servos[j].joint.c_str(),
                1e3 * held[j]);
  EXPECT_TRUE(fit.converged) << fit.ceres_report;
  // A calibrated arm: the score test asks for no encoder offset.
  EXPECT_TRUE(fit.offset_hints.empty()) << fit.offset_hints.front().joint;
  // What 12 s of logs give: every k_t within 2% (measured 0.06-0.4%) and the held-out steps
  // within 3 mrad RMS on every joint (measured 0.64-0.73; the one-joint fits: 5 to 71 mrad).
  // Not asserted here: R (measured +1.6 to +2.2%) and the payload (−4.2%, 0.249 kg; the file
  // said 0.2) need the 60 s of the validation.
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    EXPECT_LT(relative(fit.servos[j].torque_constant_nm_per_a(),
                       truth.servos[j].servo.motor.torque_constant_nm_per_a),
              0.02)
        << fit.servos[j].joint;
    EXPECT_LT(held[j], 0.003) << fit.servos[j].joint;
  }
}

// The same 12 s of the same plant, its encoders off its kinematics (the shoulder reads 20 mrad
// ahead of its angle, the elbow 14 mrad behind, the base 30 mrad ahead): fitted with
// fit_position_offsets, the base's offset is held at 0 (its axis is vertical: nothing in the
// dynamics depends on its angle), every k_t is within 2% as on the calibrated arm (measured
// 0.05–0.5%), the shoulder's offset within 3 mrad and four of its deviations (measured +21.5 ±
// 0.9 mrad). The elbow's is within four of its deviations, but those are wide (measured −64 ±
// 32 mrad): it moves the payload, whose centre of mass is fitted too, and to first order the
// two are one. An offset δ turns the forearm's whole first moment M₁ (its own mass's and the
// payload's) about the elbow's axis y; the payload's centre of mass moved by δ (M₁_z, 0,
// −M₁_x)/m_p does the same to every gravity and coupling torque, and only the second moments
// (the inertia about the base's axis) tell them apart. The fit says so (weak_parameters): the
// elbow's offset is weakly determined, trading with the payload's centre of mass along x at a
// correlation near +1, and the regression slope of that centre of mass on the offset in the
// fit's covariance, ρ σ_x/σ_δ, is M₁_z/m_p (measured 0.406 m against 0.401). (On 60 s of the
// validation's logs: −5.7 ± 8.8 mrad for −13.8, the shoulder +19.81 ± 0.16 for +19.94:
// docs/identify.md, "Calibration offsets", which also measures what holding the elbow's offset
// instead would cost.) Without the offsets, those 60 s put the payload at +51%.
TEST(WholeArm, FitsTheEncoderOffsetsOfAMiscalibratedArm) {
  const plant::RobotDescription truth = truth_robot();
  const plant::RobotDescription nominal = plant::load_robot("cool3");
  const std::vector<double> offset = {0.03, 0.02, -0.014};
  const double d = 6.0;
  const std::vector<plant::ServoLog> logs = {
      record(truth, "multisine", {0.3, 0.7, 1.3}, 1, d, {}, offset),
      record(truth, "multisine", {0.2, 0.5, 1.1}, 2, d, {{0.6 * d, 0.6 * d + 0.3}}, offset)};
  WholeArmOptions o;
  // The sandwich: these logs' plant rounds a noise-free encoder for its firmware, where the
  // residuals' deviations are the right ones and the simulated replicas, with the noise in
  // the firmware, about 1.5 times too large (docs/identify.md, "Which deviations by default").
  o.simulated_deviation_replicas = 0;
  o.fit_position_offsets = true;
  const WholeArmFit fit = fit_whole_arm(nominal, logs, {"ms1", "ms2"}, o);
  EXPECT_TRUE(fit.converged) << fit.ceres_report;
  EXPECT_TRUE(fit.position_offsets_fitted);
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    const WholeArmServo& s = fit.servos[j];
    std::printf("[ info ] %s: offset %+.3f ± %.3f mrad (true %+.1f), k_t %.4f (true %.4f)\n",
                s.joint.c_str(), 1e3 * s.position_offset_rad, 1e3 * s.position_offset_stddev_rad,
                1e3 * offset[j], s.torque_constant_nm_per_a(),
                truth.servos[j].servo.motor.torque_constant_nm_per_a);
    EXPECT_LT(relative(s.torque_constant_nm_per_a(),
                       truth.servos[j].servo.motor.torque_constant_nm_per_a),
              0.02)
        << s.joint;
  }
  std::printf("[ info ] payload %.4f kg (true 0.26); %.1f s, %d iterations\n", fit.payload_mass_kg,
              fit.fit_time_s, fit.iterations);
  EXPECT_FALSE(fit.servos[0].position_offset_fitted);
  EXPECT_EQ(fit.servos[0].position_offset_rad, 0.0);
  for (size_t j = 1; j < 3; ++j) {
    const WholeArmServo& s = fit.servos[j];
    EXPECT_TRUE(s.position_offset_fitted) << s.joint;
    EXPECT_GT(s.position_offset_stddev_rad, 0.0) << s.joint;
    EXPECT_LT(std::abs(s.position_offset_rad - offset[j]), 4.0 * s.position_offset_stddev_rad)
        << s.joint;
  }
  EXPECT_NEAR(fit.servos[1].position_offset_rad, offset[1], 3e-3);
  EXPECT_TRUE(fit.offset_hints.empty());  // the score test is for fits without the offsets
  // The elbow's offset and the payload's centre of mass: the confound the physics predicts.
  const std::vector<WholeArmWeakParameter> weak = weak_parameters(fit);
  for (const WholeArmWeakParameter& w : weak) {
    std::printf(
        "[ info ] weakly determined: %s %.4g ± %.2g (%.1f times its bound), trades with %s "
        "(%+.3f)\n",
        w.name.c_str(), w.value, w.stddev, w.relative, w.partner.c_str(), w.correlation);
  }
  const auto elbow = std::find_if(weak.begin(), weak.end(), [](const WholeArmWeakParameter& w) {
    return w.name == "elbow.position_offset_rad";
  });
  ASSERT_NE(elbow, weak.end());
  EXPECT_EQ(elbow->partner, "payload.com_x_m");
  EXPECT_GT(elbow->correlation, 0.95);
  EXPECT_EQ(std::count_if(weak.begin(), weak.end(),
                          [](const WholeArmWeakParameter& w) {
                            return w.name == "shoulder.position_offset_rad";
                          }),
            0)
      << "the shoulder's offset is held by the upper arm's own mass";
  const plant::ArmJoint& forearm = nominal.arm.joints[2];  // its link and the tool fixed to it
  const Eigen::Vector3d payload_com(fit.payload_com_m[0], fit.payload_com_m[1],
                                    fit.payload_com_m[2]);
  const Eigen::Vector3d first_moment =
      forearm.link.mass_kg * forearm.link.com_m + fit.payload_mass_kg * payload_com;
  const double slope = elbow->correlation * fit.payload_com_stddev_m[0] / elbow->stddev;
  std::printf("[ info ] payload com x on the elbow's offset: slope %.4f m, M1_z/m_p %.4f m\n",
              slope, first_moment.z() / fit.payload_mass_kg);
  EXPECT_NEAR(slope, first_moment.z() / fit.payload_mass_kg,
              0.05 * first_moment.z() / fit.payload_mass_kg);
  // The text suggests the shoulder's zero_ticks (23 deviations from 0, 0.6 tick of deviation),
  // not the elbow's (2.0 deviations from 0).
  const std::string text = format_whole_arm_text(fit, {}, {}, &nominal);
  EXPECT_NE(text.find("shoulder +21"), std::string::npos) << text;
  EXPECT_NE(text.find("(zero_ticks 2048 → 2062 ± 0.6)"), std::string::npos) << text;
  EXPECT_NE(text.find("within three deviations of 0: zero_ticks as it is"), std::string::npos)
      << text;
  EXPECT_NE(text.find("elbow.position_offset_rad"), std::string::npos) << text;
  // whole-arm.yaml the same: the shoulder's zero_ticks, none for the elbow.
  const std::string yaml =
      format_whole_arm_summary(fit, nominal, {}, {}, {"b.yaml", "s.yaml", "e.yaml"}, "h", "t");
  EXPECT_NE(yaml.find("zero_ticks: 2062"), std::string::npos) << yaml;
  EXPECT_EQ(yaml.find("zero_ticks: 2006"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("within_three_deviations_of_0: true"), std::string::npos) << yaml;
  // With the torque on but for one 0.3 s fall, β = k_t²/R and b act as one damping: a weak b
  // trades with its own servo's k_t or R.
  int viscous = 0;
  for (const WholeArmWeakParameter& w : weak) {
    const size_t dot = w.name.find('.');
    if (w.name.substr(dot) != ".viscous_nm_s_per_rad") continue;
    ++viscous;
    const std::string joint = w.name.substr(0, dot + 1);
    EXPECT_TRUE(w.partner == joint + "torque_constant_nm_per_a" ||
                w.partner == joint + "resistance_ohm")
        << w.name << " trades with " << w.partner;
    EXPECT_LT(w.correlation, -0.5) << w.name;  // more damping from one, less from the other
  }
  EXPECT_GE(viscous, 1);
  // The same arm recorded at the servo's noise (0.1 mrad) and fitted without the offsets: the
  // score test at that fit asks for the shoulder's, with its sign (measured: a step of +12.1 ±
  // 3.8 mrad for +20, 3.2 deviations: a hint, not an estimate).
  // (On the 0.5 mrad logs above the step is +20.5 ± 7.8 mrad: 2.6 deviations, no hint.)
  const std::vector<plant::ServoLog> quiet = {
      record(truth, "multisine", {0.3, 0.7, 1.3}, 1, d, {}, offset, 0.0001),
      record(truth, "multisine", {0.2, 0.5, 1.1}, 2, d, {{0.6 * d, 0.6 * d + 0.3}}, offset,
             0.0001)};
  WholeArmOptions plain;
  // The score test takes the residuals' sandwich, made before any replica: none is needed.
  plain.simulated_deviation_replicas = 0;
  const WholeArmFit blind = fit_whole_arm(nominal, quiet, {"ms1", "ms2"}, plain);
  for (const WholeArmOffsetHint& h : blind.offset_hints) {
    std::printf("[ info ] without the offsets, the score test asks for %s: %+.2f ± %.2f mrad\n",
                blind.servos[static_cast<size_t>(h.joint)].joint.c_str(), 1e3 * h.step_rad,
                1e3 * h.step_stddev_rad);
  }
  const auto shoulder = std::find_if(blind.offset_hints.begin(), blind.offset_hints.end(),
                                     [](const WholeArmOffsetHint& h) { return h.joint == 1; });
  ASSERT_NE(shoulder, blind.offset_hints.end());
  EXPECT_GT(shoulder->step_rad, 0.0);
  EXPECT_NE(format_whole_arm_text(blind, {}, {}).find("refit with --fit-offsets"),
            std::string::npos);
}

// weak_parameters on a fit written by hand: a deviation beyond its bound is weak, weakest first,
// with the most correlated other parameter when |ρ| ≥ 0.5; the read delay is never judged; the
// deviations are the fit's as reported now (a bootstrap's once it has replaced them).
TEST(WholeArm, WeakParametersAreTheDeviationsBeyondTheirBounds) {
  WholeArmFit fit;
  WholeArmServo s;
  s.joint = "j";
  s.alpha_nm_per_v = 0.4;
  s.beta_nm_s_per_rad = 0.6;
  s.stddev = {1e-4, 1e-4, 1e-5, 1e-4, 1e-4, std::nan(""), 0.003};  // b = 0.03 ± 10%
  s.armature_kg_m2 = 0.01;
  s.coulomb_nm = 0.1;
  s.static_excess_nm = 0.05;
  s.viscous_nm_s_per_rad = 0.03;
  s.position_offset_fitted = true;
  s.position_offset_rad = 0.01;
  s.position_offset_stddev_rad = 0.003;  // two ticks of 1.5 mrad
  fit.servos = {s};
  fit.read_delay_s = 0.002;
  fit.read_delay_stddev_s = 0.001;  // 50%, but not judged
  fit.parameter_names = {"j.torque_constant_nm_per_a",
                         "j.resistance_ohm",
                         "j.armature_kg_m2",
                         "j.coulomb_nm",
                         "j.static_nm",
                         "j.viscous_nm_s_per_rad",
                         "read_delay_s",
                         "j.position_offset_rad"};
  fit.weak_deviation_bound = {0.03, 0.075, 2e-4, 2e-3, 3e-3, 6e-4, 0.0, 1.5e-3};
  fit.parameter_correlation = Eigen::MatrixXd::Identity(8, 8);
  fit.parameter_correlation(5, 1) = fit.parameter_correlation(1, 5) = -0.7;  // b and R
  fit.parameter_correlation(5, 0) = fit.parameter_correlation(0, 5) = 0.6;   // b and k_t
  fit.parameter_correlation(7, 6) = fit.parameter_correlation(6, 7) = 0.4;   // below 0.5
  std::vector<WholeArmWeakParameter> weak = weak_parameters(fit);
  ASSERT_EQ(weak.size(), 2u);
  EXPECT_EQ(weak[0].name, "j.viscous_nm_s_per_rad");
  EXPECT_NEAR(weak[0].relative, 5.0, 1e-12);
  EXPECT_EQ(weak[0].partner, "j.resistance_ohm");
  EXPECT_DOUBLE_EQ(weak[0].correlation, -0.7);
  EXPECT_EQ(weak[1].name, "j.position_offset_rad");
  EXPECT_NEAR(weak[1].relative, 2.0, 1e-12);
  EXPECT_TRUE(weak[1].partner.empty());
  fit.servos[0].stddev[6] = 5e-4;  // as a bootstrap would report it: within its bound now
  weak = weak_parameters(fit);
  ASSERT_EQ(weak.size(), 1u);
  EXPECT_EQ(weak[0].name, "j.position_offset_rad");
  fit.parameter_names.pop_back();  // names that do not match the fit's parameters: none
  EXPECT_TRUE(weak_parameters(fit).empty());
}

// The deviations of k_t = β/α, R = β/α² and τ_s = τ_c + excess by the delta method, against
// the closed forms written out by hand.
TEST(WholeArm, DerivedDeviationsByTheDeltaMethod) {
  WholeArmServo s;
  s.alpha_nm_per_v = 0.4;
  s.beta_nm_s_per_rad = 0.6;
  s.stddev[0] = 0.01;   // α
  s.stddev[1] = 0.02;   // β
  s.stddev[3] = 0.003;  // τ_c
  s.stddev[4] = 0.004;  // τ_s − τ_c
  s.alpha_beta_covariance = 0.5 * 0.01 * 0.02;
  s.coulomb_static_excess_covariance = -0.2 * 0.003 * 0.004;
  const double da = -0.6 / 0.16, db = 1.0 / 0.4;  // ∂k_t/∂α, ∂k_t/∂β
  EXPECT_NEAR(s.torque_constant_stddev(),
              std::sqrt(da * da * 1e-4 + db * db * 4e-4 + 2 * da * db * 1e-4), 1e-12);
  const double ra = -2.0 * 0.6 / 0.064, rb = 1.0 / 0.16;  // ∂R/∂α, ∂R/∂β
  EXPECT_NEAR(s.resistance_stddev(),
              std::sqrt(ra * ra * 1e-4 + rb * rb * 4e-4 + 2 * ra * rb * 1e-4), 1e-12);
  EXPECT_NEAR(s.static_stddev(), std::sqrt(9e-6 + 16e-6 - 2 * 0.2 * 12e-6), 1e-15);
  EXPECT_NEAR(s.alpha_beta_correlation(), 0.5, 1e-12);
}

// Identifiability against what the physics says: with the torque on throughout, the back-EMF
// damping β and the viscous friction b act as one damping β + b, so the information has a null
// direction per joint; a torque-off interval (b alone acts) removes them.
TEST(WholeArm, TorqueOffMakesBackEmfAndViscousFrictionIdentifiable) {
  const plant::RobotDescription nominal = plant::load_robot("cool3");
  WholeArmOptions o;
  const plant::ServoLog on = record(nominal, "multisine", {0.3, 0.7, 1.3}, 1, 4.0);
  const plant::ServoLog off = record(nominal, "multisine", {0.3, 0.7, 1.3}, 1, 4.0, {{2.0, 2.3}});
  const WholeArmInformation i_on = whole_arm_information(nominal, {on}, {"on"}, o);
  const WholeArmInformation i_off = whole_arm_information(nominal, {off}, {"off"}, o);
  std::printf(
      "[ info ] torque on throughout: rank %d of %d; with 0.3 s off: rank %d (ln det %.1f "
      "-> %.1f)\n",
      i_on.rank, i_on.parameters, i_off.rank, i_on.log_det, i_off.log_det);
  EXPECT_EQ(i_on.parameters, 23);  // 6 per servo, 4 of the payload, the read delay
  EXPECT_LE(i_on.rank, i_on.parameters - 3);
  EXPECT_GE(i_off.rank, i_on.rank + 3);
  EXPECT_GT(i_off.log_det, i_on.log_det);
}

// Priors where the logs cannot separate two parameters: with the torque on throughout only the
// sum β + b of each joint's damping is informed (above). With priors (±20% of the robot file's
// values) the information has full rank; the fit recovers each joint's β + b of the truth (within
// its deviation), keeps
// b (which the logs leave undetermined) near the file's value, and reports the prior's deviation
// for it, not one that the logs would not support.
TEST(WholeArm, PriorsInformWhatTheLogsCannotSeparate) {
  const plant::RobotDescription truth = truth_robot();
  const plant::RobotDescription nominal = plant::load_robot("cool3");
  const plant::ServoLog on = record(truth, "multisine", {0.3, 0.7, 1.3}, 3, 4.0);
  WholeArmOptions o;
  const WholeArmInformation without = whole_arm_information(nominal, {on}, {"on"}, o);
  o.prior_relative_spread = 0.2;
  // The sandwich, whose deviations the figures below were measured with (the plant's firmware
  // reads a noise-free encoder: docs/identify.md, "Which deviations by default").
  o.simulated_deviation_replicas = 0;
  const WholeArmInformation with = whole_arm_information(nominal, {on}, {"on"}, o);
  // The three β/b directions gain their priors' information. (The relative figure scales each
  // column by its value: the payload's lateral centre of mass, 0 in the file, stays below its
  // threshold; the fit's own rank, on JᵀJ itself, is full.)
  EXPECT_GE(with.rank, without.rank + 3);
  const WholeArmFit fit = fit_whole_arm(nominal, {on}, {"on"}, o);
  ASSERT_TRUE(fit.converged) << fit.ceres_report;
  EXPECT_EQ(fit.information_rank, fit.information_columns);
  EXPECT_DOUBLE_EQ(fit.prior_relative_spread, 0.2);
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    const WholeArmServo& s = fit.servos[j];
    const plant::MotorParams<>& t = truth.servos[j].servo.motor;
    const plant::MotorParams<>& f = nominal.servos[j].servo.motor;
    const double damping_truth =
        t.torque_constant_nm_per_a * t.torque_constant_nm_per_a / t.resistance_ohm +
        t.friction.viscous_nm_s_per_rad;
    const double b_file = f.friction.viscous_nm_s_per_rad, prior_sd = 0.2 * b_file;
    std::printf("[ info ] %s: beta + b %.4f (truth %.4f); b %.4f +- %.4f (file %.4f +- %.4f)\n",
                s.joint.c_str(), s.beta_nm_s_per_rad + s.viscous_nm_s_per_rad, damping_truth,
                s.viscous_nm_s_per_rad, s.stddev[6], b_file, prior_sd);
    // β + b within two of β's reported deviations (which carries the sum's: b's is the
    // prior's) and within 3% (measured with the fitted reading noise, the default: −2.4, −1.1,
    // −1.9%, i.e. 1.8, 0.7, 1.3 deviations; with the continuous readings 1.3, 0.6, 1.1).
    const double sum_error = std::abs(s.beta_nm_s_per_rad + s.viscous_nm_s_per_rad - damping_truth);
    std::printf("[ info ] %s: beta +- %.4f\n", s.joint.c_str(), s.stddev[1]);
    EXPECT_LT(sum_error, 2.0 * s.stddev[1]) << s.joint;
    EXPECT_LT(sum_error / damping_truth, 0.03) << s.joint;
    EXPECT_LT(std::abs(s.viscous_nm_s_per_rad - b_file), 2.0 * prior_sd) << s.joint;
    EXPECT_GT(s.stddev[6], prior_sd / 1.5) << s.joint;
    EXPECT_LT(s.stddev[6], prior_sd * 1.5) << s.joint;
  }
  // What only a prior informs is weakly determined, and says with what it trades: each b, at
  // about its prior's 20% (ten times the 2% bound), against its own servo's back-EMF damping
  // through k_t or R.
  const std::vector<WholeArmWeakParameter> weak = weak_parameters(fit);
  for (const WholeArmServo& s : fit.servos) {
    const auto b = std::find_if(weak.begin(), weak.end(), [&s](const WholeArmWeakParameter& w) {
      return w.name == s.joint + ".viscous_nm_s_per_rad";
    });
    ASSERT_NE(b, weak.end()) << s.joint;
    std::printf("[ info ] weakly determined: %s (%.1f times its bound), trades with %s (%+.3f)\n",
                b->name.c_str(), b->relative, b->partner.c_str(), b->correlation);
    EXPECT_GT(b->relative, 10.0 / 1.5) << s.joint;
    EXPECT_LT(b->relative, 10.0 * 1.5) << s.joint;
    EXPECT_TRUE(b->partner == s.joint + ".torque_constant_nm_per_a" ||
                b->partner == s.joint + ".resistance_ohm")
        << s.joint << ": " << b->partner;
  }
  WholeArmOptions bad = o;
  bad.prior_relative_spread = -0.1;
  EXPECT_THROW(fit_whole_arm(nominal, {on}, {"on"}, bad), std::invalid_argument);
  bad = o;
  bad.function_tolerance = 0.0;  // it would stop only on the iteration limit
  EXPECT_THROW(fit_whole_arm(nominal, {on}, {"on"}, bad), std::invalid_argument);
}

// A short fit's outputs: one smc-identification/1 file per joint that reads back equal, that a
// robot file names as `joints.<j>.identification` (its k_t and friction then replace the
// servo model's), and a whole-arm summary with the payload.
TEST(WholeArm, IdentificationFilesFeedTheRobotFile) {
  const ShortFit sf = short_fit();
  const auto& [nominal, log, o, fit] = sf;
  const std::vector<WholeArmTrace> train = {whole_arm_trace(fit, nominal, log, "ms", o)};
  const std::vector<IdentificationFile> files =
      whole_arm_identification_files(fit, nominal, train, {}, "fnv1a64:0", "test");
  ASSERT_EQ(files.size(), 3u);
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "whole-arm-out";
  std::filesystem::create_directories(dir);
  for (const IdentificationFile& f : files) {
    const std::string path = (dir / (f.joint + ".identification.yaml")).string();
    write_identification_file(path, f);
    const IdentificationFile back = read_identification_file(path);
    EXPECT_TRUE(back == f) << f.joint;
    ASSERT_NE(back.find_parameter("stribeck_velocity_rad_s"), nullptr);
    EXPECT_EQ(back.find_parameter("stribeck_velocity_rad_s")->at_bound, "held");
    ASSERT_TRUE(back.derived.has_value());
    EXPECT_EQ(back.derived->stiffness_nm_per_rad.size(), 1u);
  }
  // A robot file that names the shoulder's file.
  std::filesystem::copy_file(std::string(SMC_SOURCE_DIR) + "/plant/robots/cool3.urdf",
                             dir / "cool3.urdf", std::filesystem::copy_options::overwrite_existing);
  std::ifstream in(std::string(SMC_SOURCE_DIR) + "/plant/robots/cool3.yaml");
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string entry = "shoulder: {servo: XM430-W350, id: 2}";
  ASSERT_NE(yaml.find(entry), std::string::npos);
  yaml.replace(
      yaml.find(entry), entry.size(),
      "shoulder: {servo: XM430-W350, id: 2, identification: shoulder.identification.yaml}");
  std::ofstream(dir / "robot.yaml") << yaml;
  const plant::RobotDescription identified = plant::load_robot((dir / "robot.yaml").string());
  const plant::MotorParams<>& m = identified.servos[1].servo.motor;
  EXPECT_DOUBLE_EQ(m.torque_constant_nm_per_a, fit.servos[1].torque_constant_nm_per_a());
  EXPECT_DOUBLE_EQ(m.friction.viscous_nm_s_per_rad, fit.servos[1].viscous_nm_s_per_rad);
  EXPECT_DOUBLE_EQ(identified.servos[0].servo.motor.torque_constant_nm_per_a,
                   nominal.servos[0].servo.motor.torque_constant_nm_per_a);  // not named
  const std::string summary =
      format_whole_arm_summary(fit, nominal, train, {}, {"a", "b", "c"}, "fnv1a64:0", "test");
  EXPECT_NE(summary.find("schema: smc-whole-arm/1"), std::string::npos);
  EXPECT_NE(summary.find("mass_kg"), std::string::npos);
  EXPECT_NE(summary.find("relative_condition_number"), std::string::npos);
}

// Known truth for the bootstrap's replicas: a fit that is the truth itself, noise-free
// readings, and a log made at another firmware gain than the robot file's: the replica of the
// log (its goals and torque-off intervals, joint by joint, run again on the fitted arm, at the
// log's gain) reproduces the log within a tick. At the robot file's gain instead it would not.
TEST(WholeArmBootstrap, AReplicaOfANoiseFreeLogOfTheFittedArmIsThatLog) {
  plant::RobotDescription truth = truth_robot();
  for (plant::JointServo& js : truth.servos) js.servo.firmware.p_gain_raw = 500;  // file: 800
  plant::PlantOptions po;
  po.bus_latency_s = 0.002;
  const plant::PlantModel model(truth, po);
  plant::ExcitationSpec spec;
  spec.kind = "multisine";
  spec.center_rad = truth.home_rad;
  spec.amplitude_rad = plant::excitation_amplitudes(truth.arm, 0.45, {});
  spec.frequencies_hz = {0.3, 0.7, 1.3};
  spec.duration_s = 3.0;
  plant::OpenLoopOptions oo;
  oo.torque_off = {{1.5, 1.8}, {0.5, 1.0, {"base_yaw"}}};  // the arm falls; the base coasts
  const plant::ServoLog log = plant::record_open_loop(model, *plant::make_excitation(spec), oo);
  ASSERT_EQ(log.metadata.at("kp.shoulder"), "500");
  ASSERT_EQ(log.joints[0].torque_enable[150], 0.0);  // 0.75 s: the base's torque alone off
  ASSERT_EQ(log.joints[1].torque_enable[150], 1.0);

  const plant::RobotDescription nominal = plant::load_robot("cool3");
  WholeArmFit fit = robot_as_fit(truth);  // the truth, as a fit would report it
  fit.read_delay_s = 0.002;
  const plant::RobotDescription fitted = whole_arm_fitted_robot(fit, nominal);
  EXPECT_DOUBLE_EQ(fitted.servos[1].servo.motor.torque_constant_nm_per_a,
                   truth.servos[1].servo.motor.torque_constant_nm_per_a);
  EXPECT_DOUBLE_EQ(fitted.arm.joints[2].armature_kg_m2, truth.arm.joints[2].armature_kg_m2);
  EXPECT_EQ(fitted.servos[1].servo.firmware.p_gain_raw, 800);  // the file's: the log says 500

  const plant::ServoLog replica = whole_arm_replica_log(fitted, fit, log, "ms", 7, 1);
  ASSERT_EQ(replica.size(), log.size());
  const double tick = truth.servos[0].servo.rad_per_tick();
  for (size_t j = 0; j < log.joints.size(); ++j) {
    double worst = 0.0;
    for (size_t k = 0; k < log.size(); ++k) {
      EXPECT_NEAR(replica.joints[j].goal_rad[k], log.joints[j].goal_rad[k], 1e-9);
      EXPECT_EQ(replica.joints[j].torque_enable[k], log.joints[j].torque_enable[k]) << k;
      worst = std::max(worst,
                       std::abs(replica.joints[j].position_rad[k] - log.joints[j].position_rad[k]));
    }
    std::printf("[ info ] replica of a noise-free log, %s: worst difference %.2f ticks\n",
                log.joint_names[j].c_str(), worst / tick);
    EXPECT_LE(worst, 1.01 * tick) << log.joint_names[j];
  }
  EXPECT_EQ(replica.metadata.at("kp.shoulder"), "500");
  // At the robot file's gain the same goals move the arm otherwise: the gain is the log's.
  plant::ServoLog at_file_gain_log = log;
  for (const std::string& name : log.joint_names) at_file_gain_log.metadata["kp." + name] = "800";
  const plant::ServoLog wrong = whole_arm_replica_log(fitted, fit, at_file_gain_log, "ms", 7, 1);
  double worst = 0.0;
  for (size_t k = 0; k < log.size(); ++k)
    worst =
        std::max(worst, std::abs(wrong.joints[1].position_rad[k] - log.joints[1].position_rad[k]));
  EXPECT_GT(worst, 5.0 * tick);
}

// A measurement, not run by default (docs/identify.md, "The replicas' making checked"): the
// bootstrap with the truth of a `scripts/whole-arm-validation.sh` run as its "fit", its
// replicas made at the truth and fitted from the robot file as the seeds were, against the
// spread of the seeds' fits. With the truth as the fit the replicas are more noise seeds, so
// their spread is the seeds' (measured on cool3's 24 seeds with coasts, the firmware reading
// the noise: geometric mean 0.90, the elbow's k_t 0.84; a bootstrap made at a fit: 0.85 and
// 0.55 over eight fits).
//   SMC_VALIDATION_DIR=OUT [SMC_BOOTSTRAP_REPLICAS=8] [SMC_BOOTSTRAP_SEED=77] identify_tests
//     --gtest_filter='WholeArmBootstrap.AtTheTruthOfAValidation'
TEST(WholeArmBootstrap, AtTheTruthOfAValidation) {
  const char* dir = std::getenv("SMC_VALIDATION_DIR");
  if (dir == nullptr) GTEST_SKIP() << "SMC_VALIDATION_DIR not set: a measurement, not a check";
  const std::string v = dir;
  const plant::RobotDescription truth = plant::load_robot(v + "/truth.yaml");
  const plant::RobotDescription nominal = plant::load_robot(truth.name);
  std::vector<plant::ServoLog> logs;
  std::vector<std::string> names;
  for (int d = 1; d <= 3; ++d) {
    const std::string p = v + "/seed1/train" + std::to_string(d) + ".csv";
    logs.push_back(resample(read_log(p), 0.005, p));
    names.push_back(p);
  }
  // The truth as a fit: its servo values, its payload, the validation's latency and noise.
  WholeArmFit fit = robot_as_fit(truth);
  fit.read_delay_s = metadata_number(logs[0], names[0], "bus_latency_s");
  fit.reading_noise_rad = 1e-4;  // scripts/whole-arm-validation.sh --noise 0.0001
  WholeArmBootstrapOptions b;
  const char* replicas = std::getenv("SMC_BOOTSTRAP_REPLICAS");
  b.replicas = replicas != nullptr ? std::atoi(replicas) : 8;
  const char* seed = std::getenv("SMC_BOOTSTRAP_SEED");
  b.seed = seed != nullptr ? std::strtoull(seed, nullptr, 10) : 77;
  bootstrap_whole_arm(fit, nominal, logs, names, WholeArmOptions{}, b);
  EXPECT_EQ(fit.bootstrap_replicas, b.replicas);
  EXPECT_EQ(fit.bootstrap_failed, 0);
  // The seeds' spread, parameter by parameter, from their identification files.
  double log_sum = 0.0;
  int count = 0, within = 0;
  for (const WholeArmServo& s : fit.servos) {
    for (const char* name : {"torque_constant_nm_per_a", "resistance_ohm", "armature_kg_m2",
                             "coulomb_nm", "static_nm", "viscous_nm_s_per_rad"}) {
      std::vector<double> seeds;
      for (int k = 1; std::filesystem::exists(v + "/seed" + std::to_string(k)); ++k) {
        const IdentificationFile f = read_identification_file(
            v + "/seed" + std::to_string(k) + "/whole-arm/" + s.joint + ".identification.yaml");
        seeds.push_back(f.find_parameter(name)->value);
      }
      double mean = 0.0, var = 0.0;
      for (double x : seeds) mean += x / static_cast<double>(seeds.size());
      for (double x : seeds) var += (x - mean) * (x - mean);
      const double spread = std::sqrt(var / static_cast<double>(seeds.size() - 1));
      const std::string field = name;
      const double reported = field == "torque_constant_nm_per_a" ? s.torque_constant_stddev()
                              : field == "resistance_ohm"         ? s.resistance_stddev()
                              : field == "armature_kg_m2"         ? s.stddev[2]
                              : field == "coulomb_nm"             ? s.stddev[3]
                              : field == "static_nm"              ? s.static_stddev()
                                                                  : s.stddev[6];
      const double ratio = reported / spread;
      std::printf("[ info ] %s %s: replicas at the truth %.3g, %zu seeds %.3g, ratio %.2f\n",
                  s.joint.c_str(), name, reported, seeds.size(), spread, ratio);
      log_sum += std::log(ratio);
      ++count;
      if (ratio >= 1.0 / 1.5 && ratio <= 1.5) ++within;
    }
  }
  std::printf("[ info ] %d of %d within a factor 1.5, geometric mean %.2f\n", within, count,
              std::exp(log_sum / count));
  std::printf("%s", format_bootstrap_replicas(fit).c_str());
}

// The bootstrap end to end on a short fit: its replicas' spread replaces the deviations (the
// held Stribeck velocity keeps none), the linearised ones are kept, the same seed gives the
// same deviations, and the identification files and the text say where they come from.
TEST(WholeArmBootstrap, ReplacesTheDeviationsByTheReplicasSpread) {
  const ShortFit sf = short_fit();
  const auto& [nominal, log, o, fit] = sf;
  WholeArmBootstrapOptions bo;
  bo.replicas = 2;
  bo.plant_substeps_per_tick = 1;
  WholeArmFit a = fit, b = fit;
  int calls = 0;
  bootstrap_whole_arm(a, nominal, {log}, {"ms"}, o, bo, [&](int done, int total, double fit_s) {
    ++calls;
    EXPECT_EQ(done, calls);
    EXPECT_EQ(total, 2);
    EXPECT_GT(fit_s, 0.0);
  });
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(a.bootstrap_replicas, 2);
  EXPECT_EQ(a.bootstrap_failed, 0);
  ASSERT_TRUE(a.linearised.has_value());
  for (size_t j = 0; j < a.servos.size(); ++j) {
    for (size_t k = 0; k < 7; ++k) {
      const double lin = a.linearised->servos[j].stddev[k];
      if (std::isnan(fit.servos[j].stddev[k])) {
        EXPECT_TRUE(std::isnan(a.servos[j].stddev[k])) << j << " " << k;
        continue;
      }
      EXPECT_EQ(lin, fit.servos[j].stddev[k]);
      EXPECT_TRUE(std::isfinite(a.servos[j].stddev[k]) && a.servos[j].stddev[k] > 0.0)
          << j << " " << k;
      EXPECT_NE(a.servos[j].stddev[k], lin) << j << " " << k;
    }
    EXPECT_EQ(a.servos[j].torque_constant_nm_per_a(), fit.servos[j].torque_constant_nm_per_a());
  }
  EXPECT_GT(a.payload_mass_stddev_kg, 0.0);
  EXPECT_EQ(a.linearised->payload_mass_stddev_kg, fit.payload_mass_stddev_kg);
  // The replicas' own estimates, kept and written: their b column's sample deviation is the
  // deviation reported (two replicas: |b₁ − b₂| / √2).
  ASSERT_EQ(a.bootstrap_estimates.size(), 2u);
  EXPECT_EQ(a.bootstrap_estimates[1].replica, 2);
  for (size_t j = 0; j < a.servos.size(); ++j) {
    const double b1 = a.bootstrap_estimates[0].servos[j].viscous_nm_s_per_rad;
    const double b2 = a.bootstrap_estimates[1].servos[j].viscous_nm_s_per_rad;
    EXPECT_NEAR(a.servos[j].stddev[6], std::abs(b1 - b2) / std::sqrt(2.0), 1e-15) << j;
  }
  const std::string csv = format_bootstrap_replicas(a);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;
  EXPECT_EQ(csv.rfind("replica,iterations,fit_time_s,base_yaw.torque_constant_nm_per_a,", 0), 0u)
      << csv;
  EXPECT_NE(csv.find(",payload_mass_kg,payload_com_x_m,"), std::string::npos) << csv;
  EXPECT_EQ(format_bootstrap_replicas(fit), "");
  bootstrap_whole_arm(b, nominal, {log}, {"ms"}, o, bo);
  for (size_t j = 0; j < a.servos.size(); ++j)
    EXPECT_EQ(a.servos[j].stddev[6], b.servos[j].stddev[6]);
  WholeArmBootstrapOptions other = bo;
  other.seed = 2;
  WholeArmFit c = fit;
  bootstrap_whole_arm(c, nominal, {log}, {"ms"}, o, other);
  EXPECT_NE(a.servos[0].stddev[6], c.servos[0].stddev[6]);

  const std::vector<WholeArmTrace> train = {whole_arm_trace(a, nominal, log, "ms", o)};
  const std::vector<IdentificationFile> files =
      whole_arm_identification_files(a, nominal, train, {}, "fnv1a64:0", "test");
  EXPECT_EQ(files[0].bootstrap_replicas, 2);
  EXPECT_DOUBLE_EQ(files[0].find_parameter("viscous_nm_s_per_rad")->stddev, a.servos[0].stddev[6]);
  const IdentificationFile back =
      parse_identification_file(format_identification_file(files[0]), "f");
  EXPECT_TRUE(back == files[0]);
  const std::string text = format_whole_arm_text(a, train, {});
  EXPECT_NE(text.find("deviations from 2 bootstrap replicas"), std::string::npos) << text;
  EXPECT_NE(text.find("linearised deviations, for comparison"), std::string::npos) << text;

  bo.replicas = 1;
  EXPECT_THROW(bootstrap_whole_arm(c, nominal, {log}, {"ms"}, o, bo), std::invalid_argument);
}

// `--simulated-deviations N`: the linearised deviations from N replicas made by the fit's own
// rollout with the noise in the firmware (no refit), in place of the residuals' sandwich; the
// same seed gives the same deviations, another seed others; recorded in the outputs. Against
// known truth (the spread over noise seeds) in docs/identify.md, "Simulated deviations".
TEST(WholeArm, SimulatedDeviationsReplaceTheResidualsSandwich) {
  const ShortFit sf = short_fit();
  const auto& [nominal, log, o, default_fit] = sf;
  EXPECT_EQ(default_fit.simulated_deviation_replicas, 64);  // the default
  EXPECT_EQ(default_fit.deviation_window_s, 0.0);
  WholeArmOptions sandwich = o;
  sandwich.simulated_deviation_replicas = 0;
  const WholeArmFit fit = fit_whole_arm(nominal, {log}, {"ms"}, sandwich);
  ASSERT_GT(fit.deviation_window_s, 0.0);  // whole-tick readings: the sandwich
  EXPECT_EQ(fit.simulated_deviation_replicas, 0);
  WholeArmOptions so = o;
  so.simulated_deviation_replicas = 16;
  const WholeArmFit a = fit_whole_arm(nominal, {log}, {"ms"}, so);
  EXPECT_EQ(a.simulated_deviation_replicas, 16);
  EXPECT_EQ(a.deviation_window_s, 0.0);
  // The solution is the same; only its deviations differ.
  ASSERT_EQ(a.servos.size(), fit.servos.size());
  for (size_t j = 0; j < a.servos.size(); ++j) {
    EXPECT_EQ(a.servos[j].alpha_nm_per_v, fit.servos[j].alpha_nm_per_v);
    for (size_t k = 0; k < 7; ++k) {
      if (std::isnan(fit.servos[j].stddev[k])) {
        EXPECT_TRUE(std::isnan(a.servos[j].stddev[k]));
        continue;
      }
      EXPECT_TRUE(std::isfinite(a.servos[j].stddev[k]) && a.servos[j].stddev[k] > 0.0)
          << j << " " << k;
      EXPECT_NE(a.servos[j].stddev[k], fit.servos[j].stddev[k]) << j << " " << k;
    }
  }
  EXPECT_GT(a.payload_mass_stddev_kg, 0.0);
  EXPECT_EQ(a.reading_noise_stddev_rad, fit.reading_noise_stddev_rad);  // the residuals' still
  // The logs hold the noise and nothing the model misses: the replicas' residuals are theirs.
  EXPECT_FALSE(a.simulated_deviations_declined());
  std::printf("[ info ] residuals %.4f mrad RMS, the replicas' %.4f\n", 1e3 * a.residual_rms_rad,
              1e3 * a.simulated_residual_rms_rad);
  EXPECT_NEAR(a.residual_rms_rad / a.simulated_residual_rms_rad, 1.0, 0.2);
  std::printf("[ info ] covariance inflation %.3f, the replicas' %.3f\n", a.covariance_inflation,
              a.simulated_covariance_inflation);
  EXPECT_GE(a.covariance_inflation, 0.7 * a.simulated_covariance_inflation);  // measured 0.84
  EXPECT_LE(a.covariance_inflation, 1.2 * a.simulated_covariance_inflation);
  const WholeArmFit same = fit_whole_arm(nominal, {log}, {"ms"}, so);
  EXPECT_EQ(same.servos[0].stddev[6], a.servos[0].stddev[6]);
  WholeArmOptions other = so;
  other.simulated_deviation_seed = 2;
  const WholeArmFit c = fit_whole_arm(nominal, {log}, {"ms"}, other);
  EXPECT_NE(c.servos[0].stddev[6], a.servos[0].stddev[6]);
  // Threads change nothing: each replica's noise is its own seed's.
  WholeArmOptions one_thread = so;
  one_thread.num_threads = 1;
  EXPECT_EQ(fit_whole_arm(nominal, {log}, {"ms"}, one_thread).servos[1].stddev[2],
            a.servos[1].stddev[2]);

  const std::vector<WholeArmTrace> train = {whole_arm_trace(a, nominal, log, "ms", so)};
  const std::vector<IdentificationFile> files =
      whole_arm_identification_files(a, nominal, train, {}, "fnv1a64:0", "test");
  EXPECT_EQ(files[0].simulated_deviation_replicas, 16);
  const IdentificationFile back =
      parse_identification_file(format_identification_file(files[0]), "f");
  EXPECT_TRUE(back == files[0]);
  EXPECT_EQ(back.simulated_deviation_replicas, 16);
  const std::string text = format_whole_arm_text(a, train, {});
  EXPECT_NE(text.find("deviations from 16 simulated replicas"), std::string::npos) << text;
  EXPECT_EQ(text.find("times too small"), std::string::npos) << text;
  // The sandwich's text says what it can miss, and how to get the default back.
  const std::string sandwich_text =
      format_whole_arm_text(fit, {whole_arm_trace(fit, nominal, log, "ms", sandwich)}, {});
  EXPECT_NE(sandwich_text.find("times too small"), std::string::npos) << sandwich_text;
  EXPECT_NE(sandwich_text.find("leave out --simulated-deviations 0"), std::string::npos)
      << sandwich_text;
  EXPECT_NE(format_whole_arm_summary(a, nominal, train, {}, {"a", "b", "c"}, "h", "t")
                .find("simulated_deviation_replicas: 16"),
            std::string::npos);
  EXPECT_EQ(whole_arm_json(a, train, {}, {"a", "b", "c"}).at("simulated_deviation_replicas"), 16);

  WholeArmOptions bad = so;
  bad.simulated_deviation_replicas = 1;
  EXPECT_THROW(fit_whole_arm(nominal, {log}, {"ms"}, bad), std::invalid_argument);
}

// Residuals the noise does not explain decline the replicas: with the payload held at the
// robot file's 0.2 kg (the plant carries 0.26) the residuals are model error, which replicas
// of the model do not contain; the deviations are then the sandwich's, exactly, and the text
// says why.
TEST(WholeArm, ModelErrorDeclinesTheSimulatedDeviations) {
  const ShortFit sf = short_fit();
  const auto& [nominal, log, o, fit] = sf;
  WholeArmOptions held = o;
  held.fit_payload = false;
  held.simulated_deviation_replicas = 0;
  const WholeArmFit sandwich = fit_whole_arm(nominal, {log}, {"ms"}, held);
  held.simulated_deviation_replicas = 16;
  const WholeArmFit a = fit_whole_arm(nominal, {log}, {"ms"}, held);
  std::printf("[ info ] residuals %.3f mrad RMS, the replicas' %.3f\n", 1e3 * a.residual_rms_rad,
              1e3 * a.simulated_residual_rms_rad);
  EXPECT_TRUE(a.simulated_deviations_declined());
  EXPECT_GT(a.residual_rms_rad, 1.5 * a.simulated_residual_rms_rad);
  EXPECT_EQ(a.simulated_deviation_replicas, 0);
  EXPECT_EQ(a.deviation_window_s, sandwich.deviation_window_s);
  for (size_t j = 0; j < a.servos.size(); ++j) {
    for (size_t k = 0; k < 7; ++k) {
      if (std::isnan(sandwich.servos[j].stddev[k])) continue;
      EXPECT_EQ(a.servos[j].stddev[k], sandwich.servos[j].stddev[k]) << j << " " << k;
    }
  }
  const std::vector<WholeArmTrace> train = {whole_arm_trace(a, nominal, log, "ms", held)};
  const std::string text = format_whole_arm_text(a, train, {});
  EXPECT_NE(text.find("simulated replicas' deviations were declined: the residuals' RMS"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("the deviations are the residuals' sandwich's"), std::string::npos) << text;
  EXPECT_EQ(text.find("times too small"), std::string::npos) << text;
  EXPECT_NE(format_whole_arm_summary(a, nominal, train, {}, {"a", "b", "c"}, "h", "t")
                .find("simulated_deviations_declined: true"),
            std::string::npos);
  EXPECT_EQ(whole_arm_json(a, train, {}, {"a", "b", "c"}).at("simulated_deviations_declined"),
            true);
  // A smaller error, which the residuals' RMS does not show but their correlation does: the
  // payload's centre of mass the truth's, its mass held 10% high, the fit run to convergence.
  // (Measured: the residuals 0.43 times the replicas' RMS, whose fitted noise went up, but an
  // inflation 1.41 times theirs. At 2% and 5% off, 2 s of logs show nothing: 0.76 and 0.77.)
  plant::RobotDescription near = nominal;
  near.payload->inertia.com_m = truth_robot().payload->inertia.com_m;
  near.payload->inertia.mass_kg = 0.26 * 1.1;
  WholeArmOptions converged = held;
  converged.max_iterations = 30;
  const WholeArmFit b = fit_whole_arm(near, {log}, {"ms"}, converged);
  std::printf(
      "[ info ] payload 10%% high: residuals %.3f mrad RMS and inflation %.3f, the "
      "replicas' %.3f and %.3f\n",
      1e3 * b.residual_rms_rad, b.covariance_inflation, 1e3 * b.simulated_residual_rms_rad,
      b.simulated_covariance_inflation);
  EXPECT_TRUE(b.converged);
  EXPECT_LT(b.residual_rms_rad, 1.5 * b.simulated_residual_rms_rad);
  EXPECT_GT(b.covariance_inflation, 1.2 * b.simulated_covariance_inflation);
  EXPECT_TRUE(b.simulated_deviations_declined());
  EXPECT_EQ(b.simulated_declined_because.find("the residuals' covariance inflation"), 0u)
      << b.simulated_declined_because;
}

// A short design for the suite: 0.25 Hz harmonics, three per joint, over `duration_s`.
ExcitationDesignOptions short_design(double duration_s, int candidates) {
  ExcitationDesignOptions o;
  o.duration_s = duration_s;
  o.base_frequency_hz = 0.25;
  o.harmonics_per_joint = 3;
  o.candidates = candidates;
  return o;
}

// The design's predicted deviations (WholeArmInformation): what physics leaves uninformed is
// named so, information adds over logs, and they are what a fit to the same log reports.
TEST(ExcitationDesign, PredictedDeviationsNameTheUninformedAndMatchAFit) {
  const plant::RobotDescription nominal = plant::load_robot("cool3");
  WholeArmOptions o;
  o.ticks = WholeArmOptions::TickModel::kGoals;  // as the design scores
  o.fit_reading_noise = false;
  o.reading_noise_rad = 0.0;  // continuous readings: c σ² (JᵀJ)⁺
  o.simulated_deviation_replicas = 0;
  const plant::ServoLog on = record(nominal, "multisine", {0.3, 0.7, 1.3}, 1, 4.0);
  const plant::ServoLog off = record(nominal, "multisine", {0.3, 0.7, 1.3}, 1, 4.0, {{2.0, 2.3}});
  const WholeArmInformation i_on = whole_arm_information(nominal, {on}, {"on"}, o);
  const WholeArmInformation i_off = whole_arm_information(nominal, {off}, {"off"}, o);
  ASSERT_EQ(i_on.names.size(), 23u);
  ASSERT_EQ(i_on.deviation_per_rad.size(), 23u);
  EXPECT_EQ(i_on.names[0], "base_yaw.torque_constant_nm_per_a");
  EXPECT_EQ(i_on.names[18], "payload.mass_kg");
  EXPECT_NEAR(i_on.values[0], 1.78, 1e-12);
  // Torque on throughout: β and b act as one damping, so k_t = β/α, R = β/α² and b have no
  // deviation; α (the torque per volt), the armature and the friction do.
  EXPECT_EQ(i_on.uninformed_parameters, 9);
  for (size_t j = 0; j < 3; ++j) {
    for (size_t k : {0u, 1u, 5u})
      EXPECT_TRUE(std::isinf(i_on.deviation_per_rad[6 * j + k])) << i_on.names[6 * j + k];
    for (size_t k : {2u, 3u, 4u})
      EXPECT_TRUE(std::isfinite(i_on.deviation_per_rad[6 * j + k])) << i_on.names[6 * j + k];
  }
  EXPECT_EQ(i_off.uninformed_parameters, 0);
  double worst = 0.0;  // over the servo parameters and the payload's mass
  for (size_t i = 0; i <= 18; ++i)
    worst = std::max(worst, i_off.deviation_per_rad[i] / std::abs(i_off.values[i]));
  EXPECT_EQ(i_off.worst_relative_deviation_per_rad, worst);
  std::printf("[ info ] worst-informed: %s, %.3g per rad\n", i_off.worst_parameter.c_str(), worst);
  {  // with the encoder offsets free, theirs too (the joints whose angle the dynamics see)
    WholeArmOptions with = o;
    with.fit_position_offsets = true;
    const WholeArmInformation i = whole_arm_information(nominal, {off}, {"off"}, with);
    ASSERT_EQ(i.names.size(), i.deviation_per_rad.size());
    EXPECT_GT(i.names.size(), 23u);
    EXPECT_EQ(i.names.back(), "elbow.position_offset_rad");
    for (size_t k = 23; k < i.names.size(); ++k)
      std::printf("[ info ] %s: %.3g per rad\n", i.names[k].c_str(), i.deviation_per_rad[k]);
    // The elbow's offset is the payload's centre of mass turned about the elbow, to first
    // order: weakly informed (an eigenvalue about 1e-12 of the largest), not uninformed.
    EXPECT_EQ(i.uninformed_parameters, 0);
    EXPECT_TRUE(std::isfinite(i.deviation_per_rad.back()));
    EXPECT_GT(i.deviation_per_rad.back(), i.deviation_per_rad[23]);
  }
  {  // a parameter at 0 (τ_s − τ_c on its bound: static = Coulomb) is informed, not null
    plant::RobotDescription flat = nominal;
    for (plant::JointServo& js : flat.servos)
      js.servo.motor.friction.static_nm = js.servo.motor.friction.coulomb_nm;
    const WholeArmInformation i = whole_arm_information(flat, {off}, {"off"}, o);
    EXPECT_EQ(i.uninformed_parameters, 0);
    EXPECT_TRUE(std::isfinite(i.deviation_per_rad[4])) << i.names[4];
    EXPECT_NE(i.worst_parameter, "base_yaw.static_nm");
  }
  // The same log twice: twice the information, each its own initial positions: 1/√2.
  const WholeArmInformation twice = whole_arm_information(nominal, {off, off}, {"a", "b"}, o);
  for (size_t i = 0; i < i_off.names.size(); ++i) {
    EXPECT_NEAR(twice.deviation_per_rad[i] * std::sqrt(2.0), i_off.deviation_per_rad[i],
                1e-6 * i_off.deviation_per_rad[i])
        << i_off.names[i];
  }
  // A fit to the log from its own truth reports c σ² (JᵀJ)⁺ at its solution: the prediction
  // times the residuals' RMS and √c, through the fit's own delta method (WholeArmServo).
  o.max_iterations = 3;
  const WholeArmFit fit = fit_whole_arm(nominal, {off}, {"off"}, o);
  const double sigma = fit.residual_rms_rad * std::sqrt(fit.covariance_inflation);
  const auto near = [&](double reported, size_t i) {
    std::printf("[ info ] %s: reported / predicted %.4f\n", i_off.names[i].c_str(),
                reported / (sigma * i_off.deviation_per_rad[i]));
    EXPECT_NEAR(reported / (sigma * i_off.deviation_per_rad[i]), 1.0, 0.15)  // 0.92-1.03
        << i_off.names[i];
  };
  for (size_t j = 0; j < 3; ++j) {
    const WholeArmServo& sv = fit.servos[j];
    near(sv.torque_constant_stddev(), 6 * j);
    near(sv.resistance_stddev(), 6 * j + 1);
    near(sv.stddev[2], 6 * j + 2);  // J_a
    near(sv.static_stddev(), 6 * j + 4);
    near(sv.stddev[6], 6 * j + 5);  // b
  }
  near(fit.payload_mass_stddev_kg, 18);
  near(fit.payload_com_stddev_m[2], 21);
}

// `--criterion worst-deviation` keeps the candidate whose worst-informed parameter is best
// informed; the default, the largest ln det. The same draws either way.
TEST(ExcitationDesign, TheCriterionRanksTheSameDraws) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  ExcitationDesignOptions o = short_design(4.0, 3);
  o.torque_off = {{2.0, 2.3}};
  const ExcitationDesign d = design_excitation(robot, o);
  o.criterion = ExcitationDesignOptions::Criterion::kWorstDeviation;
  const ExcitationDesign w = design_excitation(robot, o);
  EXPECT_EQ(w.candidate_log_det, d.candidate_log_det);
  ASSERT_EQ(w.candidate_worst_deviation.size(), 3u);
  std::vector<std::pair<int, double>> ranks;  // fewer uninformed parameters first
  for (size_t c = 0; c < 3; ++c)
    ranks.emplace_back(w.candidate_uninformed[c], w.candidate_worst_deviation[c]);
  std::printf("[ info ] uninformed %d %d %d, worst %.3g %.3g %.3g per rad\n", ranks[0].first,
              ranks[1].first, ranks[2].first, ranks[0].second, ranks[1].second, ranks[2].second);
  EXPECT_EQ(w.chosen, std::min_element(ranks.begin(), ranks.end()) - ranks.begin());
  EXPECT_EQ(d.chosen, std::max_element(d.candidate_log_det.begin(), d.candidate_log_det.end()) -
                          d.candidate_log_det.begin());
  EXPECT_EQ(w.information.worst_relative_deviation_per_rad,
            w.candidate_worst_deviation[static_cast<size_t>(w.chosen)]);
  EXPECT_EQ(parse_criterion("worst-deviation"),
            ExcitationDesignOptions::Criterion::kWorstDeviation);
  EXPECT_THROW(parse_criterion("e-optimal"), InputError);
}

// `--given`: every candidate scored together with the logs already in hand. A torque-on design
// alone leaves β and b uninformed; given a log of the arm's fall, none is. The kept candidate's
// information is that of its simulated log together with the given one, each candidate's more
// than its own, and its simulated log is the design run on the robot file's arm.
TEST(ExcitationDesign, ScoresEachCandidateTogetherWithTheGivenLogs) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  ExcitationDesignOptions fall = short_design(4.0, 1);
  fall.torque_off = {{2.0, 2.3}};
  fall.seed = 7;
  const ExcitationDesign first = design_excitation(robot, fall);
  ExcitationDesignOptions o = short_design(4.0, 2);
  const ExcitationDesign alone = design_excitation(robot, o);
  o.given_logs = {first.simulated_log};
  o.given_sources = {"fall.csv"};
  const ExcitationDesign next = design_excitation(robot, o);
  EXPECT_GT(alone.information.uninformed_parameters, 0);
  EXPECT_EQ(next.information.uninformed_parameters, 0);
  ASSERT_EQ(next.candidate_log_det.size(), 2u);
  for (size_t c = 0; c < 2; ++c) {
    std::printf("[ info ] candidate %zu: ln det %.2f alone, %.2f with the fall\n", c + 1,
                alone.candidate_log_det[c], next.candidate_log_det[c]);
    EXPECT_GT(next.candidate_log_det[c], alone.candidate_log_det[c] + 1.0);
  }
  EXPECT_EQ(next.chosen,
            std::max_element(next.candidate_log_det.begin(), next.candidate_log_det.end()) -
                next.candidate_log_det.begin());
  // These two draws rank the other way round with the fall given (measured: −169.84 and −170.62
  // alone, −81.03 and −80.21 with it).
  EXPECT_NE(next.chosen, alone.chosen);
  WholeArmOptions wo;
  wo.ticks = WholeArmOptions::TickModel::kGoals;
  const WholeArmInformation together = whole_arm_information(
      robot, {first.simulated_log, next.simulated_log}, {"fall.csv", "next"}, wo);
  // The given log's information taken once and added (each log's initial positions its own)
  // is the two logs' together.
  EXPECT_NEAR(next.information.log_det, together.log_det, 1e-9 * std::abs(together.log_det));
  ASSERT_EQ(next.information.names, together.names);
  for (size_t i = 0; i < together.names.size(); ++i) {
    EXPECT_NEAR(next.information.deviation_per_rad[i], together.deviation_per_rad[i],
                1e-7 * together.deviation_per_rad[i])
        << together.names[i];
  }
  // The simulated log is the kept candidate's (the first of two alone, the second with the
  // fall): the design's goals, in whole ticks, over its duration.
  for (const ExcitationDesign* d : {&alone, &next}) {
    const plant::ServoLog& sim = d->simulated_log;
    ASSERT_EQ(sim.size(), d->time_s.size());
    EXPECT_NEAR(sim.time_s.back(), d->duration_s, 1e-9);
    for (size_t j = 0; j < 3; ++j) {
      const double tick = robot.servos[j].servo.rad_per_tick();
      for (size_t k = 0; k < sim.size(); k += 97)
        ASSERT_NEAR(sim.joints[j].goal_rad[k], d->goal_rad[j][k], 0.5 * tick + 1e-12) << k;
    }
  }
  EXPECT_NE(alone.goal_rad, next.goal_rad);
  // A given log without the arm's joints, or one a fit would refuse (too short), is refused
  // naming it, before any candidate is simulated.
  plant::ServoLog other = first.simulated_log;
  other.joint_names[2] = "wrist";
  plant::ServoLog brief = first.simulated_log;
  brief.time_s.resize(10);
  for (plant::JointChannels& ch : brief.joints) {
    for (std::vector<double>* v : {&ch.goal_rad, &ch.position_rad, &ch.velocity_rad_s, &ch.duty,
                                   &ch.supply_voltage_v, &ch.torque_enable})
      v->resize(std::min(v->size(), size_t{10}));
  }
  for (const auto& [log, says] :
       {std::pair{&other, "--given: the arm's joint 'elbow'"}, std::pair{&brief, "10 samples"}}) {
    o.given_logs = {*log};
    int simulated = 0;
    try {
      design_excitation(robot, o, [&](int, int, const WholeArmInformation&) { ++simulated; });
      ADD_FAILURE() << "accepted: " << says;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("fall.csv"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
    EXPECT_EQ(simulated, 0) << says;
  }
  o.given_sources.clear();
  EXPECT_THROW(design_excitation(robot, o), std::invalid_argument);
}

// `--coast base_yaw`: the base's torque alone off where its goal is fastest, inside the
// fades, apart from each other and from the arm's fall by kCoastGap_s, scored with them: the
// design's information then separates the base's back-EMF from its viscous friction, which
// torque on throughout cannot (one rank more).
TEST(ExcitationDesign, CoastsAJointWhereItsGoalIsFastest) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  ExcitationDesignOptions o = short_design(12.0, 1);
  const ExcitationDesign plain = design_excitation(robot, o);
  // `auto`: the joints gravity never loads, cool3's base yaw (and each joint once).
  o.coast_joints = {"auto"};
  EXPECT_EQ(resolve_coast_joints(robot, o.coast_joints), std::vector<std::string>{"base_yaw"});
  EXPECT_EQ(resolve_coast_joints(robot, {"elbow", "auto", "base_yaw"}),
            (std::vector<std::string>{"elbow", "base_yaw"}));
  EXPECT_EQ(resolve_coast_joints(plant::load_robot("arm6"), {"auto"}),
            std::vector<std::string>{"j1_yaw"});
  try {  // a planar arm in the vertical plane: every joint carries the arm
    resolve_coast_joints(plant::load_robot("planar2"), {"auto"});
    ADD_FAILURE() << "--coast auto accepted on planar2";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--coast"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("name the joints"), std::string::npos) << e.what();
  }
  o.coasts_per_joint = 3;
  o.coast_s = 0.4;
  o.torque_off = {{4.0, 4.2}};
  const ExcitationDesign d = design_excitation(robot, o);
  // As many as there is room for: 8 s leave room for fewer than 6.
  {
    ExcitationDesignOptions crowded = o;
    crowded.coast_joints = {"base_yaw"};
    crowded.duration_s = 8.0;
    crowded.coasts_per_joint = 6;
    EXPECT_LT(design_excitation(robot, crowded).coasts.size(), 6u);
  }
  ASSERT_EQ(d.coasts.size(), 3u);
  EXPECT_EQ(d.goal_rad, plain.goal_rad);  // the same draw: only its scoring differs
  // The fastest moment of the base's goal that the fades and the gaps allow is the first kept.
  const std::vector<double>& g = d.goal_rad[0];
  const auto speed = [&](double t) {
    const auto k = static_cast<size_t>(std::lround(t / d.sample_period_s));
    return std::abs(g[k + 1] - g[k - 1]) / (2.0 * d.sample_period_s);
  };
  double fastest = 0.0;
  for (size_t i = 0; i < d.coasts.size(); ++i) {
    const plant::TorqueOffInterval& c = d.coasts[i];
    EXPECT_EQ(c.joints, std::vector<std::string>{"base_yaw"});
    EXPECT_NEAR(c.end_s - c.start_s, 0.4, 1e-9);
    EXPECT_GE(c.start_s, o.ramp_s - 1e-9);
    EXPECT_LE(c.end_s, d.duration_s - o.ramp_s + 1e-9);
    EXPECT_TRUE(c.start_s >= 4.2 + kCoastGap_s - 1e-9 || c.end_s <= 4.0 - kCoastGap_s + 1e-9)
        << c.describe();
    if (i > 0) {
      EXPECT_GE(c.start_s, d.coasts[i - 1].end_s + kCoastGap_s - 1e-9);
    }
    fastest = std::max(fastest, speed(c.start_s));
  }
  double allowed = 0.0;  // the fastest start any single coast could have had
  for (double t = o.ramp_s; t <= d.duration_s - o.ramp_s - 0.4 + 1e-9; t += d.sample_period_s) {
    if (t < 4.2 + kCoastGap_s && 4.0 < t + 0.4 + kCoastGap_s) continue;
    allowed = std::max(allowed, speed(t));
  }
  std::printf("[ info ] coasts at %.3f, %.3f, %.3f s; fastest %.3f of %.3f rad/s\n",
              d.coasts[0].start_s, d.coasts[1].start_s, d.coasts[2].start_s, fastest, allowed);
  EXPECT_NEAR(fastest, allowed, 0.02 * allowed);
  // Torque on throughout but for the arm's short fall, and then with the base's coasts too.
  EXPECT_GE(d.information.rank, plain.information.rank + 1);
  EXPECT_GT(d.information.log_det, plain.information.log_det);
  // A joint the arm lacks is refused, naming the option.
  o.coast_joints = {"wrist"};
  try {
    design_excitation(robot, o);
    ADD_FAILURE() << "--coast wrist accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--coast"), std::string::npos) << e.what();
  }
}

// `smc excite`'s design: inside the joint limits and the servos' no-load speed, every joint on
// its own harmonics, the kept candidate the most informative, the same draw for the same seed.
TEST(ExcitationDesign, StaysWithinTheLimitsAndKeepsTheMostInformativeDraw) {
  const plant::RobotDescription robot = plant::load_robot("cool3");
  ExcitationDesignOptions o = short_design(4.0, 2);  // one 4 s period of 0.25 Hz
  o.torque_off = {{2.0, 2.3}};
  const ExcitationDesign d = design_excitation(robot, o);
  ASSERT_EQ(d.joints.size(), 3u);
  EXPECT_EQ(d.candidate_log_det.size(), 2u);
  EXPECT_EQ(d.information.log_det,
            *std::max_element(d.candidate_log_det.begin(), d.candidate_log_det.end()));
  std::set<long> harmonics;
  for (size_t j = 0; j < 3; ++j) {
    const plant::ArmJoint& jt = robot.arm.joints[j];
    for (double f : d.frequencies_hz[j])
      EXPECT_TRUE(harmonics.insert(std::lround(f / o.base_frequency_hz)).second) << f;
    const std::vector<double>& g = d.goal_rad[j];
    EXPECT_NEAR(g.front(), robot.home_rad[j], 1e-12);  // faded in and out at home
    EXPECT_NEAR(g.back(), robot.home_rad[j], 1e-9);
    const double speed = robot.servos[j].servo.supply_voltage_v /
                         robot.servos[j].servo.motor.torque_constant_nm_per_a;
    for (size_t k = 0; k < g.size(); ++k) {
      ASSERT_GE(g[k], jt.lower_rad);
      ASSERT_LE(g[k], jt.upper_rad);
      if (k > 0) {
        ASSERT_LE(std::abs(g[k] - g[k - 1]) / d.sample_period_s, 0.8 * speed + 1e-9);
      }
    }
  }
  const ExcitationDesign again = design_excitation(robot, o);
  EXPECT_EQ(again.goal_rad, d.goal_rad);
  // Bad options name the option.
  o.harmonics_per_joint = 0;
  try {
    design_excitation(robot, o);
    ADD_FAILURE() << "0 harmonics accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--harmonics"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace smc::identify
