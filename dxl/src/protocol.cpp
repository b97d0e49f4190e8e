#include "smc/dxl/protocol.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <stdexcept>

namespace smc::dxl {
namespace {

constexpr std::array<std::uint8_t, 4> kHeader = {0xFF, 0xFF, 0xFD, 0x00};
constexpr size_t kMaxPacket = kMaxPacketLength;

// Table-driven CRC-16/BUYPASS (poly 0x8005, MSB first, init 0).
constexpr std::array<std::uint16_t, 256> make_table() {
  std::array<std::uint16_t, 256> t{};
  for (int i = 0; i < 256; ++i) {
    std::uint16_t c = static_cast<std::uint16_t>(i << 8);
    for (int b = 0; b < 8; ++b)
      c = static_cast<std::uint16_t>((c & 0x8000) ? (c << 1) ^ 0x8005 : (c << 1));
    t[i] = c;
  }
  return t;
}
constexpr auto kTable = make_table();

}  // namespace

const char* error_name(std::uint8_t code) {
  switch (code & 0x7F) {
    case kNoError:
      return "no error";
    case kResultFail:
      return "result fail";
    case kInstructionError:
      return "instruction error";
    case kCrcError:
      return "CRC error";
    case kDataRangeError:
      return "data range error";
    case kDataLengthError:
      return "data length error";
    case kDataLimitError:
      return "data limit error";
    case kAccessError:
      return "access error";
    default:
      return "unknown error";
  }
}

std::uint16_t crc16(std::span<const std::uint8_t> bytes) {
  std::uint16_t crc = 0;
  for (const std::uint8_t b : bytes) {
    crc = static_cast<std::uint16_t>((crc << 8) ^ kTable[((crc >> 8) ^ b) & 0xFF]);
  }
  return crc;
}

Bytes stuff(std::span<const std::uint8_t> p) {
  Bytes out;
  out.reserve(p.size() + p.size() / 3 + 1);
  for (size_t i = 0; i < p.size(); ++i) {
    out.push_back(p[i]);
    if (i >= 2 && p[i] == 0xFD && p[i - 1] == 0xFF && p[i - 2] == 0xFF) out.push_back(0xFD);
  }
  return out;
}

Bytes unstuff(std::span<const std::uint8_t> p) {
  Bytes out;
  out.reserve(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    out.push_back(p[i]);
    if (i >= 2 && p[i] == 0xFD && p[i - 1] == 0xFF && p[i - 2] == 0xFF && i + 1 < p.size() &&
        p[i + 1] == 0xFD) {
      ++i;  // drop the stuffing byte
    }
  }
  return out;
}

namespace {
// Header, ID, LEN, then `head` (INST, or INST and the error byte) and `params`, stuffed as
// they are appended (SPEC §8: an FD after every FF FF FD from INST on), then the CRC.
void encode_into(Bytes& out, std::uint8_t id, std::span<const std::uint8_t> head,
                 std::span<const std::uint8_t> params) {
  out.clear();
  for (const std::uint8_t b : kHeader) out.push_back(b);  // (insert: a GCC 12 false warning)
  out.push_back(id);
  out.push_back(0);  // LEN, set below
  out.push_back(0);
  constexpr size_t kFirst = 7;  // INST
  const auto put = [&](std::uint8_t b) {
    out.push_back(b);
    const size_t i = out.size() - 1;
    if (i >= kFirst + 2 && b == 0xFD && out[i - 1] == 0xFF && out[i - 2] == 0xFF) {
      out.push_back(0xFD);
    }
  };
  for (const std::uint8_t b : head) put(b);
  for (const std::uint8_t b : params) put(b);
  const size_t len = out.size() - kFirst + 2;  // + CRC
  if (len > 0xFFFF) throw std::invalid_argument("dxl: packet too long");
  out[5] = static_cast<std::uint8_t>(len & 0xFF);
  out[6] = static_cast<std::uint8_t>(len >> 8);
  append_u16(out, crc16(out));
}
}  // namespace

void encode_instruction_into(Bytes& out, std::uint8_t id, std::uint8_t instruction,
                             std::span<const std::uint8_t> params) {
  const std::uint8_t head[1] = {instruction};
  encode_into(out, id, head, params);
}

Bytes encode_instruction(std::uint8_t id, std::uint8_t instruction,
                         std::span<const std::uint8_t> params) {
  Bytes out;
  encode_instruction_into(out, id, instruction, params);
  return out;
}

Bytes encode_status(std::uint8_t id, std::uint8_t error, std::span<const std::uint8_t> params) {
  const std::uint8_t head[2] = {kStatus, error};
  Bytes out;
  encode_into(out, id, head, params);
  return out;
}

void append_u16(Bytes& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}

void append_u32(Bytes& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
}

std::int32_t read_i32(std::span<const std::uint8_t> b, size_t offset) {
  if (offset + 4 > b.size()) throw std::out_of_range("dxl: read_i32 past the end");
  const std::uint32_t v = static_cast<std::uint32_t>(b[offset]) |
                          (static_cast<std::uint32_t>(b[offset + 1]) << 8) |
                          (static_cast<std::uint32_t>(b[offset + 2]) << 16) |
                          (static_cast<std::uint32_t>(b[offset + 3]) << 24);
  return static_cast<std::int32_t>(v);
}

Bytes ping(std::uint8_t id) {
  return encode_instruction(id, kPing);
}

Bytes read(std::uint8_t id, std::uint16_t address, std::uint16_t length) {
  Bytes p;
  append_u16(p, address);
  append_u16(p, length);
  return encode_instruction(id, kRead, p);
}

Bytes write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data) {
  Bytes p;
  append_u16(p, address);
  p.insert(p.end(), data.begin(), data.end());
  return encode_instruction(id, kWrite, p);
}

Bytes reboot(std::uint8_t id) {
  return encode_instruction(id, kReboot);
}

Bytes reg_write(std::uint8_t id, std::uint16_t address, std::span<const std::uint8_t> data) {
  Bytes p;
  append_u16(p, address);
  p.insert(p.end(), data.begin(), data.end());
  return encode_instruction(id, kRegWrite, p);
}

Bytes action(std::uint8_t id) {
  return encode_instruction(id, kAction);
}

Bytes factory_reset(std::uint8_t id, std::uint8_t option) {
  const std::uint8_t p[1] = {option};
  return encode_instruction(id, kFactoryReset, p);
}

Bytes clear_multi_turn(std::uint8_t id) {
  const std::uint8_t p[5] = {0x01, 0x44, 0x58, 0x4C, 0x22};
  return encode_instruction(id, kClear, p);
}

Bytes bulk_read(std::span<const BulkReadEntry> entries) {
  Bytes p;
  for (const BulkReadEntry& e : entries) {
    p.push_back(e.id);
    append_u16(p, e.address);
    append_u16(p, e.length);
  }
  return encode_instruction(kBroadcastId, kBulkRead, p);
}

Bytes bulk_write(std::span<const BulkWriteEntry> entries) {
  Bytes p;
  for (const BulkWriteEntry& e : entries) {
    p.push_back(e.id);
    append_u16(p, e.address);
    append_u16(p, static_cast<std::uint16_t>(e.data.size()));
    p.insert(p.end(), e.data.begin(), e.data.end());
  }
  return encode_instruction(kBroadcastId, kBulkWrite, p);
}

namespace {
// Sync Read and Fast Sync Read share their parameters: address, length, the IDs.
void group_read_into(Bytes& out, Bytes& p, std::uint8_t instruction, std::uint16_t address,
                     std::uint16_t length, std::span<const std::uint8_t> ids) {
  p.clear();
  append_u16(p, address);
  append_u16(p, length);
  p.insert(p.end(), ids.begin(), ids.end());
  encode_instruction_into(out, kBroadcastId, instruction, p);
}
}  // namespace

void sync_read_into(Bytes& out, Bytes& p, std::uint16_t address, std::uint16_t length,
                    std::span<const std::uint8_t> ids) {
  group_read_into(out, p, kSyncRead, address, length, ids);
}

void fast_sync_read_into(Bytes& out, Bytes& p, std::uint16_t address, std::uint16_t length,
                         std::span<const std::uint8_t> ids) {
  group_read_into(out, p, kFastSyncRead, address, length, ids);
}

Bytes fast_sync_read(std::uint16_t address, std::uint16_t length,
                     std::span<const std::uint8_t> ids) {
  Bytes out, scratch;
  fast_sync_read_into(out, scratch, address, length, ids);
  return out;
}

Bytes sync_read(std::uint16_t address, std::uint16_t length, std::span<const std::uint8_t> ids) {
  Bytes out, scratch;
  sync_read_into(out, scratch, address, length, ids);
  return out;
}

void sync_write_into(Bytes& out, Bytes& p, std::uint16_t address, std::uint16_t length,
                     std::span<const std::uint8_t> ids, std::span<const std::uint8_t> data) {
  if (data.size() != ids.size() * length) throw std::invalid_argument("dxl: sync_write data size");
  p.clear();
  append_u16(p, address);
  append_u16(p, length);
  for (size_t i = 0; i < ids.size(); ++i) {
    p.push_back(ids[i]);
    p.insert(p.end(), data.begin() + static_cast<long>(i * length),
             data.begin() + static_cast<long>((i + 1) * length));
  }
  encode_instruction_into(out, kBroadcastId, kSyncWrite, p);
}

Bytes sync_write(std::uint16_t address, std::uint16_t length, std::span<const std::uint8_t> ids,
                 std::span<const std::uint8_t> data) {
  Bytes out, scratch;
  sync_write_into(out, scratch, address, length, ids, data);
  return out;
}

StreamParser::StreamParser() {
  buffer_.reserve(2 * (kMaxPacket + 16));  // a longest packet and a read after it
}

void StreamParser::feed(std::span<const std::uint8_t> bytes) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

std::optional<Packet> StreamParser::next() {
  Packet p;
  if (!next(p)) return std::nullopt;
  return p;
}

bool StreamParser::next(Packet& p) {
  while (true) {
    // Find a header; what comes before it is garbage. Without one, keep the last 3 bytes:
    // they may be the start of a header still arriving.
    const auto it = std::search(buffer_.begin(), buffer_.end(), kHeader.begin(), kHeader.end());
    if (it == buffer_.end()) {
      if (buffer_.size() > 3) {
        skipped_bytes_ += static_cast<int>(buffer_.size() - 3);
        buffer_.erase(buffer_.begin(), buffer_.end() - 3);
      }
      return false;
    }
    skipped_bytes_ += static_cast<int>(it - buffer_.begin());
    buffer_.erase(buffer_.begin(), it);
    if (buffer_.size() < 7) return false;
    const size_t len = static_cast<size_t>(buffer_[5]) | (static_cast<size_t>(buffer_[6]) << 8);
    if (len < 3 || len > kMaxPacket) {  // impossible: resynchronise after this header
      ++crc_errors_;
      skipped_bytes_ += 1;
      buffer_.erase(buffer_.begin());
      continue;
    }
    const size_t total = 7 + len;
    if (buffer_.size() < total) return false;
    const std::uint16_t stated =
        static_cast<std::uint16_t>(buffer_[total - 2] | (buffer_[total - 1] << 8));
    const std::uint16_t actual = crc16(std::span<const std::uint8_t>(buffer_.data(), total - 2));
    if (stated != actual) {
      ++crc_errors_;
      skipped_bytes_ += 1;
      buffer_.erase(buffer_.begin());
      continue;
    }
    // Unstuff INST .. last parameter (buffer_[7, total − 2)) straight into the packet.
    p.id = buffer_[4];
    p.error = 0;
    p.params.clear();
    const size_t begin = 7, end = total - 2;
    size_t k = 0;  // index in the unstuffed payload
    bool ok = end > begin;
    for (size_t i = begin; i < end; ++i, ++k) {
      const std::uint8_t b = buffer_[i];
      if (k == 0) {
        p.instruction = b;
      } else if (k == 1 && p.instruction == kStatus) {
        p.error = b;
      } else {
        p.params.push_back(b);
      }
      if (unstuffing_ && i >= begin + 2 && b == 0xFD && buffer_[i - 1] == 0xFF &&
          buffer_[i - 2] == 0xFF && i + 1 < end && buffer_[i + 1] == 0xFD) {
        ++i;  // drop the stuffing byte
      }
    }
    if (ok && p.instruction == kStatus && k < 2) ok = false;
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<long>(total));
    if (ok) return true;
  }
}

std::string hex(std::span<const std::uint8_t> bytes) {
  std::string s;
  char buf[4];
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%02X", bytes[i]);
    if (i) s += ' ';
    s += buf;
  }
  return s;
}

}  // namespace smc::dxl
