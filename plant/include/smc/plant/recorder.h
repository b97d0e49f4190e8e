// Open-loop recording on the simulated arm: the goals of a trajectory written every sample
// period, what the servos report read back, as a SPEC §7 log — what `smc simulate` writes and
// what the identification's synthetic data sets are made of.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "smc/plant/log.h"
#include "smc/plant/plant.h"
#include "smc/plant/trajectory.h"

namespace smc::plant {

// An interval [start_s, end_s) [s] with the torque of `joints` off, every joint's when it is
// empty (`--torque-off START:END[:JOINT,...]`): those joints move freely (an arm with all of
// them off falls, as in the shared logs' lift-and-drop). It separates friction from back-EMF.
struct TorqueOffInterval {
  TorqueOffInterval() = default;
  TorqueOffInterval(double start, double end, std::vector<std::string> names = {})
      : start_s(start), end_s(end), joints(std::move(names)) {}
  double start_s = 0.0, end_s = 0.0;
  std::vector<std::string> joints;  // joint names; empty: every joint
  bool covers(double t, const std::string& joint) const;
  bool well_formed() const;      // finite, 0 <= start_s < end_s
  std::string describe() const;  // "12:12.3 s", "5:6 s (base_yaw)"
};
// Whether `joint` has its torque off at time t [s].
bool torque_off_at(const std::vector<TorqueOffInterval>& intervals, double t,
                   const std::string& joint);
// "no joint 'NAME' (the arm has A, B, C)" when `arm` has no joint `name`, else empty.
std::string unknown_joint_error(const ArmModel& arm, const std::string& name);
// Refuses (smc::InputError naming `source`) an interval that names a joint `arm` lacks.
void check_torque_off_joints(const std::vector<TorqueOffInterval>& intervals, const ArmModel& arm,
                             const std::string& source);

// The goals written after a torque-off interval (`--torque-on-blend S`). With torque back on, a
// servo drives from where its joint coasted or fell to towards its goal, which can be far (a
// coasting base 0.66 rad from it in docs/identify.md's validation): up to full PWM, a jolt. Over
// a blend of duration T > 0 the goal written is instead q_on + w (goal − q_on) at τ after the
// torque came on, q_on the position read then, w = (1 − cos(π τ/T))/2; from T on, the goal
// itself. Between two positions within the joint's limits, it stays within them (a term for the
// velocity read would carry a falling joint's goal on down). The log records the goals written,
// so the identification sees what the servos were given.
class TorqueOnBlend {
 public:
  TorqueOnBlend(int joints, double duration_s);  // duration_s 0: no blend (the goal at once)
  // Joint j's torque came on at t [s] with the joint read at q [rad].
  void torque_on(int j, double t_s, double q_rad);
  // The goal to write for joint j at t [s] when the trajectory's is goal_rad.
  double goal(int j, double t_s, double goal_rad) const;
  // Refuses (smc::InputError naming `source`) a duration that is not finite or outside 0..10 s.
  static void check(double duration_s, const std::string& source);

 private:
  double duration_s_;
  std::vector<double> start_s_, from_rad_;  // per joint; start NaN: no blend running
};

// How record_open_loop() samples the run.
struct OpenLoopOptions {
  double sample_period_s = 0.005;             // host read/write period [s]
  std::vector<TorqueOffInterval> torque_off;  // (checked against the arm's joints)
  double torque_on_blend_s = 0.0;             // TorqueOnBlend's duration (0: none)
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

// Faster than this, an open-loop run has diverged (identify refuses such logs too) [rad/s].
inline constexpr double kDivergedSpeedRadS = 1000.0;

// Empty when every reading of `log` is finite and slower than kDivergedSpeedRadS; else the
// sentence that says which joint blew up and what to change (a physics step of
// `physics_step_s` too long for the arm): `smc simulate` and smc.simulate refuse such a log.
std::string open_loop_divergence(const ServoLog& log, double physics_step_s);

// `smc simulate --json` (open loop): how well the servos followed their goals, from what the
// host read — each reading against the goal written the sample before.
struct OpenLoopJointSummary {
  std::string name;
  double rms_goal_error_rad = 0.0;             // RMS of q(k) − q_cmd(k−1) [rad]
  double max_goal_error_rad = 0.0;             // [rad]
  double pwm_saturation_fraction = 0.0;        // share of samples at the PWM limit
  double stiffness_nm_per_rad = 0.0;           // K_s of SPEC eq. (4)
  double back_emf_damping_nm_s_per_rad = 0.0;  // B_e of SPEC eq. (4)
};
struct OpenLoopSummary {
  std::string robot;        // robot source
  std::string trajectory;   // the --trajectory option
  double duration_s = 0.0;  // of the trajectory [s]
  double physics_step_s = 0.0;
  double wall_time_s = 0.0;         // time the run took [s]
  std::string log;                  // the CSV written
  double rms_goal_error_rad = 0.0;  // over all joints
  double max_goal_error_rad = 0.0;
  double pwm_saturation_fraction = 0.0;
  std::vector<OpenLoopJointSummary> joints;
};
// The error figures and servo constants of `log` (robot, trajectory and times left to the
// caller).
OpenLoopSummary summarize_open_loop(const ServoLog& log, const RobotDescription& robot);
void to_json(nlohmann::json& j, const OpenLoopJointSummary& s);
void from_json(const nlohmann::json& j, OpenLoopJointSummary& s);
void to_json(nlohmann::json& j, const OpenLoopSummary& s);
void from_json(const nlohmann::json& j, OpenLoopSummary& s);

}  // namespace smc::plant
