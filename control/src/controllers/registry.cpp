#include "registry.h"
#include "smc/control/control_period.h"

#include <fmt/format.h>

#include <cassert>
#include <cmath>
#include <stdexcept>

namespace smc::control {

// ---------------------------------------------------------------- the table
namespace {

// A registration with its gain table in the public form, built once.
struct Entry {
  ControllerRegistration registration;
  std::vector<GainInfo> info;
};

std::vector<Entry> build_entries() {
  // The seven controllers, in the order controller_names() lists them. An eighth one is a
  // line here (docs/control.md, "Adding a controller").
  std::vector<ControllerRegistration> all = {
      kinematic_registration(), pd_gravity_registration(), computed_torque_registration(),
      smc_registration(),       tdc_registration(),        ntsm_tde_registration(),
      abnftsmc_registration(),
  };
  std::vector<Entry> entries;
  for (ControllerRegistration& r : all) {
    assert(r.default_gains != nullptr && r.make != nullptr);
    std::vector<GainInfo> info;
    for (const GainSpec& g : r.gains) {
      info.push_back({g.name, g.unit, g.meaning, g.constraint.text, g.one_value});
    }
    entries.push_back({std::move(r), std::move(info)});
  }
  return entries;
}

const std::vector<Entry>& entries() {
  static const std::vector<Entry> table = build_entries();
  return table;
}

const Entry& find_entry(const std::string& controller) {
  for (const Entry& e : entries()) {
    if (e.registration.name == controller) return e;
  }
  std::string names;
  for (const auto& n : controller_names()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown controller '" + controller + "' (one of: " + names + ")");
}

}  // namespace

// ---------------------------------------------------------------- constraints
bool GainConstraint::holds(double value, double other) const {
  switch (kind) {
    case Kind::kPositive:
      return value > 0.0;
    case Kind::kNonNegative:
      return value >= 0.0;
    case Kind::kOpenInterval:
      return value > lower && value < upper;
    case Kind::kClosedInterval:
      return value >= lower && value <= upper;
    case Kind::kGreaterThanGain:
      return value > other;
    case Kind::kAtLeastGain:
      return value >= other;
  }
  return false;
}

GainConstraint GainConstraint::positive() {
  return {Kind::kPositive, 0.0, 0.0, "", "> 0"};
}

GainConstraint GainConstraint::non_negative() {
  return {Kind::kNonNegative, 0.0, 0.0, "", ">= 0"};
}

GainConstraint GainConstraint::open_interval(double lower, double upper, const std::string& gain) {
  return {Kind::kOpenInterval, lower, upper, "", fmt::format("{} < {} < {}", lower, gain, upper)};
}

GainConstraint GainConstraint::closed_interval(double lower, double upper,
                                               const std::string& gain) {
  return {Kind::kClosedInterval, lower, upper, "",
          fmt::format("{} <= {} <= {}", lower, gain, upper)};
}

GainConstraint GainConstraint::greater_than_gain(const std::string& gain,
                                                 const std::string& other) {
  return {Kind::kGreaterThanGain, 0.0, 0.0, other, gain + " > " + other};
}

GainConstraint GainConstraint::at_least_gain(const std::string& other) {
  return {Kind::kAtLeastGain, 0.0, 0.0, other, ">= " + other};
}

// ---------------------------------------------------------------- reading gains
GainValues::GainValues(const ControllerRegistration& controller, const GainSet& given,
                       const GainSet& defaults, int n_joints)
    : controller_(controller), given_(given), defaults_(defaults), n_joints_(n_joints) {
  const std::string& c = controller.name;
  for (const auto& [name, values] : given) {
    if (!defaults.count(name)) {
      std::string known;
      for (const auto& [k, v] : defaults) known += (known.empty() ? "" : ", ") + k;
      throw GainError(name,
                      fmt::format("{}: unknown gain '{}' (gains of {}: {})", c, name, c, known));
    }
    if (values.size() != 1 && values.size() != static_cast<size_t>(n_joints)) {
      throw GainError(
          name, fmt::format("{}: gain '{}' has {} values, expected 1 or {} (one per joint)", c,
                            name, values.size(), n_joints));
    }
    for (size_t i = 0; i < values.size(); ++i) {
      if (!std::isfinite(values[i])) {
        throw GainError(name, fmt::format("{}: gain '{}'[{}] is not finite", c, name, i));
      }
    }
  }
}

const GainSpec& GainValues::spec(const std::string& name) const {
  for (const GainSpec& g : controller_.gains) {
    if (g.name == name) return g;
  }
  throw std::logic_error(controller_.name + ": no gain '" + name + "' in its table");
}

JointVectord GainValues::raw(const std::string& name) const {
  const auto it = given_.find(name);
  const std::vector<double>& v = it != given_.end() ? it->second : defaults_.at(name);
  JointVectord out(n_joints_);
  for (int i = 0; i < n_joints_; ++i) out[i] = v.size() == 1 ? v[0] : v[i];
  return out;
}

JointVectord GainValues::checked(const std::string& name) const {
  const GainSpec& g = spec(name);
  assert(!g.one_value);
  const JointVectord v = raw(name);
  const JointVectord other = g.constraint.other_gain.empty() ? JointVectord::Zero(n_joints_)
                                                             : raw(g.constraint.other_gain);
  for (int i = 0; i < n_joints_; ++i) {
    if (!g.constraint.holds(v[i], other[i])) {
      throw GainError(name, fmt::format("{}: {}[{}] = {}, expected {}", controller_.name, name, i,
                                        v[i], g.constraint.text));
    }
  }
  return v;
}

double GainValues::one_value(const std::string& name) const {
  const GainSpec& g = spec(name);
  assert(g.one_value);
  const JointVectord v = raw(name);
  for (int i = 1; i < n_joints_; ++i) {
    if (v[i] != v[0]) {
      throw GainError(name, fmt::format("{}: gain '{}' must be one value for all joints",
                                        controller_.name, name));
    }
  }
  const double other = g.constraint.other_gain.empty() ? 0.0 : raw(g.constraint.other_gain)[0];
  if (!g.constraint.holds(v[0], other)) {
    throw GainError(name, fmt::format("{}: {} = {}, expected {}", controller_.name, name, v[0],
                                      g.constraint.text));
  }
  return v[0];
}

void size_output(int n_joints, ControlOutput& out) noexcept {
  out.torque_nm.setZero(n_joints);
  out.expected_acceleration_rad_s2.setZero(n_joints);
  out.goal_rad.setZero(n_joints);
  out.sliding.setZero(n_joints);
  out.switching_gain.setZero(n_joints);
}

// ---------------------------------------------------------------- the public functions
const std::vector<std::string>& controller_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Entry& e : entries()) out.push_back(e.registration.name);
    return out;
  }();
  return names;
}

const std::vector<GainInfo>& gain_info(const std::string& controller) {
  return find_entry(controller).info;
}

GainSet default_gains(const std::string& controller, const plant::RobotDescription& robot) {
  return find_entry(controller).registration.default_gains(robot);
}

std::unique_ptr<Controller> make_controller(const std::string& name,
                                            const plant::RobotDescription& robot,
                                            const GainSet& gains, double control_period_s) {
  if (const std::string p = control_period_problem(control_period_s); !p.empty()) {
    throw std::invalid_argument("control period " + p);
  }
  const ControllerRegistration& r = find_entry(name).registration;
  const GainSet defaults = r.default_gains(robot);
  const GainValues values(r, gains, defaults, robot.arm.dof());
  return r.make(values, robot, control_period_s);
}

}  // namespace smc::control
