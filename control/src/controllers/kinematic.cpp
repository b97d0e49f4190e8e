// kinematic: q_cmd = q_d, what the servo does alone. No gains.
#include "registry.h"

namespace smc::control {
namespace {

class Kinematic final : public Controller {
 public:
  std::string_view name() const override { return "kinematic"; }
  bool outputs_torque() const override { return false; }
  void reset(const JointVectord&, const JointVectord&) override {}
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    size_output(static_cast<int>(in.q.size()), out);
    out.goal_rad = in.q_d;
  }
};

}  // namespace

ControllerRegistration kinematic_registration() {
  return {"kinematic",
          {},
          [](const plant::RobotDescription&) { return GainSet{}; },
          [](const GainValues&, const plant::RobotDescription&,
             double) -> std::unique_ptr<Controller> { return std::make_unique<Kinematic>(); }};
}

}  // namespace smc::control
