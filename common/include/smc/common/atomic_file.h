// Atomic file output: a reader (or a crash) sees either the previous file or the complete
// new one, never a partial file.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace smc {

// Writes `contents` to a temporary file beside `path`, flushes it to disk and renames it
// over `path`. A symlink is written through: the regular file it resolves to is replaced and
// the link stays. Throws std::runtime_error naming the path on any failure (and leaves no
// temporary file behind), and before writing anything when `path` exists and is not a regular
// file or a symlink to one (a device, a FIFO, a socket, a directory: resolve_output_file).
void write_file_atomic(const std::string& path, std::string_view contents);

// The largest input file the toolkit reads: 512 MiB (an hour of a 6-joint log at 1 kHz is
// about 0.4 GiB). docs/refused-input.md.
inline constexpr size_t kMaxInputFileBytes = size_t{512} << 20;

// Reads a whole file: a regular file, a pipe or a FIFO. Throws smc::InputError naming the path
// if it cannot be read, is a directory or a device (`/dev/zero` never ends), or holds more than
// `max_bytes` (a regular file's size is checked before reading).
std::string read_file(const std::string& path, size_t max_bytes = kMaxInputFileBytes);

}  // namespace smc
