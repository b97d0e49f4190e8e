// Dynamixel Protocol 2.0 packets (SPEC §8): encoding with byte stuffing and CRC-16, decoding
// of status packets, and a streaming parser that resynchronises after garbage.
//
//   FF FF FD 00 | ID | LEN_L LEN_H | INST | params | CRC_L CRC_H,   LEN = params + 3
//
// CRC-16: polynomial 0x8005, initial value 0, no reflection, no final XOR, over the header
// through the last parameter, low byte first. Byte stuffing: wherever FF FF FD occurs from
// INST to the last parameter, an extra FD follows; LEN and CRC are computed after stuffing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace smc::dxl {

using Bytes = std::vector<std::uint8_t>;

inline constexpr std::uint8_t kBroadcastId = 0xFE;
inline constexpr std::uint8_t kMaxId = 252;
// The largest LEN the parser accepts; larger values are treated as corruption.
inline constexpr std::size_t kMaxPacketLength = 4096;

enum Instruction : std::uint8_t {
  kPing = 0x01,
  kRead = 0x02,
  kWrite = 0x03,
  kRegWrite = 0x04,
  kAction = 0x05,
  kFactoryReset = 0x06,
  kReboot = 0x08,
  kClear = 0x10,
  kStatus = 0x55,
  kSyncRead = 0x82,
  kSyncWrite = 0x83,
  kFastSyncRead = 0x8A,
  kBulkRead = 0x92,
  kBulkWrite = 0x93,
};

// Factory Reset's parameter (e-manual protocol2 "Factory Reset": 0xFF all, 0x01 all but the
// ID, 0x02 all but the ID and the Baud Rate).
enum FactoryResetOption : std::uint8_t {
  kResetAll = 0xFF,
  kResetAllButId = 0x01,
  kResetAllButIdAndBaud = 0x02,
};

// Error field of a status packet: bit 7 Alert (a hardware error is latched), bits 0–6 a code.
enum ErrorCode : std::uint8_t {
  kNoError = 0x00,
  kResultFail = 0x01,
  kInstructionError = 0x02,
  kCrcError = 0x03,
  kDataRangeError = 0x04,
  kDataLengthError = 0x05,
  kDataLimitError = 0x06,
  kAccessError = 0x07,
};
inline constexpr std::uint8_t kAlertBit = 0x80;
// Human-readable name of an error code (bits 0–6).
const char* error_name(std::uint8_t code);

// CRC-16 of SPEC §8 over `bytes` (CRC("123456789") = 0xFEE8).
std::uint16_t crc16(std::span<const std::uint8_t> bytes);

// Inserts the FD after every FF FF FD of `payload` (INST through the last parameter).
Bytes stuff(std::span<const std::uint8_t> payload);
// Removes them; the inverse of stuff().
Bytes unstuff(std::span<const std::uint8_t> payload);

// A whole instruction packet: header, ID, LEN, INST, stuffed parameters, CRC.
Bytes encode_instruction(std::uint8_t id, std::uint8_t instruction,
                         std::span<const std::uint8_t> params = {});
// A whole status packet (what a servo answers): INST 0x55, the error byte, parameters.
Bytes encode_status(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> params = {});

// Instruction builders for the parts of the protocol the toolkit uses.
Bytes ping(std::uint8_t id);
Bytes read(std::uint8_t id, std::uint16_t address, std::uint16_t length);
Bytes write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data);
Bytes reboot(std::uint8_t id);
Bytes sync_read(std::uint16_t address, std::uint16_t length, std::span<const std::uint8_t> ids);
// `data` holds one entry of `length` bytes per ID, in the order of `ids`.
Bytes sync_write(std::uint16_t address, std::uint16_t length, std::span<const std::uint8_t> ids,
                 std::span<const std::uint8_t> data);

// Fast Sync Read (0x8A): Sync Read's parameters; the listed servos answer with one status
// packet (ID 0xFE) that holds a slot per servo: error, ID, `length` data bytes, CRC (2).
Bytes fast_sync_read(std::uint16_t address, std::uint16_t length,
                     std::span<const std::uint8_t> ids);
void fast_sync_read_into(Bytes& out, Bytes& scratch, std::uint16_t address, std::uint16_t length,
                         std::span<const std::uint8_t> ids);
// Bytes of the Fast Sync Read status for `servos` servos of `length` bytes each:
// 8 + servos · (length + 4).
inline std::size_t fast_sync_read_status_bytes(std::size_t servos, std::size_t length) {
  return 8 + servos * (length + 4);
}

// Reg Write (0x04): a Write the servo holds until Action (0x05); Factory Reset (0x06) with
// its option; Clear (0x10) of the multi-turn position (P1 = 0x01, then the fixed 44 58 4C 22).
Bytes reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data);
Bytes action(std::uint8_t id);
Bytes factory_reset(std::uint8_t id, std::uint8_t option);
Bytes clear_multi_turn(std::uint8_t id);
// Bulk Read (0x92): per servo ID, address, length; each servo answers with its own status.
struct BulkReadEntry {
  std::uint8_t id;
  std::uint16_t address;
  std::uint16_t length;
};
Bytes bulk_read(std::span<const BulkReadEntry> entries);
// Bulk Write (0x93): per servo ID, address, length, data; no status.
struct BulkWriteEntry {
  std::uint8_t id;
  std::uint16_t address;
  Bytes data;
};
Bytes bulk_write(std::span<const BulkWriteEntry> entries);

// The same packets written into `out` (cleared first, its capacity reused) with `scratch` for
// the parameters: no allocation once the buffers have grown, for the control loop.
void encode_instruction_into(Bytes& out, std::uint8_t id, std::uint8_t instruction,
                             std::span<const std::uint8_t> params);
void sync_read_into(Bytes& out, Bytes& scratch, std::uint16_t address, std::uint16_t length,
                    std::span<const std::uint8_t> ids);
void sync_write_into(Bytes& out, Bytes& scratch, std::uint16_t address, std::uint16_t length,
                     std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data);

// Little-endian helpers for control-table values.
void append_u16(Bytes& out, std::uint16_t v);
void append_u32(Bytes& out, std::uint32_t v);
std::int32_t read_i32(std::span<const std::uint8_t> bytes, size_t offset);

// A decoded packet (parameters unstuffed). For a status packet, `error` is the error byte and
// `params` follow it.
struct Packet {
  std::uint8_t id = 0;
  std::uint8_t instruction = 0;
  std::uint8_t error = 0;
  Bytes params;
  bool is_status() const { return instruction == kStatus; }
  bool alert() const { return is_status() && (error & kAlertBit); }
  std::uint8_t error_code() const { return error & 0x7F; }
};

// Incremental parser of a byte stream (a serial line): feed() bytes as they arrive, next()
// yields complete packets whose CRC checks. Garbage before a header is skipped; a packet
// with a bad CRC or an impossible length is dropped and counted, and parsing resumes at the
// next header. The caller times out partial packets with reset().
class StreamParser {
 public:
  StreamParser();
  void feed(std::span<const std::uint8_t> bytes);
  // The next complete, valid packet, if any.
  std::optional<Packet> next();
  // The same into `out` (its parameter buffer reused: no allocation once it has grown);
  // false when no complete packet is buffered (`out` is then unspecified).
  bool next(Packet& out);
  // Whether the parameters are unstuffed (the default). A Fast Sync Read status is not
  // stuffed (its slots are read by position): the client switches unstuffing off for it.
  void set_unstuffing(bool on) { unstuffing_ = on; }
  // Forgets buffered bytes (a time-out on a partial packet).
  void reset() { buffer_.clear(); }
  bool has_partial() const { return !buffer_.empty(); }
  int crc_errors() const { return crc_errors_; }
  int skipped_bytes() const { return skipped_bytes_; }

 private:
  Bytes buffer_;
  bool unstuffing_ = true;
  int crc_errors_ = 0;
  int skipped_bytes_ = 0;
};

// Hex dump "FF FF FD 00 ...", for printing packets while debugging a bus.
std::string hex(std::span<const std::uint8_t> bytes);

}  // namespace smc::dxl
