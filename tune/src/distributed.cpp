#include "smc/tune/distributed.h"

#include <fmt/format.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>

namespace smc::tune {
namespace {

enum class Command : std::int32_t { kBeginJob, kEvaluate, kEndJob, kTimeRound, kStop };

// A round's command: the header, then `candidates` × `dimension` doubles (kEvaluate) or the
// fingerprint's characters (kBeginJob). `value` is the job (kBeginJob), the evaluator
// (kEvaluate), the exit code (kStop) or the values per rank (kTimeRound).
struct Header {
  Command command = Command::kStop;
  std::int32_t value = 0;
  std::int32_t candidates = 0;
  std::int32_t dimension = 0;
};

constexpr int kValuesPerTask = 6;  // cost, rms, max, tv, saturation, diverged

std::string message(const Header& h, const void* payload = nullptr, std::size_t bytes = 0) {
  std::string m(sizeof h + bytes, '\0');
  std::memcpy(m.data(), &h, sizeof h);
  if (bytes > 0) std::memcpy(m.data() + sizeof h, payload, bytes);
  return m;
}

Header header_of(const std::string& m) {
  if (m.size() < sizeof(Header)) throw std::runtime_error("a round's command is cut short");
  Header h;
  std::memcpy(&h, m.data(), sizeof h);
  return h;
}

// Rank r's tasks among `total`: r, r + N, r + 2N, ...
std::vector<std::size_t> tasks_of(int rank, int ranks, std::size_t total) {
  std::vector<std::size_t> t;
  for (auto i = static_cast<std::size_t>(rank); i < total; i += static_cast<std::size_t>(ranks))
    t.push_back(i);
  return t;
}

std::vector<int> counts_of(int ranks, std::size_t total) {
  std::vector<int> c(static_cast<std::size_t>(ranks));
  for (int r = 0; r < ranks; ++r)
    c[static_cast<std::size_t>(r)] =
        kValuesPerTask * static_cast<int>(tasks_of(r, ranks, total).size());
  return c;
}

const Evaluator& evaluator_of(const PreparedJob& p, std::int32_t id) {
  const Evaluator* e = nullptr;
  switch (static_cast<EvaluatorId>(id)) {
    case EvaluatorId::kTraining:
      e = p.train_eval.get();
      break;
    case EvaluatorId::kHeldOut:
      e = p.holdout_eval.get();
      break;
    case EvaluatorId::kKinematic:
      e = p.kinematic.get();
      break;
    case EvaluatorId::kOod:
      e = p.ood_eval.get();
      break;
    case EvaluatorId::kOodKinematic:
      e = p.ood_kinematic.get();
      break;
  }
  if (!e) throw std::runtime_error(fmt::format("evaluator {}: the job has none", id));
  return *e;
}

std::vector<control::GainSet> gains_of(const PreparedJob& p,
                                       const std::vector<std::vector<double>>& points) {
  std::vector<control::GainSet> g;
  for (const auto& x : points) g.push_back(x.empty() ? control::GainSet{} : p.space->gains(x));
  return g;
}

// This rank's share of a round: its tasks' results, kValuesPerTask each.
std::vector<double> run_share(const Evaluator& e, const std::vector<control::GainSet>& gains,
                              int rank, int ranks, const ScenarioProgress& progress) {
  const auto tasks = tasks_of(rank, ranks, gains.size() * e.scenario_count());
  std::vector<double> out;
  out.reserve(tasks.size() * kValuesPerTask);
  for (const Evaluation& r : e.evaluate_tasks(gains, tasks, progress)) {
    out.insert(out.end(), {r.cost, r.rms_error_rad, r.max_error_rad, r.tv_cmd_rad_per_s,
                           r.saturation_fraction, static_cast<double>(r.diverged)});
  }
  return out;
}

void time_rounds(Communicator& comm, std::size_t command_bytes, int values_per_rank,
                 int repetitions) {
  const std::vector<int> counts(static_cast<std::size_t>(comm.size()), values_per_rank);
  const std::vector<double> mine(static_cast<std::size_t>(values_per_rank), 0.0);
  for (int i = 0; i < repetitions; ++i) {
    std::string m(comm.rank() == 0 ? command_bytes : 0, '\0');
    comm.broadcast(m);
    comm.gather(mine, counts);
  }
}

}  // namespace

void SerialCommunicator::abort(int code) {
  std::_Exit(code);
}

JobRanks::JobRanks(Communicator& comm, std::size_t index, const PreparedJob& prepared)
    : comm_(comm), prepared_(prepared) {
  std::string m = message({Command::kBeginJob, static_cast<std::int32_t>(index), 0, 0},
                          prepared.fingerprint.data(), prepared.fingerprint.size());
  comm_.broadcast(m);
}

std::vector<Evaluation> JobRanks::evaluate(EvaluatorId which,
                                           const std::vector<std::vector<double>>& points,
                                           const ScenarioProgress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const Evaluator& e = evaluator_of(prepared_, static_cast<std::int32_t>(which));
  const std::size_t d = points.empty() ? 0 : points[0].size();
  std::vector<double> flat;
  for (const auto& x : points) {
    if (x.size() != d) throw std::invalid_argument("candidates of different dimensions");
    flat.insert(flat.end(), x.begin(), x.end());
  }
  std::string m = message({Command::kEvaluate, static_cast<std::int32_t>(which),
                           static_cast<std::int32_t>(points.size()), static_cast<std::int32_t>(d)},
                          flat.data(), flat.size() * sizeof(double));
  comm_.broadcast(m);
  ++rounds_;
  candidates_ += static_cast<long long>(points.size());
  const std::size_t total = points.size() * e.scenario_count();
  ++round_tasks_[static_cast<long long>(total)];
  const std::vector<int> counts = counts_of(comm_.size(), total);
  // Rank 0's share; an error here still completes the round (the other ranks are in it).
  std::vector<double> mine;
  std::exception_ptr error;
  try {
    mine = run_share(e, gains_of(prepared_, points), 0, comm_.size(), progress);
  } catch (...) {
    error = std::current_exception();
    mine.assign(static_cast<std::size_t>(counts[0]), 0.0);
  }
  const std::vector<double> all = comm_.gather(mine, counts);
  if (error) std::rethrow_exception(error);
  // Task t came from rank t mod N, as its (t div N)-th: back in task order, then reduced.
  std::vector<std::size_t> offset(counts.size(), 0);
  for (std::size_t r = 1; r < counts.size(); ++r)
    offset[r] = offset[r - 1] + static_cast<std::size_t>(counts[r - 1]);
  const auto n_ranks = static_cast<std::size_t>(comm_.size());
  std::vector<Evaluation> per_task(total);
  for (std::size_t t = 0; t < total; ++t) {
    const double* v = all.data() + offset[t % n_ranks] + (t / n_ranks) * kValuesPerTask;
    per_task[t] = {v[0], v[1], v[2], v[3], v[4], static_cast<int>(v[5])};
  }
  std::vector<Evaluation> out;
  for (std::size_t k = 0; k < points.size(); ++k)
    out.push_back(e.reduce(&per_task[k * e.scenario_count()]));
  seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void JobRanks::end() {
  std::string m = message({Command::kEndJob, 0, 0, 0});
  comm_.broadcast(m);
}

void stop_ranks(Communicator& comm, int code) {
  std::string m = message({Command::kStop, code, 0, 0});
  comm.broadcast(m);
}

double time_round(Communicator& comm, std::size_t command_bytes, int values_per_rank,
                  int repetitions) {
  std::string m = message({Command::kTimeRound, values_per_rank, repetitions,
                           static_cast<std::int32_t>(command_bytes)});
  comm.broadcast(m);
  const auto t0 = std::chrono::steady_clock::now();
  time_rounds(comm, command_bytes, values_per_rank, repetitions);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
         std::max(1, repetitions);
}

int serve(Communicator& comm, const std::vector<TuneJob>& jobs, const std::string& batch_path,
          int threads) {
  std::unique_ptr<PreparedJob> job;
  try {
    for (;;) {
      std::string m;
      comm.broadcast(m);
      const Header h = header_of(m);
      switch (h.command) {
        case Command::kStop:
          return h.value;
        case Command::kBeginJob: {
          const auto index = static_cast<std::size_t>(h.value);
          if (index >= jobs.size()) throw std::runtime_error(fmt::format("no job {}", index));
          job = std::make_unique<PreparedJob>(prepare_job(jobs[index], index, batch_path, threads));
          const std::string fingerprint = m.substr(sizeof h);
          if (job->fingerprint != fingerprint) {
            throw std::runtime_error(fmt::format(
                "{}: job {} has fingerprint {} here, {} on rank 0: every rank must read the "
                "same batch and inputs",
                batch_path, jobs[index].name, job->fingerprint, fingerprint));
          }
          break;
        }
        case Command::kEndJob:
          job.reset();
          break;
        case Command::kTimeRound:
          time_rounds(comm, static_cast<std::size_t>(h.dimension), h.value, h.candidates);
          break;
        case Command::kEvaluate: {
          if (!job) throw std::runtime_error("an evaluation outside a job");
          const Evaluator& e = evaluator_of(*job, h.value);
          const auto k = static_cast<std::size_t>(h.candidates);
          const auto d = static_cast<std::size_t>(h.dimension);
          if (m.size() != sizeof h + k * d * sizeof(double))
            throw std::runtime_error("a round's command has the wrong size");
          std::vector<std::vector<double>> points(k, std::vector<double>(d));
          for (std::size_t i = 0; i < k; ++i) {
            if (d > 0)
              std::memcpy(points[i].data(), m.data() + sizeof h + i * d * sizeof(double),
                          d * sizeof(double));
          }
          const auto counts = counts_of(comm.size(), k * e.scenario_count());
          comm.gather(run_share(e, gains_of(*job, points), comm.rank(), comm.size(), {}), counts);
          break;
        }
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "smc tune (rank %d of %d): %s\n", comm.rank(), comm.size(), e.what());
    comm.abort(1);
  }
  return 1;  // (abort does not return)
}

}  // namespace smc::tune
