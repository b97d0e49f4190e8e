// Internal: the parameter tables of the servo models and the indices the rollouts use.
#pragma once

#include <array>
#include <vector>

#include "smc/identify/parameters.h"

namespace smc::identify::detail {

// Fitted parametrisation of the physical model. k_t and R enter eq. (3) only through
// α = k_t/R (torque per volt of duty) and β = k_t²/R (back-EMF damping B_e), which are better
// conditioned; k_t = β/α and R = β/α² are reported.
enum PhysicalIndex {
  kAlpha,
  kBeta,
  kArmature,
  kCoulomb,
  kStaticExcess,
  kStribeckV,
  kViscous,
  kOffset,
  kLoadFriction,
  kReadDelay,
  kLoadStaticExcess,
  kBackDrivenLoadFriction
};
constexpr int kPhysical = 12;
enum TfIndex { kOmega, kZeta, kGain, kDelay, kBias };
constexpr int kTf = 5;

// The physical parameters a model holds fixed (at 0, v_s at its starting value).
inline std::vector<int> fixed_parameters(ServoModelKind kind) {
  switch (kind) {
    case ServoModelKind::kCoulombViscous:
      return {kStaticExcess, kStribeckV, kLoadFriction, kLoadStaticExcess, kBackDrivenLoadFriction};
    case ServoModelKind::kStribeck:
      return {kLoadFriction, kLoadStaticExcess, kBackDrivenLoadFriction};
    case ServoModelKind::kLoadDependent:
      return {kLoadStaticExcess, kBackDrivenLoadFriction};
    case ServoModelKind::kLoadStiction:
      return {kBackDrivenLoadFriction};
    case ServoModelKind::kLoadAsymmetric:
      return {kLoadStaticExcess};
    case ServoModelKind::kTransferFunction:
      return {};
  }
  return {};
}

// clang-format off
inline constexpr std::array<ParameterSpec, kPhysical> kPhysicalSpecs{{
  // name                            unit         initial lower  upper  reported as
  {"torque_per_volt_nm_per_v",      "N·m/V",     0.11,   1e-3,  5.0,   "torque_constant_nm_per_a", "N·m/A"},
  {"back_emf_damping_nm_s_per_rad", "N·m·s/rad", 0.04,   1e-4,  5.0,   "resistance_ohm",           "Ω"},
  {"armature_kg_m2",                "kg·m²",     0.0025, 0.0,   0.1,   "armature_kg_m2",           "kg·m²"},
  {"coulomb_nm",                    "N·m",       0.03,   0.0,   2.0,   "coulomb_nm",               "N·m"},
  {"static_excess_nm",              "N·m",       0.02,   0.0,   2.0,   "static_nm",                "N·m"},
  {"stribeck_velocity_rad_s",       "rad/s",     0.1,    0.005, 2.0,   "stribeck_velocity_rad_s",  "rad/s"},
  {"viscous_nm_s_per_rad",          "N·m·s/rad", 0.01,   0.0,   2.0,   "viscous_nm_s_per_rad",     "N·m·s/rad"},
  {"position_offset_rad",           "rad",       0.0,    -0.3,  0.3,   "position_offset_rad",      "rad"},
  {"load_friction_ratio",           "-",         0.1,    0.0,   2.0,   "load_friction_ratio",      "-"},
  {"read_delay_s",                  "s",         0.002,  0.0,   0.02,  "read_delay_s",             "s"},
  {"load_static_excess_ratio",      "-",         0.05,   0.0,   2.0,   "load_static_excess_ratio", "-"},
  {"back_driven_load_friction_ratio", "-",       0.1,    0.0,   2.0,   "back_driven_load_friction_ratio", "-"},
}};
inline constexpr std::array<ParameterSpec, kTf> kTfSpecs{{
  {"omega_n", "rad/s", 12.0,  0.5,  300.0, "omega_n", "rad/s"},
  {"zeta",    "-",     0.4,   0.01, 5.0,   "zeta",    "-"},
  {"dc_gain", "-",     0.9,   0.01, 2.0,   "dc_gain", "-"},
  {"delay",   "s",     0.005, 0.0,  0.1,   "delay",   "s"},
  {"bias",    "rad",   0.0,   -0.5, 0.5,   "bias",    "rad"},
}};
// clang-format on

// The indices above name the tables' rows.
static_assert(kPhysicalSpecs[kAlpha].name == "torque_per_volt_nm_per_v");
static_assert(kPhysicalSpecs[kBeta].name == "back_emf_damping_nm_s_per_rad");
static_assert(kPhysicalSpecs[kArmature].name == "armature_kg_m2");
static_assert(kPhysicalSpecs[kCoulomb].name == "coulomb_nm");
static_assert(kPhysicalSpecs[kStaticExcess].name == "static_excess_nm");
static_assert(kPhysicalSpecs[kStribeckV].name == "stribeck_velocity_rad_s");
static_assert(kPhysicalSpecs[kViscous].name == "viscous_nm_s_per_rad");
static_assert(kPhysicalSpecs[kOffset].name == "position_offset_rad");
static_assert(kPhysicalSpecs[kLoadFriction].name == "load_friction_ratio");
static_assert(kPhysicalSpecs[kReadDelay].name == "read_delay_s");
static_assert(kPhysicalSpecs[kLoadStaticExcess].name == "load_static_excess_ratio");
static_assert(kPhysicalSpecs[kBackDrivenLoadFriction].name == "back_driven_load_friction_ratio");
static_assert(kTfSpecs[kOmega].name == "omega_n" && kTfSpecs[kZeta].name == "zeta" &&
              kTfSpecs[kGain].name == "dc_gain" && kTfSpecs[kDelay].name == "delay" &&
              kTfSpecs[kBias].name == "bias");

}  // namespace smc::identify::detail
