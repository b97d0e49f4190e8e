#include "smc/common/io_guard.h"

#include <fmt/format.h>
#include <fnmatch.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "smc/common/error.h"

namespace smc {
namespace {

namespace fs = std::filesystem;

const char* kind_of(mode_t mode) {
  if (S_ISREG(mode)) return "a regular file";
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symlink";
  return "not a regular file";
}

// stat(2) through symlinks; nullopt when the path does not exist (or a link dangles).
std::optional<struct stat> stat_of(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return std::nullopt;
  return st;
}

bool same_file(const struct stat& a, const struct stat& b) {
  return a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

// The path with symlinks resolved as far as it exists, made absolute (for outputs that do not
// exist yet: two spellings of one new file compare equal).
std::string resolved(const std::string& path) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  return ec ? path : p.lexically_normal().string();
}

// The nearest ancestor of `dir` that exists ("." for a relative path without one).
fs::path nearest_existing(fs::path dir) {
  std::error_code ec;
  if (dir.empty()) dir = ".";
  dir = fs::absolute(dir, ec);
  while (!dir.empty() && !fs::exists(dir, ec)) {
    if (dir == dir.parent_path()) break;
    dir = dir.parent_path();
  }
  return dir;
}

void check_writable_location(const OutputPath& out, const fs::path& dir) {
  const fs::path base = nearest_existing(dir);
  const auto st = stat_of(base.string());
  if (!st || !S_ISDIR(st->st_mode)) {
    throw InputError(out.what, "",
                     fmt::format("{}: cannot be created: {} is {}", out.path, base.string(),
                                 st ? kind_of(st->st_mode) : "missing"));
  }
  if (::access(base.c_str(), W_OK | X_OK) != 0) {
    throw InputError(out.what, "",
                     fmt::format("{}: cannot be written: directory {}: {}", out.path, base.string(),
                                 std::strerror(errno)));
  }
}

}  // namespace

std::string resolve_output_file(const std::string& path) {
  struct stat lst {};
  if (::lstat(path.c_str(), &lst) != 0) return path;  // a new file
  if (S_ISREG(lst.st_mode)) return path;
  if (S_ISLNK(lst.st_mode)) {
    std::error_code ec;
    const fs::path target = fs::canonical(path, ec);
    if (ec) {
      throw std::runtime_error(fmt::format(
          "{}: a symlink that does not resolve to a file ({}): not replaced", path, ec.message()));
    }
    const auto st = stat_of(target.string());
    if (!st || !S_ISREG(st->st_mode)) {
      throw std::runtime_error(
          fmt::format("{}: a symlink to {}, which is {}: not replaced (outputs are regular files)",
                      path, target.string(), st ? kind_of(st->st_mode) : "missing"));
    }
    return target.string();
  }
  throw std::runtime_error(
      fmt::format("{} is {}, not a regular file: not replaced (outputs are regular files)", path,
                  kind_of(lst.st_mode)));
}

void check_distinct_inputs(const std::vector<InputPath>& inputs) {
  for (size_t i = 0; i < inputs.size(); ++i) {
    const auto a = stat_of(inputs[i].path);
    if (!a) continue;
    for (size_t k = 0; k < i; ++k) {
      const auto b = stat_of(inputs[k].path);
      if (b && same_file(*a, *b)) {
        throw InputError(inputs[i].what, "",
                         fmt::format("{} is the same file as {} given to {}: give each input "
                                     "once",
                                     inputs[i].path, inputs[k].path, inputs[k].what));
      }
    }
  }
}

void check_io(const std::vector<InputPath>& inputs, const std::vector<OutputPath>& outputs) {
  struct Seen {
    const OutputPath* out;
    std::string resolved;
    std::optional<struct stat> st;
  };
  std::vector<Seen> seen;
  for (const OutputPath& out : outputs) {
    if (out.path.empty()) continue;
    const bool dir_output = out.kind == OutputPath::Kind::kDirectory;
    struct stat lst {};
    const bool exists = ::lstat(out.path.c_str(), &lst) == 0;
    std::optional<struct stat> st = stat_of(out.path);
    if (exists && !dir_output) {
      try {
        (void)resolve_output_file(out.path);
      } catch (const std::runtime_error& e) {
        throw InputError(out.what, "", e.what());
      }
    }
    if (exists && dir_output && !(st && S_ISDIR(st->st_mode))) {
      throw InputError(out.what, "",
                       fmt::format("{} is {}, not a directory", out.path,
                                   st ? kind_of(st->st_mode) : "a dangling symlink"));
    }
    const std::string where = resolved(out.path);
    // Writable where it goes: the directory itself for a directory output, else its parent.
    check_writable_location(out, dir_output ? fs::path(where) : fs::path(where).parent_path());
    for (const InputPath& in : inputs) {
      if (in.path.empty()) continue;
      const auto ist = stat_of(in.path);
      const bool same = (st && ist) ? same_file(*st, *ist) : where == resolved(in.path);
      if (!same) continue;
      if (!out.may_replace.empty() && out.may_replace == in.what) continue;
      if (dir_output) {
        throw InputError(out.what, "",
                         fmt::format("{} is also the input {} ({}): an output directory must "
                                     "not be an input",
                                     out.path, in.what, in.path));
      }
      throw InputError(out.what, "",
                       fmt::format("{} is also the input {} ({}): writing it would destroy "
                                   "the input; choose another output path",
                                   out.path, in.what, in.path));
    }
    for (const Seen& s : seen) {
      const bool same = (st && s.st) ? same_file(*st, *s.st) : where == s.resolved;
      if (same) {
        throw InputError(out.what, "",
                         fmt::format("{} is also the output {} ({}): one would overwrite the "
                                     "other; choose two paths",
                                     out.path, s.out->what, s.out->path));
      }
    }
    seen.push_back({&out, where, st});
  }
  // Files that the directory outputs' own files would overwrite.
  for (const OutputPath& dir : outputs) {
    if (dir.path.empty() || dir.kind != OutputPath::Kind::kDirectory || dir.writes.empty())
      continue;
    const std::string d = resolved(dir.path);
    const auto written_as = [&](const std::string& path) -> std::string {
      const fs::path r(resolved(path));
      if (r.parent_path().string() != d) return "";
      const std::string name = r.filename().string();
      for (const std::string& pattern : dir.writes) {
        if (::fnmatch(pattern.c_str(), name.c_str(), 0) == 0) return pattern;
      }
      return "";
    };
    for (const OutputPath& out : outputs) {
      if (out.path.empty() || out.kind != OutputPath::Kind::kFile) continue;
      if (const std::string pattern = written_as(out.path); !pattern.empty()) {
        throw InputError(out.what, "",
                         fmt::format("{} is where {} writes its own files ({}): one would "
                                     "overwrite the other; choose a path outside {}",
                                     out.path, dir.what, pattern, dir.path));
      }
    }
    // What is already there under a name the command writes must be replaceable as a file
    // output is (a regular file, or a symlink to one): a FIFO, a device or a symlink to one
    // is refused now, before the work, not when the file is written.
    std::error_code ec;
    if (fs::is_directory(dir.path, ec)) {
      int looked = 0;
      for (auto it = fs::directory_iterator(dir.path, ec); !ec && it != fs::directory_iterator();
           it.increment(ec)) {
        if (++looked > 100000) break;  // a directory that large is not ours to scan
        const std::string name = it->path().filename().string();
        for (const std::string& pattern : dir.writes) {
          if (::fnmatch(pattern.c_str(), name.c_str(), 0) != 0) continue;
          try {
            (void)resolve_output_file(it->path().string());
          } catch (const std::runtime_error& e) {
            throw InputError(dir.what, "",
                             fmt::format("{} writes {} there: {}", dir.path, pattern, e.what()));
          }
          break;
        }
      }
    }
    for (const InputPath& in : inputs) {
      if (in.path.empty()) continue;
      if (const std::string pattern = written_as(in.path); !pattern.empty()) {
        throw InputError(in.what, "",
                         fmt::format("{} lies in the output directory {} ({}) under a name it "
                                     "writes there ({}): the run would overwrite it; move it or "
                                     "choose another output directory",
                                     in.path, dir.what, dir.path, pattern));
      }
    }
  }
}

}  // namespace smc
