// The recorder: runs excitation trajectories in kinematic mode (goal = trajectory) on the real
// servos and writes logs ready for `smc identify` (SPEC §7 with the identification metadata),
// so that a new arm goes record → identify → tune → deploy.
#pragma once

#include <atomic>
#include <string>
#include <utility>
#include <vector>

#include "smc/deploy/stop_reason.h"
#include "smc/deploy/stopped_error.h"
#include "smc/dxl/transport.h"
#include "smc/plant/log.h"
#include "smc/plant/recorder.h"
#include "smc/plant/robot_description.h"

namespace smc::deploy {

struct RecorderOptions {
  std::string port;
  int baud = 1000000;
  std::string excitation = "multisine";  // multisine | chirp | steps
  // A goal trajectory CSV (t, q_cmd.<joint>..., `smc excite`'s output) run instead of the
  // excitation; the move before it goes to its first sample instead of home.
  std::string trajectory;
  std::vector<std::string> joints;  // move only these (the others hold home); empty: all
  double duration_s = 8.0;
  double amplitude_rad = 0.4;
  std::vector<double> frequencies_hz{0.2, 0.5, 0.9};  // multisine
  double chirp_start_hz = 0.1, chirp_end_hz = 3.0;    // chirp
  double hold_s = 1.0;                                // steps
  double sample_period_s = 0.005;                     // host read/write period
  // Intervals [start, end) [s] of the excitation's time with the torque of every servo, or of
  // the named joints' servos, off (they move freely; an arm with all off falls; `smc excite
  // --torque-off` designs for them): what separates the back-EMF damping from the viscous
  // friction in `smc identify --whole-arm`. Each at least one sample period long and inside the
  // excitation. A joint with torque off that is about to pass its limits is caught: torque on
  // where it is, and the recording stops (kJointLimit).
  std::vector<plant::TorqueOffInterval> torque_off;
  // After each interval the goals blend from where the joint is to the excitation's over this
  // long [s] (plant::TorqueOnBlend; 0: the excitation's goal at once, a full-PWM jolt back).
  double torque_on_blend_s = 0.0;
  int watchdog_20ms = 25;
  int timeout_budget = 20;  // consecutive missed replies of one servo before stopping

  // Throws smc::InputError naming the command-line option (or the field that has none).
  void validate() const;
};

// What a recording made: its log and why it ended.
struct RecordSummary {
  StopReason stop_reason = StopReason::kCompleted;
  std::string stop_message = "completed";  // the same as a sentence
  // SPEC §7 with the identification metadata (`stopped` and `stop` when it ended early:
  // mark_cut_short)
  plant::ServoLog log;
  std::string shutdown;               // what the stop confirmed (StopReport::describe())
  std::vector<std::string> warnings;  // advice that did not stop the run (bus_budget.h)
};

// Moves the arm to home (2 s), then runs the excitation and returns its log (time 0 at the
// excitation's start; `torque_enable.<joint>` 0 in the rows of its torque_off). A stop while
// torque is off (the user, a joint beyond its limits) first switches it back on holding the
// arm where it is, unless a joint is outside its servo's range: then torque stays off. The options
// and the excitation they make (joints, limits) are checked before the port is opened:
// smc::InputError naming the option. Errors before any motion throw std::runtime_error naming the
// servo; an error once torque is being switched on throws StoppedError after sending torque off and
// watchdog disarm to every servo (it says what they acknowledged and carries the log so far, marked
// cut short). With `transport` (which must outlive the call) it talks through that instead of
// opening the port, on its clock: a dxl::SimulatedLine makes the recording lockstep (tests).
RecordSummary run_record(const plant::RobotDescription& robot, const RecorderOptions& options,
                         const std::atomic<bool>& stop, dxl::Transport* transport = nullptr);

}  // namespace smc::deploy
