// Synthetic identification logs for the tests: made by the Bullet plant from pendulum1's known
// servo parameters (the truth an identification must recover).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "smc/identify/servo_fit.h"
#include "smc/plant/recorder.h"

namespace smc::identify {

// Six synthetic logs of pendulum1 (kp 200 and 400; multi-sine, steps, chirp; torque off for a
// while in two of them), sensor noise of the given seed, quantised as the servo reports.
inline std::vector<FitLog> synthetic_logs(std::uint64_t seed, double noise_rad) {
  std::vector<FitLog> logs;
  for (const int kp : {200, 400}) {
    plant::RobotDescription robot = plant::load_robot("pendulum1");
    plant::RobotOverrides o;
    o.p_gain_raw = kp;
    o.apply(robot);
    plant::PlantOptions po;
    po.seed = seed + static_cast<std::uint64_t>(kp);
    po.position_noise_rad = noise_rad;
    po.velocity_noise_rad_s = 10 * noise_rad;
    const plant::PlantModel model(robot, po);
    const std::vector<double> c{0.0};
    struct Run {
      std::unique_ptr<plant::Trajectory> traj;
      std::vector<plant::TorqueOffInterval> off;
    };
    std::vector<Run> runs;
    runs.push_back({plant::make_multisine({c, {0.8}, {0.3, 0.7, 1.3}, 6.0, 0.5}), {{4.0, 5.0}}});
    runs.push_back({plant::make_steps({c, {0.6}, 1.0, 6.0}), {}});
    runs.push_back({plant::make_chirp({c, {0.5}, 0.2, 3.0, 6.0, 0.5}), {{2.5, 3.2}}});
    int i = 0;
    for (const Run& r : runs) {
      plant::OpenLoopOptions rec;
      rec.torque_off = r.off;
      const plant::ServoLog log = plant::record_open_loop(model, *r.traj, rec);
      logs.push_back(make_fit_log(
          log, "synthetic-kp" + std::to_string(kp) + "-" + std::to_string(i++), "pendulum"));
    }
  }
  return logs;
}

}  // namespace smc::identify
