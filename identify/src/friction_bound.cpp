// SPEC eq. (2): the friction residual along the logs and its envelope.
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "rollout.h"

namespace smc::identify {

using detail::firmware_model;

FrictionBound friction_bound(const ServoFitResult& fit, const std::vector<FitLog>& logs,
                             const ServoFitOptions& o, double coverage) {
  if (fit.model == ServoModelKind::kTransferFunction) {
    throw std::invalid_argument("friction_bound: needs a physical model");
  }
  if (!(coverage > 0.0 && coverage < 1.0))
    throw std::invalid_argument("friction_bound: coverage in (0, 1)");
  const double kt = fit.parameter("torque_constant_nm_per_a").value;
  const double r = fit.parameter("resistance_ohm").value;
  const double ja = fit.parameter("armature_kg_m2").value;
  const double offset = fit.parameter("position_offset_rad").value;
  // Samples (|q|, q̇², |τ_f|).
  std::vector<std::array<double, 3>> pts;
  for (const FitLog& log : logs) {
    const plant::ServoModel servo = firmware_model(log, o);
    const double ml = log.load_mass_kg * log.load_length_m;
    const double inertia = ml * log.load_length_m + log.load_inertia_kg_m2 + ja;
    const double h = log.period_s;
    plant::MotorParams<double> motor;
    motor.torque_constant_nm_per_a = kt;
    motor.resistance_ohm = r;
    for (size_t k = 2; k + 2 < log.position_rad.size(); ++k) {
      const auto& q = log.position_rad;
      // Central differences over ±2 samples (smoother than ±1 on tick-quantised positions).
      const double qd = (q[k + 2] - q[k - 2]) / (4 * h);
      const double qdd = (q[k + 2] - 2 * q[k] + q[k - 2]) / (4 * h * h);
      double tau_m = 0.0;
      if (log.torque_on[k] > 0.5) {
        plant::FirmwareState<double> fw;
        const double duty =
            plant::firmware_duty<double>(servo, fw, log.goal_rad[k], q[k], o.quantize);
        tau_m = plant::motor_torque_nm<double>(motor, duty, log.supply_v[k], qd);
      }
      double load = inertia * qdd + ml * o.gravity_m_s2 * std::sin(q[k] - offset);
      if (log.arm_load) {
        const ArmLoad& a = *log.arm_load;
        plant::JointVectord qa(static_cast<int>(a.positions[k].size()));
        for (size_t i = 0; i < a.positions[k].size(); ++i)
          qa[static_cast<int>(i)] = a.positions[k][i];
        qa[a.joint] -= offset;
        load = (plant::mass_matrix<double>(*a.arm, qa)(a.joint, a.joint) + ja) * qdd +
               plant::gravity_torque<double>(*a.arm, qa)[a.joint];
      }
      const double tau_f = tau_m - load;
      pts.push_back({std::abs(q[k]), qd * qd, std::abs(tau_f)});
    }
  }
  FrictionBound best;
  best.coverage_target = coverage;
  best.samples = pts.size();
  if (pts.empty()) return best;
  // For each shape (v1, v2) on a log grid, v0 is the coverage quantile of |τ_f| − v1|q| − v2 q̇²;
  // keep the shape whose bound has the least mean over the samples.
  double best_mean = 1e300;
  std::vector<double> slack(pts.size());
  const size_t index =
      std::min(pts.size() - 1,
               static_cast<size_t>(std::ceil(coverage * static_cast<double>(pts.size()))) - 1);
  for (int a = -1; a <= 12; ++a) {
    const double v1 = a < 0 ? 0.0 : 1e-4 * std::pow(2.0, a);
    for (int b = -1; b <= 14; ++b) {
      const double v2 = b < 0 ? 0.0 : 1e-5 * std::pow(2.0, b);
      for (size_t i = 0; i < pts.size(); ++i)
        slack[i] = pts[i][2] - v1 * pts[i][0] - v2 * pts[i][1];
      std::nth_element(slack.begin(), slack.begin() + static_cast<long>(index), slack.end());
      const double v0 = std::max(0.0, slack[index]);
      double mean = 0.0;
      for (const auto& p : pts) mean += v0 + v1 * p[0] + v2 * p[1];
      mean /= static_cast<double>(pts.size());
      if (mean < best_mean) {
        best_mean = mean;
        best.v0_nm = v0;
        best.v1_nm_per_rad = v1;
        best.v2_nm_s2_per_rad2 = v2;
      }
    }
  }
  size_t covered = 0;
  for (const auto& p : pts) {
    covered +=
        p[2] <= best.v0_nm + best.v1_nm_per_rad * p[0] + best.v2_nm_s2_per_rad2 * p[1] + 1e-15;
  }
  best.coverage_achieved = static_cast<double>(covered) / static_cast<double>(pts.size());
  return best;
}

}  // namespace smc::identify
