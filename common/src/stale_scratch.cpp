#include "smc/common/stale_scratch.h"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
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
  for (const fs::directory_entry& e : it) {
    const pid_t pid = scratch_pid(e.path().filename().string(), prefix);
    if (pid <= 0 || pid == ::getpid()) continue;
    // kill(pid, 0) fails with ESRCH only when no such process exists (EPERM: it exists).
    if (::kill(pid, 0) == 0 || errno != ESRCH) continue;
    const auto modified = fs::last_write_time(e.path(), ec);
    if (ec || now - modified < min_age) continue;
    if (fs::remove_all(e.path(), ec) > 0 && !ec) ++removed;
  }
  return removed;
}

}  // namespace smc
