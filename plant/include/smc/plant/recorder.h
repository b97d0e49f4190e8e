// Open-loop recording on the simulated arm: the goals of a trajectory written every sample
// period, what the servos report read back, as a SPEC §7 log — what `smc simulate` writes and
// what the identification's synthetic data sets are made of.
#pragma once

#include <utility>
#include <vector>

#include "smc/plant/log.h"
#include "smc/plant/plant.h"
#include "smc/plant/trajectory.h"

namespace smc::plant {

// How record_open_loop() samples the run.
struct OpenLoopOptions {
  double sample_period_s = 0.005;  // host read/write period [s]
  // Intervals [start, end) [s] during which every servo's torque is off (the arm falls
  // freely, as in the shared logs' lift-and-drop): they separate friction from back-EMF.
  std::vector<std::pair<double, double>> torque_off_s;
};

// The metadata a log needs for `smc identify`: robot, firmware gains per joint (kp.<joint>,
// p_divisor.<joint>, pwm_limit.<joint>) and, for a one-joint robot, its load as a pendulum
// (load_mass_kg, load_length_m, load_inertia_kg_m2 about the centre of mass) and vin_v.
void add_identification_metadata(ServoLog& log, const RobotDescription& robot);

// Runs `trajectory` on a fresh plant of `model` (starting at rest on its first point) and
// returns the log: one row per sample period, the measurement read then the goal written,
// with the metadata of add_identification_metadata().
ServoLog record_open_loop(const PlantModel& model, const Trajectory& trajectory,
                          const OpenLoopOptions& options);

}  // namespace smc::plant
