// The simulated arm: a Bullet btMultiBody (double precision) whose joints are driven by the
// servo firmware model of SPEC §2.1, with the friction of SPEC §2, a payload, seeded sensor
// noise, tick quantisation and bus latency.
//
// Model / data split (STYLE): a PlantModel is an immutable description that many simulations
// share; a Plant is one simulation (its own Bullet body, servo states, noise generator and
// measurement buffer), so independent Plants run in parallel threads. Plant::step() allocates
// nothing and throws nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "smc/plant/robot_description.h"
#include "smc/plant/types.h"

namespace smc::plant {

// Time integration of the rigid-body dynamics. Both use Bullet's articulated-body pass for the
// accelerations; docs/plant.md compares their energy drift and cost.
enum class Integrator {
  kHeun,               // explicit trapezoid (2nd order, two passes a step): the default
  kSemiImplicitEuler,  // Bullet's own scheme (1st order, one pass): faster, drifts more
};

struct PlantOptions {
  Integrator integrator = Integrator::kHeun;
  int substeps_per_tick = 1;          // physics steps per firmware tick (dt = 1/(rate·substeps))
  double bus_latency_s = 0.002;       // age of what the host reads [s] (one 2 ms control period)
  double position_noise_rad = 0.0;    // std. dev. of sensor noise before quantisation [rad]
  double velocity_noise_rad_s = 0.0;  // std. dev. of velocity noise [rad/s]
  std::uint64_t seed = 1;             // noise seed; equal seeds give identical runs
  bool servos_enabled = true;         // false: no motor torque at all (bare dynamics, tests)
  bool friction_enabled = true;       // false: no joint friction (energy tests)
  bool quantize = true;               // firmware and host see whole ticks and velocity units
  // Where the sensor noise is. false (the default, what the tuner's scenarios and the shipped
  // gains were made with): only the host's reading is noisy, the firmware's encoder is the
  // noise-free position. true: the firmware's encoder is the noisy reading the host reads, as
  // on a real servo (its Present Position is its firmware's own encoder reading); the noise
  // is drawn once a firmware tick. The same with no noise.
  bool encoder_noise_in_firmware = false;
  // Mechanical end stops at the robot file's joint limits: a joint that reaches one stops
  // there (a perfectly inelastic impact) and rests against it while pushed. Off for the
  // simulation runs (a reference stays inside the limits, find_limit_violation says when not);
  // on for the virtual bus, whose arm stands for a real one with torque off (docs/plant.md).
  bool end_stops = false;
  // A calibration error per joint [rad] (empty: none; else one per joint): each encoder reads
  // its joint's angle plus this, so the host's readings, the firmware's present position and
  // the goal registers are all in that frame, while the arm's dynamics (gravity, inertia) are
  // at the joint's true angle. What a servo horn mounted off its mark, or a robot file's
  // zero_ticks off by a few ticks, does to a real arm. record_open_loop starts the arm where
  // its encoders read the trajectory's first sample. The whole-arm fit estimates it
  // (docs/identify.md, "Calibration offsets").
  std::vector<double> encoder_offset_rad;

  // Throws PlantOptionsError naming the first bad field.
  void validate() const;
};

// A bad PlantOptions field: `field` (e.g. "bus_latency_s") and `why` ("2 s, expected 0..1 s"),
// so that a command can name its own option; what() is "PlantOptions.<field>: <why>".
struct PlantOptionsError : std::invalid_argument {
  PlantOptionsError(std::string field_name, std::string reason)
      : std::invalid_argument("PlantOptions." + field_name + ": " + reason),
        field(std::move(field_name)),
        why(std::move(reason)) {}
  std::string field, why;
};

// What the host reads from the bus: values sampled by the firmware one bus latency ago.
struct Measurement {
  double sample_time_s = 0.0;   // plant time at which the firmware sampled [s]
  JointVectord position_rad;    // Present Position (whole ticks when quantised) (n)
  JointVectord velocity_rad_s;  // Present Velocity (whole velocity units) (n)
  JointVectord duty;            // Present PWM as a duty cycle in [-1, 1] (n)
};

class PlantModel {
 public:
  // Validates the options and that all servos share one firmware rate.
  PlantModel(RobotDescription robot, PlantOptions options = {});

  const RobotDescription& robot() const { return robot_; }
  const ArmModel& arm() const { return arm_; }  // with the payload merged
  const PlantOptions& options() const { return options_; }
  int dof() const { return arm_.dof(); }
  double firmware_rate_hz() const { return firmware_rate_hz_; }
  double physics_step_s() const { return 1.0 / (firmware_rate_hz_ * options_.substeps_per_tick); }
  int latency_ticks() const { return latency_ticks_; }  // bus latency in firmware ticks
  // PlantOptions::encoder_offset_rad as a vector of every joint's (zeros when none).
  const JointVectord& encoder_offset_rad() const { return encoder_offset_; }

 private:
  RobotDescription robot_;
  ArmModel arm_;
  PlantOptions options_;
  double firmware_rate_hz_ = 1000.0;
  int latency_ticks_ = 0;
  JointVectord encoder_offset_;
};

class Plant {
 public:
  // The model must outlive the plant. Starts at rest at the robot's home posture.
  explicit Plant(const PlantModel& model);
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  Plant(Plant&&) noexcept;
  Plant& operator=(Plant&&) noexcept;

  // Puts the arm at q0 with velocity qd0 (its true angles), time 0, goals where its encoders
  // read q0 (q0 plus any encoder offset), torque on, buffers filled with the initial state.
  void reset(const JointVectord& q0, const JointVectord& qd0);

  // The host's Goal Position writes [rad] (n); the firmware rounds them to whole ticks.
  void set_goal_positions(const JointVectord& goal_rad) noexcept;
  // Torque Enable of one joint; off leaves a free joint with friction only.
  void set_torque_enabled(int joint, bool enabled) noexcept;
  // Extra joint torques [N·m] (n) applied in addition to the servos (disturbances, tests).
  void set_external_torque(const JointVectord& torque_nm) noexcept;

  // Advances one physics step. Noexcept and allocation free.
  void step() noexcept;
  // Advances until the plant time reaches `time_s` (whole steps).
  void advance_to(double time_s) noexcept;

  const Measurement& measurement() const noexcept;  // what the host reads now
  double time_s() const noexcept { return time_s_; }
  const JointVectord& position_rad() const noexcept { return q_; }  // true state (n)
  const JointVectord& velocity_rad_s() const noexcept { return qd_; }
  const JointVectord& goal_rad() const noexcept { return goal_; }  // as written by the host
  const JointVectord& duty() const noexcept { return duty_; }      // firmware output (n)
  const JointVectord& motor_torque_nm() const noexcept { return motor_torque_; }  // τ_m (n)
  const JointVectord& friction_torque_nm() const noexcept { return friction_torque_; }
  bool torque_enabled(int joint) const noexcept { return torque_enabled_[joint]; }

  // Bullet's joint accelerations [rad/s²] for a state and joint torques, with no servo and no
  // friction: the independent check of the Eigen dynamics. Leaves the simulation unchanged.
  JointVectord bullet_accelerations(const JointVectord& q, const JointVectord& qd,
                                    const JointVectord& tau);

 private:
  struct Bullet;
  void firmware_tick() noexcept;
  void record_sample() noexcept;
  void set_bullet_state(const JointVectord& q, const JointVectord& qd) noexcept;
  void refresh_inverse_mass(const JointVectord& q) noexcept;
  void apply_end_stops(const JointVectord& q0, JointVectord& q, JointVectord& v) noexcept;
  void bullet_acceleration(const JointVectord& q, const JointVectord& qd,
                           const JointVectord* dry_torque, JointVectord& acc) noexcept;

  const PlantModel* model_;
  std::unique_ptr<Bullet> bullet_;
  double time_s_ = 0.0;
  long step_count_ = 0;
  JointVectord q_, qd_, goal_, duty_, motor_torque_, friction_torque_, external_;
  JointVectord last_acceleration_;  // q̈ of the previous step (friction treatment choice)
  JointVectord inverse_mass_q_;     // configuration of the cached inverse mass matrix
  JointVectord encoder_rad_;        // the last sample's noisy position, before rounding (n)
  std::vector<FirmwareState<double>> firmware_;
  std::vector<char> torque_enabled_;
  // Ring buffer of firmware samples for the bus latency.
  std::vector<Measurement> samples_;
  int sample_head_ = 0;
};

}  // namespace smc::plant
