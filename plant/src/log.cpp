#include "smc/plant/log.h"

#include "smc/common/atomic_file.h"
#include "smc/common/csv.h"

namespace smc::plant {

void ServoLog::append(double t_s, const double* goal, const double* position,
                      const double* velocity, const double* duty, const double* vin,
                      const double* enable) {
  if (joints.size() != joint_names.size()) joints.resize(joint_names.size());
  time_s.push_back(t_s);
  for (size_t j = 0; j < joints.size(); ++j) {
    joints[j].goal_rad.push_back(goal[j]);
    joints[j].position_rad.push_back(position[j]);
    joints[j].velocity_rad_s.push_back(velocity[j]);
    joints[j].duty.push_back(duty[j]);
    joints[j].supply_voltage_v.push_back(vin[j]);
    joints[j].torque_enable.push_back(enable[j]);
  }
}

void ServoLog::reserve(size_t samples) {
  if (joints.size() != joint_names.size()) joints.resize(joint_names.size());
  time_s.reserve(samples);
  for (JointChannels& ch : joints) {
    for (std::vector<double>* v : {&ch.goal_rad, &ch.position_rad, &ch.velocity_rad_s, &ch.duty,
                                   &ch.supply_voltage_v, &ch.torque_enable}) {
      v->reserve(samples);
    }
  }
}

std::string format_log_csv(const ServoLog& log) {
  CsvTable table;
  table.metadata = log.metadata;
  table.columns.push_back("t");
  for (const std::string& j : log.joint_names) {
    for (const char* c : {"q_cmd.", "q.", "dq.", "pwm.", "vin.", "torque_enable."}) {
      table.columns.push_back(c + j);
    }
  }
  table.rows.reserve(log.size());
  for (size_t k = 0; k < log.size(); ++k) {
    std::vector<double> row;
    row.reserve(table.columns.size());
    row.push_back(log.time_s[k]);
    for (const JointChannels& ch : log.joints) {
      row.insert(row.end(), {ch.goal_rad[k], ch.position_rad[k], ch.velocity_rad_s[k], ch.duty[k],
                             ch.supply_voltage_v[k], ch.torque_enable[k]});
    }
    table.rows.push_back(std::move(row));
  }
  return format_csv(table);
}

void write_log_csv(const std::string& path, const ServoLog& log) {
  write_file_atomic(path, format_log_csv(log));
}

}  // namespace smc::plant
