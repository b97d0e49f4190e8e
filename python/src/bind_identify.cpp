// Identification (smc::identify): `smc identify` on log files, ServoLog objects or arrays, and
// identification files.
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/common/io_guard.h"
#include "smc/identify/excitation_design.h"
#include "smc/identify/identification_file.h"
#include "smc/identify/identify_run.h"
#include "smc/identify/identify_summary.h"
#include "smc/identify/log_io.h"
#include "smc/identify/model_selection.h"
#include "smc/identify/parameters.h"
#include "smc/identify/servo_fit.h"
#include "smc/identify/whole_arm.h"

namespace smc::python {

namespace {

using identify::IdentificationFile;

py::dict estimate_dict(const identify::Estimate& e) {
  py::dict d;
  d["name"] = e.name;
  d["unit"] = e.unit;
  d["value"] = e.value;
  d["stddev"] = e.stddev;
  d["at_bound"] = e.at_bound;
  d["cv_stddev"] = e.cv_stddev;
  return d;
}

py::object derived_dict(const IdentificationFile& f) {
  if (!f.derived) return py::none();
  const identify::DerivedConstants& c = *f.derived;
  py::dict d;
  d["back_emf_damping_nm_s_per_rad"] =
      py::make_tuple(c.back_emf_damping_nm_s_per_rad.value, c.back_emf_damping_nm_s_per_rad.stddev);
  d["torque_per_volt_nm_per_v"] =
      py::make_tuple(c.torque_per_volt_nm_per_v.value, c.torque_per_volt_nm_per_v.stddev);
  d["torque_per_volt_back_emf_correlation"] = c.torque_per_volt_back_emf_correlation;
  py::list stiffness;
  for (const identify::StiffnessEntry& s : c.stiffness_nm_per_rad) {
    py::dict e;
    e["kp"] = s.kp;
    e["vin_v"] = s.vin_v;
    e["value"] = s.value_nm_per_rad;
    e["stddev"] = s.stddev_nm_per_rad;
    stiffness.append(e);
  }
  d["stiffness_nm_per_rad"] = stiffness;
  return d;
}

py::object bound_dict(const IdentificationFile& f) {
  if (!f.friction_bound) return py::none();
  const identify::FrictionBound& b = *f.friction_bound;
  py::dict d;
  d["v0_nm"] = b.v0_nm;
  d["v1_nm_per_rad"] = b.v1_nm_per_rad;
  d["v2_nm_s2_per_rad2"] = b.v2_nm_s2_per_rad2;
  d["coverage_target"] = b.coverage_target;
  d["coverage_achieved"] = b.coverage_achieved;
  return d;
}

py::object band_dict(const IdentificationFile& f) {
  if (!f.prediction_band) return py::none();
  const identify::PredictionBandSummary& b = *f.prediction_band;
  py::dict d;
  d["coverage_target"] = b.coverage_target;
  d["model_error_rad"] = b.model_error_rad;
  d["model_error_growth_per_rad"] = b.model_error_growth_per_rad;
  d["cv_coverage"] = b.cv_coverage;
  d["holdout_coverage"] = b.holdout_coverage;
  return d;
}

// One input log: a path (read as `smc identify` reads it) or a ServoLog, resampled; its name
// (the path, or log<i>) and the bytes its provenance hash covers (the file, or its CSV text).
struct InputLog {
  std::string name;
  plant::ServoLog log;
  std::string bytes;
};

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

InputLog input_log(const py::handle& item, const std::string& role, size_t index,
                   double resample_s) {
  InputLog in;
  plant::ServoLog raw;
  if (py::isinstance<plant::ServoLog>(item)) {
    raw = item.cast<plant::ServoLog>();
    in.name = fmt::format("{}{}", role, index);
    in.bytes = plant::format_log_csv(raw);
  } else {
    in.name = py::str(py::module_::import("os").attr("fspath")(item));
    raw = identify::read_log(in.name);
    in.bytes = file_bytes(in.name);
  }
  in.log = identify::resample(raw, resample_s, in.name);
  return in;
}

// Logs read once each, from paths or ServoLogs: the same ServoLog object, or the same path,
// given twice is refused with `why`; check_files() then refuses one file under two names.
class DistinctLogs {
 public:
  void read(const py::sequence& set, const char* role, double resample_s, const char* why,
            std::vector<InputLog>& out) {
    size_t i = 0;
    for (const py::handle item : set) {
      if (py::isinstance<plant::ServoLog>(item)) {
        for (const py::object& o : objects_) {
          if (o.is(item))
            throw InputError(role, "", fmt::format("the same ServoLog is given twice: {}", why));
        }
        objects_.push_back(py::reinterpret_borrow<py::object>(item));
      } else {  // refused before it is read
        const std::string path = py::str(py::module_::import("os").attr("fspath")(item));
        for (const InputPath& p : paths_) {
          if (p.path == path)
            throw InputError(role, "", fmt::format("'{}' is given twice: {}", path, why));
        }
        paths_.push_back({role, path});
      }
      out.push_back(input_log(item, role, i++, resample_s));
    }
  }
  void check_files() const { check_distinct_inputs(paths_); }

 private:
  std::vector<py::object> objects_;  // held: a sequence may make its items as they are asked
  std::vector<InputPath> paths_;
};

// The training and held-out logs of a fit, read and resampled, checked as the command line
// checks its --logs and --holdout: a list each (not one path), at least one training log, no
// log both trained on and held out.
struct InputLogs {
  std::vector<InputLog> train, holdout;
  std::string logs_hash;  // provenance: FNV-1a 64 over every input's bytes, in order
};

// {names[i]: values[i]} (a fit's or a design's parameters by name).
py::dict named_dict(const std::vector<std::string>& names, const std::vector<double>& values) {
  py::dict out;
  for (size_t i = 0; i < names.size(); ++i) out[py::str(names[i])] = values[i];
  return out;
}

InputLogs read_input_logs(const py::sequence& logs, const py::sequence& holdout,
                          double resample_s) {
  for (const auto& [set, name] : {std::pair{&logs, "logs"}, std::pair{&holdout, "holdout"}}) {
    if (py::isinstance<py::str>(*set) || py::isinstance<py::bytes>(*set)) {
      throw InputError(
          name, "", "a list of logs, not one path: [" + std::string(py::str(py::repr(*set))) + "]");
    }
  }
  if (py::len(logs) == 0) throw InputError("logs", "", "at least one training log is required");
  if (!(resample_s > 0.0 && resample_s <= 0.1)) {
    throw InputError("resample_s", "",
                     fmt::format("{} s, expected 0 < period <= 0.1 s", resample_s));
  }
  InputLogs in;
  DistinctLogs seen;
  const char* why =
      "a log both trained on and held out would make the held-out score a training score";
  seen.read(logs, "logs", resample_s, why, in.train);
  seen.read(holdout, "holdout", resample_s, why, in.holdout);
  seen.check_files();
  std::uint64_t h = kFnvOffsetBasis;
  for (const auto* set : {&in.train, &in.holdout})
    for (const InputLog& log : *set) h = fnv1a64(log.bytes, h);
  in.logs_hash = fnv1a64_label(h);
  return in;
}

struct IdentifyResult {
  IdentificationFile file;
  identify::IdentifyRunResult run;
  py::object summary;
  // How the logs were read, for rollout(): the joint, the arm (if any), the resampling.
  std::string joint;
  std::optional<plant::RobotDescription> robot;
  double resample_s = 0.005;
};

// The chosen model's free rollout on a log (read and resampled as the fit's logs were), with
// its 95% band: what the plots of `smc identify` show.
py::dict rollout(const IdentifyResult& r, const py::handle& log) {
  const InputLog in = input_log(log, "log", 0, r.resample_s);
  const identify::FitLog fit_log =
      r.robot ? identify::make_arm_fit_log(in.log, in.name, r.joint, *r.robot)
              : identify::make_fit_log(in.log, in.name, r.joint);
  std::vector<double> model;
  identify::PredictionBand band;
  {
    py::gil_scoped_release release;
    model = identify::simulate_fit(r.run.best(), fit_log, r.run.best_options());
    band = identify::prediction_band(r.run.best(), fit_log, r.run.best_options());
  }
  std::vector<double> time(fit_log.goal_rad.size());
  for (size_t k = 0; k < time.size(); ++k) time[k] = static_cast<double>(k) * fit_log.period_s;
  py::dict d;
  d["time_s"] = to_array(time);
  d["goal_rad"] = to_array(fit_log.goal_rad);
  d["measured_rad"] = to_array(fit_log.position_rad);
  d["model_rad"] = to_array(model);
  d["lower_rad"] = to_array(band.lower_rad);
  d["upper_rad"] = to_array(band.upper_rad);
  d["torque_on"] = to_array(fit_log.torque_on);
  return d;
}

// What identify_whole_arm returns: the per-joint files, the summary, the text and the fit's
// traces.
struct WholeArmResult {
  std::vector<IdentificationFile> files;
  py::object summary;
  std::string summary_yaml, text;
  std::string bootstrap_replicas_csv;           // OUT/bootstrap-replicas.csv ("" without)
  std::vector<identify::WholeArmTrace> traces;  // training logs, then held out
};

py::dict trace_dict(const identify::WholeArmTrace& t) {
  const size_t samples = t.goal_rad.empty() ? 0 : t.goal_rad.front().size();
  std::vector<double> time(samples);
  for (size_t k = 0; k < samples; ++k) time[k] = static_cast<double>(k) * t.period_s;
  const auto channel = [&](const std::vector<std::vector<double>>& c) {
    std::vector<const std::vector<double>*> cols;
    for (const auto& col : c) cols.push_back(&col);
    return columns_to_array(cols, samples);
  };
  py::dict d;
  d["name"] = t.name;
  d["joint_names"] = t.joints;
  d["time_s"] = to_array(time);
  d["goal_rad"] = channel(t.goal_rad);
  d["measured_rad"] = channel(t.measured_rad);
  d["model_rad"] = channel(t.model_rad);
  d["mae_rad"] = to_array(t.mae_rad);
  d["rms_rad"] = to_array(t.rms_rad);
  return d;
}

}  // namespace

void bind_identify(py::module_& m) {
  py::class_<IdentificationFile>(
      m, "IdentificationFile",
      "An identification (schema smc-identification/1, docs/formats.md): the chosen model's "
      "parameters ± σ, the derived converter constants, the friction bound, the scores, the "
      "per-log MAE and the provenance")
      .def_property_readonly(
          "model", [](const IdentificationFile& f) { return identify::model_name(f.model); })
      .def_readonly("joint", &IdentificationFile::joint)
      .def_property_readonly(
          "parameters",
          [](const IdentificationFile& f) {
            py::list l;
            for (const identify::Estimate& e : f.parameters) l.append(estimate_dict(e));
            return l;
          },
          "Dicts of name, unit, value, stddev, at_bound ('lower', 'upper', 'held' or ''), "
          "cv_stddev, in the fit's order")
      .def(
          "parameter",
          [](const IdentificationFile& f, const std::string& name) {
            const identify::Estimate* e = f.find_parameter(name);
            if (!e) throw py::key_error(name);
            return estimate_dict(*e);
          },
          py::arg("name"), "One parameter's dict (KeyError if the model has none of that name)")
      .def_property_readonly("derived", &derived_dict,
                             "B_e, α = k_t/R (value, stddev) and the K_s table (physical models)")
      .def_property_readonly("friction_bound", &bound_dict, "SPEC eq. (2) envelope or None")
      .def_property_readonly("prediction_band", &band_dict)
      .def_readonly("train_mae_rad", &IdentificationFile::train_mae_rad)
      .def_readonly("holdout_mae_rad", &IdentificationFile::holdout_mae_rad)
      .def_readonly("cv_scheme", &IdentificationFile::cv_scheme)
      .def_readonly("cv_mae_rad", &IdentificationFile::cv_mae_rad)
      .def_readonly("cost", &IdentificationFile::cost)
      .def_readonly("iterations", &IdentificationFile::iterations)
      .def_readonly("fit_time_s", &IdentificationFile::fit_time_s)
      .def_readonly("covariance_inflation", &IdentificationFile::covariance_inflation)
      .def_property_readonly(
          "logs",
          [](const IdentificationFile& f) {
            py::list l;
            for (const identify::ScoredLog& s : f.logs) {
              py::dict d;
              d["name"] = s.name;
              d["role"] = s.role;
              d["mae_rad"] = s.mae_rad;
              d["rms_rad"] = s.rms_rad;
              d["residual_lag1_autocorrelation"] = s.residual_lag1_autocorrelation;
              l.append(d);
            }
            return l;
          },
          "Per log: name, role (train or holdout), mae_rad, rms_rad, whiteness")
      .def_readonly("logs_hash", &IdentificationFile::logs_hash)
      .def_readonly("tool", &IdentificationFile::tool)
      .def_readonly("source", &IdentificationFile::source, "The file it was read from")
      .def_readonly("content_hash", &IdentificationFile::content_hash)
      .def("to_yaml", &identify::format_identification_file)
      .def("to_text", &identify::format_identification_text, "What `smc identify` prints")
      .def(
          "write",
          [](const IdentificationFile& f, const std::string& path) {
            identify::write_identification_file(path, f);
          },
          py::arg("path"), "Writes the file atomically")
      .def("__eq__",
           [](const IdentificationFile& a, const IdentificationFile& b) { return a == b; })
      .def("__repr__", [](const IdentificationFile& f) {
        return fmt::format("<smc.IdentificationFile {} of {}, train MAE {:.2f} mrad>",
                           identify::model_name(f.model), f.joint, 1e3 * f.train_mae_rad);
      });
  m.def("read_identification_file", &identify::read_identification_file, py::arg("path"),
        "InputError naming file, line and field");
  m.def("parse_identification_file", &identify::parse_identification_file, py::arg("text"),
        py::arg("source") = "<string>");

  py::class_<IdentifyResult>(m, "IdentifyResult", "What identify() returns")
      .def_readonly("file", &IdentifyResult::file,
                    "The identification (what `smc identify` writes to OUT/identification.yaml)")
      .def_readonly("summary", &IdentifyResult::summary, "As `smc identify --json` writes it")
      .def_property_readonly("selected_by",
                             [](const IdentifyResult& r) { return r.run.selected_by; })
      .def_property_readonly(
          "candidates",
          [](const IdentifyResult& r) {
            py::list l;
            for (size_t i = 0; i < r.run.candidates.size(); ++i) {
              const identify::IdentifyCandidate& c = r.run.candidates[i];
              py::dict d;
              d["label"] = c.label();
              d["train_mae_rad"] = c.fit.train_mae_rad;
              d["cv_scheme"] = c.cv.scheme;
              d["cv_mae_rad"] = c.cv.available() ? py::cast(c.cv.mae_rad) : py::none();
              d["fit_time_s"] = c.fit.fit_time_s;
              d["chosen"] = i == r.run.chosen;
              l.append(d);
            }
            return l;
          },
          "Every candidate tried (label, train_mae_rad, cv_scheme, cv_mae_rad, fit_time_s, "
          "chosen), in order")
      .def("rollout", &rollout, py::arg("log"),
           "The chosen model's free rollout on a log (a path or a ServoLog, read as the fit's "
           "logs were): dict of time_s, goal_rad, measured_rad, model_rad, lower_rad and "
           "upper_rad (its 95% band), torque_on");

  m.def(
      "identify",
      [](const py::sequence& logs, const py::sequence& holdout, const std::string& model,
         const std::string& joint, std::optional<plant::RobotDescription> robot, double resample_s,
         double p_divisor, const std::vector<std::string>& losses,
         const std::vector<double>& segments_s, double coverage, const py::object& progress) {
        const auto require = [](bool ok, const char* field, const std::string& expected) {
          if (!ok) throw InputError(field, "", expected);
        };
        require(!segments_s.empty(), "segments_s", "expected at least one length");
        for (const double seg : segments_s) {
          require(seg >= 0.0 && seg <= 3600.0, "segments_s",
                  fmt::format("{} s, expected 0 (off) or a positive length", seg));
        }
        require(!losses.empty(), "losses", "expected squares, huber or both");
        std::vector<bool> robust;
        for (const std::string& l : losses) {
          require(l == "squares" || l == "huber", "losses",
                  fmt::format("'{}', expected squares or huber", l));
          robust.push_back(l == "huber");
        }
        require(coverage > 0.5 && coverage < 1.0, "coverage",
                fmt::format("{}, expected 0.5 < coverage < 1", coverage));
        require(p_divisor > 0.0 && std::isfinite(p_divisor), "p_divisor",
                fmt::format("{}, expected > 0", p_divisor));
        identify::IdentifyRunOptions run;
        try {
          run.models = identify::candidate_models(model);
        } catch (const std::invalid_argument& e) {
          throw InputError("model", "", e.what());
        }
        run.fit.p_divisor = p_divisor;
        if (robot) identify::use_robot_servo(*robot, joint, run.fit);
        run.robust_losses = robust;
        run.segments_s = segments_s;
        run.coverage = coverage;
        const InputLogs inputs = read_input_logs(logs, holdout, resample_s);
        const auto fit_logs = [&](const std::vector<InputLog>& set) {
          std::vector<identify::FitLog> out;
          for (const InputLog& in : set) {
            out.push_back(robot ? identify::make_arm_fit_log(in.log, in.name, joint, *robot)
                                : identify::make_fit_log(in.log, in.name, joint));
          }
          return out;
        };
        const std::vector<identify::FitLog> train = fit_logs(inputs.train),
                                            held = fit_logs(inputs.holdout);
        const std::string& logs_hash = inputs.logs_hash;

        // The progress callback runs on this thread with the GIL; an exception it raises
        // stops the run and is raised again here.
        std::optional<py::error_already_set> callback_error;
        identify::IdentifyProgress on_progress;
        if (!progress.is_none()) {
          on_progress = [&](const identify::IdentifyCandidate& c,
                            const identify::ServoFitResult* fit) {
            if (callback_error) return;
            py::gil_scoped_acquire acquire;
            try {
              py::dict d;
              d["label"] = c.label();
              d["done"] = fit != nullptr;
              d["train_mae_rad"] = fit ? py::cast(fit->train_mae_rad) : py::none();
              d["cv_mae_rad"] = fit && c.cv.available() ? py::cast(c.cv.mae_rad) : py::none();
              progress(d);
            } catch (py::error_already_set& e) {
              callback_error = std::move(e);
              throw std::runtime_error("the progress callback raised");
            }
          };
        }
        IdentifyResult result;
        try {
          py::gil_scoped_release release;
          result.run = identify::run_identification(train, held, run, on_progress);
        } catch (const std::runtime_error&) {
          if (callback_error) throw *callback_error;
          throw;
        }
        result.joint = joint;
        result.robot = robot;
        result.resample_s = resample_s;
        result.file = identify::make_identification_file(result.run, joint, logs_hash,
                                                         "smc.identify " SMC_VERSION);
        result.summary =
            to_python(nlohmann::json(identify::make_identify_summary(result.run, result.file, "")));
        return result;
      },
      py::arg("logs"), py::kw_only(), py::arg("holdout") = py::tuple(),
      py::arg("model") = "load-dependent", py::arg("joint") = "pendulum",
      py::arg("robot") = py::none(), py::arg("resample_s") = 0.005, py::arg("p_divisor") = 256.0,
      py::arg("losses") = std::vector<std::string>{"squares"},
      py::arg("segments_s") = std::vector<double>{0.0, 1.0}, py::arg("coverage") = 0.99,
      py::arg("progress") = py::none(),
      "`smc identify` (one joint): every candidate (model × segment length × loss) "
      "cross-validated on the training logs, the lowest CV MAE kept, then the held-out logs "
      "scored once. logs and holdout: paths (SPEC §7 CSV or the shared JSON logs) or "
      "ServoLog objects (ServoLog.from_arrays for arrays). model: a name, several separated "
      "by commas, or 'all'. robot: the load is that arm's joint instead of the log's "
      "pendulum. progress(dict) is called before and after each candidate. The GIL is "
      "released while it fits.");

  py::class_<WholeArmResult>(m, "WholeArmResult", "What identify_whole_arm() returns")
      .def_readonly("files", &WholeArmResult::files,
                    "One IdentificationFile per joint (what OUT/<joint>.identification.yaml holds)")
      .def_readonly("summary", &WholeArmResult::summary,
                    "As `smc identify --whole-arm --json` writes it")
      .def_readonly("summary_yaml", &WholeArmResult::summary_yaml, "OUT/whole-arm.yaml's text")
      .def_readonly("text", &WholeArmResult::text, "What `smc identify --whole-arm` prints")
      .def_readonly("bootstrap_replicas_csv", &WholeArmResult::bootstrap_replicas_csv,
                    "With bootstrap: each replica's estimates, OUT/bootstrap-replicas.csv's text "
                    "(empty without)")
      .def_property_readonly(
          "traces",
          [](const WholeArmResult& r) {
            py::list l;
            for (const identify::WholeArmTrace& t : r.traces) l.append(trace_dict(t));
            return l;
          },
          "Per log (training, then held out): name, joint_names, time_s (T), goal_rad, "
          "measured_rad and model_rad (T × n: the fitted arm's free rollout), mae_rad, rms_rad");
  m.def(
      "identify_whole_arm",
      [](const plant::RobotDescription& robot, const py::sequence& logs,
         const py::sequence& holdout, double resample_s, int max_iterations, bool fit_payload,
         double prior_spread, double prior_noise_rad, const std::string& ticks,
         const py::object& reading_noise_rad, int bootstrap, double deviation_window_s,
         double function_tolerance, bool fit_offsets, int simulated_deviations) {
        identify::WholeArmOptions o;
        if (simulated_deviations == 1 || simulated_deviations < 0 || simulated_deviations > 10000) {
          throw InputError(
              "simulated_deviations", "",
              fmt::format("{}, expected 0 (none) or 2..10000 replicas", simulated_deviations));
        }
        o.simulated_deviation_replicas = simulated_deviations;
        if (!(function_tolerance >= 1e-12 && function_tolerance <= 1e-2)) {
          throw InputError("function_tolerance", "",
                           fmt::format("{}, expected 1e-12..0.01", function_tolerance));
        }
        o.function_tolerance = function_tolerance;
        if (!(deviation_window_s >= 0.005 && deviation_window_s <= 60.0)) {
          throw InputError(
              "deviation_window_s", "",
              fmt::format("{}, expected a window in 0.005..60 [s]", deviation_window_s));
        }
        o.deviation_window_s = deviation_window_s;
        if (bootstrap == 1 || bootstrap < 0 || bootstrap > 200) {
          throw InputError("bootstrap", "",
                           fmt::format("{}, expected 0 (none) or 2..200 replicas", bootstrap));
        }
        try {
          o.ticks = identify::parse_tick_model(ticks);
        } catch (const std::invalid_argument& e) {
          throw InputError("ticks", "", e.what());
        }
        if (max_iterations < 1 || max_iterations > 1000) {
          throw InputError("max_iterations", "",
                           fmt::format("{}, expected 1..1000", max_iterations));
        }
        if (!(prior_spread >= 0.0 && prior_spread <= 10.0)) {
          throw InputError("prior_spread", "", fmt::format("{}, expected 0..10", prior_spread));
        }
        if (!(prior_noise_rad > 0.0) || !std::isfinite(prior_noise_rad)) {
          throw InputError("prior_noise_rad", "",
                           fmt::format("{}, expected a noise > 0 [rad]", prior_noise_rad));
        }
        if (py::isinstance<py::bool_>(reading_noise_rad)) {
          throw InputError("reading_noise_rad", "",
                           "a bool, expected a noise in 0..0.1 [rad] or 'fit'");
        }
        try {
          if (py::isinstance<py::str>(reading_noise_rad)) {
            const std::string v = reading_noise_rad.cast<std::string>();
            if (v != "fit") {  // a number is passed as one, not as its text
              throw std::invalid_argument("'" + v + "': expected a noise in 0..0.1 [rad] or 'fit'");
            }
            identify::set_reading_noise(o, v);
          } else {
            double v = 0.0;
            try {
              v = reading_noise_rad.cast<double>();
            } catch (const py::cast_error&) {
              throw InputError("reading_noise_rad", "",
                               "expected a noise in 0..0.1 [rad] or 'fit', got " +
                                   py::repr(reading_noise_rad).cast<std::string>());
            }
            identify::set_reading_noise(o, v);
          }
        } catch (const std::invalid_argument& e) {
          throw InputError("reading_noise_rad", "", e.what());
        }
        const InputLogs inputs = read_input_logs(logs, holdout, resample_s);
        std::vector<plant::ServoLog> train_logs, held_logs;
        std::vector<std::string> train_names, held_names;
        for (const InputLog& in : inputs.train) {
          train_logs.push_back(in.log);
          train_names.push_back(in.name);
        }
        for (const InputLog& in : inputs.holdout) {
          held_logs.push_back(in.log);
          held_names.push_back(in.name);
        }
        o.max_iterations = max_iterations;
        o.fit_payload = fit_payload;
        o.fit_position_offsets = fit_offsets;
        o.prior_relative_spread = prior_spread;
        o.prior_noise_rad = prior_noise_rad;
        WholeArmResult r;
        std::vector<identify::WholeArmTrace> train_traces, held_traces;
        std::vector<std::string> names;
        nlohmann::json summary;
        {
          py::gil_scoped_release release;
          identify::WholeArmFit fit = identify::fit_whole_arm(robot, train_logs, train_names, o);
          if (bootstrap > 0) {
            identify::WholeArmBootstrapOptions bo;
            bo.replicas = bootstrap;
            identify::bootstrap_whole_arm(fit, robot, train_logs, train_names, o, bo);
            r.bootstrap_replicas_csv = identify::format_bootstrap_replicas(fit);
          }
          for (size_t k = 0; k < train_logs.size(); ++k)
            train_traces.push_back(
                identify::whole_arm_trace(fit, robot, train_logs[k], train_names[k], o));
          for (size_t k = 0; k < held_logs.size(); ++k)
            held_traces.push_back(
                identify::whole_arm_trace(fit, robot, held_logs[k], held_names[k], o));
          const std::string tool = "smc.identify_whole_arm " SMC_VERSION;
          r.files = identify::whole_arm_identification_files(fit, robot, train_traces, held_traces,
                                                             inputs.logs_hash, tool);
          for (const IdentificationFile& f : r.files)
            names.push_back(f.joint + ".identification.yaml");
          r.summary_yaml = identify::format_whole_arm_summary(fit, robot, train_traces, held_traces,
                                                              names, inputs.logs_hash, tool);
          r.text = identify::format_whole_arm_text(fit, train_traces, held_traces, &robot);
          r.traces = train_traces;
          r.traces.insert(r.traces.end(), held_traces.begin(), held_traces.end());
          summary = identify::whole_arm_json(fit, train_traces, held_traces, names);
        }
        r.summary = to_python(summary);
        return r;
      },
      py::arg("robot"), py::arg("logs"), py::kw_only(), py::arg("holdout") = py::tuple(),
      py::arg("resample_s") = 0.005, py::arg("max_iterations") = 60, py::arg("fit_payload") = true,
      py::arg("prior_spread") = 0.0, py::arg("prior_noise_rad") = 0.0005,
      py::arg("ticks") = "staircase", py::arg("reading_noise_rad") = py::str("fit"),
      py::arg("bootstrap") = 0, py::arg("deviation_window_s") = 0.5,
      py::arg("function_tolerance") = identify::WholeArmOptions{}.function_tolerance,
      py::arg("fit_offsets") = false,
      py::arg("simulated_deviations") = identify::WholeArmOptions{}.simulated_deviation_replicas,
      "`smc identify --robot R --whole-arm`: every joint's servo (k_t, R, armature, friction), "
      "the payload's mass and centre of mass (fit_payload) and the read delay at once, through "
      "the arm's rigid-body dynamics, fitted to every joint's logged position (logs: paths or "
      "ServoLog objects with every joint); the held-out logs scored with the fit. prior_spread "
      "> 0 (= --prior-spread): Gaussian priors on the robot file's values, that fraction their "
      "standard deviation, weighed against prior_noise_rad of position noise. ticks (= --ticks): "
      "staircase, goals or none, how the rollout takes the firmware's whole ticks. "
      "reading_noise_rad (= --reading-noise): the logged positions are whole ticks after "
      "Gaussian noise and are compared with their expected value, that noise fitted with the "
      "rest ('fit', the default: 0.05 to 1 tick) or given (> 0, [rad]); 0, compared with the "
      "position itself. bootstrap (= --bootstrap): the deviations from that many parametric-"
      "bootstrap replicas (each one fit more; 0: the linearised ones). deviation_window_s (= "
      "--deviation-window): the linearised deviations' sandwich window [s]. function_tolerance (= "
      "--function-tolerance): Levenberg–Marquardt stops when an iteration lowers the cost by "
      "less than this fraction of it. fit_offsets (= --fit-offsets): each joint's encoder offset "
      "too (summary joints.<j>.position_offset_rad), the calibration error between its reading "
      "and its angle in the robot's kinematics. simulated_deviations (= "
      "--simulated-deviations): the linearised deviations from that many replicas made by the "
      "fit's own model with the noise in the firmware (64 by default; 0: from the residuals' "
      "sandwich, which deviation_window_s sets, as where the replicas are declined). The GIL is "
      "released "
      "while it fits.");

  m.def(
      "whole_arm_information",
      [](const plant::RobotDescription& robot, const py::sequence& logs, double resample_s,
         bool fit_payload) {
        const InputLogs inputs = read_input_logs(logs, py::list(), resample_s);
        std::vector<plant::ServoLog> train;
        std::vector<std::string> names;
        for (const InputLog& in : inputs.train) {
          train.push_back(in.log);
          names.push_back(in.name);
        }
        identify::WholeArmOptions o;
        o.ticks = identify::WholeArmOptions::TickModel::kGoals;  // as `smc excite` scores
        o.fit_payload = fit_payload;
        identify::WholeArmInformation info;
        {
          py::gil_scoped_release release;
          info = identify::whole_arm_information(robot, train, names, o);
        }
        py::dict out;
        out["parameters"] = info.parameters;
        out["rank"] = info.rank;
        out["log_det"] = info.log_det;
        out["condition_number"] = info.condition_number;
        out["values"] = named_dict(info.names, info.values);
        out["deviation_per_rad"] = named_dict(info.names, info.deviation_per_rad);
        out["uninformed_parameters"] = info.uninformed_parameters;
        out["worst_parameter"] = info.worst_parameter;
        out["worst_relative_deviation_per_rad"] = info.worst_relative_deviation_per_rad;
        return out;
      },
      py::arg("robot"), py::arg("logs"), py::kw_only(), py::arg("resample_s") = 0.005,
      py::arg("fit_payload") = true,
      "How much recorded or simulated logs (paths or ServoLogs, as identify_whole_arm takes) "
      "inform the whole-arm fit at the robot's values, before fitting: `smc excite`'s "
      "criterion for these logs together. A dict: parameters, rank, log_det, condition_number, "
      "values and deviation_per_rad by parameter name (the linearised deviation per rad of "
      "reading noise with continuous readings, a lower bound for whole ticks; inf where a "
      "direction is not informed), uninformed_parameters, worst_parameter and "
      "worst_relative_deviation_per_rad (over the servo parameters and the payload's mass).");

  using identify::ExcitationDesign;
  py::class_<ExcitationDesign>(m, "ExcitationDesign",
                               "What design_excitation() returns (`smc excite`'s design)")
      .def_readonly("joints", &ExcitationDesign::joints)
      .def_readonly("duration_s", &ExcitationDesign::duration_s,
                    "Rounded up to whole periods of the base frequency [s]")
      .def_readonly("sample_period_s", &ExcitationDesign::sample_period_s)
      .def_property_readonly(
          "time_s", [](const ExcitationDesign& d) { return to_array(d.time_s); }, "(T) [s]")
      .def_property_readonly(
          "goal_rad",
          [](const ExcitationDesign& d) {
            std::vector<const std::vector<double>*> cols;
            for (const auto& g : d.goal_rad) cols.push_back(&g);
            return columns_to_array(cols, d.time_s.size());
          },
          "(T × n) goal positions [rad]")
      .def_readonly("frequencies_hz", &ExcitationDesign::frequencies_hz, "Per joint [Hz]")
      .def_readonly("amplitude_rad", &ExcitationDesign::amplitude_rad,
                    "Per joint: its peak excursion from home [rad]")
      .def_readonly("peak_velocity_rad_s", &ExcitationDesign::peak_velocity_rad_s,
                    "Per joint: the goal's peak speed [rad/s]")
      .def_readonly("candidate_log_det", &ExcitationDesign::candidate_log_det,
                    "Per candidate: ln det of the fit's relative information (its log with the "
                    "given ones)")
      .def_readonly("candidate_worst_deviation", &ExcitationDesign::candidate_worst_deviation,
                    "Per candidate: its largest relative deviation of a servo parameter or the "
                    "payload's mass, per rad of reading noise")
      .def_readonly("candidate_uninformed", &ExcitationDesign::candidate_uninformed,
                    "Per candidate: its servo parameters and payload mass with no deviation (a "
                    "direction its log, with the given ones, does not inform)")
      .def_readonly("chosen", &ExcitationDesign::chosen, "The candidate kept (0-based)")
      .def_property_readonly(
          "predicted_deviation_per_rad",
          [](const ExcitationDesign& d) {
            return named_dict(d.information.names, d.information.deviation_per_rad);
          },
          "The kept candidate's linearised deviation per rad of reading noise, by parameter, "
          "its log together with the given ones (continuous readings: a lower bound; `smc "
          "excite --noise` prints them)")
      .def_property_readonly(
          "design_values",
          [](const ExcitationDesign& d) {
            return named_dict(d.information.names, d.information.values);
          },
          "The values the design was scored at (the robot file's), by parameter")
      .def_property_readonly(
          "worst_parameter",
          [](const ExcitationDesign& d) { return d.information.worst_parameter; },
          "The servo parameter or payload mass with the largest relative deviation")
      .def_readonly("simulated_log", &ExcitationDesign::simulated_log,
                    "The kept candidate's simulated log (the robot file's arm, its coasts and "
                    "torque_off_s applied), for the next design's given=")
      .def_property_readonly(
          "coasts",
          [](const ExcitationDesign& d) {
            py::list out;
            for (const plant::TorqueOffInterval& c : d.coasts)
              out.append(py::make_tuple(c.start_s, c.end_s, c.joints));
            return out;
          },
          "The coasts (coast=...) as torque_off_s entries: [(start, end, [joint])] [s]")
      .def_property_readonly(
          "log_det", [](const ExcitationDesign& d) { return d.information.log_det; },
          "The kept candidate's ln det")
      .def_property_readonly(
          "rank", [](const ExcitationDesign& d) { return d.information.rank; },
          "Rank of its information matrix")
      .def_property_readonly(
          "parameters", [](const ExcitationDesign& d) { return d.information.parameters; },
          "Parameters the information counts")
      .def_property_readonly(
          "condition_number",
          [](const ExcitationDesign& d) { return d.information.condition_number; })
      .def("to_csv", &identify::format_goal_csv,
           "The goal trajectory CSV's text (t, q_cmd.<joint>... [rad]; what `smc excite --out` "
           "writes)")
      .def(
          "write",
          [](const ExcitationDesign& d, const std::string& path) {
            write_file_atomic(path, identify::format_goal_csv(d));
          },
          py::arg("path"), "Writes the goal trajectory CSV atomically")
      .def("__repr__", [](const ExcitationDesign& d) {
        return fmt::format("<smc.ExcitationDesign {} joints, {} s, candidate {} of {}>",
                           d.joints.size(), d.duration_s, d.chosen + 1, d.candidate_log_det.size());
      });
  m.def(
      "design_excitation",
      [](const plant::RobotDescription& robot, double duration_s, double base_frequency_hz,
         int harmonics, double amplitude_rad, double limit_fraction, double velocity_fraction,
         double ramp_s, int candidates, std::uint64_t seed, double sample_period_s,
         const py::sequence& torque_off_s, const std::vector<std::string>& coast, int coasts,
         double coast_s, const std::string& criterion, const py::sequence& given,
         const py::object& progress) {
        identify::ExcitationDesignOptions o;
        o.duration_s = duration_s;
        o.base_frequency_hz = base_frequency_hz;
        o.harmonics_per_joint = harmonics;
        o.max_amplitude_rad = amplitude_rad;
        o.limit_fraction = limit_fraction;
        o.velocity_fraction = velocity_fraction;
        o.ramp_s = ramp_s;
        o.candidates = candidates;
        o.seed = seed;
        o.sample_period_s = sample_period_s;
        o.torque_off = to_torque_off(torque_off_s, "torque_off_s");
        o.coast_joints = coast;
        o.coasts_per_joint = coasts;
        o.coast_s = coast_s;
        plant::check_torque_off_joints(o.torque_off, robot.arm, "torque_off_s");
        if (py::isinstance<py::str>(given) || py::isinstance<py::bytes>(given)) {
          throw InputError(
              "given", "",
              "a list of logs, not one path: [" + std::string(py::str(py::repr(given))) + "]");
        }
        static const std::map<std::string, std::string> kArguments = {
            {"--criterion", "criterion"},
            {"--duration", "duration_s"},
            {"--base-frequency", "base_frequency_hz"},
            {"--harmonics", "harmonics"},
            {"--amplitude", "amplitude_rad"},
            {"--limit-fraction", "limit_fraction"},
            {"--velocity-fraction", "velocity_fraction"},
            {"--ramp", "ramp_s"},
            {"--candidates", "candidates"},
            {"--sample-period", "sample_period_s"},
            {"--torque-off", "torque_off_s"},
            {"--coast", "coast"},
            {"--coasts", "coasts"},
            {"--coast-duration", "coast_s"}};
        try {
          o.criterion = identify::parse_criterion(criterion);
          o.validate();
        } catch (const InputError& e) {
          rethrow_with_argument_name(e, kArguments);
        }
        // The logs in hand, once each (as --given: a log twice would count twice), on the
        // design's grid.
        {
          DistinctLogs seen;
          std::vector<InputLog> logs;
          seen.read(given, "given", o.sample_period_s, "each counts once", logs);
          seen.check_files();
          for (InputLog& in : logs) {
            o.given_logs.push_back(std::move(in.log));
            o.given_sources.push_back(std::move(in.name));
          }
        }
        // After each candidate, on this thread with the GIL: Ctrl-C is looked for and the
        // progress callback called; either stops the design, raised again here.
        std::optional<py::error_already_set> callback_error;
        const identify::DesignProgress on_progress =
            [&](int i, int n, const identify::WholeArmInformation& info) {
              if (callback_error) return;
              py::gil_scoped_acquire acquire;
              try {
                if (PyErr_CheckSignals() != 0) throw py::error_already_set();
                if (!progress.is_none()) progress(i, n, info.log_det);
              } catch (py::error_already_set& e) {
                callback_error = std::move(e);
                throw std::runtime_error("the progress callback raised");
              }
            };
        try {
          py::gil_scoped_release release;
          return identify::design_excitation(robot, o, on_progress);
        } catch (const InputError& e) {  // the design's own checks (--harmonics, --amplitude)
          rethrow_with_argument_name(e, kArguments);
        } catch (const std::runtime_error&) {
          if (callback_error) throw *callback_error;
          throw;
        }
      },
      py::arg("robot"), py::kw_only(), py::arg("duration_s") = 20.0,
      py::arg("base_frequency_hz") = 0.1, py::arg("harmonics") = 4, py::arg("amplitude_rad") = 0.6,
      py::arg("limit_fraction") = 0.8, py::arg("velocity_fraction") = 0.8, py::arg("ramp_s") = 1.0,
      py::arg("candidates") = 8, py::arg("seed") = 1, py::arg("sample_period_s") = 0.005,
      py::arg("torque_off_s") = py::list(), py::arg("coast") = std::vector<std::string>{},
      py::arg("coasts") = 4, py::arg("coast_s") = 0.5, py::arg("criterion") = "log-det",
      py::arg("given") = py::list(), py::arg("progress") = py::none(),
      "`smc excite --robot R`: a multi-joint goal trajectory for identify_whole_arm, per joint "
      "a sum of harmonics of base_frequency_hz on harmonic numbers no other joint uses, within "
      "the joint limits (limit_fraction of the room from home, at most amplitude_rad) and the "
      "servos' no-load speed (velocity_fraction), faded in and out over ramp_s; of `candidates` "
      "random phase draws (seed), the one whose simulated log gives the whole-arm fit the "
      "largest ln det of its information. torque_off_s: [(start, end)] [s] intervals with "
      "torque off in the scoring simulation ((start, end, [joint, ...]) for those joints') (= "
      "--torque-off; simulate the recording with the "
      "same). coast, coasts, coast_s: --coast (['auto'] for the joints gravity never "
      "loads), --coasts, --coast-duration (the picked intervals in the result's coasts). "
      "criterion: `log-det` (D-optimal) or `worst-deviation` (the smallest "
      "largest relative deviation of a servo parameter or the payload's mass, = --criterion). "
      "given: logs (paths or ServoLogs, resampled to sample_period_s) the fit will also be "
      "given, every candidate scored together with them (= --given; an earlier design's "
      "simulated_log, or a recording). progress(i, n, log_det) after each candidate. The GIL "
      "is released while it designs.");
}

}  // namespace smc::python
