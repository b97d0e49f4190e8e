// Robot descriptions: a URDF for links, joints, inertias and limits, plus a YAML file that
// maps each joint to its servo model (SPEC §7). Loading validates everything and throws
// smc::InputError naming the file, the line where known, the field and the reason.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "smc/plant/arm_model.h"
#include "smc/plant/servo_model.h"
#include "smc/plant/types.h"

namespace smc::plant {

// What an identification file (schema smc-identification/1, `smc identify`) gave one joint's
// servo model: YAML `identification: FILE` of the joint or of its servo type.
struct JointIdentification {
  std::string path;           // the file, resolved against the robot file's folder
  std::string content_hash;   // FNV-1a 64 of its bytes ("fnv1a64:…", IdentificationFile's)
  double read_delay_s = 0.0;  // identified read delay [s] (0 when the file has none)
};

// The servo behind one joint, and how its encoder maps to the joint angle (the calibration):
// ticks = zero_ticks + direction · q / rad_per_tick. A servo's Present Position and Goal
// Position are in ticks (the Homing Offset (address 20) already applied by the firmware).
struct JointServo {
  std::string joint_name;  // URDF joint
  int bus_id = 1;          // Dynamixel ID, 0–252
  ServoModel servo;
  // The tick the servo reads at q = 0 rad: YAML `zero_ticks`, default the middle of one turn
  // (2048 of 4096, where an X-series horn is centred). Extended position mode reaches
  // ±1,048,575 ticks, so that is the range.
  int zero_ticks = kDefaultTicksPerTurn / 2;
  int direction = 1;  // +1, or −1 for a servo mounted mirrored (YAML `direction`)
  // Set when an identification replaced k_t, R, armature and friction of `servo`.
  std::optional<JointIdentification> identification;

  // The goal tick of joint angle `q_rad` (rounded to the nearest tick).
  std::int64_t ticks_of(double q_rad) const;
  // The joint angle of a reading `ticks` [rad].
  double rad_of(double ticks) const {
    return direction * (ticks - zero_ticks) * servo.rad_per_tick();
  }
};

// Largest |tick| of an X-series servo in extended position mode (Operating Mode 4).
inline constexpr int kMaxExtendedTicks = 1048575;

// A payload rigidly attached to a link (e.g. what the end effector holds).
struct Payload {
  std::string link;      // URDF link it is attached to
  int joint_index = -1;  // index of the joint that moves that link
  RigidInertia inertia;  // in that link's frame
};

struct RobotDescription {
  std::string name;                // robot name (preset name or YAML `name`)
  std::string source;              // where it came from (file path or "preset:NAME")
  ArmModel arm;                    // links and joints, armature from the servos, no payload
  std::vector<JointServo> servos;  // one per arm joint, same order as arm.joints
  std::optional<Payload> payload;  // end-effector payload, if any
  std::vector<double> home_rad;    // rest posture [rad] (n), YAML `home_rad`, default 0
  // FNV-1a 64 over the robot YAML's bytes, then the URDF's ("fnv1a64:…"): what a gain file's
  // provenance.robot_hash is compared with. Identification files are hashed apart
  // (JointServo::identification).
  std::string content_hash;

  // The largest identified read delay among the joints [s]; nullopt when no joint carries an
  // identification.
  std::optional<double> largest_identified_read_delay_s() const;

  // The arm with the payload merged into its link (what the plant simulates).
  ArmModel arm_with_payload() const;
};

// Parses URDF text into an ArmModel. Supported joints: revolute, continuous and fixed (fixed
// children are merged into their parent link). Throws InputError for malformed XML, other
// joint types, negative or non-physical masses and inertias, and bad limits.
ArmModel parse_urdf(const std::string& urdf_text, const std::string& source);

// Loads a robot from its YAML servo map; the URDF path inside is relative to the YAML file, and
// so are identification files (`identification:` of a servo type or a joint: its k_t, R,
// armature and friction replace the servo's; the joint's wins over its servo type's).
RobotDescription load_robot_file(const std::string& yaml_path);

// Loads a robot from YAML text whose URDF is given as text too (for presets and tests);
// identification files are relative to the folder of `yaml_source`.
RobotDescription load_robot_text(const std::string& yaml_text, const std::string& yaml_source,
                                 const std::string& urdf_text, const std::string& urdf_source);

// Changes applied to every servo and the payload after loading (for presets such as
// `pendulum1`, whose gain and supply the user sets).
struct RobotOverrides {
  std::optional<int> p_gain_raw;           // firmware Position P Gain for every joint
  std::optional<double> supply_voltage_v;  // V_in [V] for every joint
  std::optional<double> payload_scale;     // payload mass and inertia multiplied by this
  std::optional<double> firmware_rate_hz;  // firmware loop rate [Hz] for every joint

  void apply(RobotDescription& robot) const;  // validates the values (InputError)
};

// Names of the presets shipped with the code: pendulum1, planar2, cool3, arm6.
std::vector<std::string> preset_names();

// Loads a preset by name, or a robot YAML file when `name_or_path` is not a preset.
RobotDescription load_robot(const std::string& name_or_path);

// The preset's YAML and URDF texts (to write them out for users to copy and edit).
struct PresetFiles {
  std::string yaml;
  std::string urdf;
  std::string urdf_file_name;
};
std::optional<PresetFiles> preset_files(const std::string& name);

}  // namespace smc::plant
