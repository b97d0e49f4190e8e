#include "smc/plant/log.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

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
  // q_cmd and q are required; the other channels are written where every joint has them (a
  // JSON log, or one made from arrays, may lack some: their columns are left out, as a CSV
  // without them reads back).
  using Channel = std::vector<double> JointChannels::*;
  static constexpr std::pair<const char*, Channel> kChannels[] = {
      {"q_cmd.", &JointChannels::goal_rad},
      {"q.", &JointChannels::position_rad},
      {"dq.", &JointChannels::velocity_rad_s},
      {"pwm.", &JointChannels::duty},
      {"vin.", &JointChannels::supply_voltage_v},
      {"torque_enable.", &JointChannels::torque_enable}};
  std::vector<Channel> written;
  for (const auto& [prefix, channel] : kChannels) {
    bool complete = true;
    for (const JointChannels& ch : log.joints)
      complete = complete && (ch.*channel).size() == log.size();
    if (complete || channel == &JointChannels::goal_rad ||
        channel == &JointChannels::position_rad) {
      if (!complete) {
        throw std::invalid_argument(fmt::format("format_log_csv: {} has {} samples, the log {}",
                                                prefix, (log.joints.front().*channel).size(),
                                                log.size()));
      }
      written.push_back(channel);
    }
  }
  CsvTable table;
  table.metadata = log.metadata;
  table.columns.push_back("t");
  for (const std::string& j : log.joint_names) {
    for (const auto& [prefix, channel] : kChannels) {
      if (std::find(written.begin(), written.end(), channel) != written.end()) {
        table.columns.push_back(prefix + j);
      }
    }
  }
  table.rows.reserve(log.size());
  for (size_t k = 0; k < log.size(); ++k) {
    std::vector<double> row;
    row.reserve(table.columns.size());
    row.push_back(log.time_s[k]);
    for (const JointChannels& ch : log.joints) {
      for (const Channel c : written) row.push_back((ch.*c)[k]);
    }
    table.rows.push_back(std::move(row));
  }
  return format_csv(table);
}

void write_log_csv(const std::string& path, const ServoLog& log) {
  write_file_atomic(path, format_log_csv(log));
}

}  // namespace smc::plant
