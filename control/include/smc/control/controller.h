// The controllers behind one interface, so that the closed-loop runner, the tuner and the
// deployment runtime treat them alike: the adaptive backstepping NFTSM with TDE (SPEC §4) and
// the baselines (kinematic, PD + gravity, computed torque, boundary-layer SMC, TDC, NTSM-TDE).
// docs/control.md gives each one's equations and gains.
#pragma once

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "smc/control/joint_vector.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/types.h"

namespace smc::control {

using plant::JointVectord;

// What a controller sees each control period, for N joints (fixed size N, or Eigen::Dynamic
// for the Controller interface: ControlInput). The free functions of the laws (abnftsmc_step)
// take the fixed-size form, the Controller interface the dynamic one.
template <int N>
struct ControlInputN {
  double time_s = 0.0;        // time of the period [s]
  Vec<N> q_d;                 // reference position [rad] (n)
  Vec<N> qd_d;                // reference velocity [rad/s] (n)
  Vec<N> qdd_d;               // reference acceleration [rad/s²] (n)
  Vec<N> q;                   // measured position [rad] (n), quantised, one bus latency old
  Vec<N> qd;                  // measured velocity [rad/s] (n), quantised, one bus latency old
  Vec<N> previous_torque_nm;  // torque the converter achieved last period [N·m] (n), for TDE
  // 1 where last period's torque was not achieved as asked (the converter clamped it to its
  // band or the effort limit, or the goal to a joint limit), else 0 (n; zero, or empty for the
  // dynamic size, when not set): for anti-windup.
  Vec<N> previous_saturated = zero_or_empty<N>();
};
using ControlInput = ControlInputN<Eigen::Dynamic>;

// What it returns (n each). Torque controllers fill torque_nm and expected_acceleration
// (for the dynamic converter); the kinematic controller fills goal_rad.
struct ControlOutput {
  JointVectord torque_nm;
  JointVectord expected_acceleration_rad_s2;
  JointVectord goal_rad;
  JointVectord sliding;         // sliding variable s where the law has one, else 0
  JointVectord switching_gain;  // K̂ (adaptive) or the fixed switching gain, else 0
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string_view name() const = 0;
  // true: torque_nm goes through a converter; false: goal_rad is sent as is.
  virtual bool outputs_torque() const = 0;
  // Clears the state (filters, adaptive gains) for a run starting at q, q̇.
  virtual void reset(const JointVectord& q, const JointVectord& qd) = 0;
  // One control period. Noexcept, allocation free.
  virtual void step(const ControlInput& in, ControlOutput& out) noexcept = 0;
};

// Gains by name, one value per joint (a file may give one value for all joints).
using GainSet = std::map<std::string, std::vector<double>>;

// A gain that violates its constraint; gain() names it so that a caller can point at the
// line of a gain file.
class GainError : public std::invalid_argument {
 public:
  GainError(std::string gain, const std::string& message)
      : std::invalid_argument(message), gain_(std::move(gain)) {}
  const std::string& gain() const { return gain_; }

 private:
  std::string gain_;
};

// Names of the controllers: kinematic, pd-gravity, computed-torque, smc, tdc, ntsm-tde,
// abnftsmc.
const std::vector<std::string>& controller_names();

// One gain of a controller (for --help, files and docs).
struct GainInfo {
  std::string name;        // as in gain files: "lambda1"
  std::string unit;        // "rad/s²", "-" for a pure number
  std::string meaning;     // one line
  std::string constraint;  // what make_controller checks, as its messages print it: "> 0"
  bool one_value = false;  // true: one value for all joints (accel_filter_hz)
};
// The gains of a controller in the order docs and help list them; throws
// std::invalid_argument for an unknown controller.
const std::vector<GainInfo>& gain_info(const std::string& controller);

// Documented default gains of a controller for a robot (docs/control.md gives the rules:
// the TDE inertia M̄ from the robot's mass matrix at home, the rest fixed numbers).
GainSet default_gains(const std::string& controller, const plant::RobotDescription& robot);

// Builds a controller. `robot` is the *nominal* model (the model-based baselines use its
// dynamics; the simulated plant may differ). Missing gains take their defaults; unknown gains,
// wrong joint counts and violated constraints (SPEC §4) throw std::invalid_argument naming
// the gain, joint and constraint.
std::unique_ptr<Controller> make_controller(const std::string& name,
                                            const plant::RobotDescription& robot,
                                            const GainSet& gains, double control_period_s);

}  // namespace smc::control
