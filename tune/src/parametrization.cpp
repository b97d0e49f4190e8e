#include "smc/tune/parametrization.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace smc::tune {

Parametrization::Parametrization(const std::string& controller,
                                 const plant::RobotDescription& robot, double assumed_latency_s)
    : controller_(controller), defaults_(control::default_gains(controller, robot)) {
  if (defaults_.count("tde_delay_s")) {
    defaults_["tde_delay_s"] = {control::tde_delay_rule_s(robot, assumed_latency_s)};
  }
  if (controller == "abnftsmc") {
    coords_ = {{"lambda1", 0.1, 20.0, true},         {"lambda2", 0.005, 0.5, true},
               {"gamma2", 1.1, 1.9, false},          {"gamma1_minus_gamma2", 0.05, 1.0, true},
               {"k_r", 10.0, 3000.0, true},          {"phi", 0.001, 0.1, true},
               {"k_min", 1.0, 60.0, true},           {"k_span", 1.0, 100.0, true},
               {"rho", 100.0, 50000.0, true},        {"epsilon", 0.0002, 0.02, true},
               {"sigma", 0.05, 20.0, true},          {"m_bar_scale", 0.3, 6.0, true},
               {"accel_filter_hz", 5.0, 150.0, true}};
  } else if (controller == "ntsm-tde") {
    coords_ = {{"beta", 0.005, 0.5, true},      {"gamma", 1.1, 1.9, false},
               {"k", 1.0, 100.0, true},         {"phi", 0.001, 0.1, true},
               {"m_bar_scale", 0.3, 6.0, true}, {"accel_filter_hz", 5.0, 150.0, true}};
  } else if (controller == "tdc") {
    coords_ = {{"kp", 50.0, 5000.0, true},
               {"kd", 5.0, 200.0, true},
               {"m_bar_scale", 0.3, 6.0, true},
               {"accel_filter_hz", 5.0, 150.0, true}};
  } else if (controller == "smc") {
    coords_ = {{"lambda", 2.0, 100.0, true}, {"k", 1.0, 200.0, true}, {"phi", 0.05, 5.0, true}};
  } else if (controller == "pd-gravity") {
    coords_ = {{"kp", 1.0, 200.0, true}, {"kd", 0.01, 5.0, true}};
  } else if (controller == "computed-torque") {
    coords_ = {{"kp", 50.0, 5000.0, true}, {"kd", 5.0, 200.0, true}};
  } else {
    throw std::invalid_argument("controller '" + controller + "' has no gains to tune");
  }
}

namespace {
double from_unit(const TunedGain& g, double u) {
  u = std::clamp(u, 0.0, 1.0);
  if (g.log_scale) return std::exp(std::log(g.lower) + u * (std::log(g.upper) - std::log(g.lower)));
  return g.lower + u * (g.upper - g.lower);
}
double to_unit(const TunedGain& g, double v) {
  v = std::clamp(v, g.lower, g.upper);
  if (g.log_scale)
    return (std::log(v) - std::log(g.lower)) / (std::log(g.upper) - std::log(g.lower));
  return (v - g.lower) / (g.upper - g.lower);
}
}  // namespace

control::GainSet Parametrization::gains(const std::vector<double>& unit) const {
  if (unit.size() != coords_.size())
    throw std::invalid_argument("Parametrization::gains: wrong dimension");
  control::GainSet g = defaults_;
  double gamma2 = 0.0, gamma_excess = 0.0, k_min = 0.0, k_span = 0.0;
  for (size_t i = 0; i < coords_.size(); ++i) {
    const double v = from_unit(coords_[i], unit[i]);
    const std::string& name = coords_[i].name;
    if (name == "gamma1_minus_gamma2") {
      gamma_excess = v;
    } else if (name == "k_span") {
      k_span = v;
    } else if (name == "m_bar_scale") {
      for (double& m : g["m_bar"]) m *= v;
    } else {
      g[name] = {v};
      if (name == "gamma2") gamma2 = v;
      if (name == "k_min") k_min = v;
    }
  }
  if (controller_ == "abnftsmc") {
    g["gamma1"] = {gamma2 + gamma_excess};
    g["k_max"] = {k_min + k_span};
  }
  return g;
}

std::vector<double> Parametrization::default_point() const {
  std::vector<double> u;
  auto first = [&](const std::string& n) { return defaults_.at(n).front(); };
  for (const TunedGain& c : coords_) {
    double v;
    if (c.name == "gamma1_minus_gamma2") {
      v = first("gamma1") - first("gamma2");
    } else if (c.name == "k_span") {
      v = first("k_max") - first("k_min");
    } else if (c.name == "m_bar_scale") {
      v = 1.0;
    } else {
      v = first(c.name);
    }
    u.push_back(to_unit(c, v));
  }
  return u;
}

}  // namespace smc::tune
