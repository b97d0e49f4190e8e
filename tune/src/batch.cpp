#include "smc/tune/batch.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/strict_yaml.h"
#include "smc/control/control_period.h"
#include "smc/control/controller.h"
#include "smc/identify/identification_file.h"

namespace smc::tune {
namespace {

struct Reader {
  std::string source;
  int line(const YAML::Node& n) const { return n.IsDefined() ? n.Mark().line + 1 : 0; }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& field,
                         const std::string& why) const {
    throw InputError(source, line(n), field, why);
  }
  void keys(const YAML::Node& map, const std::string& where,
            const std::set<std::string>& allowed) const {
    if (!map.IsMap()) fail(map, where, "expected a mapping");
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) fail(kv.first, where.empty() ? k : where + "." + k, "unknown field");
    }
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
    return n.Scalar();
  }
  int integer(const YAML::Node& n, const std::string& field) const {
    const double v = number(n, field);
    if (v != std::floor(v) || v < 0 || v > 1e7) {
      fail(n, field, fmt::format("{}: expected a whole number 0..10000000", n.Scalar()));
    }
    return static_cast<int>(v);
  }
  void range(const YAML::Node& n, const std::string& field, double& lo, double& hi) const {
    if (n.IsSequence() && n.size() == 2) {
      lo = number(n[0], field + "[0]");
      hi = number(n[1], field + "[1]");
    } else {
      lo = hi = number(n, field);
    }
    if (hi < lo) fail(n, field, "expected [min, max] with min <= max");
  }
};

}  // namespace

namespace {
std::vector<TuneJob> load_batch_unwrapped(const std::string& path) {
  const Reader r{path};
  const YAML::Node root = load_yaml_strict(read_file(path), path);
  if (!root.IsMap()) throw InputError(path, "", "expected a YAML mapping at the top");
  r.keys(root, "", {"schema", "jobs"});
  if (!root["schema"] || !root["schema"].IsScalar() || root["schema"].Scalar() != "smc-batch/1") {
    r.fail(root["schema"], "schema", "expected 'schema: smc-batch/1'");
  }
  const YAML::Node jobs = root["jobs"];
  if (!jobs || !jobs.IsSequence() || jobs.size() == 0)
    r.fail(jobs, "jobs", "expected a list of jobs");
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::vector<TuneJob> out;
  std::set<std::string> names;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const YAML::Node j = jobs[i];
    const std::string w = fmt::format("jobs[{}]", i);
    r.keys(j, w,
           {"name", "robot", "controller", "control_period_s", "assumed_latency_s",
            "identification", "scenarios", "ood", "weights", "optimizer"});
    TuneJob job;
    job.line = r.line(j);
    for (const char* req : {"name", "robot", "controller"}) {
      if (!j[req]) r.fail(j, w + "." + req, "missing required field");
    }
    for (const auto& kv : j) job.lines[kv.first.Scalar()] = r.line(kv.first);
    job.name = r.text(j["name"], w + ".name");
    if (!names.insert(job.name).second) r.fail(j["name"], w + ".name", "duplicate job name");
    // The name becomes file names (OUT/<name>.gains.yaml, its checkpoint): nothing that would
    // hide them, split them or make them unreadable.
    if (job.name.empty()) r.fail(j["name"], w + ".name", "empty");
    if (job.name.find('/') != std::string::npos)
      r.fail(j["name"], w + ".name", "no '/' in a job name");
    if (job.name.front() == '.' || job.name.front() == '-')
      r.fail(j["name"], w + ".name", "a job name starts with a letter, a digit or '_'");
    for (const char ch : job.name) {
      if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f)
        r.fail(j["name"], w + ".name", "a control character (a newline?) in a job name");
    }
    for (const char ch : job.name) {
      const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                      (ch >= '0' && ch <= '9') || ch == '-' || ch == '_' || ch == '.';
      if (!ok) {
        r.fail(j["name"], w + ".name",
               fmt::format("'{}' in a job name: file names take letters, digits, '-', '_' and "
                           "'.'",
                           ch));
      }
    }
    if (job.name.size() > 100) r.fail(j["name"], w + ".name", "longer than 100 characters");
    job.robot = r.text(j["robot"], w + ".robot");
    if (job.robot.find('/') != std::string::npos || job.robot.find(".yaml") != std::string::npos) {
      const std::filesystem::path p(job.robot);
      if (p.is_relative()) job.robot = (dir / p).string();
    }
    job.controller = r.text(j["controller"], w + ".controller");
    const auto& known = control::controller_names();
    if (std::find(known.begin(), known.end(), job.controller) == known.end()) {
      r.fail(j["controller"], w + ".controller",
             fmt::format("unknown controller '{}' (one of: {})", job.controller,
                         fmt::join(known, ", ")));
    }
    if (j["control_period_s"]) {
      job.control_period_s = r.number(j["control_period_s"], w + ".control_period_s");
      if (const std::string p = control::control_period_problem(job.control_period_s); !p.empty()) {
        r.fail(j["control_period_s"], w + ".control_period_s", p);
      }
    }
    if (j["assumed_latency_s"]) {
      job.assumed_latency_given = true;
      job.assumed_latency_s = r.number(j["assumed_latency_s"], w + ".assumed_latency_s");
      if (!(job.assumed_latency_s >= 0.0 && job.assumed_latency_s <= 0.045)) {
        r.fail(j["assumed_latency_s"], w + ".assumed_latency_s",
               fmt::format("{} s, expected 0..0.045 s", job.assumed_latency_s));
      }
    }
    if (j["identification"]) {
      std::filesystem::path p(r.text(j["identification"], w + ".identification"));
      if (p.is_relative()) p = dir / p;
      job.identification = p.string();
    }
    if (const YAML::Node s = j["scenarios"]) {
      const std::string sw = w + ".scenarios";
      r.keys(s, sw,
             {"train", "holdout", "seed", "duration_s", "amplitude_rad", "frequencies_hz",
              "frequency_jitter", "payload_scale", "friction_scale", "latency_s",
              "position_noise_rad", "torque_constant_rel_std", "resistance_rel_std"});
      ScenarioSpec& sp = job.scenarios;
      if (s["train"]) job.train_scenarios = r.integer(s["train"], sw + ".train");
      if (s["holdout"]) job.holdout_scenarios = r.integer(s["holdout"], sw + ".holdout");
      if (s["seed"])
        job.scenario_seed = static_cast<std::uint64_t>(r.integer(s["seed"], sw + ".seed"));
      if (s["duration_s"]) sp.duration_s = r.number(s["duration_s"], sw + ".duration_s");
      if (s["amplitude_rad"])
        sp.amplitude_rad = r.number(s["amplitude_rad"], sw + ".amplitude_rad");
      if (s["frequencies_hz"]) {
        sp.frequencies_hz.clear();
        for (size_t k = 0; k < s["frequencies_hz"].size(); ++k) {
          sp.frequencies_hz.push_back(r.number(s["frequencies_hz"][k], sw + ".frequencies_hz"));
        }
      }
      if (s["frequency_jitter"])
        sp.frequency_jitter = r.number(s["frequency_jitter"], sw + ".frequency_jitter");
      if (s["payload_scale"])
        r.range(s["payload_scale"], sw + ".payload_scale", sp.payload_scale_min,
                sp.payload_scale_max);
      if (s["friction_scale"])
        r.range(s["friction_scale"], sw + ".friction_scale", sp.friction_scale_min,
                sp.friction_scale_max);
      if (s["latency_s"])
        r.range(s["latency_s"], sw + ".latency_s", sp.latency_min_s, sp.latency_max_s);
      if (s["position_noise_rad"])
        sp.position_noise_rad = r.number(s["position_noise_rad"], sw + ".position_noise_rad");
      if (s["torque_constant_rel_std"])
        sp.torque_constant_rel_std =
            r.number(s["torque_constant_rel_std"], sw + ".torque_constant_rel_std");
      if (s["resistance_rel_std"])
        sp.resistance_rel_std = r.number(s["resistance_rel_std"], sw + ".resistance_rel_std");
      if (job.train_scenarios < 1)
        r.fail(s["train"], sw + ".train", "at least one training scenario");
      // Every scenario is drawn and held in memory before the first evaluation.
      if (job.train_scenarios + job.holdout_scenarios > kMaxScenarios) {
        r.fail(s["train"], sw + ".train",
               fmt::format("{} training + {} held-out scenarios: more than the {} a job may have",
                           job.train_scenarios, job.holdout_scenarios, kMaxScenarios));
      }
      try {
        sp.validate();
      } catch (const std::invalid_argument& e) {
        r.fail(s, sw, e.what());
      }
    }
    if (const YAML::Node o = j["ood"]) {
      const std::string ow = w + ".ood";
      r.keys(o, ow,
             {"count", "payload_scale", "latency_s", "friction_scale", "noise_scale", "trajectory",
              "segment_s"});
      OodSpec& d = job.ood;
      if (o["count"]) d.count = r.integer(o["count"], ow + ".count");
      if (d.count > kMaxScenarios) {
        r.fail(
            o["count"], ow + ".count",
            fmt::format("{} scenarios: more than the {} a job may have", d.count, kMaxScenarios));
      }
      if (o["payload_scale"]) d.payload_scale = r.number(o["payload_scale"], ow + ".payload_scale");
      if (o["latency_s"]) d.latency_s = r.number(o["latency_s"], ow + ".latency_s");
      if (o["friction_scale"])
        d.friction_scale = r.number(o["friction_scale"], ow + ".friction_scale");
      if (o["noise_scale"]) d.noise_scale = r.number(o["noise_scale"], ow + ".noise_scale");
      if (o["trajectory"]) d.trajectory = r.text(o["trajectory"], ow + ".trajectory");
      if (o["segment_s"]) d.segment_s = r.number(o["segment_s"], ow + ".segment_s");
      try {
        d.validate();
      } catch (const std::invalid_argument& e) {
        r.fail(o, ow, e.what());
      }
    }
    if (const YAML::Node wt = j["weights"]) {
      const std::string ww = w + ".weights";
      r.keys(wt, ww, {"rms", "max", "tv", "torque", "saturation", "divergence"});
      CostWeights& c = job.weights;
      if (wt["rms"]) c.rms = r.number(wt["rms"], ww + ".rms");
      if (wt["max"]) c.max = r.number(wt["max"], ww + ".max");
      if (wt["tv"]) c.tv = r.number(wt["tv"], ww + ".tv");
      if (wt["torque"]) c.torque = r.number(wt["torque"], ww + ".torque");
      if (wt["saturation"]) c.saturation = r.number(wt["saturation"], ww + ".saturation");
      if (wt["divergence"]) c.divergence = r.number(wt["divergence"], ww + ".divergence");
      try {
        c.validate();
      } catch (const std::invalid_argument& e) {
        r.fail(wt, ww, e.what());
      }
    }
    if (const YAML::Node o = j["optimizer"]) {
      const std::string ow = w + ".optimizer";
      r.keys(o, ow,
             {"global", "global_evaluations", "local", "local_evaluations",
              "global_evaluations_per_dimension", "local_evaluations_per_dimension", "population",
              "local_starts", "seed", "max_wall_time_s"});
      TuneOptions& t = job.optimizer;
      if (o["global"]) t.global_algorithm = r.text(o["global"], ow + ".global");
      if (o["local"]) t.local_algorithm = r.text(o["local"], ow + ".local");
      if (o["global_evaluations"])
        t.global_evaluations = r.integer(o["global_evaluations"], ow + ".global_evaluations");
      if (o["local_evaluations"])
        t.local_evaluations = r.integer(o["local_evaluations"], ow + ".local_evaluations");
      if (o["global_evaluations_per_dimension"])
        t.global_evaluations_per_dimension = r.integer(o["global_evaluations_per_dimension"],
                                                       ow + ".global_evaluations_per_dimension");
      if (o["local_evaluations_per_dimension"])
        t.local_evaluations_per_dimension = r.integer(o["local_evaluations_per_dimension"],
                                                      ow + ".local_evaluations_per_dimension");
      if (o["population"]) t.population = r.integer(o["population"], ow + ".population");
      if (o["local_starts"]) t.local_starts = r.integer(o["local_starts"], ow + ".local_starts");
      if (o["seed"]) t.seed = static_cast<std::uint64_t>(r.integer(o["seed"], ow + ".seed"));
      if (o["max_wall_time_s"])
        t.max_wall_time_s = r.number(o["max_wall_time_s"], ow + ".max_wall_time_s");
      try {
        t.validate();
      } catch (const std::invalid_argument& e) {
        r.fail(o, ow, e.what());
      }
    }
    out.push_back(job);
  }
  return out;
}
}  // namespace

std::vector<TuneJob> load_batch(const std::string& path) {
  return with_yaml_errors(path, [&] { return load_batch_unwrapped(path); });
}

namespace {

// The joint model of α and β of an identification (its `derived` block).
MotorConstantSpread spread_of(const identify::IdentificationFile& file) {
  const std::string& path = file.source;
  const auto line = [&](const char* field) {
    const auto it = file.field_lines.find(field);
    return it == file.field_lines.end() ? 0 : it->second;
  };
  if (!file.derived) {
    throw InputError(path, "derived",
                     "missing: the joint draw of k_t/R and k_t²/R needs a physical model");
  }
  auto rel_std = [&](const identify::ValueWithStddev& v, const char* name) {
    if (!(v.value > 0.0 && v.stddev >= 0.0)) {
      throw InputError(
          path, line("derived"), std::string("derived.") + name,
          fmt::format("value {}, stddev {}: expected value > 0, stddev >= 0", v.value, v.stddev));
    }
    return std::min(0.29, v.stddev / v.value);
  };
  MotorConstantSpread m;
  m.torque_per_volt_rel_std =
      rel_std(file.derived->torque_per_volt_nm_per_v, "torque_per_volt_nm_per_v");
  m.back_emf_damping_rel_std =
      rel_std(file.derived->back_emf_damping_nm_s_per_rad, "back_emf_damping_nm_s_per_rad");
  m.correlation = file.derived->torque_per_volt_back_emf_correlation;
  return m;
}

}  // namespace

IdentificationProvenance apply_identification(const std::string& path, ScenarioSpec& spec,
                                              int n_joints) {
  const identify::IdentificationFile file = identify::read_identification_file(path);
  auto rel_std = [&](const char* name) {
    const std::string field = std::string("parameters.") + name;
    const identify::Estimate* e = file.find_parameter(name);
    if (!e) throw InputError(path, field, "missing (needs a physical model)");
    if (!(e->value > 0.0 && e->stddev >= 0.0)) {
      throw InputError(path, file.parameter_lines.at(name), field, "not positive");
    }
    return std::min(0.29, e->stddev / e->value);
  };
  spec.torque_constant_rel_std = rel_std("torque_constant_nm_per_a");
  spec.resistance_rel_std = rel_std("resistance_ohm");
  spec.identified_spread.assign(static_cast<size_t>(n_joints), spread_of(file));
  IdentificationProvenance p;
  p.identification_hash = file.content_hash;
  p.logs_hash = file.logs_hash;
  return p;
}

bool apply_robot_identifications(const plant::RobotDescription& robot, ScenarioSpec& spec) {
  const size_t n = robot.servos.size();
  bool any = false;
  if (spec.identified_spread.empty()) spec.identified_spread.resize(n);
  for (size_t j = 0; j < n; ++j) {
    const auto& id = robot.servos[j].identification;
    if (!id) continue;
    any = true;
    if (spec.identified_spread[j]) continue;
    const identify::IdentificationFile file = identify::read_identification_file(id->path);
    if (file.content_hash != id->content_hash) {
      throw InputError(id->path, "",
                       fmt::format("changed while in use: hashes to {}, {} was loaded with {}",
                                   file.content_hash, robot.source, id->content_hash));
    }
    spec.identified_spread[j] = spread_of(file);
  }
  if (!any && std::none_of(spec.identified_spread.begin(), spec.identified_spread.end(),
                           [](const auto& s) { return s.has_value(); })) {
    spec.identified_spread.clear();  // nothing identified: the independent draws, as before
  }
  return any;
}

std::vector<TuneJob> select_jobs(std::vector<TuneJob> jobs, const std::string& robot,
                                 const std::string& job, const std::string& batch_path,
                                 const std::string& job_option) {
  if (!robot.empty()) {
    for (TuneJob& j : jobs) j.robot = robot;
  }
  if (job.empty()) return jobs;
  std::vector<std::string> names;
  for (const TuneJob& j : jobs) {
    if (j.name == job) return {j};
    names.push_back(j.name);
  }
  throw InputError(job_option, "",
                   fmt::format("'{}': no such job in {} (its jobs: {})", job, batch_path,
                               fmt::join(names, ", ")));
}

}  // namespace smc::tune
