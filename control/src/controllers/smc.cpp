// smc, boundary-layer sliding-mode control on the nominal model:
//   s = ė + λ e;  τ = M(q) (q̈_d − λ ė − K sat(s/φ)) + C(q, q̇) q̇ + G(q)
#include "registry.h"
#include "smc/control/abnftsmc.h"
#include "smc/plant/dynamics.h"

namespace smc::control {
namespace {

class BoundarySmc final : public Controller {
 public:
  // lambda [1/s] (n), k [rad/s²] (n), phi [rad/s] (n).
  BoundarySmc(plant::ArmModel arm, JointVectord lambda, JointVectord k, JointVectord phi)
      : arm_(std::move(arm)), lambda_(std::move(lambda)), k_(std::move(k)), phi_(std::move(phi)) {}
  std::string_view name() const override { return "smc"; }
  bool outputs_torque() const override { return true; }
  void reset(const JointVectord&, const JointVectord&) override {}
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    const int n = arm_.dof();
    size_output(n, out);
    JointVectord v(n);
    for (int i = 0; i < n; ++i) {
      const double e = in.q[i] - in.q_d[i], ed = in.qd[i] - in.qd_d[i];
      const double s = ed + lambda_[i] * e;
      v[i] = in.qdd_d[i] - lambda_[i] * ed - k_[i] * sat(s / phi_[i]);
      out.sliding[i] = s;
      out.switching_gain[i] = k_[i];
    }
    out.torque_nm = plant::inverse_dynamics<double>(arm_, in.q, in.qd, v);
    out.expected_acceleration_rad_s2 = v;
  }

 private:
  plant::ArmModel arm_;
  JointVectord lambda_, k_, phi_;
};

}  // namespace

ControllerRegistration smc_registration() {
  return {"smc",
          {{"lambda", "1/s", "surface slope, s = ė + λe", GainConstraint::positive()},
           {"k", "rad/s²", "switching gain", GainConstraint::non_negative()},
           {"phi", "rad/s", "boundary-layer half-width", GainConstraint::positive()}},
          [](const plant::RobotDescription&) {
            return GainSet{{"lambda", {20.0}}, {"k", {20.0}}, {"phi", {0.5}}};
          },
          [](const GainValues& g, const plant::RobotDescription& robot,
             double) -> std::unique_ptr<Controller> {
            // phi, k, lambda: the order refusals have always named them in.
            JointVectord phi = g.checked("phi");
            JointVectord k = g.checked("k");
            JointVectord lambda = g.checked("lambda");
            return std::make_unique<BoundarySmc>(robot.arm_with_payload(), std::move(lambda),
                                                 std::move(k), std::move(phi));
          }};
}

}  // namespace smc::control
