// The parts of the Dynamixel X-series control table the toolkit uses (SPEC §8): addresses,
// sizes, and which items live in EEPROM (writable only with torque off).
#pragma once

#include <cstdint>
#include <string>

namespace smc::dxl::xseries {

struct Item {
  std::uint16_t address;
  std::uint8_t size;  // bytes, little endian
};

inline constexpr Item kModelNumber{0, 2};
inline constexpr Item kFirmwareVersion{6, 1};
inline constexpr Item kId{7, 1};
inline constexpr Item kBaudRate{8, 1};
inline constexpr Item kReturnDelayTime{9, 1};  // ×2 µs
inline constexpr Item kDriveMode{10, 1};       // bit 0: reverse mode
inline constexpr Item kOperatingMode{11, 1};   // 3 = position, 4 = extended position
inline constexpr Item kHomingOffset{20, 4};    // ticks
inline constexpr Item kPwmLimit{36, 2};
// Position mode's goal range [ticks], factory 4095 and 0 (XM430-W350 e-manual, control table
// addresses 48 and 52); not used in extended position mode.
inline constexpr Item kMaxPositionLimit{48, 4};
inline constexpr Item kMinPositionLimit{52, 4};
inline constexpr Item kShutdown{63, 1};
inline constexpr Item kTorqueEnable{64, 1};
inline constexpr Item kLed{65, 1};
inline constexpr Item kStatusReturnLevel{68, 1};
inline constexpr Item kHardwareErrorStatus{70, 1};  // bit 5: overload
inline constexpr Item kPositionDGain{80, 2};
inline constexpr Item kPositionIGain{82, 2};
inline constexpr Item kPositionPGain{84, 2};
inline constexpr Item kBusWatchdog{98, 1};  // ×20 ms, 0 = off; reads −1 (0xFF) once expired
inline constexpr Item kGoalPwm{100, 2};
inline constexpr Item kGoalPosition{116, 4};
inline constexpr Item kMoving{122, 1};
inline constexpr Item kPresentPwm{124, 2};
inline constexpr Item kPresentLoad{126, 2};
inline constexpr Item kPresentVelocity{128, 4};      // 0.229 rpm
inline constexpr Item kPresentPosition{132, 4};      // ticks
inline constexpr Item kPresentInputVoltage{144, 2};  // 0.1 V
inline constexpr Item kPresentTemperature{146, 1};   // °C

inline constexpr std::uint16_t kEepromEnd = 64;   // addresses below are EEPROM
inline constexpr std::uint16_t kTableSize = 256;  // what the virtual servo implements
inline constexpr std::uint8_t kPositionMode = 3;
inline constexpr std::uint8_t kExtendedPositionMode = 4;  // multi-turn, ±1,048,575 ticks
inline constexpr std::uint8_t kOverloadError = 0x20;

// Model Number of a servo model name (XM430-W350 1020, XL330-M288 1200, XL430-W250 1060); 0
// for an unknown name.
std::uint16_t model_number(const std::string& model_name);

}  // namespace smc::dxl::xseries
