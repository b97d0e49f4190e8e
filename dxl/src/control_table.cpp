// The XM430-W350 control table. Every value below is the e-manual's
// (https://emanual.robotis.com/docs/en/dxl/x/xm430-w350/, ROBOTIS-GIT/emanual
// docs/en/dxl/x/xm430-w350.md and its _includes/en/dxl/control_table_*.md): the Initial Value
// column, and the Value Range of each item's section. Where a section gives no range the
// comment says which one is used.
#include "smc/dxl/control_table.h"

#include <array>

namespace smc::dxl::xseries {
namespace {

constexpr Access R = Access::kRead;
constexpr Access RW = Access::kReadWrite;
constexpr std::int64_t kU32 = 0xFFFFFFFFLL;

constexpr std::array<ItemInfo, 52> kItems = {{
    // EEPROM
    {"Model Number", 0, 2, R, 0, 0xFFFF, 1020, false},
    {"Model Information", 2, 4, R, 0, kU32, 0, false},
    {"Firmware Version", 6, 1, R, 0, 255, 52, false},
    {"ID", 7, 1, RW, 0, 252, 1, false},                   // control_table_id: 0 ~ 252
    {"Baud Rate", 8, 1, RW, 0, 7, 1, false},              // control_table_baudrate_2: 0 ~ 7
    {"Return Delay Time", 9, 1, RW, 0, 254, 250, false},  // 0 ~ 254, ×2 µs
    {"Drive Mode", 10, 1, RW, 0, 0x0D, 0, false},         // bits 0, 2, 3 defined (0 ~ 13 used)
    {"Operating Mode", 11, 1, RW, 0, 16, 3, false},       // 0, 1, 3, 4, 5, 16 (checked apart)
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

}  // namespace

std::span<const ItemInfo> items() {
  return kItems;
}

std::optional<ItemInfo> item_at(std::uint16_t a) {
  for (const ItemInfo& i : items()) {
    if (a >= i.address && a < i.address + i.size) return i;
  }
  // Indirect Address n: 2 bytes, RW, 64 ~ 661 (control_table_indirect_data: "EEPROM address
  // can't be assigned"); Indirect Data n: 1 byte, inherits its target's properties.
  auto indirect = [&](std::uint16_t addr0, std::uint16_t data0) -> std::optional<ItemInfo> {
    if (a >= addr0 && a < addr0 + 2 * kIndirectCount) {
      const int n = (a - addr0) / 2;
      return ItemInfo{"Indirect Address",
                      static_cast<std::uint16_t>(addr0 + 2 * n),
                      2,
                      RW,
                      64,
                      kTableSize - 1,
                      data0 + n,
                      false};
    }
    if (a >= data0 && a < data0 + kIndirectCount) {
      return ItemInfo{"Indirect Data", a, 1, RW, 0, 255, 0, false};
    }
    return std::nullopt;
  };
  if (auto i = indirect(kIndirectAddress1, kIndirectData1)) return i;
  return indirect(kIndirectAddress29, kIndirectData29);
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
