// computed-torque: τ = M(q) (q̈_d − K_p e − K_d ė) + C(q, q̇) q̇ + G(q) on the nominal model.
#include "registry.h"
#include "smc/plant/dynamics.h"

namespace smc::control {
namespace {

class ComputedTorque final : public Controller {
 public:
  // kp [1/s²] (n), kd [1/s] (n).
  ComputedTorque(plant::ArmModel arm, JointVectord kp, JointVectord kd)
      : arm_(std::move(arm)), kp_(std::move(kp)), kd_(std::move(kd)) {}
  std::string_view name() const override { return "computed-torque"; }
  bool outputs_torque() const override { return true; }
  void reset(const JointVectord&, const JointVectord&) override {}
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    size_output(arm_.dof(), out);
    const JointVectord e = in.q - in.q_d, ed = in.qd - in.qd_d;
    const JointVectord v = in.qdd_d - kp_.cwiseProduct(e) - kd_.cwiseProduct(ed);
    out.torque_nm = plant::inverse_dynamics<double>(arm_, in.q, in.qd, v);
    out.expected_acceleration_rad_s2 = v;
  }

 private:
  plant::ArmModel arm_;
  JointVectord kp_, kd_;
};

}  // namespace

ControllerRegistration computed_torque_registration() {
  return {"computed-torque",
          {{"kp", "1/s²", "proportional gain (ω_n²)", GainConstraint::non_negative()},
           {"kd", "1/s", "derivative gain (2ζω_n)", GainConstraint::non_negative()}},
          [](const plant::RobotDescription&) {
            return GainSet{{"kp", {400.0}}, {"kd", {40.0}}};
          },
          [](const GainValues& g, const plant::RobotDescription& robot,
             double) -> std::unique_ptr<Controller> {
            // kd is checked before kp (the order refusals have always named them in).
            JointVectord kd = g.checked("kd");
            JointVectord kp = g.checked("kp");
            return std::make_unique<ComputedTorque>(robot.arm_with_payload(), std::move(kp),
                                                    std::move(kd));
          }};
}

}  // namespace smc::control
