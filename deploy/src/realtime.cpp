#include "smc/deploy/realtime.h"

#include <fmt/format.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "smc/common/error.h"

namespace smc::deploy {

void RealtimeRequest::validate() const {
  if (priority < 1 || priority > 99)
    throw InputError("--rt-priority", "", fmt::format("{}, expected 1..99", priority));
  const long cpus = ::sysconf(_SC_NPROCESSORS_ONLN);
  if (cpu < -1 || (cpu >= 0 && cpu >= cpus))
    throw InputError("--cpu", "", fmt::format("{}, expected 0..{} (or -1: any)", cpu, cpus - 1));
}

std::string RealtimeResult::describe(const RealtimeRequest& r) const {
  std::string s;
  const auto add = [&](const std::string& part) { s += (s.empty() ? "" : ", ") + part; };
  if (fifo) add(fmt::format("SCHED_FIFO {}", r.priority));
  if (locked) add("memory locked");
  if (pinned) add(fmt::format("CPU {}", r.cpu));
  return s.empty() ? "normal scheduling" : s;
}

RealtimeResult enter_realtime(const RealtimeRequest& r) {
  r.validate();
  RealtimeResult out;
  sched_param p{};
  p.sched_priority = r.priority;
  if (::sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
    out.fifo = true;
  } else {
    out.refusals.push_back(fmt::format(
        "SCHED_FIFO refused ({}): run as root, or allow the user real-time priority (a line "
        "'USER - rtprio 99' in /etc/security/limits.conf, then log in again; in a container, "
        "the capability CAP_SYS_NICE)",
        std::strerror(errno)));
  }
  if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    out.locked = true;
  } else {
    out.refusals.push_back(fmt::format(
        "locking memory refused ({}): raise the memlock limit ('USER - memlock unlimited' in "
        "/etc/security/limits.conf, or ulimit -l unlimited)",
        std::strerror(errno)));
  }
  if (r.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(r.cpu, &set);
    if (::sched_setaffinity(0, sizeof(set), &set) == 0) {
      out.pinned = true;
    } else {
      out.refusals.push_back(
          fmt::format("pinning to CPU {} refused ({})", r.cpu, std::strerror(errno)));
    }
  }
  return out;
}

}  // namespace smc::deploy
