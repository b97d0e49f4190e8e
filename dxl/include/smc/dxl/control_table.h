// The Dynamixel X-series control table (SPEC §8): addresses, sizes, access (R / RW), EEPROM or
// RAM, value ranges and factory values, one table per servo model the virtual bus emulates.
//
// Sources: the ROBOTIS e-manual (https://emanual.robotis.com/, repository ROBOTIS-GIT/emanual),
// "Control Table of EEPROM Area" and "Control Table of RAM Area" of
//   [XM]    docs/en/dxl/x/xm430-w350.md (/docs/en/dxl/x/xm430-w350/),
//   [XL288] docs/en/dxl/x/xl330-m288.md (/docs/en/dxl/x/xl330-m288/),
//   [XL077] docs/en/dxl/x/xl330-m077.md (/docs/en/dxl/x/xl330-m077/),
// and the _includes/en/dxl/control_table_*.md pages they include. The XL330-M288 and
// XL330-M077 have tables of their own (dxl/src/control_table.cpp); every other model is
// emulated with the XM430-W350's table, only its Model Number differs. The Item constants
// below are the XM430-W350's addresses; the XL330 has the same ones up to 146 (it lacks
// Acceleration Limit (40) and the Indirect items past 20, and adds Startup Configuration (60),
// PWM Slope (62) and Backup Ready (147)).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace smc::dxl::xseries {

struct Item {
  std::uint16_t address;
  std::uint8_t size;  // bytes, little endian
};

// EEPROM area (addresses 0..63): writable only with Torque Enable = 0.
inline constexpr Item kModelNumber{0, 2};
inline constexpr Item kModelInformation{2, 4};
inline constexpr Item kFirmwareVersion{6, 1};
inline constexpr Item kId{7, 1};
inline constexpr Item kBaudRate{8, 1};
inline constexpr Item kReturnDelayTime{9, 1};  // ×2 µs
inline constexpr Item kDriveMode{10, 1};       // bit 0: reverse mode
inline constexpr Item kOperatingMode{11, 1};   // 3 = position, 4 = extended position
inline constexpr Item kSecondaryId{12, 1};
inline constexpr Item kProtocolType{13, 1};
inline constexpr Item kHomingOffset{20, 4};  // ticks
inline constexpr Item kMovingThreshold{24, 4};
inline constexpr Item kTemperatureLimit{31, 1};
inline constexpr Item kMaxVoltageLimit{32, 2};
inline constexpr Item kMinVoltageLimit{34, 2};
inline constexpr Item kPwmLimit{36, 2};
inline constexpr Item kCurrentLimit{38, 2};
inline constexpr Item kAccelerationLimit{40, 4};
inline constexpr Item kVelocityLimit{44, 4};
// Position mode's goal range [ticks], factory 4095 and 0; not used in extended position mode.
inline constexpr Item kMaxPositionLimit{48, 4};
inline constexpr Item kMinPositionLimit{52, 4};
inline constexpr Item kStartupConfiguration{60, 1};  // XL330 only
inline constexpr Item kPwmSlope{62, 1};              // XL330 only
inline constexpr Item kShutdown{63, 1};
// RAM area (64 .. the table's end): back to the factory values at a reboot.
inline constexpr Item kTorqueEnable{64, 1};
inline constexpr Item kLed{65, 1};
inline constexpr Item kStatusReturnLevel{68, 1};
inline constexpr Item kRegisteredInstruction{69, 1};
inline constexpr Item kHardwareErrorStatus{70, 1};  // bit 5: overload
inline constexpr Item kVelocityIGain{76, 2};
inline constexpr Item kVelocityPGain{78, 2};
inline constexpr Item kPositionDGain{80, 2};
inline constexpr Item kPositionIGain{82, 2};
inline constexpr Item kPositionPGain{84, 2};
inline constexpr Item kFeedforward2ndGain{88, 2};
inline constexpr Item kFeedforward1stGain{90, 2};
inline constexpr Item kBusWatchdog{98, 1};  // ×20 ms, 0 = off; reads −1 (0xFF) once expired
inline constexpr Item kGoalPwm{100, 2};
inline constexpr Item kGoalCurrent{102, 2};
inline constexpr Item kGoalVelocity{104, 4};
inline constexpr Item kProfileAcceleration{108, 4};
inline constexpr Item kProfileVelocity{112, 4};
inline constexpr Item kGoalPosition{116, 4};
inline constexpr Item kRealtimeTick{120, 2};  // ms, wraps at 32,767
inline constexpr Item kMoving{122, 1};
inline constexpr Item kMovingStatus{123, 1};
inline constexpr Item kPresentPwm{124, 2};
inline constexpr Item kPresentLoad{126, 2};      // (XL330 name of the same address)
inline constexpr Item kPresentCurrent{126, 2};   // ModelTable::current_unit_a
inline constexpr Item kPresentVelocity{128, 4};  // 0.229 rpm
inline constexpr Item kPresentPosition{132, 4};  // ticks
inline constexpr Item kVelocityTrajectory{136, 4};
inline constexpr Item kPositionTrajectory{140, 4};
inline constexpr Item kPresentInputVoltage{144, 2};  // 0.1 V
inline constexpr Item kPresentTemperature{146, 1};   // °C
inline constexpr Item kBackupReady{147, 1};          // XL330 only
// XM430-W350: Indirect Address 1..28 at 168 + 2 (n − 1) (factory 224 + n − 1), Indirect Data
// 1..28 at 224 + n − 1; Indirect Address 29..56 at 578 + 2 (n − 29) (factory 634 + n − 29),
// Indirect Data 29..56 at 634 + n − 29. Indirect Data n reads and writes the byte Indirect
// Address n names. (The XL330's one block: ModelTable::indirect.)
inline constexpr std::uint16_t kIndirectAddress1 = 168, kIndirectData1 = 224;
inline constexpr std::uint16_t kIndirectAddress29 = 578, kIndirectData29 = 634;
inline constexpr int kIndirectCount = 28;  // per block

inline constexpr std::uint16_t kEepromEnd = 64;  // addresses below are EEPROM (every model)
// The largest table (XM430-W350, addresses 0..661): the storage a servo of any model needs.
inline constexpr std::uint16_t kTableSize = 662;
inline constexpr std::uint8_t kPositionMode = 3;
inline constexpr std::uint8_t kExtendedPositionMode = 4;
inline constexpr std::int32_t kExtendedPositionRange = 1'048'575;  // ±256 rev (goal position)
inline constexpr std::uint8_t kOverloadError = 0x20;
inline constexpr double kCurrentUnitA = 0.00269;     // XM430-W350 Present/Goal Current LSB [A]
inline constexpr double kXl330CurrentUnitA = 0.001;  // XL330: "about 1 [mA]" [XL288]

enum class Access : std::uint8_t { kRead, kReadWrite };

// One control-table item: where, how wide, who may write it, its value range and factory
// value (the model's e-manual page). `min`/`max` are the Data Range of a write (signed items as
// signed values); `values`, when not 0, narrows it to the values whose bit is set (bit v: value
// v, for items whose e-manual lists separate values, such as Operating Mode); the limit items
// that bound goals further (Data Limit Error) are checked in the virtual bus's write().
struct ItemInfo {
  const char* name;
  std::uint16_t address;
  std::uint8_t size;
  Access access;
  std::int64_t min, max;
  std::int64_t factory;
  bool is_signed;
  std::uint32_t values = 0;
};

// An Indirect block: Indirect Address 1..count at `address` + 2 (n − 1), factory `data` + n − 1,
// and Indirect Data 1..count at `data` + n − 1.
struct IndirectBlock {
  std::uint16_t address, data;
  int count;
};

// One servo model's control table: its items and what else differs between models.
struct ModelTable {
  const char* name;                         // the e-manual page's model
  std::span<const ItemInfo> items;          // in address order, indirect items excluded
  std::span<const IndirectBlock> indirect;  // the Indirect Address/Data blocks
  std::uint16_t size;                       // addresses 0 .. size − 1
  double current_unit_a;                    // Goal/Present Current, Current Limit LSB [A]
};

// The table the virtual bus uses for `model_name` (a robot file's servo model): the
// XL330-M288's and XL330-M077's own; the XM430-W350's for every other name.
const ModelTable& model_table(const std::string& model_name);
// The item of `table` that contains `address`, if any (indirect addresses and data included as
// 2-byte and 1-byte items).
std::optional<ItemInfo> item_at(const ModelTable& table, std::uint16_t address);

// Model Number of a servo model name (XM430-W350 1020, XL330-M288 1200, XL430-W250 1060); 0
// for an unknown name.
std::uint16_t model_number(const std::string& model_name);

// Baud Rate (8) index → bps (e-manual control_table_baudrate_2: 0 9,600, 1 57,600 (factory),
// 2 115,200, 3 1M, 4 2M, 5 3M, 6 4M, 7 4.5M); 0 for an index outside 0..7.
int baud_of_index(std::uint8_t index);
// The inverse; nullopt for a speed the X series does not offer.
std::optional<std::uint8_t> baud_index_of(int bps);
// The highest Baud Rate (8) index a model has: 6 (4 Mbps) for the XL330, XC330 and XM335,
// whose e-manual tables stop there, 7 (4.5 Mbps) for the other X-series servos
// (control_table_baudrate_2).
std::uint8_t max_baud_index(const std::string& model_name);
// Those eight speeds as a refusal lists them [bps].
inline constexpr const char* kBaudRatesText =
    "9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000 or 4500000";

}  // namespace smc::dxl::xseries
