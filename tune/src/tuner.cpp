#include "smc/tune/tuner.h"

#include <fmt/format.h>
#include <algorithm>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <set>
#include <stdexcept>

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

struct Context {
  const Parametrization* space;
  const Evaluator* evaluator;
  Checkpoint* checkpoint;
  TuneSummary* summary;
  const std::function<void(const TuneProgress&)>* progress;
  const ScenarioProgress* scenarios;
  int budget;
  const char* stage;
};

double objective(const std::vector<double>& x, std::vector<double>&, void* data) {
  Context& c = *static_cast<Context*>(data);
  double cost = 0.0;
  const Checkpoint::Hit hit = c.checkpoint->lookup(x, cost);
  const bool cached = hit != Checkpoint::Hit::kMiss;
  if (!cached) {
    const Evaluation e = c.evaluator->evaluate(c.space->gains(x), *c.scenarios);
    cost = e.cost;
    c.checkpoint->append(x, e, c.stage);
  }
  TuneSummary& s = *c.summary;
  ++s.evaluations;
  if (hit == Checkpoint::Hit::kFromFile) ++s.from_checkpoint;
  if (cost < s.best_cost) {
    s.best_cost = cost;
    s.best_point = x;
  }
  s.best_cost_history.push_back(s.best_cost);
  if (*c.progress) (*c.progress)({s.evaluations, c.budget, cost, s.best_cost, cached});
  return cost;
}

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
  check_algorithm(global_algorithm, "global", 'G');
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

TuneSummary tune(const Parametrization& space, const Evaluator& evaluator,
                 const TuneOptions& options,
                 const std::function<void(const TuneProgress&)>& progress,
                 const ScenarioProgress& scenarios) {
  options.validate();
  const auto t0 = std::chrono::steady_clock::now();
  Checkpoint checkpoint(options.checkpoint_path);
  TuneSummary s;
  s.best_cost = 1e300;
  const int dim = space.dimension();
  const int global_budget = options.global_budget(dim), local_budget = options.local_budget(dim);
  const int budget = 1 + global_budget + local_budget;
  Context ctx{&space, &evaluator, &checkpoint, &s, &progress, &scenarios, budget, "default"};
  const unsigned d = static_cast<unsigned>(space.dimension());
  std::vector<double> x = space.default_point(), unused;
  s.default_cost = objective(x, unused, &ctx);
  auto run_stage = [&](const std::string& algorithm, int evaluations, const char* stage) {
    if (algorithm.empty() || evaluations == 0) return;
    nlopt::srand(options.seed);  // NLopt's generator is global: seed it for each stage
    nlopt::opt opt(algorithm.c_str(), d);
    opt.set_lower_bounds(std::vector<double>(d, 0.0));
    opt.set_upper_bounds(std::vector<double>(d, 1.0));
    opt.set_maxeval(evaluations);
    if (stage[0] == 'g') opt.set_population(static_cast<unsigned>(options.population_for(dim)));
    opt.set_maxtime(options.max_wall_time_s);
    opt.set_xtol_rel(1e-6);
    if (stage[0] == 'l') opt.set_initial_step(0.05);
    ctx.stage = stage;
    opt.set_min_objective(objective, &ctx);
    std::vector<double> start = s.best_point;
    double f = 0.0;
    nlopt::result r;
    try {
      r = opt.optimize(start, f);
    } catch (const nlopt::roundoff_limited&) {
      r = nlopt::XTOL_REACHED;
    }
    s.termination +=
        fmt::format("{}{}: {}", s.termination.empty() ? "" : "; ", stage, result_name(r));
  };
  run_stage(options.global_algorithm, global_budget, "global");
  run_stage(options.local_algorithm, local_budget, "local");
  s.best_gains = space.gains(s.best_point);
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace smc::tune
