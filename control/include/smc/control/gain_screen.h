// The closed-loop screen of a gain file: gains that are each within their range can still be
// unstable together (an M̄ far above the arm's inertia, a TDC kp of 1e9, a switching gain of
// 1e9 with φ = 1e-9) and keep the PWM saturated with goals swinging by thousands of rad/s.
// `smc gains check` runs this screen and prints its figures; `smc deploy` refuses a file that
// fails it unless told --ignore-screen (docs/deploy.md, "Before the first run").
#pragma once

#include <string>
#include <vector>

#include "smc/control/closed_loop.h"
#include "smc/control/gains_file.h"
#include "smc/plant/robot_description.h"

namespace smc::control {

// The screen's run and its limits. The run: the robot's nominal model (no payload change, the
// default plant: 2 ms bus latency, position quantisation and noise), the controller at the
// file's control period with its converter, along `smc deploy`'s default excitation (a
// multi-sine of `amplitude_rad` at 0.25, 0.6 and 1.3 Hz around home) for `duration_s`.
struct GainScreenLimits {
  double duration_s = 5.0;
  double amplitude_rad = 0.4;
  // Fails above these. Tuned files (tune/gains/) stay far below them (docs/deploy.md gives
  // their figures); the unstable files of the refusal catalogue are far above.
  double max_pwm_saturation = 0.25;   // share of periods at the PWM limit, worst joint
  double max_goal_rate_rad_s = 60.0;  // 99th percentile of |Δgoal|/L, worst joint [rad/s]
  double max_rms_error_rad = 0.2;     // of the worst joint [rad]

  void validate() const;  // throws std::invalid_argument naming the field
};

struct GainScreen {
  bool passed = false;
  std::vector<std::string> failures;     // one sentence each: figure, limit
  double pwm_saturation_fraction = 0.0;  // worst joint
  double goal_rate_p99_rad_s = 0.0;      // worst joint [rad/s]
  double rms_error_rad = 0.0;            // of the worst joint [rad]
  std::string worst_rms_joint;           // its name
  double max_error_rad = 0.0;
  bool diverged = false;
  // "passed: PWM saturated 0.0% (limit 25%), goal rate p99 3.1 rad/s (limit 60), RMS error
  // 4.2 mrad (limit 200)"
  std::string describe(const GainScreenLimits& limits) const;
  // The failures joined by "; " (empty when passed).
  std::string failure_text() const;
};

// The screen's verdict on a closed-loop run that has been made (`smc simulate` judges its own
// run with it): the limits applied to its records at control period `control_period_s`.
GainScreen judge_closed_loop(const ClosedLoopResult& run, double control_period_s,
                             const GainScreenLimits& limits = {});

// Runs the screen. `file` must already pass check_gain_file(file, robot).
GainScreen screen_gains(const GainFile& file, const plant::RobotDescription& robot,
                        const GainScreenLimits& limits = {});

}  // namespace smc::control
