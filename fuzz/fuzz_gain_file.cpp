// Fuzz target: gain files, schema smc-gains/1 (smc::control::parse_gain_file, the text entry
// point of load_gain_file), the checksum helpers on arbitrary text, and the round trip
// parse -> format_gain_file -> parse, which must give back the same gains.
#include <cstdint>
#include <exception>
#include <string>

#include "fuzz_util.h"
#include "smc/control/gains_file.h"

namespace {

// Valid UTF-8 without control characters: text the YAML emitter is expected to write back
// unchanged (it replaces invalid UTF-8 with U+FFFD and escapes control characters, which is
// not a bug of the gain files).
bool plain_text(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7F) return false;
    size_t len = 1;
    std::uint32_t cp = c;
    if (c >= 0x80) {
      if (c >= 0xC2 && c <= 0xDF) {
        len = 2, cp = c & 0x1F;
      } else if (c >= 0xE0 && c <= 0xEF) {
        len = 3, cp = c & 0x0F;
      } else if (c >= 0xF0 && c <= 0xF4) {
        len = 4, cp = c & 0x07;
      } else {
        return false;
      }
      if (i + len > s.size()) return false;
      for (size_t k = 1; k < len; ++k) {
        const auto cc = static_cast<unsigned char>(s[i + k]);
        if ((cc & 0xC0) != 0x80) return false;
        cp = (cp << 6) | (cc & 0x3F);
      }
      if ((len == 3 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) ||
          (len == 4 && (cp < 0x10000 || cp > 0x10FFFF)) || (cp >= 0x80 && cp <= 0x9F) ||
          cp == 0xFEFF) {
        return false;
      }
    }
    i += len;
  }
  return true;
}

bool all_plain(const smc::control::GainFile& f) {
  for (const auto& j : f.joint_names) {
    if (!plain_text(j)) return false;
  }
  for (const auto& [k, v] : f.provenance) {
    if (!plain_text(k) || !plain_text(v)) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string text = smc::fuzz::as_text(data, size);
  // Checksums are defined on any text; a re-stamped text carries its own checksum, on a line
  // that ends as the text's first line does (CRLF or LF).
  const std::string restamped = smc::control::restamp_gain_file(text);
  const size_t first_lf = text.find('\n');
  const bool crlf = first_lf != std::string::npos && first_lf > 0 && text[first_lf - 1] == '\r';
  const std::string stamp =
      "checksum: " + smc::control::gain_file_checksum(restamped) + (crlf ? "\r\n" : "\n");
  SMC_FUZZ_CHECK(restamped.size() >= stamp.size() &&
                 restamped.compare(restamped.size() - stamp.size(), stamp.size(), stamp) == 0);
  smc::control::GainFile f;
  try {
    f = smc::control::parse_gain_file(text, "fuzz.gains.yaml");
  } catch (const std::exception& e) {
    return smc::fuzz::refused(e);
  }
  SMC_FUZZ_CHECK(f.control_period_s > 0.0 && f.control_period_s <= 0.1);
  for (const auto& [name, values] : f.gains) SMC_FUZZ_CHECK(!values.empty());
  const std::string formatted = smc::control::format_gain_file(f);
  if (!all_plain(f)) return 0;
  // What the tuner and `smc gains` write loads back, with its checksum, to the same gains.
  const smc::control::GainFile g = smc::control::parse_gain_file(formatted, "fuzz (formatted)");
  SMC_FUZZ_CHECK(g.has_checksum);
  SMC_FUZZ_CHECK(g.controller == f.controller);
  SMC_FUZZ_CHECK(g.control_period_s == f.control_period_s);
  SMC_FUZZ_CHECK(g.joint_names == f.joint_names);
  SMC_FUZZ_CHECK(g.gains == f.gains);
  SMC_FUZZ_CHECK(g.converter_kind == f.converter_kind);
  SMC_FUZZ_CHECK(g.lookahead_s == f.lookahead_s);
  SMC_FUZZ_CHECK(g.provenance == f.provenance);
  return 0;
}
