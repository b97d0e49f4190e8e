// The control tables of the servo models the virtual bus emulates. Every value below is the
// e-manual's (repository ROBOTIS-GIT/emanual, published at https://emanual.robotis.com/): the
// Initial Value column, and the Range column or the Value Range of each item's section. Where
// a page gives no range, or two that disagree, the comment says which one is used.
//   [XM]    docs/en/dxl/x/xm430-w350.md and its _includes/en/dxl/control_table_*.md
//   [XL288] docs/en/dxl/x/xl330-m288.md (Control Table of EEPROM/RAM Area, item sections)
//   [XL077] docs/en/dxl/x/xl330-m077.md (the same page set; only the values noted differ)
//   _includes/en/dxl/control_table_X.md pages are named by X alone.
#include "smc/dxl/control_table.h"

#include <array>

namespace smc::dxl::xseries {
namespace {

constexpr Access R = Access::kRead;
constexpr Access RW = Access::kReadWrite;
constexpr std::int64_t kU32 = 0xFFFFFFFFLL;

// Operating Mode (11): 0 current, 1 velocity, 3 position, 4 extended position, 5 current-based
// position, 16 PWM; 2 and 6..15 do not exist (opmode_six_2, the include of both pages).
constexpr std::uint32_t kOperatingModes =
    1u << 0 | 1u << 1 | 1u << 3 | 1u << 4 | 1u << 5 | 1u << 16;

// XM430-W350 [XM].
constexpr std::array<ItemInfo, 52> kXm430Items = {{
    // EEPROM
    {"Model Number", 0, 2, R, 0, 0xFFFF, 1020, false},
    {"Model Information", 2, 4, R, 0, kU32, 0, false},
    {"Firmware Version", 6, 1, R, 0, 255, 52, false},
    {"ID", 7, 1, RW, 0, 252, 1, false},                   // control_table_id: 0 ~ 252
    {"Baud Rate", 8, 1, RW, 0, 7, 1, false},              // control_table_baudrate_2: 0 ~ 7
    {"Return Delay Time", 9, 1, RW, 0, 254, 250, false},  // 0 ~ 254, ×2 µs
    {"Drive Mode", 10, 1, RW, 0, 0x0D, 0, false},         // bits 0, 2, 3 defined (0 ~ 13 used)
    {"Operating Mode", 11, 1, RW, 0, 16, 3, false, kOperatingModes},
    {"Secondary(Shadow) ID", 12, 1, RW, 0, 255, 255, false},
    {"Protocol Type", 13, 1, RW, 1, 2, 2, false},
    {"Homing Offset", 20, 4, RW, -1'044'479, 1'044'479, 0, true},
    {"Moving Threshold", 24, 4, RW, 0, 1023, 10, false},
    {"Temperature Limit", 31, 1, RW, 0, 100, 80, false},
    {"Max Voltage Limit", 32, 2, RW, 95, 160, 160, false},  // control_table_volt_limit_2
    {"Min Voltage Limit", 34, 2, RW, 95, 160, 95, false},
    {"PWM Limit", 36, 2, RW, 0, 885, 885, false},
    {"Current Limit", 38, 2, RW, 0, 1193, 1193, false},
    {"Acceleration Limit", 40, 4, RW, 0, 32767, 32767, false},
    {"Velocity Limit", 44, 4, RW, 0, 1023, 350, false},
    {"Max Position Limit", 48, 4, RW, 0, 4095, 4095, false},
    {"Min Position Limit", 52, 4, RW, 0, 4095, 0, false},
    {"Shutdown", 63, 1, RW, 0, 255, 52, false},  // a bit mask; no range given: any byte
    // RAM
    {"Torque Enable", 64, 1, RW, 0, 1, 0, false},
    {"LED", 65, 1, RW, 0, 1, 0, false},
    {"Status Return Level", 68, 1, RW, 0, 2, 2, false},
    {"Registered Instruction", 69, 1, R, 0, 1, 0, false},
    {"Hardware Error Status", 70, 1, R, 0, 255, 0, false},
    {"Velocity I Gain", 76, 2, RW, 0, 16383, 1920, false},
    {"Velocity P Gain", 78, 2, RW, 0, 16383, 100, false},
    {"Position D Gain", 80, 2, RW, 0, 16383, 0, false},
    {"Position I Gain", 82, 2, RW, 0, 16383, 0, false},
    {"Position P Gain", 84, 2, RW, 0, 16383, 800, false},
    {"Feedforward 2nd Gain", 88, 2, RW, 0, 16383, 0, false},
    {"Feedforward 1st Gain", 90, 2, RW, 0, 16383, 0, false},
    {"Bus Watchdog", 98, 1, RW, 0, 127, 0, false},        // 0 off, 1 ~ 127 ×20 ms; −1 read only
    {"Goal PWM", 100, 2, RW, -885, 885, 0, true},         // ± PWM Limit (Data Limit)
    {"Goal Current", 102, 2, RW, -1193, 1193, 0, true},   // ± Current Limit (Data Limit)
    {"Goal Velocity", 104, 4, RW, -1023, 1023, 0, true},  // ± Velocity Limit (Data Limit)
    {"Profile Acceleration", 108, 4, RW, 0, 32767, 0, false},
    {"Profile Velocity", 112, 4, RW, 0, 32767, 0, false},
    {"Goal Position", 116, 4, RW, -1'048'575, 1'048'575, 0, true},  // by mode (checked apart)
    {"Realtime Tick", 120, 2, R, 0, 32767, 0, false},
    {"Moving", 122, 1, R, 0, 1, 0, false},
    {"Moving Status", 123, 1, R, 0, 255, 0, false},
    {"Present PWM", 124, 2, R, -885, 885, 0, true},
    {"Present Current", 126, 2, R, -32768, 32767, 0, true},
    {"Present Velocity", 128, 4, R, INT32_MIN, INT32_MAX, 0, true},
    {"Present Position", 132, 4, R, INT32_MIN, INT32_MAX, 0, true},
    {"Velocity Trajectory", 136, 4, R, INT32_MIN, INT32_MAX, 0, true},
    {"Position Trajectory", 140, 4, R, INT32_MIN, INT32_MAX, 0, true},
    {"Present Input Voltage", 144, 2, R, 0, 0xFFFF, 0, false},
    {"Present Temperature", 146, 1, R, 0, 255, 0, false},
}};
constexpr std::array<IndirectBlock, 2> kXm430Indirect = {{
    {kIndirectAddress1, kIndirectData1, kIndirectCount},
    {kIndirectAddress29, kIndirectData29, kIndirectCount},
}};

// XL330-M288 [XL288] and XL330-M077 [XL077]: one page set, these values apart.
struct Xl330Values {
  std::int64_t model_number, velocity_limit, velocity_i_gain, velocity_p_gain, position_i_gain;
};
constexpr Xl330Values kXl330M288{1200, 445, 1600, 180, 0};
constexpr Xl330Values kXl330M077{1190, 1620, 400, 40, 400};

// Protocol Type (13) of the XL330: 2 Protocol 2.0, 20 Experimental S.BUS, 21 Experimental iBUS,
// 22 RC-PWM (protocolversion, its xl330/xc330 table); the Range column says 2 ~ 22.
constexpr std::uint32_t kXl330Protocols = 1u << 2 | 1u << 20 | 1u << 21 | 1u << 22;

// Every address, size, access, Initial Value and range below is the Control Table of EEPROM/RAM
// Area of [XL288] / [XL077] (the two pages' tables are the same but for Xl330Values), unless the
// comment names an include or another section.
constexpr std::array<ItemInfo, 54> xl330_items(const Xl330Values& v) {
  return {{
      // EEPROM
      {"Model Number", 0, 2, R, 0, 0xFFFF, v.model_number, false},  // 1,200 / 1,190
      {"Model Information", 2, 4, R, 0, kU32, 0, false},
      // Initial Value "-": the XM430-W350's 52 kept (the page names no firmware version).
      {"Firmware Version", 6, 1, R, 0, 255, 52, false},
      {"ID", 7, 1, RW, 0, 252, 1, false},
      {"Baud Rate", 8, 1, RW, 0, 6, 1, false},  // 0 ~ 6: no 4.5 Mbps (index 7)
      {"Return Delay Time", 9, 1, RW, 0, 254, 250, false},
      // 0 ~ 5 (the Range column). drivemode describes bit 3 (Torque On by Goal Update) for the
      // XL330 from firmware V46, which would allow up to 13: the page's narrower range is kept
      // (a value the emulator refuses and a servo might take fails safe in a test).
      {"Drive Mode", 10, 1, RW, 0, 5, 0, false},
      {"Operating Mode", 11, 1, RW, 0, 16, 3, false, kOperatingModes},
      // The Range column says 0 ~ 252, but the factory value is 255: shadowid's 0 ~ 255
      // (253 ~ 255 switch the Secondary ID off) is used, as for the XM430.
      {"Secondary(Shadow) ID", 12, 1, RW, 0, 255, 255, false},
      {"Protocol Type", 13, 1, RW, 2, 22, 2, false, kXl330Protocols},
      {"Homing Offset", 20, 4, RW, -1'044'479, 1'044'479, 0, true},
      {"Moving Threshold", 24, 4, RW, 0, 1023, 10, false},
      {"Temperature Limit", 31, 1, RW, 0, 100, 70, false},  // 70 °C
      {"Max Voltage Limit", 32, 2, RW, 31, 70, 70, false},  // 7.0 V, 3.1 ~ 7.0 V
      {"Min Voltage Limit", 34, 2, RW, 31, 70, 35, false},  // 3.5 V
      {"PWM Limit", 36, 2, RW, 0, 885, 885, false},
      {"Current Limit", 38, 2, RW, 0, 1750, 1750, false},  // about 1 mA ("Current Limit")
      // (No Acceleration Limit (40): the page has none; 40..43 are undefined.)
      {"Velocity Limit", 44, 4, RW, 0, 2047, v.velocity_limit, false},  // 445 / 1,620
      {"Max Position Limit", 48, 4, RW, 0, 4095, 4095, false},
      {"Min Position Limit", 52, 4, RW, 0, 4095, 0, false},
      // Bit 0 Startup Torque On, bit 1 RAM Restore (60_startup_configuration); the Range
      // column says "3": 0 ~ 3. Stored, not acted on at a reboot.
      {"Startup Configuration", 60, 1, RW, 0, 3, 0, false},
      // 1.977 mV/ms; the Range column says 1 ~ 255, the section 0 ~ 255: the column's kept.
      {"PWM Slope", 62, 1, RW, 1, 255, 140, false},
      // 53 = 0x35: input voltage, overheating, electrical shock, overload (shutdown, its
      // xl330 table); no range given: any byte.
      {"Shutdown", 63, 1, RW, 0, 255, 53, false},
      // RAM
      {"Torque Enable", 64, 1, RW, 0, 1, 0, false},
      {"LED", 65, 1, RW, 0, 1, 0, false},
      {"Status Return Level", 68, 1, RW, 0, 2, 2, false},
      {"Registered Instruction", 69, 1, R, 0, 1, 0, false},
      {"Hardware Error Status", 70, 1, R, 0, 255, 0, false},
      {"Velocity I Gain", 76, 2, RW, 0, 16383, v.velocity_i_gain, false},  // 1,600 / 400
      {"Velocity P Gain", 78, 2, RW, 0, 16383, v.velocity_p_gain, false},  // 180 / 40
      {"Position D Gain", 80, 2, RW, 0, 16383, 0, false},
      {"Position I Gain", 82, 2, RW, 0, 16383, v.position_i_gain, false},  // 0 / 400
      {"Position P Gain", 84, 2, RW, 0, 16383, 400, false},
      {"Feedforward 2nd Gain", 88, 2, RW, 0, 16383, 0, false},
      {"Feedforward 1st Gain", 90, 2, RW, 0, 16383, 0, false},
      // The Range column says 1 ~ 127; buswatchdog's 0 (off, clears the error) is kept.
      {"Bus Watchdog", 98, 1, RW, 0, 127, 0, false},
      {"Goal PWM", 100, 2, RW, -885, 885, 0, true},         // ± PWM Limit (Data Limit)
      {"Goal Current", 102, 2, RW, -1750, 1750, 0, true},   // ± Current Limit (Data Limit)
      {"Goal Velocity", 104, 4, RW, -2047, 2047, 0, true},  // ± Velocity Limit (Data Limit)
      {"Profile Acceleration", 108, 4, RW, 0, 32767, 0, false},
      {"Profile Velocity", 112, 4, RW, 0, 32767, 0, false},
      {"Goal Position", 116, 4, RW, -1'048'575, 1'048'575, 0, true},  // by mode (goal_position_2)
      {"Realtime Tick", 120, 2, R, 0, 32767, 0, false},
      {"Moving", 122, 1, R, 0, 1, 0, false},
      {"Moving Status", 123, 1, R, 0, 255, 0, false},
      {"Present PWM", 124, 2, R, -885, 885, 0, true},
      {"Present Current", 126, 2, R, -32768, 32767, 0, true},  // 1 mA units
      {"Present Velocity", 128, 4, R, INT32_MIN, INT32_MAX, 0, true},
      {"Present Position", 132, 4, R, INT32_MIN, INT32_MAX, 0, true},
      {"Velocity Trajectory", 136, 4, R, INT32_MIN, INT32_MAX, 0, true},
      {"Position Trajectory", 140, 4, R, INT32_MIN, INT32_MAX, 0, true},
      {"Present Input Voltage", 144, 2, R, 0, 0xFFFF, 0, false},
      {"Present Temperature", 146, 1, R, 0, 255, 0, false},
      // 0 ~ 1 (backup_ready): 0, no backup (the Control Table Backup instruction is not
      // emulated).
      {"Backup Ready", 147, 1, R, 0, 1, 0, false},
  }};
}
constexpr std::array<ItemInfo, 54> kXl330M288Items = xl330_items(kXl330M288);
constexpr std::array<ItemInfo, 54> kXl330M077Items = xl330_items(kXl330M077);
// Indirect Address 1..20 at 168 ~ 206 (factory 208 ~ 227), Indirect Data 1..20 at 208 ~ 227;
// the table ends at 227 (the RAM table's last rows).
constexpr std::array<IndirectBlock, 1> kXl330Indirect = {{{168, 208, 20}}};

constexpr ModelTable kXm430W350{"XM430-W350", kXm430Items, kXm430Indirect, kTableSize,
                                kCurrentUnitA};
constexpr ModelTable kXl330M288Table{"XL330-M288", kXl330M288Items, kXl330Indirect, 228,
                                     kXl330CurrentUnitA};
constexpr ModelTable kXl330M077Table{"XL330-M077", kXl330M077Items, kXl330Indirect, 228,
                                     kXl330CurrentUnitA};

}  // namespace

const ModelTable& model_table(const std::string& name) {
  if (name.rfind("XL330-M288", 0) == 0) return kXl330M288Table;
  if (name.rfind("XL330-M077", 0) == 0) return kXl330M077Table;
  return kXm430W350;
}

std::optional<ItemInfo> item_at(const ModelTable& table, std::uint16_t a) {
  for (const ItemInfo& i : table.items) {
    if (a >= i.address && a < i.address + i.size) return i;
  }
  // Indirect Address n: 2 bytes, RW, 64 ~ the table's last address (indirect_data: "EEPROM
  // address can't be assigned"; the XL330 pages: 64 ~ 227); Indirect Data n: 1 byte, inherits
  // its target's properties.
  for (const IndirectBlock& b : table.indirect) {
    if (a >= b.address && a < b.address + 2 * b.count) {
      const int n = (a - b.address) / 2;
      return ItemInfo{"Indirect Address",
                      static_cast<std::uint16_t>(b.address + 2 * n),
                      2,
                      RW,
                      kEepromEnd,
                      table.size - 1,
                      b.data + n,
                      false};
    }
    if (a >= b.data && a < b.data + b.count) {
      return ItemInfo{"Indirect Data", a, 1, RW, 0, 255, 0, false};
    }
  }
  return std::nullopt;
}

std::uint16_t model_number(const std::string& name) {
  if (name.rfind("XM430-W350", 0) == 0) return 1020;
  if (name.rfind("XM430-W210", 0) == 0) return 1030;
  if (name.rfind("XL430-W250", 0) == 0) return 1060;
  if (name.rfind("XL330-M288", 0) == 0) return 1200;
  if (name.rfind("XL330-M077", 0) == 0) return 1190;
  return 0;
}

int baud_of_index(std::uint8_t index) {
  constexpr std::array<int, 8> kBaud = {9600,    57600,   115200,  1000000,
                                        2000000, 3000000, 4000000, 4500000};
  return index < kBaud.size() ? kBaud[index] : 0;
}

std::uint8_t max_baud_index(const std::string& name) {
  for (const char* prefix : {"XL330", "XC330", "XM335"}) {
    if (name.rfind(prefix, 0) == 0) return 6;
  }
  return 7;
}

std::optional<std::uint8_t> baud_index_of(int bps) {
  for (std::uint8_t i = 0; i < 8; ++i) {
    if (baud_of_index(i) == bps) return i;
  }
  return std::nullopt;
}

}  // namespace smc::dxl::xseries
