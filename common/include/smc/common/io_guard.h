// The guard every command runs before any work: its outputs cannot destroy its inputs, one
// another or a device, and every output location is writable. docs/refused-input.md
// ("Outputs that would destroy something") lists what it refuses.
#pragma once

#include <string>
#include <vector>

namespace smc {

// A path a command reads: `what` names it for the user ("--logs", "file").
struct InputPath {
  std::string what;
  std::string path;
};

// A path a command writes. A file output is replaced atomically (write_file_atomic); a
// directory output receives files.
struct OutputPath {
  enum class Kind { kFile, kDirectory };
  std::string what;
  std::string path;
  Kind kind = Kind::kFile;
  // The command edits this input in place on purpose (`gains stamp FILE`, `calibrate --robot R
  // --out R`): an output that is the input named here is allowed.
  std::string may_replace;
  // A directory output: the names the command writes into it (fnmatch(3) patterns such as
  // "*.fit.csv", "identification.yaml"). A file output or an input in that directory under
  // such a name is refused: the command would overwrite it.
  std::vector<std::string> writes;
};

// Throws smc::InputError(output.what, ...) before anything is computed or written when
//   - an output is one of the inputs (same file, compared by device and inode, so hard links
//     and symlinks are caught; or the same resolved path), unless it names it in may_replace;
//   - a directory output is an input file, or a file output is an input directory;
//   - a file output, or an input, lies in a directory output under a name the command writes
//     there (OutputPath::writes);
//   - two outputs are the same file or the same directory;
//   - an existing file output is not a regular file (a directory, a character or block device,
//     a FIFO, a socket), or a symlink whose target is not one; a symlink to a regular file is
//     written through (the link stays, its target is replaced);
//   - a directory output exists and is not a directory;
//   - an output's directory cannot be created or written (checked on the nearest existing
//     ancestor with access(2)).
// Empty paths are skipped (an option that was not given).
void check_io(const std::vector<InputPath>& inputs, const std::vector<OutputPath>& outputs);

// Throws smc::InputError(second.what, ...) when two of `inputs` are the same file (device and
// inode), e.g. a log given both for training and as held out.
void check_distinct_inputs(const std::vector<InputPath>& inputs);

// Where write_file_atomic puts `path`'s bytes: `path` itself, or for a symlink the regular file
// it resolves to. Throws std::runtime_error naming `path` for an existing non-regular file (a
// device, a FIFO, a socket, a directory) or a dangling or looping symlink.
std::string resolve_output_file(const std::string& path);

}  // namespace smc
