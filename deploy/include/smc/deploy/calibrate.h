// Calibration of a robot's encoders: with the arm held still at its home posture and torque
// off, the tick each servo reads gives the joint's zero_ticks (the tick at 0 rad), and the
// robot file is rewritten with them — only those numbers change, comments and layout stay.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "smc/plant/robot_description.h"

namespace smc::deploy {

struct CalibrationOptions {
  int reads = 10;                 // Present Position reads per servo (the median is used)
  double read_interval_s = 0.02;  // time between two rounds of reads [s]
  double settle_s = 0.3;          // wait after torque off before the first read [s]
  int max_spread_ticks = 4;       // a joint whose reads spread more moved: refused [ticks]

  void validate() const;  // throws smc::InputError naming the field
};

// One joint's reading and the zero_ticks it implies.
struct JointCalibration {
  std::string joint;             // URDF joint name
  int bus_id = 0;                // Dynamixel ID
  int present_ticks = 0;         // median Present Position over the reads [ticks]
  int spread_ticks = 0;          // largest − smallest read [ticks]
  int direction = 1;             // from the robot file (+1, or −1 for a mirrored mount)
  double home_rad = 0.0;         // robot.home_rad of the joint: the posture held [rad]
  int old_zero_ticks = 0;        // the robot file's zero_ticks
  int zero_ticks = 0;            // measured: present − direction · round(home / rad_per_tick)
  double old_reading_rad = 0.0;  // the posture as the old zero_ticks read it [rad]
};

struct CalibrationReading {
  std::vector<JointCalibration> joints;  // in the robot's joint order

  // (joint name, measured zero_ticks) for set_zero_ticks().
  std::vector<std::pair<std::string, int>> zero_ticks_by_joint() const;
};

// The zero_ticks of `servo` when it reads `present_ticks` at joint angle `home_rad`: the
// inverse of JointServo::ticks_of, direction from the robot file.
int zero_ticks_at(const plant::JointServo& servo, double home_rad, int present_ticks);

// Opens `port` at `baud`, pings every servo of `robot` (one that does not answer, or answers
// as another model: std::runtime_error naming joint and ID, nothing written), switches torque
// OFF on every servo (the user holds the arm at robot.home_rad), reads Present Position
// options.reads times and returns the median and spread per joint with the zero_ticks they
// imply. A joint that moved more than options.max_spread_ticks during the reads is refused
// (std::runtime_error: "hold the arm still"). Never switches torque on.
CalibrationReading read_calibration(const std::string& port, int baud,
                                    const plant::RobotDescription& robot,
                                    const CalibrationOptions& options = {});

// The robot YAML `yaml_text` (from file `source`) with `zero_ticks` of each named entry of
// `joints` set — replaced where present, added where not — and every other byte unchanged
// (comments, order, other fields). Flow (`elbow: {servo: X, id: 3}`) and block entries are
// both edited. What cannot be edited safely (a joint missing from the file, an alias, a quoted
// or non-numeric zero_ticks, an edit that would change anything else) is refused with
// smc::InputError naming the file, line and field.
std::string set_zero_ticks(const std::string& yaml_text, const std::string& source,
                           const std::vector<std::pair<std::string, int>>& zero_ticks_by_joint);

}  // namespace smc::deploy
