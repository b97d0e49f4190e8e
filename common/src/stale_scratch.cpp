#include "smc/common/stale_scratch.h"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace smc {

namespace fs = std::filesystem;

namespace {

// The PID in `name` after `prefix`, then the end or a '-'; 0 when the name is not of that form.
pid_t scratch_pid(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return 0;
  size_t end = prefix.size();
  long long pid = 0;
  while (end < name.size() && name[end] >= '0' && name[end] <= '9') {
    pid = pid * 10 + (name[end] - '0');
    if (pid > 1'000'000'000) return 0;  // not a PID
    ++end;
  }
  if (end == prefix.size() || (end < name.size() && name[end] != '-')) return 0;
  return static_cast<pid_t>(pid);
}

}  // namespace

int remove_stale_scratch(const fs::path& dir, const std::string& prefix,
                         std::chrono::seconds min_age) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) return 0;
  const auto now = fs::file_time_type::clock::now();
  int removed = 0;
  for (; it != fs::directory_iterator(); it.increment(ec)) {
    if (ec) break;
    const fs::path path = it->path();
    const pid_t pid = scratch_pid(path.filename().string(), prefix);
    if (pid <= 0 || pid == ::getpid()) continue;
    // Only a real directory of this user (not a symlink, not another user's in a shared /tmp).
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid())
      continue;
    // kill(pid, 0) fails with ESRCH only when no such process exists (EPERM: it exists).
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;
    std::error_code e;
    const auto modified = fs::last_write_time(path, e);
    if (e || now - modified < min_age) continue;
    if (fs::remove_all(path, e) > 0 && !e) ++removed;
  }
  return removed;
}

}  // namespace smc
