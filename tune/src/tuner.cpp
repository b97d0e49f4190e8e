#include "smc/tune/tuner.h"

#include <fmt/format.h>
#include <algorithm>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <set>
#include <stdexcept>
#include <thread>

#include <unistd.h>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"
#include "smc/common/hash.h"
#include "smc/common/strict_json.h"

namespace smc::tune {
namespace {

const char* result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached";
    case nlopt::MAXEVAL_REACHED:
      return "evaluation budget reached";
    case nlopt::MAXTIME_REACHED:
      return "time budget reached";
    default:
      return "stopped";
  }
}

// The checkpoint: one JSON object per line, {"x": [...], "cost": c, ..., "check": "fnv1a64:…"}
// where `check` hashes the line's other keys (dumped sorted, without it). A last line cut short
// by a kill (no newline at the end of the file) is ignored when reading; any other line that
// does not parse, fails its check, or holds a negative or non-finite cost or a non-finite x is
// refused (smc::InputError naming the file and the line) rather than adopted.
std::string checkpoint_check(nlohmann::json j) {
  j.erase("check");
  return fnv1a64_label(fnv1a64(j.dump()));
}

class Checkpoint {
 public:
  explicit Checkpoint(const std::string& path) : path_(path) {
    if (path_.empty()) return;
    std::string text;
    std::error_code ec;
    const auto status = std::filesystem::status(path_, ec);
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
      // A FIFO would block the read, a device would be written to.
      throw InputError(path_, "",
                       "the checkpoint is not a regular file (a FIFO, a device or a directory): "
                       "remove it, or tune into another --out");
    }
    if (std::filesystem::exists(status)) text = read_file(path_);
    size_t begin = 0;
    int line_no = 0;
    while (begin < text.size()) {
      const size_t end = text.find('\n', begin);
      ++line_no;
      if (end == std::string::npos) {
        // Cut short by a kill: that evaluation runs again, and the partial line goes (else
        // the next line appended would run on from it).
        if (::truncate(path_.c_str(), static_cast<off_t>(begin)) != 0) {
          throw std::runtime_error(path_ + ": cannot drop the checkpoint's partial last line");
        }
        break;
      }
      const std::string line = text.substr(begin, end - begin);
      begin = end + 1;
      if (line.empty()) continue;
      const auto refuse = [&](const std::string& why) {
        throw InputError(path_, line_no, "",
                         why +
                             ": the checkpoint is corrupt or was edited; delete it to start "
                             "the job over");
      };
      nlohmann::json j;
      try {
        j = parse_json_strict(line, path_);
      } catch (const InputError& e) {
        refuse(std::string("not a checkpoint line (") + e.what() + ")");
      }
      if (!j.is_object() || !j.contains("check") || !j["check"].is_string() ||
          j["check"].get<std::string>() != checkpoint_check(j)) {
        refuse("its integrity check fails");
      }
      std::vector<double> x;
      double cost = 0.0;
      try {
        x = j.at("x").get<std::vector<double>>();
        cost = j.at("cost").get<double>();
      } catch (const nlohmann::json::exception&) {
        refuse("no x list or no cost number");
      }
      if (!(std::isfinite(cost) && cost >= 0.0)) {
        refuse(fmt::format("cost {} (expected finite and >= 0)", cost));
      }
      // The other fields as the tuner writes them (a recomputed check does not make an edited
      // line plausible).
      const auto number_at_least_0 = [&](const char* key) {
        return j.contains(key) && j[key].is_number() && std::isfinite(j[key].get<double>()) &&
               j[key].get<double>() >= 0.0;
      };
      if (!number_at_least_0("rms_error_rad")) refuse("rms_error_rad not a finite number >= 0");
      if (!j.contains("diverged") || !j["diverged"].is_number_integer() ||
          j["diverged"].get<long long>() < 0) {
        refuse("diverged not a whole number >= 0");
      }
      if (!j.contains("stage") || !j["stage"].is_string() ||
          (j["stage"] != "default" && j["stage"] != "global" && j["stage"] != "local")) {
        refuse("stage not default, global or local");
      }
      for (const double v : x) {
        if (!std::isfinite(v)) refuse("a non-finite x");
      }
      cache_[x] = cost;
      from_file_.insert(x);
    }
    out_ = std::fopen(path_.c_str(), "a");
    if (!out_) throw std::runtime_error(path_ + ": cannot open the checkpoint for appending");
  }
  ~Checkpoint() {
    if (out_) std::fclose(out_);
  }
  Checkpoint(const Checkpoint&) = delete;
  Checkpoint& operator=(const Checkpoint&) = delete;

  enum class Hit { kMiss, kFromFile, kRepeat };
  // kFromFile: the first time a point the file held is asked for; kRepeat: a point this run
  // already had (the optimiser asks for some twice), from the file or not.
  Hit lookup(const std::vector<double>& x, double& cost) {
    const auto it = cache_.find(x);
    if (it == cache_.end()) return Hit::kMiss;
    cost = it->second;
    return asked_.insert(x).second && from_file_.count(x) ? Hit::kFromFile : Hit::kRepeat;
  }
  void append(const std::vector<double>& x, const Evaluation& e, const char* stage) {
    cache_[x] = e.cost;
    asked_.insert(x);
    if (!out_) return;
    nlohmann::json j;
    j["x"] = x;
    j["cost"] = e.cost;
    j["stage"] = stage;
    j["rms_error_rad"] = e.rms_error_rad;
    j["diverged"] = e.diverged;
    j["check"] = checkpoint_check(j);
    const std::string line = j.dump() + "\n";
    std::fwrite(line.data(), 1, line.size(), out_);
    std::fflush(out_);  // a kill after this keeps the line
  }

 private:
  std::string path_;
  std::map<std::vector<double>, double> cache_;
  std::set<std::vector<double>> from_file_, asked_;
  std::FILE* out_ = nullptr;
};

// One tuning run's bookkeeping: every round of candidates goes through costs(), which takes
// what the checkpoint holds, evaluates the rest in one call, appends them to the checkpoint
// and records every candidate in the round's order (so the summary, the best point and the
// history are the same however the round was evaluated).
class Run {
 public:
  Run(const Parametrization& space, const BatchObjective& evaluate, Checkpoint& checkpoint,
      TuneSummary& summary, const std::function<void(const TuneProgress&)>& progress, int budget)
      : space_(space),
        evaluate_(evaluate),
        checkpoint_(checkpoint),
        s_(summary),
        progress_(progress),
        budget_(budget) {}

  // An error in a round (an evaluation, the checkpoint, the progress callback: a caller that
  // stops the run) ends the run: NLopt turns an objective's exception into a forced stop that
  // some algorithms do not heed, so every later round throws it again before evaluating
  // anything, and rethrow_if_stopped() raises it after each NLopt stage.
  std::vector<double> costs(const std::vector<std::vector<double>>& points, const char* stage) {
    if (stopped_) std::rethrow_exception(stopped_);
    try {
      return costs_unchecked(points, stage);
    } catch (...) {
      stopped_ = std::current_exception();
      throw;
    }
  }
  void rethrow_if_stopped() const {
    if (stopped_) std::rethrow_exception(stopped_);
  }

  std::vector<double> costs_unchecked(const std::vector<std::vector<double>>& points,
                                      const char* stage) {
    std::vector<double> cost(points.size(), 0.0);
    std::vector<Checkpoint::Hit> hit(points.size(), Checkpoint::Hit::kMiss);
    std::vector<std::vector<double>> missing;
    std::map<std::vector<double>, std::size_t> missing_index;
    std::vector<std::size_t> slot(points.size(), 0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      hit[i] = checkpoint_.lookup(points[i], cost[i]);
      if (hit[i] != Checkpoint::Hit::kMiss) continue;
      const auto [it, added] = missing_index.emplace(points[i], missing.size());
      if (added) missing.push_back(points[i]);
      slot[i] = it->second;
    }
    if (!missing.empty()) {
      const std::vector<Evaluation> e = evaluate_(missing);
      if (e.size() != missing.size())
        throw std::logic_error("the objective returned the wrong number of evaluations");
      for (std::size_t m = 0; m < missing.size(); ++m) checkpoint_.append(missing[m], e[m], stage);
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (hit[i] == Checkpoint::Hit::kMiss) cost[i] = e[slot[i]].cost;
      }
    }
    for (std::size_t i = 0; i < points.size(); ++i) {
      ++s_.evaluations;
      if (hit[i] == Checkpoint::Hit::kFromFile) ++s_.from_checkpoint;
      if (cost[i] < s_.best_cost) {
        s_.best_cost = cost[i];
        s_.best_point = points[i];
      }
      s_.best_cost_history.push_back(s_.best_cost);
      evaluated_.push_back({cost[i], points[i]});
      if (progress_) {
        progress_(
            {s_.evaluations, budget_, cost[i], s_.best_cost, hit[i] != Checkpoint::Hit::kMiss});
      }
    }
    return cost;
  }

  // The `count` best distinct points evaluated so far, best first (ties: the earlier one).
  std::vector<std::vector<double>> best_points(std::size_t count) const {
    std::vector<std::size_t> order(evaluated_.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return evaluated_[a].first < evaluated_[b].first;
    });
    std::vector<std::vector<double>> out;
    std::set<std::vector<double>> seen;
    for (const std::size_t i : order) {
      if (out.size() == count) break;
      if (seen.insert(evaluated_[i].second).second) out.push_back(evaluated_[i].second);
    }
    return out;
  }

  const Parametrization& space() const { return space_; }

 private:
  const Parametrization& space_;
  const BatchObjective& evaluate_;
  Checkpoint& checkpoint_;
  TuneSummary& s_;
  const std::function<void(const TuneProgress&)>& progress_;
  int budget_;
  std::vector<std::pair<double, std::vector<double>>> evaluated_;  // in evaluation order
  std::exception_ptr stopped_;  // the error that ended the run (costs())
};

// splitmix64 (Steele, Lea, Flood 2014): a portable generator, the same numbers everywhere.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::size_t below(std::size_t n) { return static_cast<std::size_t>(next() % n); }
};

// A Latin hypercube of `count` points in [0, 1]^d: in each coordinate, one point per slice
// of width 1/count (slices shuffled per coordinate, the point uniform within its slice).
std::vector<std::vector<double>> latin_hypercube(int count, int d, std::uint64_t seed) {
  SplitMix64 rng{seed ^ 0x5eed1a7e1a7e5eedULL};
  const auto n = static_cast<std::size_t>(count);
  std::vector<std::vector<double>> points(n, std::vector<double>(static_cast<std::size_t>(d)));
  std::vector<std::size_t> slice(n);
  for (int k = 0; k < d; ++k) {
    for (std::size_t i = 0; i < n; ++i) slice[i] = i;
    for (std::size_t i = n; i > 1; --i) std::swap(slice[i - 1], slice[rng.below(i)]);
    for (std::size_t i = 0; i < n; ++i) {
      points[i][static_cast<std::size_t>(k)] =
          (static_cast<double>(slice[i]) + rng.uniform()) / static_cast<double>(n);
    }
  }
  return points;
}

struct ObjectiveData {
  Run* run;
  const char* stage;
};

double sequential_objective(const std::vector<double>& x, std::vector<double>&, void* data) {
  const auto& d = *static_cast<ObjectiveData*>(data);
  return d.run->costs({x}, d.stage)[0];
}

// Local searches in lock-step: each runs NLopt on its own thread, its objective posting the
// point and waiting; the coordinating thread (the caller's: the only one that evaluates, and
// so the only one that talks to other ranks) evaluates one point of every search still
// running per round, in the searches' order. Each search sees only its own costs, so the
// rounds are the same whatever evaluates them.
class LockStep {
 public:
  explicit LockStep(std::size_t searches) : slots_(searches) {}

  // From search k's thread: the cost of x (throws nlopt::forced_stop once the run stops).
  double cost(std::size_t k, const std::vector<double>& x) {
    std::unique_lock lock(mutex_);
    Slot& s = slots_[k];
    s.point = x;
    s.waiting = true;
    changed_.notify_all();
    changed_.wait(lock, [&] { return !s.waiting || stopping_; });
    if (s.waiting) throw nlopt::forced_stop();
    return s.cost;
  }
  void finished(std::size_t k) {
    const std::lock_guard lock(mutex_);
    slots_[k].done = true;
    changed_.notify_all();
  }
  // From the coordinating thread: runs rounds until every search has finished.
  void coordinate(Run& run, const char* stage) {
    for (;;) {
      std::vector<std::size_t> asking;
      std::vector<std::vector<double>> points;
      {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [&] {
          return std::all_of(slots_.begin(), slots_.end(),
                             [](const Slot& s) { return s.done || s.waiting; });
        });
        for (std::size_t k = 0; k < slots_.size(); ++k) {
          if (slots_[k].waiting) {
            asking.push_back(k);
            points.push_back(slots_[k].point);
          }
        }
      }
      if (asking.empty()) return;
      const std::vector<double> costs = run.costs(points, stage);
      const std::lock_guard lock(mutex_);
      for (std::size_t i = 0; i < asking.size(); ++i) {
        slots_[asking[i]].cost = costs[i];
        slots_[asking[i]].waiting = false;
      }
      changed_.notify_all();
    }
  }
  void stop() {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    changed_.notify_all();
  }

 private:
  struct Slot {
    std::vector<double> point;
    double cost = 0.0;
    bool waiting = false, done = false;
  };
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Slot> slots_;
  bool stopping_ = false;
};

}  // namespace

void TuneOptions::validate() const {
  auto check_algorithm = [](const std::string& name, const char* field, char kind) {
    if (name.empty()) return;
    if (nlopt_algorithm_from_string(name.c_str()) < 0) {
      throw std::invalid_argument(
          fmt::format("optimizer.{}: unknown NLopt algorithm '{}'", field, name));
    }
    if (name.size() < 2 || name[0] != kind || name[1] != 'N') {
      throw std::invalid_argument(
          fmt::format("optimizer.{}: '{}' is not a derivative-free {} algorithm ({}N_...)", field,
                      name, kind == 'G' ? "global" : "local", kind));
    }
  };
  if (global_algorithm != kLatinHypercube) check_algorithm(global_algorithm, "global", 'G');
  check_algorithm(local_algorithm, "local", 'L');
  if (global_evaluations < 0 || local_evaluations < 0 || global_budget(1) + local_budget(1) < 1) {
    throw std::invalid_argument("optimizer: evaluation budgets must be >= 0 and not both 0");
  }
  if (global_evaluations_per_dimension < 0 || global_evaluations_per_dimension > 10000 ||
      local_evaluations_per_dimension < 0 || local_evaluations_per_dimension > 10000) {
    throw std::invalid_argument("optimizer: evaluations per dimension must be 0..10000");
  }
  if (population < 0 || population > 100000) {
    throw std::invalid_argument("optimizer.population must be 0 (the rule) .. 100000");
  }
  if (local_starts < 1 || local_starts > 256)
    throw std::invalid_argument("optimizer.local_starts must be 1..256");
  if (!(max_wall_time_s > 0.0))
    throw std::invalid_argument("optimizer.max_wall_time_s must be > 0");
}

int population_rule(int dimension) {
  return 2 * (dimension + 1);  // > d + 1, what CRS2 needs
}

int TuneOptions::global_budget(int dimension) const {
  return global_evaluations_per_dimension > 0 ? global_evaluations_per_dimension * dimension
                                              : global_evaluations;
}

int TuneOptions::local_budget(int dimension) const {
  return local_evaluations_per_dimension > 0 ? local_evaluations_per_dimension * dimension
                                             : local_evaluations;
}

int TuneOptions::population_for(int dimension) const {
  return population > 0 ? population : population_rule(dimension);
}

std::string TuneSummary::brief() const {
  return fmt::format(
      "{} evaluations ({} from the checkpoint), cost {:.5g} -> {:.5g} ({:+.1f}%), {:.1f} s ({})",
      evaluations, from_checkpoint, default_cost, best_cost,
      100.0 * (best_cost / default_cost - 1.0), wall_time_s, termination);
}

TuneSummary tune(const Parametrization& space, const BatchObjective& evaluate,
                 const TuneOptions& options,
                 const std::function<void(const TuneProgress&)>& progress) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  Checkpoint checkpoint(options.checkpoint_path);
  TuneSummary s;
  s.best_cost = 1e300;
  const int dim = space.dimension();
  const int global_budget = options.global_budget(dim), local_budget = options.local_budget(dim);
  const int budget = 1 + global_budget + local_budget;
  Run run(space, evaluate, checkpoint, s, progress, budget);
  const unsigned d = static_cast<unsigned>(space.dimension());
  s.default_cost = run.costs({space.default_point()}, "default")[0];
  const auto note = [&](const char* stage, const std::string& result) {
    s.termination += fmt::format("{}{}: {}", s.termination.empty() ? "" : "; ", stage, result);
  };
  // An NLopt stage from `start` with `evaluations`, its objective `objective(x)`.
  const auto nlopt_stage = [&](const std::string& algorithm, int evaluations, const char* stage,
                               std::vector<double> start, nlopt::vfunc objective, void* data) {
    nlopt::opt opt(algorithm.c_str(), d);
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_maxeval(evaluations);
    if (stage[0] == 'g') opt.set_population(static_cast<unsigned>(options.population_for(dim)));
    opt.set_maxtime(options.max_wall_time_s);
    opt.set_xtol_rel(1e-6);
    if (stage[0] == 'l') opt.set_initial_step(0.05);
    opt.set_min_objective(objective, data);
    double f = 0.0;
    nlopt::result result = nlopt::XTOL_REACHED;
    try {
      result = opt.optimize(start, f);
    } catch (const nlopt::roundoff_limited&) {
      result = nlopt::XTOL_REACHED;
    } catch (...) {
      run.rethrow_if_stopped();  // the objective's own error, not NLopt's "nlopt failure"
      throw;
    }
    run.rethrow_if_stopped();
    return result;
  };
  ObjectiveData global_data{&run, "global"}, local_data{&run, "local"};
  if (options.global_algorithm == kLatinHypercube && global_budget > 0) {
    const auto design = latin_hypercube(global_budget, dim, options.seed);
    for (std::size_t i = 0; i < design.size(); i += kDesignRound) {
      const std::size_t end = std::min(design.size(), i + kDesignRound);
      run.costs({design.begin() + static_cast<std::ptrdiff_t>(i),
                 design.begin() + static_cast<std::ptrdiff_t>(end)},
                "global");
    }
    note("global", fmt::format("design of {} points evaluated", design.size()));
  } else if (!options.global_algorithm.empty() && global_budget > 0) {
    nlopt::srand(options.seed);  // NLopt's generator is global: seed it for each stage
    note("global", result_name(nlopt_stage(options.global_algorithm, global_budget, "global",
                                           s.best_point, sequential_objective, &global_data)));
  }
  if (!options.local_algorithm.empty() && local_budget > 0) {
    nlopt::srand(options.seed);
    if (options.local_starts == 1) {
      note("local", result_name(nlopt_stage(options.local_algorithm, local_budget, "local",
                                            s.best_point, sequential_objective, &local_data)));
    } else {
      const auto starts = run.best_points(static_cast<std::size_t>(options.local_starts));
      const auto k = static_cast<int>(starts.size());
      LockStep lock_step(starts.size());
      struct Search {
        LockStep* lock_step;
        std::size_t index;
        nlopt::result result = nlopt::FAILURE;
      };
      std::vector<Search> searches(starts.size());
      const nlopt::vfunc objective = [](const std::vector<double>& x, std::vector<double>&,
                                        void* data) {
        const auto& search = *static_cast<Search*>(data);
        return search.lock_step->cost(search.index, x);
      };
      std::vector<std::thread> threads;
      for (std::size_t i = 0; i < starts.size(); ++i) {
        searches[i] = {&lock_step, i};
        const int evaluations = local_budget / k + (static_cast<int>(i) < local_budget % k);
        threads.emplace_back([&, i, evaluations] {
          try {
            searches[i].result = nlopt_stage(options.local_algorithm, std::max(1, evaluations),
                                             "local", starts[i], objective, &searches[i]);
          } catch (const std::exception&) {
            searches[i].result = nlopt::FORCED_STOP;  // the run stopped (the error is below)
          }
          lock_step.finished(i);
        });
      }
      try {
        lock_step.coordinate(run, "local");
      } catch (...) {
        lock_step.stop();
        for (auto& t : threads) t.join();
        throw;
      }
      for (auto& t : threads) t.join();
      std::string results;
      for (const Search& search : searches)
        results += fmt::format("{}{}", results.empty() ? "" : ", ", result_name(search.result));
      note("local", fmt::format("{} searches: {}", k, results));
    }
  }
  s.best_gains = space.gains(s.best_point);
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

TuneSummary tune(const Parametrization& space, const Evaluator& evaluator,
                 const TuneOptions& options,
                 const std::function<void(const TuneProgress&)>& progress,
                 const ScenarioProgress& scenarios) {
  const BatchObjective evaluate = [&](const std::vector<std::vector<double>>& points) {
    // Every scenario of every candidate on the evaluator's threads, then each candidate
    // reduced as Evaluator::evaluate does.
    std::vector<control::GainSet> gains;
    for (const auto& x : points) gains.push_back(space.gains(x));
    const std::size_t n = evaluator.scenario_count();
    std::vector<std::size_t> tasks(n * points.size());
    for (std::size_t t = 0; t < tasks.size(); ++t) tasks[t] = t;
    const std::vector<Evaluation> results = evaluator.evaluate_tasks(gains, tasks, scenarios);
    std::vector<Evaluation> out;
    for (std::size_t k = 0; k < points.size(); ++k)
      out.push_back(evaluator.reduce(&results[k * n]));
    return out;
  };
  return tune(space, evaluate, options, progress);
}

}  // namespace smc::tune
