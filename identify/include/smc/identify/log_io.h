// Servo logs for identification: the CSV format of SPEC §7 (read back what `smc simulate` and
// `smc record` write) and the JSON logs of the shared XL330 data set, validated with errors
// that name file, line and column, and resampled to a uniform period.
#pragma once

#include <string>
#include <vector>

#include "smc/plant/log.h"

namespace smc::identify {

using plant::ServoLog;

// Reads a SPEC §7 CSV log. Required columns: t and per joint q_cmd.<joint>, q.<joint>;
// optional dq, pwm, vin, torque_enable (absent: empty vector, torque on). Time must increase
// strictly; every cell is a finite number; angles beyond ±4π rad are refused as wrong units.
ServoLog read_log_csv(const std::string& path);

// Imports a JSON log of datasets/xl330-pendulum (raw or processed) as it is: entries with
// timestamp, goal_position, position, speed, input_volts, torque_enable; the file's mass,
// length, kp and vin become metadata (load_mass_kg, load_length_m, kp.<joint>, vin_v). The
// joint is named `joint_name` (default "pendulum", as in the pendulum1 preset).
ServoLog import_pendulum_json(const std::string& path, const std::string& joint_name = "pendulum");

// Reads either format by extension (.json or .csv).
ServoLog read_log(const std::string& path);

// The most samples a resampled log may have: 2,000,000 (2.8 h at the default 5 ms). The work
// of every later step grows with it.
inline constexpr double kMaxResampledSamples = 2e6;

// Linear interpolation onto t0, t0 + dt, ... (torque_enable: the previous sample's value).
// Throws smc::InputError naming `source` and field "t", before allocating anything, when the
// log's time span and period_s imply more than kMaxResampledSamples samples (the figure, and
// the log's largest gap, are in the message: timestamps in milliseconds or a gap in the
// recording are the usual causes).
ServoLog resample(const ServoLog& log, double period_s, const std::string& source = "log");

// The log's mean sample period [s]: its time span over its intervals (0 with fewer than two
// samples).
double mean_sample_period_s(const ServoLog& log);

// What resample(log, period_s) does to this log, for a note to the user: "" when the log is
// already sampled every period_s, else e.g. "1510 samples 0.1-9.6 ms apart (mean 4.0 ms)
// resampled to 1201 every 5 ms by linear interpolation".
std::string describe_resampling(const ServoLog& log, double period_s);

// Notes on metadata keys that no writer of this toolkit uses ("log.csv:4: # load_inertia_kgm2:
// not a key this toolkit reads or writes ..."): a misspelt optional key is otherwise ignored
// without a word, and the fit changes.
std::vector<std::string> unknown_metadata_notes(const ServoLog& log, const std::string& source);

// The common checks of a log about to be fitted: at least `min_samples`, the named joints
// present, excitation (the goal must move by more than `min_excitation_rad`). Throws
// smc::InputError naming the log.
void check_identifiable(const ServoLog& log, const std::string& source,
                        const std::vector<std::string>& joints, double min_excitation_rad);

// Value of a numeric metadata key, or throws InputError naming the key. The physical ones are
// held to a plausible range (docs/formats.md): load_mass_kg 0 < m <= 50 kg, load_length_m
// 0 < l <= 5 m, load_inertia_kg_m2 0..10 kg·m², vin_v 0 < V <= 60 V; the JSON importer holds
// mass, length and vin to the same ranges, and speeds to ±1000 rad/s.
double metadata_number(const ServoLog& log, const std::string& source, const std::string& key);

}  // namespace smc::identify
