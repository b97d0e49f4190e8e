// ntsm-tde, nonsingular terminal sliding mode with TDE (Jin et al. 2009):
//   s = e + β sig(ė)^γ;  τ = M̄ (q̈_d − (βγ)⁻¹ sig(ė)^(2−γ) − K sat(s/φ)) + N̂
// with N̂ the time-delay estimate of SPEC §4 eq. (7).
#include <cmath>

#include "smc/control/abnftsmc.h"
#include "tde_common.h"

namespace smc::control {
namespace {

double sign(double x) {
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

class NtsmTde final : public TdeController {
 public:
  // beta [rad^(1−γ)·s^γ] (n), gamma (n), k [rad/s²] (n), phi [rad] (n), m_bar [kg·m²] (n),
  // filter_hz [Hz], delay_s [s], period_s [s].
  NtsmTde(JointVectord beta, JointVectord gamma, JointVectord k, JointVectord phi,
          JointVectord m_bar, double filter_hz, double delay_s, double period_s,
          const plant::RobotDescription& robot)
      : TdeController(std::move(m_bar), filter_hz, delay_s, period_s, robot),
        beta_(std::move(beta)),
        gamma_(std::move(gamma)),
        k_(std::move(k)),
        phi_(std::move(phi)) {}
  std::string_view name() const override { return "ntsm-tde"; }
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    const JointVectord n_hat = estimate(in, out);
    for (int i = 0; i < static_cast<int>(in.q.size()); ++i) {
      const double e = in.q[i] - in.q_d[i], ed = in.qd[i] - in.qd_d[i];
      const double a = std::abs(ed);
      const double ed_pow = a > 0.0 ? std::pow(a, gamma_[i]) : 0.0;  // |ė|^γ
      const double s = e + beta_[i] * sign(ed) * ed_pow;
      const double ed_term = ed_pow > 0.0 ? sign(ed) * a * a / ed_pow : 0.0;  // sig(ė)^(2−γ)
      const double u = in.qdd_d[i] - ed_term / (beta_[i] * gamma_[i]) - k_[i] * sat(s / phi_[i]);
      out.torque_nm[i] = m_bar_[i] * u + n_hat[i];
      out.expected_acceleration_rad_s2[i] = u;
      out.sliding[i] = s;
      out.switching_gain[i] = k_[i];
    }
  }

 private:
  JointVectord beta_, gamma_, k_, phi_;
};

}  // namespace

ControllerRegistration ntsm_tde_registration() {
  return {
      "ntsm-tde",
      {{"beta", "rad^(1−γ)·s^γ", "surface gain, s = e + β sig(ė)^γ", GainConstraint::positive()},
       {"gamma", "-", "terminal exponent, 1 < γ < 2",
        GainConstraint::open_interval(1.0, 2.0, "gamma")},
       {"k", "rad/s²", "switching gain", GainConstraint::non_negative()},
       {"phi", "rad", "boundary-layer half-width", GainConstraint::positive()},
       {"m_bar", "kg·m²", "TDE inertia M̄", GainConstraint::positive()},
       accel_filter_gain(),
       tde_delay_gain()},
      [](const plant::RobotDescription& robot) {
        return GainSet{{"beta", {0.05}},
                       {"gamma", {1.5}},
                       {"k", {20.0}},
                       {"phi", {0.01}},
                       {"m_bar", default_m_bar(robot)},
                       {"accel_filter_hz", {40.0}},
                       {"tde_delay_s", {default_tde_delay_s(robot)}}};
      },
      [](const GainValues& g, const plant::RobotDescription& robot,
         double period_s) -> std::unique_ptr<Controller> {
        // accel_filter_hz, gamma, m_bar, phi, k, beta: the order refusals have always
        // named them in.
        const double filter_hz = g.one_value("accel_filter_hz");
        const double delay_s = g.one_value("tde_delay_s");
        tde_delay_periods(delay_s, period_s, "ntsm-tde");
        JointVectord gamma = g.checked("gamma");
        JointVectord m_bar = g.checked("m_bar");
        JointVectord phi = g.checked("phi");
        JointVectord k = g.checked("k");
        JointVectord beta = g.checked("beta");
        return std::make_unique<NtsmTde>(std::move(beta), std::move(gamma), std::move(k),
                                         std::move(phi), std::move(m_bar), filter_hz, delay_s,
                                         period_s, robot);
      }};
}

}  // namespace smc::control
