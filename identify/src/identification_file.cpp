#include "smc/identify/identification_file.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <set>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/common/strict_yaml.h"

namespace smc::identify {
namespace {

// Text that writes back as it was read: valid UTF-8 without control characters (tab allowed).
// yaml-cpp's emitter escapes other bytes, so the file would not read back the same.
bool printable_utf8(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t') || c == 0x7F) return false;
      ++i;
      continue;
    }
    // A lead byte and its continuation bytes.
    size_t more = 0;
    if (c >= 0xC2 && c <= 0xDF) {
      more = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      more = 2;
    } else if (c >= 0xF0 && c <= 0xF4) {
      more = 3;
    } else {
      return false;
    }
    if (i + more >= s.size()) return false;  // cut off at the end
    // The second byte's range excludes overlong forms, UTF-16 surrogates and > U+10FFFF.
    const auto c1 = static_cast<unsigned char>(s[i + 1]);
    if ((c == 0xE0 && c1 < 0xA0) || (c == 0xED && c1 > 0x9F) || (c == 0xF0 && c1 < 0x90) ||
        (c == 0xF4 && c1 > 0x8F)) {
      return false;
    }
    // C1 controls (U+0080..U+009F) are control characters too.
    if (c == 0xC2 && c1 < 0xA0) return false;
    for (size_t k = 1; k <= more; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0) != 0x80) return false;
    }
    i += more + 1;
  }
  return true;
}

const char* const kFrictionEquation = "|tau_f| <= v0 + v1 |q| + v2 qd^2 (SPEC eq. 2)";

// Checked access to a parsed document: every refusal names file, line and field.
struct Reader {
  std::string source;
  int line(const YAML::Node& n) const { return n.IsDefined() ? n.Mark().line + 1 : 0; }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& field,
                         const std::string& why) const {
    throw InputError(source, line(n), field, why);
  }
  void map(const YAML::Node& n, const std::string& field) const {
    if (!n.IsMap()) fail(n, field, "expected a mapping");
  }
  double number(const YAML::Node& n, const std::string& field) const {
    double v = 0.0;
    try {
      if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "");
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, field, "expected a number");
    }
    if (!std::isfinite(v)) fail(n, field, "not finite");
    return v;
  }
  // A scalar as text: a list or a mapping where a name is expected is refused here, not as
  // yaml-cpp's "bad conversion".
  std::string text(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail(n, field, "expected a string");
    if (!printable_utf8(n.Scalar())) {
      fail(n, field,
           "expected printable UTF-8 text (a control character or a broken byte sequence)");
    }
    return n.Scalar();
  }
  int integer(const YAML::Node& n, const std::string& field) const {
    const double v = number(n, field);
    if (v != std::floor(v) || v < 0 || v > 1e9) fail(n, field, "expected a whole number >= 0");
    return static_cast<int>(v);
  }
  // An optional number: `out` keeps its value when the key is absent.
  void optional_number(const YAML::Node& map_node, const std::string& where, const char* key,
                       double& out) const {
    if (const YAML::Node n = map_node[key]) out = number(n, where + "." + key);
  }
  ValueWithStddev value_with_stddev(const YAML::Node& n, const std::string& field) const {
    map(n, field);
    ValueWithStddev v;
    optional_number(n, field, "value", v.value);
    optional_number(n, field, "stddev", v.stddev);
    return v;
  }
};

void emit_value_with_stddev(YAML::Emitter& y, const char* key, const ValueWithStddev& v) {
  y << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "value"
    << YAML::Value << v.value << YAML::Key << "stddev" << YAML::Value << v.stddev << YAML::EndMap;
}

// printf into a string (the terminal layout of `smc identify` is printf's).
void appendf(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& out, const char* format, ...) {
  va_list args, copy;
  va_start(args, format);
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  if (n > 0) {
    std::string buffer(static_cast<size_t>(n) + 1, '\0');
    std::vsnprintf(buffer.data(), buffer.size(), format, args);
    out.append(buffer.data(), static_cast<size_t>(n));
  }
  va_end(args);
}

}  // namespace

const Estimate* IdentificationFile::find_parameter(const std::string& name) const {
  for (const Estimate& e : parameters) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

bool IdentificationFile::operator==(const IdentificationFile& o) const {
  return model == o.model && joint == o.joint && parameters == o.parameters &&
         derived == o.derived && friction_bound == o.friction_bound &&
         train_mae_rad == o.train_mae_rad && holdout_mae_rad == o.holdout_mae_rad &&
         cost == o.cost && iterations == o.iterations && fit_time_s == o.fit_time_s &&
         covariance_inflation == o.covariance_inflation &&
         bootstrap_replicas == o.bootstrap_replicas &&
         simulated_deviation_replicas == o.simulated_deviation_replicas &&
         cv_scheme == o.cv_scheme && cv_mae_rad == o.cv_mae_rad &&
         prediction_band == o.prediction_band && logs == o.logs && logs_hash == o.logs_hash &&
         tool == o.tool;
}

IdentificationFile make_identification_file(const ServoFitResult& fit, const std::string& joint,
                                            const std::vector<StiffnessEntry>& stiffness,
                                            const std::optional<FrictionBound>& bound,
                                            const std::string& logs_hash, const std::string& tool) {
  IdentificationFile f;
  f.model = fit.model;
  f.joint = joint;
  f.parameters = fit.parameters;
  if (fit.model != ServoModelKind::kTransferFunction) {
    f.derived = DerivedConstants{{fit.back_emf_damping_nm_s_per_rad, fit.back_emf_damping_stddev},
                                 {fit.torque_per_volt_nm_per_v, fit.torque_per_volt_stddev},
                                 fit.torque_per_volt_back_emf_correlation,
                                 stiffness};
  }
  f.friction_bound = bound;
  f.train_mae_rad = fit.train_mae_rad;
  f.holdout_mae_rad = fit.holdout_mae_rad;
  f.cost = fit.cost;
  f.iterations = fit.iterations;
  f.fit_time_s = fit.fit_time_s;
  f.covariance_inflation = fit.covariance_inflation;
  for (const auto* set : {&fit.train, &fit.holdout}) {
    for (const LogScore& s : *set) {
      f.logs.push_back({s.name, set == &fit.train ? "train" : "holdout", s.mae_rad,
                        s.lag1_autocorrelation, s.rms_rad});
    }
  }
  f.logs_hash = logs_hash;
  f.tool = tool;
  return f;
}

std::string identification_logs_hash(const std::vector<std::string>& paths) {
  std::uint64_t h = kFnvOffsetBasis;
  for (const auto& p : paths) h = fnv1a64(read_file(p), h);
  return fnv1a64_label(h);
}

std::string format_identification_file(const IdentificationFile& f) {
  YAML::Emitter y;
  y << YAML::BeginMap;
  y << YAML::Key << "schema" << YAML::Value << kIdentificationSchema;
  y << YAML::Key << "model" << YAML::Value << model_name(f.model);
  y << YAML::Key << "joint" << YAML::Value << f.joint;
  y << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
  for (const Estimate& e : f.parameters) {
    y << YAML::Key << e.name << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "value"
      << YAML::Value << e.value;
    if (e.at_bound.empty()) {
      y << YAML::Key << "stddev" << YAML::Value << e.stddev;
    } else {
      y << YAML::Key << "at_bound" << YAML::Value << e.at_bound;
    }
    if (e.cv_stddev > 0.0) y << YAML::Key << "cv_stddev" << YAML::Value << e.cv_stddev;
    y << YAML::Key << "unit" << YAML::Value << e.unit << YAML::EndMap;
  }
  y << YAML::EndMap;
  if (f.derived) {
    y << YAML::Key << "derived" << YAML::Value << YAML::BeginMap;
    emit_value_with_stddev(y, "back_emf_damping_nm_s_per_rad",
                           f.derived->back_emf_damping_nm_s_per_rad);
    emit_value_with_stddev(y, "torque_per_volt_nm_per_v", f.derived->torque_per_volt_nm_per_v);
    y << YAML::Key << "torque_per_volt_back_emf_correlation" << YAML::Value
      << f.derived->torque_per_volt_back_emf_correlation;
    y << YAML::Key << "stiffness_nm_per_rad" << YAML::Value << YAML::BeginSeq;
    for (const StiffnessEntry& k : f.derived->stiffness_nm_per_rad) {
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "kp" << YAML::Value << k.kp << YAML::Key
        << "vin_v" << YAML::Value << k.vin_v << YAML::Key << "value" << YAML::Value
        << k.value_nm_per_rad << YAML::Key << "stddev" << YAML::Value << k.stddev_nm_per_rad
        << YAML::EndMap;
    }
    y << YAML::EndSeq;
    y << YAML::EndMap;
  }
  if (const auto& b = f.friction_bound) {
    y << YAML::Key << "friction_bound" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "equation" << YAML::Value << kFrictionEquation;
    y << YAML::Key << "v0_nm" << YAML::Value << b->v0_nm;
    y << YAML::Key << "v1_nm_per_rad" << YAML::Value << b->v1_nm_per_rad;
    y << YAML::Key << "v2_nm_s2_per_rad2" << YAML::Value << b->v2_nm_s2_per_rad2;
    y << YAML::Key << "coverage_target" << YAML::Value << b->coverage_target;
    y << YAML::Key << "coverage_achieved" << YAML::Value << b->coverage_achieved;
    y << YAML::EndMap;
  }
  y << YAML::Key << "metrics" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "train_mae_rad" << YAML::Value << f.train_mae_rad;
  y << YAML::Key << "holdout_mae_rad" << YAML::Value << f.holdout_mae_rad;
  y << YAML::Key << "cost" << YAML::Value << f.cost;
  y << YAML::Key << "iterations" << YAML::Value << f.iterations;
  y << YAML::Key << "fit_time_s" << YAML::Value << f.fit_time_s;
  y << YAML::Key << "covariance_inflation" << YAML::Value << f.covariance_inflation;
  if (f.simulated_deviation_replicas > 0) {
    y << YAML::Key << "simulated_deviation_replicas" << YAML::Value
      << f.simulated_deviation_replicas;
  }
  if (f.bootstrap_replicas > 0)
    y << YAML::Key << "bootstrap_replicas" << YAML::Value << f.bootstrap_replicas;
  y << YAML::Key << "cv_scheme" << YAML::Value << f.cv_scheme;
  y << YAML::Key << "cv_mae_rad" << YAML::Value << f.cv_mae_rad;
  y << YAML::EndMap;
  if (const auto& b = f.prediction_band) {
    y << YAML::Key << "prediction_band" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "coverage_target" << YAML::Value << b->coverage_target;
    y << YAML::Key << "model_error_rad" << YAML::Value << b->model_error_rad;
    y << YAML::Key << "model_error_growth_per_rad" << YAML::Value << b->model_error_growth_per_rad;
    y << YAML::Key << "cv_coverage" << YAML::Value << b->cv_coverage;
    y << YAML::Key << "holdout_coverage" << YAML::Value << b->holdout_coverage;
    y << YAML::EndMap;
  }
  y << YAML::Key << "logs" << YAML::Value << YAML::BeginSeq;
  for (const ScoredLog& s : f.logs) {
    y << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << s.name << YAML::Key
      << "role" << YAML::Value << s.role << YAML::Key << "mae_rad" << YAML::Value << s.mae_rad
      << YAML::Key << "rms_rad" << YAML::Value << s.rms_rad << YAML::Key
      << "residual_lag1_autocorrelation" << YAML::Value << s.residual_lag1_autocorrelation
      << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "provenance" << YAML::Value << YAML::BeginMap;
  y << YAML::Key << "logs_hash" << YAML::Value << f.logs_hash;
  y << YAML::Key << "tool" << YAML::Value << f.tool;
  y << YAML::EndMap;
  y << YAML::EndMap;
  return std::string(y.c_str()) + "\n";
}

std::string format_identification_text(const IdentificationFile& f) {
  std::string out;
  const std::string cv_text =
      f.cv_scheme == "none"
          ? std::string("no cross-validation (one training log)")
          : fmt::format("CV MAE {:.1f} mrad ({})", 1e3 * f.cv_mae_rad, f.cv_scheme);
  appendf(out, "identify: %s model, train MAE %.1f mrad, %s, holdout MAE %.1f mrad\n",
          model_name(f.model), 1e3 * f.train_mae_rad, cv_text.c_str(), 1e3 * f.holdout_mae_rad);
  if (f.bootstrap_replicas > 0) {
    appendf(out, "  deviations: the spread of %d bootstrap replicas' fits\n", f.bootstrap_replicas);
  } else if (f.simulated_deviation_replicas > 0) {
    appendf(out,
            "  deviations: linearised, from %d replicas simulated with the noise in the firmware\n",
            f.simulated_deviation_replicas);
  } else {
    appendf(out, "  deviations: covariance scaled by %.3g for correlated residuals\n",
            f.covariance_inflation);
  }
  for (const Estimate& e : f.parameters) {
    const std::string cv =
        e.cv_stddev > 0.0 ? fmt::format("  (± {:.3g} across CV folds)", e.cv_stddev) : "";
    if (e.at_bound.empty()) {
      appendf(out, "  %-26s %12.5g ± %-10.3g %s%s\n", e.name.c_str(), e.value, e.stddev,
              e.unit.c_str(), cv.c_str());
    } else {
      appendf(out, "  %-26s %12.5g   %-10s %s%s\n", e.name.c_str(), e.value,
              (e.at_bound == "held" ? std::string("held") : "at " + e.at_bound + " bound").c_str(),
              e.unit.c_str(), cv.c_str());
    }
  }
  appendf(out, "  %-40s %10s %10s %8s\n", "log", "MAE", "RMS", "role");
  for (const ScoredLog& s : f.logs) {
    appendf(out, "  %-40s %6.1f mrad %6.1f mrad %8s\n",
            std::filesystem::path(s.name).filename().string().c_str(), 1e3 * s.mae_rad,
            1e3 * s.rms_rad, s.role.c_str());
  }
  if (const auto& b = f.prediction_band) {
    appendf(out,
            "  %.0f%% band: parameters ± %.1f mrad × (1 + %g/rad · |goal − model|) model error; "
            "holds %.1f%% of samples in CV",
            100 * b->coverage_target, 1e3 * b->model_error_rad, b->model_error_growth_per_rad,
            100 * b->cv_coverage);
    if (b->holdout_coverage >= 0.0) appendf(out, ", %.1f%% held out", 100 * b->holdout_coverage);
    appendf(out, "\n");
  }
  if (f.derived) {
    const ValueWithStddev& b = f.derived->back_emf_damping_nm_s_per_rad;
    for (const StiffnessEntry& k : f.derived->stiffness_nm_per_rad) {
      appendf(out, "  K_s at kp %-5g %.1f V: %.4f ± %.2g N·m/rad; B_e %.4f ± %.2g N·m·s/rad\n",
              k.kp, k.vin_v, k.value_nm_per_rad, k.stddev_nm_per_rad, b.value, b.stddev);
    }
  }
  if (const auto& b = f.friction_bound) {
    appendf(
        out, "  friction bound (2): %.4f + %.4f|q| + %.5f q̇² N·m, covers %.1f%% of %zu samples\n",
        b->v0_nm, b->v1_nm_per_rad, b->v2_nm_s2_per_rad2, 100 * b->coverage_achieved, b->samples);
  }
  return out;
}

void write_identification_file(const std::string& path, const IdentificationFile& file) {
  write_file_atomic(path, format_identification_file(file));
}

IdentificationFile read_identification_file(const std::string& path) {
  return parse_identification_file(read_file(path), path);
}

namespace {
IdentificationFile parse_identification_unwrapped(const std::string& text,
                                                  const std::string& source) {
  const YAML::Node root = load_yaml_strict(text, source);
  const Reader r{source};
  if (!root.IsMap() || !root["schema"] || !root["schema"].IsScalar() ||
      root["schema"].Scalar() != kIdentificationSchema) {
    throw InputError(source, r.line(root["schema"]), "schema",
                     "expected an identification result (schema smc-identification/1)");
  }
  IdentificationFile f;
  f.source = source;
  f.content_hash = fnv1a64_label(fnv1a64(text));
  for (const auto& kv : root) {
    if (kv.first.IsScalar()) f.field_lines[kv.first.Scalar()] = r.line(kv.first);
  }
  if (!root["model"]) r.fail(root, "model", "missing required field");
  try {
    f.model = parse_model(r.text(root["model"], "model"));
  } catch (const std::invalid_argument& e) {
    r.fail(root["model"], "model", e.what());
  }
  if (const YAML::Node j = root["joint"]) f.joint = r.text(j, "joint");
  if (const YAML::Node ps = root["parameters"]) {
    r.map(ps, "parameters");
    for (const auto& kv : ps) {
      const std::string name = r.text(kv.first, "parameters");
      const std::string field = "parameters." + name;
      const YAML::Node p = kv.second;
      r.map(p, field);
      Estimate e;
      e.name = name;
      if (const YAML::Node b = p["at_bound"]) {
        e.at_bound = r.text(b, field + ".at_bound");
        if (e.at_bound != "lower" && e.at_bound != "upper" && e.at_bound != "held")
          r.fail(b, field + ".at_bound", "expected lower, upper or held");
        if (p["stddev"]) r.fail(p["stddev"], field + ".stddev", "a parameter at a bound has none");
      } else if (!p["stddev"]) {
        r.fail(p, field, "missing stddev (or at_bound)");
      }
      if (!p["value"]) r.fail(p, field, "missing value");
      e.value = r.number(p["value"], field + ".value");
      if (e.at_bound.empty()) e.stddev = r.number(p["stddev"], field + ".stddev");
      if (const YAML::Node cs = p["cv_stddev"]) {
        e.cv_stddev = r.number(cs, field + ".cv_stddev");
        if (!(e.cv_stddev >= 0.0)) r.fail(cs, field + ".cv_stddev", "expected >= 0");
      }
      if (!(e.stddev >= 0.0)) r.fail(p["stddev"], field + ".stddev", "expected >= 0");
      if (const YAML::Node u = p["unit"]) e.unit = r.text(u, field + ".unit");
      f.parameters.push_back(e);
      f.parameter_lines[name] = r.line(p);
    }
  }
  if (const YAML::Node d = root["derived"]) {
    r.map(d, "derived");
    DerivedConstants c;
    if (const YAML::Node b = d["back_emf_damping_nm_s_per_rad"])
      c.back_emf_damping_nm_s_per_rad =
          r.value_with_stddev(b, "derived.back_emf_damping_nm_s_per_rad");
    if (const YAML::Node a = d["torque_per_volt_nm_per_v"])
      c.torque_per_volt_nm_per_v = r.value_with_stddev(a, "derived.torque_per_volt_nm_per_v");
    if (const YAML::Node rho = d["torque_per_volt_back_emf_correlation"]) {
      c.torque_per_volt_back_emf_correlation =
          r.number(rho, "derived.torque_per_volt_back_emf_correlation");
      if (std::abs(c.torque_per_volt_back_emf_correlation) > 1.0)
        r.fail(rho, "derived.torque_per_volt_back_emf_correlation", "expected -1..1");
    }
    if (const YAML::Node ks = d["stiffness_nm_per_rad"]) {
      if (!ks.IsSequence()) r.fail(ks, "derived.stiffness_nm_per_rad", "expected a list");
      for (size_t i = 0; i < ks.size(); ++i) {
        const std::string w = "derived.stiffness_nm_per_rad[" + std::to_string(i) + "]";
        r.map(ks[i], w);
        StiffnessEntry k;
        r.optional_number(ks[i], w, "kp", k.kp);
        r.optional_number(ks[i], w, "vin_v", k.vin_v);
        r.optional_number(ks[i], w, "value", k.value_nm_per_rad);
        r.optional_number(ks[i], w, "stddev", k.stddev_nm_per_rad);
        c.stiffness_nm_per_rad.push_back(k);
      }
    }
    f.derived = c;
  }
  if (const YAML::Node b = root["friction_bound"]) {
    r.map(b, "friction_bound");
    FrictionBound fb;
    r.optional_number(b, "friction_bound", "v0_nm", fb.v0_nm);
    r.optional_number(b, "friction_bound", "v1_nm_per_rad", fb.v1_nm_per_rad);
    r.optional_number(b, "friction_bound", "v2_nm_s2_per_rad2", fb.v2_nm_s2_per_rad2);
    r.optional_number(b, "friction_bound", "coverage_target", fb.coverage_target);
    r.optional_number(b, "friction_bound", "coverage_achieved", fb.coverage_achieved);
    f.friction_bound = fb;
  }
  if (const YAML::Node m = root["metrics"]) {
    r.map(m, "metrics");
    r.optional_number(m, "metrics", "train_mae_rad", f.train_mae_rad);
    r.optional_number(m, "metrics", "holdout_mae_rad", f.holdout_mae_rad);
    r.optional_number(m, "metrics", "cost", f.cost);
    if (const YAML::Node it = m["iterations"]) f.iterations = r.integer(it, "metrics.iterations");
    r.optional_number(m, "metrics", "fit_time_s", f.fit_time_s);
    r.optional_number(m, "metrics", "covariance_inflation", f.covariance_inflation);
    if (const YAML::Node b = m["bootstrap_replicas"])
      f.bootstrap_replicas = r.integer(b, "metrics.bootstrap_replicas");
    if (const YAML::Node b = m["simulated_deviation_replicas"])
      f.simulated_deviation_replicas = r.integer(b, "metrics.simulated_deviation_replicas");
    if (const YAML::Node c = m["cv_scheme"]) f.cv_scheme = r.text(c, "metrics.cv_scheme");
    r.optional_number(m, "metrics", "cv_mae_rad", f.cv_mae_rad);
  }
  if (const YAML::Node b = root["prediction_band"]) {
    r.map(b, "prediction_band");
    PredictionBandSummary pb;
    r.optional_number(b, "prediction_band", "coverage_target", pb.coverage_target);
    r.optional_number(b, "prediction_band", "model_error_rad", pb.model_error_rad);
    r.optional_number(b, "prediction_band", "model_error_growth_per_rad",
                      pb.model_error_growth_per_rad);
    r.optional_number(b, "prediction_band", "cv_coverage", pb.cv_coverage);
    r.optional_number(b, "prediction_band", "holdout_coverage", pb.holdout_coverage);
    f.prediction_band = pb;
  }
  if (const YAML::Node ls = root["logs"]) {
    if (!ls.IsSequence()) r.fail(ls, "logs", "expected a list");
    for (size_t i = 0; i < ls.size(); ++i) {
      const std::string w = "logs[" + std::to_string(i) + "]";
      r.map(ls[i], w);
      ScoredLog s;
      if (const YAML::Node n = ls[i]["name"]) s.name = r.text(n, w + ".name");
      if (const YAML::Node n = ls[i]["role"]) s.role = r.text(n, w + ".role");
      r.optional_number(ls[i], w, "mae_rad", s.mae_rad);
      r.optional_number(ls[i], w, "rms_rad", s.rms_rad);
      r.optional_number(ls[i], w, "residual_lag1_autocorrelation", s.residual_lag1_autocorrelation);
      f.logs.push_back(s);
    }
  }
  if (const YAML::Node p = root["provenance"]) {
    r.map(p, "provenance");
    if (p["logs_hash"]) f.logs_hash = r.text(p["logs_hash"], "provenance.logs_hash");
    if (p["tool"]) f.tool = r.text(p["tool"], "provenance.tool");
  }
  return f;
}
}  // namespace

IdentificationFile parse_identification_file(const std::string& text, const std::string& source) {
  return with_yaml_errors(source, [&] { return parse_identification_unwrapped(text, source); });
}

}  // namespace smc::identify
