// Tuning batches (smc::tune): `smc tune` in this process, job after job, with a progress
// callback; the gain files it writes are read with load_gain_file.
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "common.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/tune/batch.h"
#include "smc/tune/batch_summary.h"
#include "smc/tune/job.h"

namespace smc::python {

void bind_tune(py::module_& m) {
  m.def(
      "batch_jobs",
      [](const std::string& batch) {
        py::list out;
        for (const tune::TuneJob& job : tune::load_batch(batch)) {
          py::dict d;
          d["name"] = job.name;
          d["robot"] = job.robot;
          d["controller"] = job.controller;
          d["train_scenarios"] = job.train_scenarios;
          d["holdout_scenarios"] = job.holdout_scenarios;
          out.append(d);
        }
        return out;
      },
      py::arg("batch"),
      "The jobs of a batch file (smc-batch/1): dicts of name, robot, controller, "
      "train_scenarios, holdout_scenarios (InputError naming the batch's line and field)");
  m.def(
      "tune",
      [](const std::string& batch, const std::string& out_dir, int threads,
         std::optional<std::string> job_name, std::optional<std::string> robot,
         const py::object& progress) {
        if (threads < 1 || threads > 64) {
          throw InputError("threads", "", fmt::format("{}, expected 1..64", threads));
        }
        const std::vector<tune::TuneJob> jobs = tune::select_jobs(
            tune::load_batch(batch), robot.value_or(""), job_name.value_or(""), batch, "job");
        // Every job checked before the first runs: a bad job writes nothing.
        for (size_t i = 0; i < jobs.size(); ++i) tune::prepare_job(jobs[i], i, batch, threads);

        // Between evaluations (on the tuner's thread, with the GIL): Ctrl-C, and the callback.
        // Either stops the run (its checkpoint keeps every finished evaluation: run again to
        // resume) and is raised here.
        std::optional<py::error_already_set> python_error;
        tune::BatchSummary summary;
        const auto t0 = std::chrono::steady_clock::now();
        for (size_t i = 0; i < jobs.size(); ++i) {
          const tune::TuneJob& job = jobs[i];
          const auto between = [&](const tune::TuneProgress& p) {
            py::gil_scoped_acquire acquire;
            try {
              if (PyErr_CheckSignals() != 0) throw py::error_already_set();
              if (!progress.is_none()) {
                py::dict d;
                d["job"] = job.name;
                d["evaluation"] = p.evaluation;
                d["budget"] = p.budget;
                d["cost"] = p.cost;
                d["best_cost"] = p.best_cost;
                d["from_checkpoint"] = p.from_checkpoint;
                progress(d);
              }
            } catch (py::error_already_set& e) {
              python_error = std::move(e);
              throw std::runtime_error("stopped from Python");
            }
          };
          const tune::PreparedJob prepared = tune::prepare_job(job, i, batch, threads);
          tune::JobResult r;
          try {
            py::gil_scoped_release release;
            r = tune::run_job(
                job, prepared,
                {.out_dir = out_dir, .tool = "smc.tune " SMC_VERSION, .progress = between});
          } catch (const std::exception&) {
            if (python_error) throw *python_error;
            throw;
          }
          summary.jobs.push_back(r.summary);
        }
        summary.wall_time_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        summary.ranks = 1;
        summary.threads_per_rank = threads;
        return to_python(nlohmann::json(summary));
      },
      py::arg("batch"), py::arg("out_dir") = "tune-out", py::kw_only(), py::arg("threads") = 2,
      py::arg("job") = py::none(), py::arg("robot") = py::none(), py::arg("progress") = py::none(),
      "`smc tune --batch BATCH --out OUT_DIR` in this process: each job tuned from its "
      "default gains (resuming from its checkpoint in out_dir), scored on its held-out "
      "scenarios and exported to out_dir/<job>.gains.yaml; the same gain files as the command "
      "line. job: only this one; robot: every job on this robot. progress(dict of job, "
      "evaluation, budget, cost, best_cost, from_checkpoint) after each evaluation; an "
      "exception it raises, or Ctrl-C, stops the run with its checkpoint kept. Returns the "
      "summary `smc tune --json` writes. The GIL is released while it runs.");
}

}  // namespace smc::python
