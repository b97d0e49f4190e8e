// A tuning run over several processes (MPI ranks, docs/tune.md "On MPI"). Rank 0 owns the
// optimisers, the checkpoint and the output files. Each round it sends every rank the round's
// candidates; each rank runs its share of the (candidate, scenario) tasks on its threads (task t
// on rank t mod N); rank 0 gathers the per-scenario results and reduces each candidate in
// scenario order (Evaluator::reduce). The costs, and so the gain files, are the same for any
// number of ranks and threads. The tuner sees a BatchObjective; the transport is a
// Communicator: SerialCommunicator for one process, world() for MPI.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "smc/tune/batch.h"
#include "smc/tune/evaluator.h"
#include "smc/tune/job.h"

namespace smc::tune {

// A communication call that failed (a rank died, the network went): the run cannot go on.
struct CommunicationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What one rank spent communicating.
struct CommunicationStats {
  double seconds = 0.0;  // [s] inside communication calls (waiting for slower ranks included)
  long long calls = 0;   // collective calls
  long long bytes = 0;   // sent and received by this rank
};

// The processes of a run and the two collectives the rounds need.
class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;  // 0 .. size() - 1
  virtual int size() const = 0;  // processes, >= 1
  // Started by an MPI launcher (even on one rank: the runs of a scaling measurement then take
  // the same path for every N).
  virtual bool distributed() const = 0;
  // Rank 0's `bytes` on every rank (collective).
  virtual void broadcast(std::string& bytes) = 0;
  // At rank 0: every rank's `mine` concatenated in rank order, rank r's holding counts[r]
  // values (`mine` must hold counts[rank()]); elsewhere empty (collective).
  virtual std::vector<double> gather(const std::vector<double>& mine,
                                     const std::vector<int>& counts) = 0;
  // Ends every rank's process with `code` (for a rank that cannot go on).
  [[noreturn]] virtual void abort(int code) = 0;
  virtual std::string description() const = 0;  // e.g. "one process", "MPI (Open MPI v4.1.4)"
  const CommunicationStats& stats() const { return stats_; }

 protected:
  CommunicationStats stats_;
};

class SerialCommunicator final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  bool distributed() const override { return false; }
  void broadcast(std::string&) override {}
  std::vector<double> gather(const std::vector<double>& mine, const std::vector<int>&) override {
    return mine;
  }
  [[noreturn]] void abort(int code) override;
  std::string description() const override { return "one process"; }
};

// The processes this program runs in: the MPI world when the program was built with MPI
// (CMake SMC_WITH_MPI) and started by mpirun or srun (MPI is initialised here and finalised
// when the communicator is destroyed), else a SerialCommunicator. Defined in the smc program's
// library smc_tune_world (not installed). Throws std::runtime_error if MPI cannot start.
std::unique_ptr<Communicator> world();

// The evaluators of a prepared job, as rank 0 and the other ranks name them in a round.
enum class EvaluatorId : std::int32_t { kTraining, kHeldOut, kKinematic, kOod, kOodKinematic };

// Rank 0's side of one job: every evaluation of the job over all ranks.
class JobRanks {
 public:
  // Tells every rank to build job `index` of the batch (each checks that its fingerprint is
  // `prepared`'s: the same batch file and inputs on every node).
  JobRanks(Communicator& comm, std::size_t index, const PreparedJob& prepared);
  // Evaluates candidates (unit-box points; an empty point: no gains, for kinematic control)
  // with evaluator `which` over all ranks: one Evaluation per candidate, in their order.
  // `progress`: rank 0's own share of the scenarios.
  std::vector<Evaluation> evaluate(EvaluatorId which,
                                   const std::vector<std::vector<double>>& points,
                                   const ScenarioProgress& progress = {});
  // Tells the ranks that the job is over (they drop it).
  void end();
  long long rounds() const { return rounds_; }
  double seconds() const { return seconds_; }  // [s] rank 0's wall time inside evaluate()
  long long candidates() const { return candidates_; }
  // Rounds by their (candidate, scenario) tasks: tasks -> rounds (the scaling model's input).
  const std::map<long long, long long>& round_tasks() const { return round_tasks_; }

 private:
  Communicator& comm_;
  const PreparedJob& prepared_;
  long long rounds_ = 0, candidates_ = 0;
  double seconds_ = 0.0;
  std::map<long long, long long> round_tasks_;
};

// The other ranks' side: builds the jobs rank 0 names and evaluates its share of each round
// until rank 0 says stop. Returns the exit code rank 0 stopped with. An error on this rank
// (a job that cannot be built, a fingerprint that differs) is printed naming the rank, and
// ends every rank (Communicator::abort).
int serve(Communicator& comm, const std::vector<TuneJob>& jobs, const std::string& batch_path,
          int threads);

// Rank 0: tells the other ranks to return `code` from serve (between rounds only).
void stop_ranks(Communicator& comm, int code);

// Rank 0: the mean time [s] of one round's communication alone, measured with `repetitions`
// rounds of the same sizes and no computation: a broadcast of `command_bytes` and a gather of
// `values_per_rank` doubles from each rank (the other ranks take part from serve).
double time_round(Communicator& comm, std::size_t command_bytes, int values_per_rank,
                  int repetitions);

}  // namespace smc::tune
