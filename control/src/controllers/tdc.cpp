// tdc, time-delay control (Youcef-Toumi & Ito 1990): τ = M̄ (q̈_d − K_d ė − K_p e) + N̂, with N̂
// the time-delay estimate of SPEC §4 eq. (7).
#include "tde_common.h"

namespace smc::control {
namespace {

class Tdc final : public TdeController {
 public:
  // kp [1/s²] (n), kd [1/s] (n), m_bar [kg·m²] (n), filter_hz [Hz], delay_s [s],
  // period_s [s].
  Tdc(JointVectord kp, JointVectord kd, JointVectord m_bar, double filter_hz, double delay_s,
      double period_s, const plant::RobotDescription& robot)
      : TdeController(std::move(m_bar), filter_hz, delay_s, period_s, robot),
        kp_(std::move(kp)),
        kd_(std::move(kd)) {}
  std::string_view name() const override { return "tdc"; }
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    const JointVectord n_hat = estimate(in, out);
    const JointVectord u =
        in.qdd_d - kd_.cwiseProduct(in.qd - in.qd_d) - kp_.cwiseProduct(in.q - in.q_d);
    out.torque_nm = m_bar_.cwiseProduct(u) + n_hat;
    out.expected_acceleration_rad_s2 = u;
  }

 private:
  JointVectord kp_, kd_;
};

}  // namespace

ControllerRegistration tdc_registration() {
  return {"tdc",
          {{"kp", "1/s²", "proportional gain", GainConstraint::non_negative()},
           {"kd", "1/s", "derivative gain", GainConstraint::non_negative()},
           {"m_bar", "kg·m²", "TDE inertia M̄", GainConstraint::positive()},
           accel_filter_gain(),
           tde_delay_gain()},
          [](const plant::RobotDescription& robot) {
            return GainSet{{"kp", {400.0}},
                           {"kd", {40.0}},
                           {"m_bar", default_m_bar(robot)},
                           {"accel_filter_hz", {40.0}},
                           {"tde_delay_s", {default_tde_delay_s(robot)}}};
          },
          [](const GainValues& g, const plant::RobotDescription& robot,
             double period_s) -> std::unique_ptr<Controller> {
            // accel_filter_hz, m_bar, kd, kp: the order refusals have always named them in.
            const double filter_hz = g.one_value("accel_filter_hz");
            const double delay_s = g.one_value("tde_delay_s");
            tde_delay_periods(delay_s, period_s, "tdc");
            JointVectord m_bar = g.checked("m_bar");
            JointVectord kd = g.checked("kd");
            JointVectord kp = g.checked("kp");
            return std::make_unique<Tdc>(std::move(kp), std::move(kd), std::move(m_bar), filter_hz,
                                         delay_s, period_s, robot);
          }};
}

}  // namespace smc::control
