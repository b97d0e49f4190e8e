// abnftsmc, adaptive backstepping NFTSM with TDE (SPEC §4 eqs. (6)–(9)): the law is
// abnftsmc_step in smc/control/abnftsmc.h; here are its gain table with the constraints of
// SPEC §4, AbnftsmcGains::validate, the Controller adapter and the registration.
#include "smc/control/abnftsmc.h"

#include <fmt/format.h>

#include <cmath>

#include "tde_common.h"

namespace smc::control {
namespace {

using DynamicGains = AbnftsmcGains<Eigen::Dynamic>;

// The gain table, in the order gain_info() lists it.
const std::vector<GainSpec>& gain_table() {
  static const std::vector<GainSpec> table = {
      {"lambda1", "rad^(1−γ1)", "Λ1, fast-terminal term of the surface (6)",
       GainConstraint::positive()},
      {"lambda2", "rad^(1−γ2)·s^γ2", "Λ2, derivative term of the surface (6)",
       GainConstraint::positive()},
      {"gamma1", "-", "γ1 > γ2", GainConstraint::greater_than_gain("gamma1", "gamma2")},
      {"gamma2", "-", "1 < γ2 < 2", GainConstraint::open_interval(1.0, 2.0, "gamma2")},
      {"k_r", "1/s²", "K_r, linear reaching gain (8)", GainConstraint::non_negative()},
      {"phi", "rad", "φ, boundary-layer half-width (8)", GainConstraint::positive()},
      {"rho", "1/s³", "ρ, adaptation rate (9)", GainConstraint::non_negative()},
      {"epsilon", "rad", "ε, adaptation dead zone (9)", GainConstraint::non_negative()},
      {"sigma", "1/s", "σ, leakage (9)", GainConstraint::non_negative()},
      {"k_min", "rad/s²", "K_min (9)", GainConstraint::non_negative()},
      {"k_max", "rad/s²", "K_max (9)", GainConstraint::at_least_gain("k_min")},
      {"m_bar", "kg·m²", "TDE inertia M̄ (7)", GainConstraint::positive()},
      accel_filter_gain(),
      tde_delay_gain(),
  };
  return table;
}

const GainSpec& spec(const std::string& name) {
  for (const GainSpec& g : gain_table()) {
    if (g.name == name) return g;
  }
  throw std::logic_error("abnftsmc: no gain '" + name + "' in its table");
}

// The per-joint fields of AbnftsmcGains by gain name, in the struct's order.
struct Field {
  const char* name;
  Vec<Eigen::Dynamic> DynamicGains::*member;
};
constexpr Field kFields[] = {
    {"lambda1", &DynamicGains::lambda1}, {"lambda2", &DynamicGains::lambda2},
    {"gamma1", &DynamicGains::gamma1},   {"gamma2", &DynamicGains::gamma2},
    {"k_r", &DynamicGains::k_r},         {"phi", &DynamicGains::phi},
    {"rho", &DynamicGains::rho},         {"epsilon", &DynamicGains::epsilon},
    {"sigma", &DynamicGains::sigma},     {"k_min", &DynamicGains::k_min},
    {"k_max", &DynamicGains::k_max},     {"m_bar", &DynamicGains::m_bar},
};

const Vec<Eigen::Dynamic>& field(const DynamicGains& g, const std::string& name) {
  for (const Field& f : kFields) {
    if (name == f.name) return g.*f.member;
  }
  throw std::logic_error("abnftsmc: no field '" + name + "'");
}

// The order the constraints are checked in, joint by joint: gamma2 before gamma1, whose
// constraint refers to it; the rest in the struct's order.
constexpr const char* kCheckOrder[] = {"gamma2", "gamma1",  "lambda1", "lambda2", "k_r",   "phi",
                                       "rho",    "epsilon", "sigma",   "k_min",   "k_max", "m_bar"};

class Abnftsmc final : public Controller {
 public:
  // gains: validated; period_s: L [s].
  Abnftsmc(DynamicGains gains, double period_s)
      : gains_(std::move(gains)),
        period_s_(period_s),
        alpha_(lowpass_alpha(gains_.accel_filter_hz, period_s)) {}
  std::string_view name() const override { return "abnftsmc"; }
  bool outputs_torque() const override { return true; }
  void reset(const JointVectord&, const JointVectord& qd) override { state_.reset(gains_, qd); }
  void step(const ControlInput& in, ControlOutput& out) noexcept override {
    size_output(static_cast<int>(in.q.size()), out);
    abnftsmc_step<Eigen::Dynamic>(gains_, period_s_, alpha_, in, state_, result_);
    out.torque_nm = result_.torque_nm;
    out.sliding = result_.sliding;
    out.switching_gain = result_.k_hat;
    out.expected_acceleration_rad_s2 =
        (result_.torque_nm - result_.n_hat).cwiseQuotient(gains_.m_bar);
  }

 private:
  DynamicGains gains_;
  double period_s_;  // L [s]
  double alpha_;     // q̈ low-pass smoothing factor
  AbnftsmcState<Eigen::Dynamic> state_;
  AbnftsmcOutput<Eigen::Dynamic> result_;
};

std::unique_ptr<Controller> make(const GainValues& g, const plant::RobotDescription& robot,
                                 double period_s) {
  DynamicGains a;
  a.accel_filter_hz = g.one_value("accel_filter_hz");  // checked first
  a.tde_delay_s = g.one_value("tde_delay_s");
  tde_delay_periods(a.tde_delay_s, period_s, "abnftsmc");
  for (const Field& f : kFields) a.*f.member = g.raw(f.name);
  try {
    a.validate();
  } catch (const GainError& e) {
    throw GainError(e.gain(), std::string("abnftsmc: ") + e.what());
  }
  a.tde_prediction = tde_prediction(robot, a.m_bar);
  return std::make_unique<Abnftsmc>(std::move(a), period_s);
}

GainSet defaults(const plant::RobotDescription& robot) {
  return {{"lambda1", {2.0}},
          {"lambda2", {0.05}},
          {"gamma1", {1.8}},
          {"gamma2", {1.5}},
          {"k_r", {200.0}},
          {"phi", {0.01}},
          {"rho", {5000.0}},
          {"epsilon", {0.002}},
          {"sigma", {1.0}},
          {"k_min", {20.0}},
          {"k_max", {40.0}},
          {"m_bar", default_m_bar(robot)},
          {"accel_filter_hz", {40.0}},
          {"tde_delay_s", {default_tde_delay_s(robot)}}};
}

}  // namespace

void validate_abnftsmc_gains(const DynamicGains& g) {
  const int n = g.dof();
  for (const Field& f : kFields) {
    const Vec<Eigen::Dynamic>& v = g.*f.member;
    if (v.size() != n) {
      throw GainError(
          f.name, fmt::format("{}: {} values, expected {} (one per joint)", f.name, v.size(), n));
    }
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(v[i])) {
        throw GainError(f.name, fmt::format("{}[{}] is not finite", f.name, i));
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    for (const char* name : kCheckOrder) {
      const GainConstraint& c = spec(name).constraint;
      const double value = field(g, name)[i];
      const double other = c.other_gain.empty() ? 0.0 : field(g, c.other_gain)[i];
      if (!c.holds(value, other)) {
        throw GainError(name, fmt::format("{}[{}] = {}, expected {}", name, i, value, c.text));
      }
    }
  }
  const GainConstraint& filter = spec("accel_filter_hz").constraint;
  if (!(filter.holds(g.accel_filter_hz, 0.0) && std::isfinite(g.accel_filter_hz))) {
    throw GainError("accel_filter_hz",
                    fmt::format("accel_filter_hz = {}, expected {} (0 = no filter)",
                                g.accel_filter_hz, filter.text));
  }
  const GainConstraint& delay = spec("tde_delay_s").constraint;
  if (!delay.holds(g.tde_delay_s, 0.0)) {
    throw GainError("tde_delay_s",
                    fmt::format("tde_delay_s = {}, expected {}", g.tde_delay_s, delay.text));
  }
}

ControllerRegistration abnftsmc_registration() {
  return {"abnftsmc", gain_table(), defaults, make};
}

}  // namespace smc::control
