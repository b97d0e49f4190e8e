// The deployment runtime: loads a gain file and drives servos over Dynamixel Protocol 2.0 —
// checks every servo (it answers, its model, position mode), configures it (torque off,
// firmware P gain from the robot file, bus watchdog, torque on), then runs the loop at the gain
// file's period: Sync Read of present velocity and position, one control::ControlLoop step
// (measurement guard, controller, converter, joint limits: the same step the simulation runner
// takes), Sync Write of goal positions. It measures its own timing and stops safely on faults
// (time-outs beyond a budget, a hardware error, a guard fault, a non-finite goal), holding
// position or turning torque off as configured.
#pragma once

#include <atomic>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "smc/control/gains_file.h"
#include "smc/deploy/bus_budget.h"
#include "smc/deploy/stop_reason.h"
#include "smc/deploy/stopped_error.h"
#include "smc/dxl/transport.h"
#include "smc/plant/log.h"
#include "smc/plant/robot_description.h"
#include "smc/plant/trajectory.h"

namespace smc::deploy {

enum class OnStop { kHold, kTorqueOff };

// How far beyond a joint limit a start-up reading may be [rad]: about 13 ticks of an X-series
// servo (an arm resting on an end stop at or a little past its limit, read in whole ticks).
inline constexpr double kStartBeyondLimitRad = 0.02;
// The posture to hold and move from at start-up: `q` (the servos' readings) clamped into the
// joint limits; throws std::runtime_error naming every joint (and its servo) that reads more
// than kStartBeyondLimitRad beyond its limits, before torque goes on.
plant::JointVectord check_start_posture(const plant::RobotDescription& robot,
                                        const plant::JointVectord& q);

struct DeployOptions {
  std::string port;  // serial device (or the virtual bus link)
  int baud = 1000000;
  double duration_s = 5.0;     // of the multi-sine, after a 2 s move to home
  double amplitude_rad = 0.4;  // multi-sine around home
  std::vector<double> frequencies_hz{0.25, 0.6, 1.3};
  // The reference to follow instead of that multi-sine (any plant::Trajectory: a CSV file of
  // goals, steps, a quintic, or a deploy::ReferenceStream fed by a program every period); the
  // runtime moves to its start in 2 s first. Checked against the joint limits like the sine.
  std::shared_ptr<const plant::Trajectory> trajectory;
  int timeout_budget = 5;       // consecutive missing replies of one servo before stopping
  int watchdog_20ms = 25;       // bus watchdog (×20 ms); 0 = off
  bool fast_sync_read = false;  // read with Fast Sync Read (0x8A) instead of Sync Read
  OnStop on_stop = OnStop::kHold;
  // The loop's own stop for gains that turn out unstable on the arm (the screen of
  // control/gain_screen.h only checks the nominal model): a joint whose goal moves faster than
  // max_goal_rate_rad_s for max_goal_rate_s in a row, or whose PWM stays at its limit for
  // max_saturation_s in a row, stops the run (StopReason::kUnstable).
  double max_goal_rate_rad_s = 60.0;
  double max_goal_rate_s = 0.1;
  double max_saturation_s = 1.0;

  // Throws smc::InputError naming the command-line option (`--frequencies: -1 Hz, expected
  // > 0`), so that `smc deploy` refuses it before the port is opened.
  void validate() const;
};

struct DeploySummary {
  bool completed = false;                           // ran the whole trajectory
  StopReason stop_reason = StopReason::kCompleted;  // why it ended
  std::string stop_message = "completed";  // the same as a sentence: "servo ID 2 missed 5 ..."
  double rms_error_rad = 0.0;              // measured position vs reference, multi-sine part
  double period_p50_ms = 0.0, period_p99_ms = 0.0;  // loop period percentiles [ms]
  int periods = 0, overruns = 0;                    // overrun: a period longer than 1.5 × L
  int timeouts = 0, crc_errors = 0, faults = 0;
  int goals_outside_limits = 0;  // must stay 0
  long clamped_goals = 0;  // goals clamped into a servo's goal range (ServoBus); the loop's stay 0
  BusBudget bus_budget;    // what one period needs on the line (bus_budget.h)
  std::vector<std::string> warnings;  // advice that did not stop the run (a latency timer > 1 ms)
  long replaced_readings = 0;         // joint-periods the measurement guard replaced
  // What the stop confirmed (ServoBus StopReport::describe()) and whether every servo
  // acknowledged every write of it.
  std::string shutdown;
  bool shutdown_acknowledged = false;
  // SPEC §7 log of the run (not in the JSON); metadata `stopped` and `stop` when it was cut
  // short (mark_cut_short).
  plant::ServoLog log;
  std::string log_path;  // where the log was written (empty until it is)
};

// `smc deploy --json` (docs/formats.md lists the keys; the log itself is not in it).
// from_json throws nlohmann::json::exception for a missing or mistyped key.
void to_json(nlohmann::json& j, const DeploySummary& s);
void from_json(const nlohmann::json& j, DeploySummary& s);

// The deployment as steps, for callers that drive the periods themselves (and for the test
// that counts allocations in the loop): construct (checks everything that needs no bus and
// allocates everything the run needs), start() (the bus: check, configure, torque on), step()
// once per period until it returns false, finish() (stop safely, the summary). run_deploy()
// below does exactly that.
class Runtime {
 public:
  // Checks the options, the gain file against the robot and the trajectory against the joint
  // limits (smc::InputError naming the option, std::runtime_error for a gain file of another
  // robot); builds the controller, the control loop (control/control_loop.h) and the reference;
  // preallocates the log and the timing buffers for every period. Nothing is opened yet.
  // With `transport`, start() talks through it (which must outlive the runtime) instead of
  // opening options.port, and the loop's deadlines are on its clock: a dxl::SimulatedLine
  // makes the run lockstep with a virtual bus (deterministic, for tests).
  Runtime(const control::GainFile& gains, const plant::RobotDescription& robot,
          const DeployOptions& options, dxl::Transport* transport = nullptr);
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  // Opens the port, checks and configures every servo (std::runtime_error naming the servo:
  // nothing moved), reads where the arm is and switches torque on (errors from then on:
  // StoppedError after torque off and watchdog disarm were sent, saying what was confirmed).
  void start();
  // Waits for the next period, reads the servos, runs one ControlLoop step and writes the goals.
  // Returns false once the run is over (completed, `stop` set, or a fault: see finish()). No
  // allocation; a bus error throws StoppedError after switching the servos off, with the log so
  // far (marked cut short) and what the switch-off confirmed.
  bool step(const std::atomic<bool>& stop);
  // Stops safely — holds where the arm is or switches torque off as configured (always off
  // after a hardware error) — and returns the summary.
  DeploySummary finish();

  long total_periods() const { return total_periods_ + 1; }  // periods of a complete run

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  long total_periods_ = 0;
};

// Runs the deployment: Runtime's steps in order. Every option and the trajectory they make
// (frequencies, amplitude within the joint limits) is checked before the port is opened:
// smc::InputError naming the option. Errors before any motion (no answer, wrong model or mode,
// joint count) throw std::runtime_error with a message naming the servo. An error once torque
// is being switched on throws StoppedError after sending torque off and watchdog disarm to
// every servo (whatever `on_stop` says): it says what they acknowledged and carries the log so
// far, marked cut short. `stop` ends the loop early (Ctrl-C), with torque
// handled as configured.
DeploySummary run_deploy(const control::GainFile& gains, const plant::RobotDescription& robot,
                         const DeployOptions& options, const std::atomic<bool>& stop,
                         dxl::Transport* transport = nullptr);

}  // namespace smc::deploy
