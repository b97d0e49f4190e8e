// The controller registry (private to the control library): each controller lives in its own
// file, control/src/controllers/NAME.cpp, and describes itself there in one
// ControllerRegistration — its name, its gain table (name, unit, meaning, constraint), its
// default-gains rule and its factory. registry.cpp lists the registrations in one explicit
// table (no self-registering statics, which a static library's linker may drop) and implements
// controller_names(), gain_info(), default_gains() and make_controller() over it.
// docs/control.md "Adding a controller" walks through an eighth one.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "smc/control/controller.h"
#include "smc/plant/robot_description.h"

namespace smc::control {

// The constraint of one gain, checked per joint (once for a one-value gain) and printed as
// `text` after "expected" in the refusal: "tdc: kd[0] = -1, expected >= 0". SPEC §4 gives
// the abnftsmc ones.
struct GainConstraint {
  enum class Kind {
    kPositive,         // x > 0
    kNonNegative,      // x >= 0
    kOpenInterval,     // lower < x < upper
    kClosedInterval,   // lower <= x <= upper
    kGreaterThanGain,  // x > other_gain (same joint)
    kAtLeastGain,      // x >= other_gain (same joint)
  };
  Kind kind = Kind::kNonNegative;
  double lower = 0.0;      // kOpenInterval only
  double upper = 0.0;      // kOpenInterval only
  std::string other_gain;  // kGreaterThanGain, kAtLeastGain: the gain compared with
  std::string text;        // the condition as messages, gain_info() and docs print it

  // Whether `value` satisfies the constraint; `other` is other_gain's value at the same joint
  // (ignored by the kinds without one). NaN never does.
  bool holds(double value, double other) const;

  static GainConstraint positive();                                // "> 0"
  static GainConstraint non_negative();                            // ">= 0"
  static GainConstraint open_interval(double lower, double upper,  // "1 < gamma < 2"
                                      const std::string& gain);
  static GainConstraint closed_interval(double lower, double upper,  // "0 <= d <= 0.05"
                                        const std::string& gain);
  static GainConstraint greater_than_gain(const std::string& gain,  // "gamma1 > gamma2"
                                          const std::string& other);
  static GainConstraint at_least_gain(const std::string& other);  // ">= k_min"
};

// One row of a controller's gain table.
struct GainSpec {
  std::string name;           // as in gain files
  std::string unit;           // "-" for a pure number
  std::string meaning;        // one line, for gain_info() and docs
  GainConstraint constraint;  // checked when the factory reads the gain
  bool one_value = false;     // one value for all joints (read with GainValues::one_value)
};

struct ControllerRegistration;

// The gains a factory reads: those given on top of the defaults, a single value applying to
// every joint. A factory reads each gain once, in the order it wants them checked: the first
// violated constraint is the one the refusal names.
class GainValues {
 public:
  // Throws GainError for a gain not in the defaults, a count other than 1 or n_joints, or a
  // non-finite value, in the order of `given`.
  GainValues(const ControllerRegistration& controller, const GainSet& given,
             const GainSet& defaults, int n_joints);

  // The values (n_joints), unchecked against the constraint (for a law that checks its gains
  // itself, such as AbnftsmcGains::validate).
  JointVectord raw(const std::string& name) const;
  // The values (n_joints) after checking the table's constraint on every joint; throws
  // GainError "{controller}: {name}[{joint}] = {value}, expected {constraint}".
  JointVectord checked(const std::string& name) const;
  // The one value of a one-value gain after checking its constraint; throws GainError
  // "{controller}: gain '{name}' must be one value for all joints" or
  // "{controller}: {name} = {value}, expected {constraint}".
  double one_value(const std::string& name) const;

 private:
  const GainSpec& spec(const std::string& name) const;

  const ControllerRegistration& controller_;
  const GainSet& given_;
  const GainSet& defaults_;
  int n_joints_;
};

// Everything the registry knows of one controller.
struct ControllerRegistration {
  std::string name;             // as on the command line and in gain files
  std::vector<GainSpec> gains;  // the gain table, in the order gain_info() lists it
  // The documented default gains for a robot (docs/control.md gives the rules); its keys are
  // exactly the names in `gains`.
  GainSet (*default_gains)(const plant::RobotDescription& robot) = nullptr;
  // Builds the controller. `robot` is the nominal model, `control_period_s` is checked
  // (0 < L <= 0.1 s) and the gains' names, counts and finiteness are.
  std::unique_ptr<Controller> (*make)(const GainValues& gains, const plant::RobotDescription& robot,
                                      double control_period_s) = nullptr;
};

// The registrations, one function per controller file, listed in registry.cpp.
ControllerRegistration kinematic_registration();        // kinematic.cpp
ControllerRegistration pd_gravity_registration();       // pd_gravity.cpp
ControllerRegistration computed_torque_registration();  // computed_torque.cpp
ControllerRegistration smc_registration();              // smc.cpp
ControllerRegistration tdc_registration();              // tdc.cpp
ControllerRegistration ntsm_tde_registration();         // ntsm_tde.cpp
ControllerRegistration abnftsmc_registration();         // abnftsmc.cpp

// For the controllers' step functions: sizes every field of `out` to n joints and zeroes it
// (allocation free: joint vectors have a fixed maximum size).
void size_output(int n_joints, ControlOutput& out) noexcept;

}  // namespace smc::control
