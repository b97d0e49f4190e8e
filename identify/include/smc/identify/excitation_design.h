// Excitation design for the whole-arm identification (issue 16, `smc excite`): a multi-joint
// goal trajectory within the joint and servo limits whose logs inform the whole-arm fit's
// parameters. Per joint a sum of harmonics of one base frequency, on harmonic numbers no other
// joint uses (joint j of n: j + 1, j + 1 + n, j + 1 + 2n, ...; the joints' excitations are
// then orthogonal over a period), faded in and out; among `candidates` random draws of the
// phases and relative amplitudes, the one whose simulated log (the robot file's arm, the plant
// model) gives the largest log det of the fit's relative information (whole_arm_information:
// D-optimal) is kept. Logs already in hand (recorded on the arm, or earlier designs' simulated
// logs) can be given: each candidate is then scored together with them, as the fit will see
// them (a sequential design: the next experiment where the ones made inform least).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "smc/identify/whole_arm.h"
#include "smc/plant/recorder.h"
#include "smc/plant/robot_description.h"

namespace smc::identify {

struct ExcitationDesignOptions {
  double duration_s = 20.0;        // rounded up to whole periods of the base frequency
  double base_frequency_hz = 0.1;  // every component a multiple of it
  int harmonics_per_joint = 4;
  // Peak excursion from home: this share of the room to the nearer joint limit, at most
  // max_amplitude_rad.
  double limit_fraction = 0.8;
  double max_amplitude_rad = 0.6;
  // Peak goal velocity: this share of the joint's velocity limit (URDF), when it has one.
  double velocity_fraction = 0.8;
  double ramp_s = 1.0;  // fade-in and fade-out [s]
  int candidates = 8;
  std::uint64_t seed = 1;
  double sample_period_s = 0.005;  // of the written trajectory and the simulated logs [s]
  // Torque off (every joint's, or some joints') over intervals of the design's simulated logs
  // (as `smc simulate --torque-off`; `smc record --torque-off` records the same), empty for
  // none.
  std::vector<plant::TorqueOffInterval> torque_off;
  // Joints to coast (`--coast`; "auto" for the joints gravity never loads, resolve_coast_joints):
  // each gets `coasts_per_joint` intervals of `coast_s` with its
  // torque alone off, each starting where its goal is fastest (greedily, at least kCoastGap_s
  // from every other coast and from torque_off, inside the fades), scored with them. For
  // joints without a gravity load (a base yaw, a wrist roll): their viscous friction apart from
  // their back-EMF without the arm falling (docs/identify.md, "Coasting the base").
  std::vector<std::string> coast_joints;
  // What the candidates are ranked by: the log det of the relative information (D-optimal,
  // every direction at once), or the largest relative deviation of a servo parameter or the
  // payload's mass (WholeArmInformation::worst_relative_deviation_per_rad, smallest kept:
  // aimed at the worst-informed estimate).
  enum class Criterion { kLogDet, kWorstDeviation };
  Criterion criterion = Criterion::kLogDet;
  int coasts_per_joint = 4;
  double coast_s = 0.5;
  // Logs the fit will also be given (`--given`: recorded, or earlier designs' simulated_log),
  // at sample_period_s, with their names for messages: every candidate is scored on them
  // together with its own simulated log. Empty: each candidate alone.
  std::vector<plant::ServoLog> given_logs;
  std::vector<std::string> given_sources;
  void validate() const;  // smc::InputError naming the option
};

struct ExcitationDesign {
  std::vector<std::string> joints;
  double duration_s = 0.0, sample_period_s = 0.0;
  std::vector<double> time_s;
  std::vector<std::vector<double>> goal_rad;        // per joint, per sample
  std::vector<std::vector<double>> frequencies_hz;  // per joint
  std::vector<double> amplitude_rad;                // per joint: its peak excursion
  std::vector<double> peak_velocity_rad_s;          // per joint
  std::vector<double> candidate_log_det;            // per candidate (with the given logs)
  std::vector<double> candidate_worst_deviation;    // per candidate, per rad of noise
  std::vector<int> candidate_uninformed;            // per candidate
  int chosen = 0;
  // Of the chosen candidate's simulated log together with the given logs (alone without them).
  WholeArmInformation information;
  // The chosen candidate's simulated log (the robot file's arm, the plant model; its coasts and
  // torque_off applied): `--simulated-log`, given to the next design of a sequence.
  plant::ServoLog simulated_log;
  // The chosen candidate's coasts (coast_joints), in time order: run them with `smc record
  // --torque-off START:END:JOINT` (excite prints them so).
  std::vector<plant::TorqueOffInterval> coasts;
};

// Apart from each other and from the given torque-off intervals by at least this [s].
inline constexpr double kCoastGap_s = 1.0;

// Progress: candidate i (0-based) of n evaluated, with its information.
using DesignProgress = std::function<void(int i, int n, const WholeArmInformation& info)>;

const char* criterion_name(ExcitationDesignOptions::Criterion c);  // "log-det", "worst-deviation"
ExcitationDesignOptions::Criterion parse_criterion(const std::string& name);  // InputError

// `names` (--coast) with "auto" replaced by the joints gravity never loads
// (plant::gravity_free_joints: a base yaw, a yaw below it; in the arm's order), each joint
// once (a name given twice coasts once): the joints that coast without the arm falling.
// smc::InputError naming `option` when "auto" finds none.
std::vector<std::string> resolve_coast_joints(const plant::RobotDescription& robot,
                                              const std::vector<std::string>& names,
                                              const std::string& option = "--coast");

// The joints the options name (--coast, --torque-off's) are the robot's, and every given log
// has every joint of the arm: smc::InputError naming the option or the log otherwise
// (design_excitation checks it first too).
void check_design_joints(const plant::RobotDescription& robot,
                         const ExcitationDesignOptions& options);

ExcitationDesign design_excitation(const plant::RobotDescription& robot,
                                   const ExcitationDesignOptions& options,
                                   const DesignProgress& progress = {});

// The goal trajectory CSV (docs/formats.md, "Goal trajectory"): t, q_cmd.<joint>... [rad].
std::string format_goal_csv(const ExcitationDesign& design);

}  // namespace smc::identify
