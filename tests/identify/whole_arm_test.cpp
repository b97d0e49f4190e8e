// The whole-arm fit (smc/identify/whole_arm.h) against known truth: logs of the Bullet plant
// (quantised, 2 ms late, 0.5 mrad of noise, as a real arm's) made with servo values and a
// payload that the robot file does not state (k_t +8%, R −5%, friction ×1.3, armature ×1.2,
// payload 0.26 kg instead of 0.2 kg, its centre of mass moved by 1.8 cm); held out: steps.
// The fit starts from the robot file's values. It takes about 2.5 minutes in Release on this
// machine, so it runs only with SMC_LONG_TESTS=1 (not in CI; issue 16 is not finished: the fit
// is to become fast enough for the suite).
#include "smc/identify/whole_arm.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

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

plant::ServoLog record(const plant::RobotDescription& truth, const std::string& kind,
                       std::vector<double> frequencies, unsigned seed, double duration_s,
                       std::vector<std::pair<double, double>> torque_off = {}) {
  plant::PlantOptions po;
  po.bus_latency_s = 0.002;
  po.position_noise_rad = 0.0005;
  po.seed = seed;
  const plant::PlantModel model(truth, po);
  plant::ExcitationSpec spec;
  spec.kind = kind;
  spec.center_rad = truth.home_rad;
  spec.amplitude_rad = plant::excitation_amplitudes(truth.arm, 0.45, {});
  spec.frequencies_hz = std::move(frequencies);
  spec.hold_s = 0.8;
  spec.duration_s = duration_s;
  plant::OpenLoopOptions oo;
  oo.torque_off_s = std::move(torque_off);
  return plant::record_open_loop(model, *plant::make_excitation(spec), oo);
}

double relative(double got, double want) {
  return std::abs(got / want - 1.0);
}

TEST(WholeArm, RecoversTheTorqueConstantsAndPredictsHeldOutStepsOfAKnownPlant) {
  if (!std::getenv("SMC_LONG_TESTS")) GTEST_SKIP() << "a long run: set SMC_LONG_TESTS=1";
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
  // The targets that the fit reaches: every k_t within 2% (measured 0.02-0.8%) and the
  // held-out steps within 3 mrad RMS on every joint (measured 1.56-1.66; the one-joint fits:
  // 5 to 71 mrad). Not reached yet, so not asserted (issue 16): the payload within 2%
  // (measured +4.1%, 0.2706 kg; the file said 0.2) and R within 2% (measured −1.6 to −2.6%).
  for (size_t j = 0; j < fit.servos.size(); ++j) {
    EXPECT_LT(relative(fit.servos[j].torque_constant_nm_per_a(),
                       truth.servos[j].servo.motor.torque_constant_nm_per_a),
              0.02)
        << fit.servos[j].joint;
    EXPECT_LT(held[j], 0.003) << fit.servos[j].joint;
  }
}

}  // namespace
}  // namespace smc::identify
