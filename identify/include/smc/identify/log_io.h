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

// Linear interpolation onto t0, t0 + dt, ... (torque_enable: the previous sample's value).
ServoLog resample(const ServoLog& log, double period_s);

// What resample(log, period_s) does to this log, for a note to the user: "" when the log is
// already sampled every period_s, else e.g. "1510 samples 0.1-9.6 ms apart (mean 4.0 ms)
// resampled to 1201 every 5 ms by linear interpolation".
std::string describe_resampling(const ServoLog& log, double period_s);

// The common checks of a log about to be fitted: at least `min_samples`, the named joints
// present, excitation (the goal must move by more than `min_excitation_rad`). Throws
// smc::InputError naming the log.
void check_identifiable(const ServoLog& log, const std::string& source,
                        const std::vector<std::string>& joints, double min_excitation_rad);

// Value of a numeric metadata key, or throws InputError naming the key.
double metadata_number(const ServoLog& log, const std::string& source, const std::string& key);

}  // namespace smc::identify
