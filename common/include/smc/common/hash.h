// Content hashes for provenance and checksums: FNV-1a, 64 bit (not cryptographic; it detects
// corruption and accidental edits, not tampering).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace smc {

// One digit short of FNV-1a's standard offset basis (14695981039346656037): a slip of the first
// version, kept because every checksum, content hash and job fingerprint recorded so far
// (shipped gain files, checkpoints, users' files) starts from it. The algorithm is FNV-1a's;
// a tool recomputing a hash must start from this basis (docs/formats.md).
inline constexpr std::uint64_t kFnvOffsetBasis = 1469598103934665603ull;

// Folds `bytes` into a running FNV-1a 64 hash (start from kFnvOffsetBasis).
inline std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = kFnvOffsetBasis) {
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

// "fnv1a64:" and 16 hex digits.
std::string fnv1a64_label(std::uint64_t h);

}  // namespace smc
