// `smc tune`: gain optimisation batches (SPEC §6), job after job (smc/tune/job.h), with the
// console progress, a convergence plot per job and the JSON summary (smc/tune/batch_summary.h).
#include <fmt/format.h>
#include <unistd.h>
#include <cmath>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.h"
#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/report/plot.h"
#include "smc/tune/batch.h"
#include "smc/tune/batch_summary.h"
#include "smc/tune/distributed.h"
#include "smc/tune/job.h"

namespace smc::app {
namespace {

namespace fs = std::filesystem;

struct TuneArgs {
  std::string batch;
  std::string out = "tune-out";
  std::string json;
  std::string robot;  // --robot: replaces every job's robot
  std::string job;    // --job: only this job of the batch
  int threads = 2;
  bool quiet = false;
};

// The console line of each evaluation: a progress bar on a terminal, every tenth otherwise.
std::function<void(const tune::TuneProgress&)> progress_printer(const tune::TuneJob& job,
                                                                const TuneArgs& a, bool tty) {
  if (a.quiet) return {};
  const auto t0 = std::chrono::steady_clock::now();
  return [name = job.name, tty, t0](const tune::TuneProgress& p) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta = p.evaluation > 0 ? elapsed / p.evaluation * (p.budget - p.evaluation) : 0.0;
    if (tty) {
      const int width = 30, filled = p.budget > 0 ? width * p.evaluation / p.budget : 0;
      std::fprintf(stderr, "\r  %s [%s%s] %d/%d best %.5g ETA %.0f s   ", name.c_str(),
                   std::string(static_cast<size_t>(std::min(filled, width)), '#').c_str(),
                   std::string(static_cast<size_t>(std::max(0, width - filled)), '.').c_str(),
                   p.evaluation, p.budget, p.best_cost, eta);
    } else if (p.evaluation % 10 == 0 || p.evaluation == 1) {
      std::fprintf(stderr, "  %s: evaluation %d/%d, best cost %.5g, ETA %.0f s\n", name.c_str(),
                   p.evaluation, p.budget, p.best_cost, eta);
    }
  };
}

// The console line inside one long evaluation (thousands of scenarios, or long ones): once it
// has run for 2 s, its scenarios done, every 0.5 s on a terminal and every 10 s otherwise.
std::function<void(const char*, std::size_t, std::size_t)> scenario_printer(
    const tune::TuneJob& job, const TuneArgs& a, bool tty) {
  if (a.quiet) return {};
  using Clock = std::chrono::steady_clock;
  struct State {
    Clock::time_point evaluation_start = Clock::now(), last_print{};
  };
  return [name = job.name, tty, state = std::make_shared<State>()](
             const char* what, std::size_t done, std::size_t total) {
    const Clock::time_point now = Clock::now();
    if (done >= total) {  // this evaluation is over: the next one starts now
      state->evaluation_start = now;
      return;
    }
    const double running = std::chrono::duration<double>(now - state->evaluation_start).count();
    const double since_print = std::chrono::duration<double>(now - state->last_print).count();
    if (running < 2.0 || since_print < (tty ? 0.5 : 10.0)) return;
    state->last_print = now;
    if (tty) {
      std::fprintf(stderr, "\r  %s: %s: scenario %zu/%zu, %.0f s into this evaluation      ",
                   name.c_str(), what, done, total, running);
    } else {
      std::fprintf(stderr, "  %s: %s: scenario %zu/%zu, %.0f s into this evaluation\n",
                   name.c_str(), what, done, total, running);
    }
  };
}

// The batch's jobs, with --robot and --job applied.
std::vector<tune::TuneJob> batch_jobs(const TuneArgs& a) {
  return tune::select_jobs(tune::load_batch(a.batch), a.robot, a.job, a.batch, "--job");
}

int run_batch(const TuneArgs& a, tune::Communicator& comm) {
  std::vector<tune::TuneJob> jobs = batch_jobs(a);
  // Every job checked before the first runs, so that a bad job writes nothing; each is built
  // again when it runs (holding all jobs' simulated arms at once would cost memory).
  for (size_t i = 0; i < jobs.size(); ++i) {
    print_robot_notes(tune::prepare_job(jobs[i], i, a.batch, a.threads).robot);
  }
  const int ranks = comm.size();
  if (!a.quiet && ranks > 1) {
    std::printf("tune: %d ranks x %d threads (%s)\n", ranks, a.threads, comm.description().c_str());
  }
  const auto t0 = std::chrono::steady_clock::now();
  const bool tty = !a.quiet && ::isatty(STDERR_FILENO);
  tune::BatchSummary summary;
  std::map<long long, long long> round_tasks;  // over the jobs
  for (size_t i = 0; i < jobs.size(); ++i) {
    const tune::TuneJob& job = jobs[i];
    if (!a.quiet) {
      std::printf("tune: job %s (%s on %s, %d + %d scenarios, %d threads)\n", job.name.c_str(),
                  job.controller.c_str(), job.robot.c_str(), job.train_scenarios,
                  job.holdout_scenarios, a.threads);
    }
    if (!a.quiet && ranks > job.train_scenarios && job.optimizer.local_starts == 1 &&
        job.optimizer.global_algorithm != tune::kLatinHypercube) {
      std::printf(
          "  note: %d ranks for %d training scenarios, one candidate at a time: %d of them idle "
          "in each round (a batch-evaluating search, optimizer.global: %s, uses them)\n",
          ranks, job.train_scenarios, ranks - job.train_scenarios, tune::kLatinHypercube);
    }
    const tune::PreparedJob prepared = tune::prepare_job(job, i, a.batch, a.threads);
    std::optional<tune::JobRanks> job_ranks;
    if (comm.distributed()) job_ranks.emplace(comm, i, prepared);
    const tune::JobResult r = tune::run_job(job, prepared,
                                            {.out_dir = a.out,
                                             .tool = "smc " SMC_VERSION,
                                             .progress = progress_printer(job, a, tty),
                                             .scenarios = scenario_printer(job, a, tty),
                                             .ranks = job_ranks ? &*job_ranks : nullptr});
    if (job_ranks) {
      summary.communication_rounds += job_ranks->rounds();
      summary.rounds_s += job_ranks->seconds();
      for (const auto& [tasks, rounds] : job_ranks->round_tasks()) round_tasks[tasks] += rounds;
      job_ranks->end();
    }
    if (tty) std::fprintf(stderr, "\n");
    const tune::JobSummary& s = r.summary;
    report::plot_convergence(r.tuning.best_cost_history,
                             (fs::path(a.out) / (job.name + ".convergence.png")).string(),
                             job.name + ": best cost per evaluation");
    if (!a.quiet) {
      std::printf("  %s: %s\n", job.name.c_str(), r.tuning.brief().c_str());
      std::printf(
          "    held out (%zu scenarios): cost %.5g -> %.5g (%+.1f%%), RMS error %.2f -> %.2f "
          "mrad (kinematic %.2f mrad, ratio %.3f)\n",
          r.holdout_scenarios, s.holdout_default_cost, s.holdout_tuned_cost,
          100.0 * (s.holdout_tuned_cost / s.holdout_default_cost - 1.0),
          1e3 * s.holdout_default_rms_error_rad, 1e3 * s.holdout_tuned_rms_error_rad,
          1e3 * s.holdout_kinematic_rms_error_rad,
          s.holdout_tuned_rms_error_rad / s.holdout_kinematic_rms_error_rad);
      if (std::isfinite(s.ood_tuned_cost)) {
        std::printf(
            "    out of distribution (%zu scenarios): cost %.5g -> %.5g, RMS error %.2f -> %.2f "
            "mrad (kinematic %.2f mrad, ratio %.3f)\n",
            job.ood.count > 0 ? static_cast<size_t>(job.ood.count) : 0u, s.ood_default_cost,
            s.ood_tuned_cost, 1e3 * s.ood_default_rms_error_rad, 1e3 * s.ood_tuned_rms_error_rad,
            1e3 * s.ood_kinematic_rms_error_rad,
            s.ood_tuned_rms_error_rad / s.ood_kinematic_rms_error_rad);
      }
      std::printf("    gains: %s\n", s.gains_file.c_str());
    }
    summary.jobs.push_back(s);
  }
  summary.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary.ranks = ranks;
  summary.threads_per_rank = a.threads;
  summary.round_tasks.assign(round_tasks.begin(), round_tasks.end());
  if (comm.distributed()) {
    summary.communication_s = comm.stats().seconds;
    // One round's messages alone, of the sizes of a cool3 round: a 13-gain candidate, a
    // rank's share of 16 scenarios.
    summary.round_messages_s =
        tune::time_round(comm, 16 + 13 * sizeof(double), 6 * ((16 + ranks - 1) / ranks), 200);
    int evaluations = 0;
    for (const tune::JobSummary& job : summary.jobs) evaluations += job.evaluations;
    if (!a.quiet) {
      std::printf(
          "tune: rank 0 spent %.3f s in MPI calls over %lld rounds (%.2f ms per evaluation, "
          "waiting for the other ranks included); one round's messages alone: %.1f us\n",
          summary.communication_s, summary.communication_rounds,
          1e3 * summary.communication_s / std::max(1, evaluations), 1e6 * summary.round_messages_s);
    }
  }
  if (!a.json.empty()) write_file_atomic(a.json, nlohmann::json(summary).dump(2) + "\n");
  return 0;
}

// Under mpirun, a rank that dies makes mpirun end the others with SIGTERM: rank 0 says what
// that means for the outputs before it goes (write(2) only: async-signal-safe), then ends as
// the signal says.
//
// The other ranks wait a moment before they end. Open MPI 4.1's mpirun sends SIGTERM to every
// rank, then waits a second before SIGKILL, but its wait is sleep(3) in a loop: a child's
// SIGCHLD interrupts it and sleep's remainder is truncated to whole seconds (0), so the first
// rank to die ends the wait. A rank without a handler dies at once, and rank 0 had only a
// millisecond or so to print. On a loaded machine it was SIGKILLed before its handler ran,
// and the message was lost (1 run in 12 of tune.mpi_killed_rank_resumes with a fit beside).
// Lingering 0.3 s (nanosleep: async-signal-safe) gives rank 0 that time. A cancelled job ends
// no later for it.
constexpr timespec kServingRankLinger{0, 300'000'000};
extern "C" void on_sigterm_serving(int signal) {
  timespec left = kServingRankLinger;
  while (::nanosleep(&left, &left) != 0 && errno == EINTR) {
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

char g_sigterm_message[1024];
std::size_t g_sigterm_message_length = 0;
extern "C" void on_sigterm(int signal) {
  [[maybe_unused]] const ssize_t n =
      ::write(STDERR_FILENO, g_sigterm_message, g_sigterm_message_length);
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

void explain_sigterm(const std::string& out) {
  const std::string text = fmt::format(
      "smc tune (rank 0): stopped by SIGTERM: another rank ended (mpirun names it) or the job "
      "was cancelled. No gain file is half written; the checkpoints in {} hold every finished "
      "evaluation: run the same command again, with any number of ranks, to resume\n",
      out);
  g_sigterm_message_length = std::min(text.size(), sizeof g_sigterm_message);
  std::memcpy(g_sigterm_message, text.data(), g_sigterm_message_length);
  std::signal(SIGTERM, on_sigterm);
}

// Rank 0 runs the batch; the other ranks evaluate their share of its rounds. An error on rank 0
// stops the others between rounds; a failed communication ends them all (MPI_Abort) with the
// checkpoint as it stands: every finished evaluation is in it, and no gain file is half
// written (they are written atomically).
int run_tune(const TuneArgs& a) {
  if (a.threads < 1 || a.threads > 64)
    throw InputError("--threads", "", fmt::format("{}, expected 1..64", a.threads));
  const std::unique_ptr<tune::Communicator> comm = tune::world();
  if (comm->rank() != 0) {
    std::signal(SIGTERM, on_sigterm_serving);
    std::vector<tune::TuneJob> jobs;
    try {
      jobs = batch_jobs(a);
    } catch (const std::exception&) {
      // rank 0 reads the same batch, reports the error and stops this rank
    }
    return tune::serve(*comm, jobs, a.batch, a.threads);
  }
  if (comm->distributed()) explain_sigterm(a.out);
  try {
    const int code = run_batch(a, *comm);
    if (comm->distributed()) tune::stop_ranks(*comm, code);
    return code;
  } catch (const tune::CommunicationError& e) {
    std::fprintf(stderr,
                 "smc tune: %s\nsmc tune: stopping every rank; the checkpoints in %s hold every "
                 "finished evaluation: run the same command again (with any number of ranks) to "
                 "resume\n",
                 e.what(), a.out.c_str());
    comm->abort(1);
  } catch (...) {
    if (comm->distributed()) tune::stop_ranks(*comm, 1);
    throw;
  }
  return 1;  // (abort does not return)
}

}  // namespace

Runner add_tune_command(CLI::App& app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune",
      "Tune controller gains with NLopt against the simulated arm over perturbed scenarios "
      "(SPEC §6). Writes per job OUT/<job>.gains.yaml, a convergence plot and a checkpoint; a "
      "killed run restarted with the same batch and --out resumes from the checkpoint. Under "
      "MPI (mpirun -np N smc tune ...) rank 0 runs the batch and every rank evaluates its share "
      "of the scenarios; the gain files are the same for any N.");
  sub->add_option("--batch", args->batch, "Batch file (YAML, schema smc-batch/1)")->required();
  output_dir(sub->add_option("--out", args->out, "Output directory"), args->out,
             {"*.gains.yaml", "*.checkpoint.jsonl", "*.convergence.png"})
      ->capture_default_str();
  output_file(sub->add_option("--json", args->json, "Also write a JSON summary to this file"),
              args->json);
  sub->add_option("--threads", args->threads, "Threads evaluating scenarios in parallel")
      ->capture_default_str();
  sub->add_option("--robot", args->robot,
                  "Run every job on this robot instead of the batch's (a preset or a robot YAML, "
                  "e.g. one whose joints name identification files)");
  sub->add_option("--job", args->job,
                  "Run only this job of the batch (its name; e.g. one job per Slurm array task)");
  sub->add_flag("--quiet", args->quiet, "Print nothing on success");
  return [args] { return run_tune(*args); };
}
}  // namespace smc::app
