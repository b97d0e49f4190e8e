// Servo logs in the CSV format of SPEC §7: time `t` [s], then per joint `q_cmd.<joint>`,
// `q.<joint>` [rad], `dq.<joint>` [rad/s], `pwm.<joint>` [duty], `vin.<joint>` [V],
// `torque_enable.<joint>` [0/1]; metadata as leading `# key: value` lines.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace smc::plant {

struct JointChannels {
  std::vector<double> goal_rad;          // q_cmd: Goal Position sent
  std::vector<double> position_rad;      // q: Present Position read
  std::vector<double> velocity_rad_s;    // dq: Present Velocity read
  std::vector<double> duty;              // pwm: Present PWM as duty [-1, 1]
  std::vector<double> supply_voltage_v;  // vin
  std::vector<double> torque_enable;     // 1 on, 0 off
};

struct ServoLog {
  std::map<std::string, std::string> metadata;  // servo model, firmware gains, load, ...
  std::map<std::string, int> metadata_lines;    // 1-based line of each key in its CSV (0: none)
  std::vector<std::string> joint_names;         // (n)
  std::vector<double> time_s;                   // t, strictly increasing
  std::vector<JointChannels> joints;            // (n), each channel as long as time_s

  // Appends one sample; every vector has one value per joint.
  void append(double t_s, const double* goal, const double* position, const double* velocity,
              const double* duty, const double* vin, const double* enable);
  // Makes room for `samples` samples of every joint, so that append() does not allocate
  // until then (the deployment runtime's loop).
  void reserve(size_t samples);
  size_t size() const { return time_s.size(); }
};

// The CSV text of a log (columns in the order above, numbers that read back exactly); a channel
// some joint lacks (a JSON log has no dq, vin, ...) is left out. std::invalid_argument when q_cmd
// or q is not as long as the log.
std::string format_log_csv(const ServoLog& log);

// Writes the log atomically (a partial file is never left behind).
void write_log_csv(const std::string& path, const ServoLog& log);

}  // namespace smc::plant
