// pd-gravity: τ = −K_p e − K_d ė + G(q) on the nominal model.
#include "registry.h"
#include "smc/plant/dynamics.h"

namespace smc::control {
namespace {

class PdGravity final : public Controller {
 public:
  // kp [N·m/rad] (n), kd [N·m·s/rad] (n).
  PdGravity(plant::ArmModel arm, JointVectord kp, JointVectord kd)
      : arm_(std::move(arm)), kp_(std::move(kp)), kd_(std::move(kd)) {}
  std::string_view name() const override { return "pd-gravity"; }
  bool outputs_torque() const override { return true; }
  void reset(const JointVectord&, const JointVectord&) override {}
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    size_output(arm_.dof(), out);
    const JointVectord e = in.q - in.q_d, ed = in.qd - in.qd_d;
    out.torque_nm =
        -kp_.cwiseProduct(e) - kd_.cwiseProduct(ed) + plant::gravity_torque<double>(arm_, in.q);
    out.expected_acceleration_rad_s2 = in.qdd_d;
  }

 private:
  plant::ArmModel arm_;
  JointVectord kp_, kd_;
};

}  // namespace

ControllerRegistration pd_gravity_registration() {
  return {"pd-gravity",
          {{"kp", "N·m/rad", "proportional gain", GainConstraint::non_negative()},
           {"kd", "N·m·s/rad", "derivative gain", GainConstraint::non_negative()}},
          [](const plant::RobotDescription&) {
            return GainSet{{"kp", {20.0}}, {"kd", {0.6}}};
          },
          [](const GainValues& g, const plant::RobotDescription& robot,
             double) -> std::unique_ptr<Controller> {
            // kd is checked before kp (the order refusals have always named them in).
            JointVectord kd = g.checked("kd");
            JointVectord kp = g.checked("kp");
            return std::make_unique<PdGravity>(robot.arm_with_payload(), std::move(kp),
                                               std::move(kd));
          }};
}

}  // namespace smc::control
