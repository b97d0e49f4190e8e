// Joint trajectories with continuous position, velocity and acceleration: the goal signals of
// open-loop runs (`smc simulate`) and the references of the controllers.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "smc/plant/arm_model.h"
#include "smc/plant/types.h"

namespace smc::plant {

// One sample of a trajectory: q, q̇, q̈ (n each).
struct TrajectorySample {
  JointVectord position_rad;
  JointVectord velocity_rad_s;
  JointVectord acceleration_rad_s2;
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual int dof() const = 0;
  virtual double duration_s() const = 0;
  // Evaluates at time t [s] into `out` (no allocation). Before 0 and after duration_s() the
  // trajectory holds its end positions with zero velocity and acceleration.
  virtual void sample(double t_s, TrajectorySample& out) const = 0;
  // Smallest and largest position of each joint over the duration, sampled every `dt_s`.
  void bounds(double dt_s, JointVectord& lowest, JointVectord& highest) const;
};

// Sum of sines per joint around a centre, faded in and out with quintic ramps so that the
// signal starts and ends at the centre with zero velocity and acceleration:
//   q_j(t) = c_j + w(t) · A_j / K · Σ_k sin(2π f_k t + φ_jk),   φ_jk fixed per (j, k).
struct MultisineSpec {
  std::vector<double> center_rad;      // c (n)
  std::vector<double> amplitude_rad;   // A (n): the sines' summed peak amplitude
  std::vector<double> frequencies_hz;  // f_k (K ≥ 1), shared by all joints
  double duration_s = 10.0;
  double ramp_s = 0.5;  // fade-in and fade-out time
};
std::unique_ptr<Trajectory> make_multisine(const MultisineSpec& spec);

// Linear chirp from f0 to f1 over the duration, same fades as the multi-sine.
struct ChirpSpec {
  std::vector<double> center_rad;     // (n)
  std::vector<double> amplitude_rad;  // (n)
  double start_hz = 0.1;
  double end_hz = 3.0;
  double duration_s = 10.0;
  double ramp_s = 0.5;
};
std::unique_ptr<Trajectory> make_chirp(const ChirpSpec& spec);

// Position steps: every `hold_s` the goal jumps between c + A and c − A (starting at c for the
// first hold). Velocity and acceleration are zero (a step has no derivative).
struct StepsSpec {
  std::vector<double> center_rad;     // (n)
  std::vector<double> amplitude_rad;  // (n)
  double hold_s = 1.0;
  double duration_s = 10.0;
};
std::unique_ptr<Trajectory> make_steps(const StepsSpec& spec);

// Quintic point to point: from each waypoint to the next in `segment_s`, with zero velocity
// and acceleration at every waypoint (q = q0 + (q1 − q0)(10τ³ − 15τ⁴ + 6τ⁵), τ = t/T).
struct QuinticSpec {
  std::vector<std::vector<double>> waypoints_rad;  // ≥ 2 points, each (n)
  double segment_s = 1.0;                          // time per segment [s]
};
std::unique_ptr<Trajectory> make_quintic(const QuinticSpec& spec);

// A trajectory from a CSV file: column `t` [s] (strictly increasing) and one column per joint,
// named `q_cmd.<joint>` or `q_d.<joint>` or `<joint>` [rad]. Interpolated by a natural cubic
// spline, so q̇ and q̈ are continuous. Throws smc::InputError naming file, line and column.
std::unique_ptr<Trajectory> load_csv_trajectory(const std::string& path,
                                                const std::vector<std::string>& joint_names);

// The same natural cubic spline through samples given in memory: `position_rad[j][k]` of joint j
// at `time_s[k]` (strictly increasing, at least kMinTrajectoryStepS apart, at most
// kMaxTrajectoryDurationS long); time is counted from time_s[0]. std::invalid_argument naming
// the index of a bad sample.
std::unique_ptr<Trajectory> make_sampled_trajectory(
    const std::vector<double>& time_s, const std::vector<std::vector<double>>& position_rad);

// An excitation around a centre: the trajectories `smc simulate`/`compare`, `smc record` and
// `smc deploy` build from their options, one rule for all of them.
// The highest excitation frequency (multi-sine components, a chirp's end) [Hz]: far above what
// a position servo follows (a few Hz), far below the 100 Hz Nyquist frequency of a 5 ms log.
inline constexpr double kMaxExcitationHz = 50.0;
// A CSV path's rows: at least this far apart [s], and its span at most this long [s].
inline constexpr double kMinTrajectoryStepS = 1e-6;
inline constexpr double kMaxTrajectoryDurationS = 3600.0;
// "" when 0 < f <= kMaxExcitationHz (0 allowed with `zero_allowed`), else why not ("60 Hz,
// expected 0 < f <= 50 Hz").
std::string excitation_frequency_error(double f_hz, bool zero_allowed = false);

struct ExcitationSpec {
  std::string kind = "multisine";                      // multisine | chirp | steps | quintic
  std::vector<double> center_rad;                      // c (n)
  std::vector<double> amplitude_rad;                   // A (n)
  std::vector<double> frequencies_hz{0.25, 0.6, 1.3};  // multisine
  double chirp_start_hz = 0.1, chirp_end_hz = 3.0;     // chirp
  double hold_s = 1.0;  // steps: time per level; quintic: time per segment [s]
  double duration_s = 10.0;
};
// Names of the kinds make_excitation() builds.
bool is_excitation_kind(const std::string& kind);
// Builds the excitation: multisine and chirp fade in and out over min(0.5 s, duration / 4);
// quintic goes home → c + A → c − A → ... → c, one hold_s per segment, as many segments as fit
// in the duration (at least two). std::invalid_argument naming the field for a bad value.
std::unique_ptr<Trajectory> make_excitation(const ExcitationSpec& spec);

// Per-joint amplitudes: `amplitude_rad` for the joints named in `moving` (every joint when it
// is empty), 0 for the others (they hold the centre). std::invalid_argument "'x' is not a joint
// of <arm>" for a name the arm does not have.
std::vector<double> excitation_amplitudes(const ArmModel& arm, double amplitude_rad,
                                          const std::vector<std::string>& moving);

// The options of a generated excitation as the commands (--trajectory KIND, --duration, ...)
// and smc.excitation take them.
struct ExcitationOptions {
  std::string kind = "multisine";  // multisine | chirp | steps | quintic
  double duration_s = 10.0;
  double amplitude_rad = 0.4;  // peak, around the centre
  std::vector<double> frequencies_hz{0.25, 0.6, 1.3};
  double chirp_start_hz = 0.1, chirp_end_hz = 3.0;
  double hold_s = 1.0;
  std::vector<std::string> move_joints;  // empty: every joint moves; else the others hold
};
// The length and peak of a path the options describe, checked: 0 < duration_s <= 3600 s and
// 0 <= amplitude_rad <= 3.2 rad; smc::InputError naming `name("duration_s")` or
// `name("amplitude_rad")`.
void check_excitation_extent(double duration_s, double amplitude_rad,
                             const std::function<std::string(const std::string& field)>& name);
// Checks the options (check_excitation_extent first) and builds the excitation around `center_rad`
// (n: a robot's home posture). smc::InputError names the bad option as `name(field)` says, field
// one of duration_s, amplitude_rad, frequencies_hz, chirp_start_hz, chirp_end_hz, hold_s,
// move_joints and kind, so that each caller names its own (`--duration`, `duration_s`). The
// joint limits are check_trajectory_fits()'s.
std::unique_ptr<Trajectory> make_checked_excitation(
    const ExcitationOptions& options, const ArmModel& arm, const std::vector<double>& center_rad,
    const std::function<std::string(const std::string& field)>& name);

// The first joint that `trajectory` takes beyond the arm's position limits (sampled every
// `dt_s`, 1e-9 rad of tolerance), with the range it spans; nullopt when every joint stays within.
struct LimitViolation {
  int joint = -1;            // index of the joint
  double lowest_rad = 0.0;   // smallest position of the joint over the trajectory [rad]
  double highest_rad = 0.0;  // largest [rad]
};
std::optional<LimitViolation> find_limit_violation(const Trajectory& trajectory,
                                                   const ArmModel& arm, double dt_s = 0.001);

// Refuses a reference that does not fit the arm, before anything moves: smc::InputError naming
// `option` ("--trajectory: 2 joints, the robot has 3"; "--trajectory: elbow: spans [0.000,
// 2.600] rad, beyond the joint limits [-2.500, 2.500] rad").
void check_trajectory_fits(const Trajectory& trajectory, const ArmModel& arm,
                           const std::string& option);

}  // namespace smc::plant
