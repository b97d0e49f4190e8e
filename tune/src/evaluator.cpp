#include "smc/tune/evaluator.h"

#include <fmt/format.h>

#include <atomic>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace smc::tune {

void CostWeights::validate() const {
  for (const auto& [name, v] : {std::pair{"rms", rms},
                                {"max", max},
                                {"tv", tv},
                                {"torque", torque},
                                {"saturation", saturation},
                                {"divergence", divergence}}) {
    if (!(v >= 0.0 && std::isfinite(v))) {
      throw std::invalid_argument(fmt::format("weights.{} = {}, expected >= 0", name, v));
    }
  }
}

Evaluator::Evaluator(plant::RobotDescription nominal, std::string controller,
                     const std::vector<Scenario>& scenarios, CostWeights weights,
                     double control_period_s, int threads, double assumed_latency_s)
    : nominal_(std::move(nominal)),
      controller_(std::move(controller)),
      weights_(weights),
      period_s_(control_period_s),
      threads_(threads) {
  weights_.validate();
  if (threads_ < 1 || threads_ > 64) throw std::invalid_argument("threads: expected 1..64");
  if (scenarios.empty()) throw std::invalid_argument("no scenario to evaluate on");
  for (const Scenario& s : scenarios) {
    Case c;
    c.model = std::make_unique<plant::PlantModel>(perturbed_robot(nominal_, s),
                                                  scenario_plant_options(s));
    c.trajectory = scenario_trajectory(nominal_, s);
    cases_.push_back(std::move(c));
  }
  // The converter knows the nominal servos and the assumed latency, not the scenario's.
  converter_ = control::make_converter(nominal_, control::ConverterKind::kDynamic,
                                       control::lookahead_rule_s(assumed_latency_s, period_s_));
}

Evaluation Evaluator::run_case(const Case& c, const control::GainSet& gains) const {
  auto controller = control::make_controller(controller_, nominal_, gains, period_s_);
  control::ClosedLoopOptions o;
  o.control_period_s = period_s_;
  o.divergence_error_rad = 1.0;  // stop a run that has clearly lost the trajectory
  const control::ClosedLoopMetrics m =
      control::run_closed_loop(*c.model, *controller, converter_, *c.trajectory, o).metrics;
  Evaluation e;
  e.rms_error_rad = m.rms_error_rad;
  e.max_error_rad = m.max_error_rad;
  e.tv_cmd_rad_per_s = m.tv_cmd_rad_per_s;
  e.saturation_fraction = m.pwm_saturation_fraction;
  e.diverged = m.diverged ? 1 : 0;
  e.cost = weights_.rms * m.rms_error_rad + weights_.max * m.max_error_rad +
           weights_.tv * m.tv_cmd_rad_per_s + weights_.torque * m.mean_abs_torque_nm +
           weights_.saturation * m.pwm_saturation_fraction +
           (m.diverged ? weights_.divergence : 0.0);
  return e;
}

Evaluation Evaluator::evaluate(const control::GainSet& gains,
                               const ScenarioProgress& progress) const {
  std::vector<std::size_t> tasks(cases_.size());
  for (std::size_t i = 0; i < tasks.size(); ++i) tasks[i] = i;
  return reduce(evaluate_tasks({gains}, tasks, progress).data());
}

std::vector<Evaluation> Evaluator::evaluate_tasks(const std::vector<control::GainSet>& candidates,
                                                  const std::vector<std::size_t>& tasks,
                                                  const ScenarioProgress& progress) const {
  const std::size_t n_cases = cases_.size();
  for (const std::size_t t : tasks) {
    if (t / n_cases >= candidates.size())
      throw std::invalid_argument(fmt::format("task {}: no such candidate", t));
  }
  std::vector<Evaluation> results(tasks.size());
  std::atomic<size_t> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  std::mutex progress_mutex;
  size_t done = 0;
  auto worker = [&] {
    for (size_t i = next++; i < tasks.size() && !failed; i = next++) {
      try {
        const std::size_t t = tasks[i];
        results[i] = run_case(cases_[t % n_cases], candidates[t / n_cases]);
        if (progress) {
          const std::lock_guard lock(progress_mutex);
          progress(++done, tasks.size());
        }
      } catch (...) {
        if (!failed.exchange(true)) error = std::current_exception();
      }
    }
  };
  const int n_threads = std::min<int>(threads_, static_cast<int>(tasks.size()));
  std::vector<std::thread> pool;
  for (int t = 1; t < n_threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return results;
}

Evaluation Evaluator::reduce(const Evaluation* per_scenario) const {
  // Deterministic reduction: scenario order, whatever thread or rank ran which.
  Evaluation total;
  const double n = static_cast<double>(cases_.size());
  for (std::size_t i = 0; i < cases_.size(); ++i) {
    const Evaluation& r = per_scenario[i];
    total.cost += r.cost / n;
    total.rms_error_rad += r.rms_error_rad / n;
    total.max_error_rad += r.max_error_rad / n;
    total.tv_cmd_rad_per_s += r.tv_cmd_rad_per_s / n;
    total.saturation_fraction += r.saturation_fraction / n;
    total.diverged += r.diverged;
  }
  return total;
}

}  // namespace smc::tune
