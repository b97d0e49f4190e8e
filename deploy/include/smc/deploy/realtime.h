// Real-time scheduling for the deployment loop (`smc deploy --realtime`): SCHED_FIFO, memory
// locked against page faults, optionally one CPU. Each part is asked for separately; what the
// system refuses (an unprivileged user, a container without CAP_SYS_NICE, a memlock limit) is
// reported with how to allow it, and the run goes on without it.
#pragma once

#include <string>
#include <vector>

namespace smc::deploy {

struct RealtimeRequest {
  int priority = 80;  // SCHED_FIFO priority, 1..99
  int cpu = -1;       // pin the calling thread to this CPU (-1: do not pin)

  // Throws smc::InputError naming the option (--rt-priority, --cpu).
  void validate() const;
};

struct RealtimeResult {
  bool fifo = false;                  // SCHED_FIFO granted
  bool locked = false;                // mlockall(MCL_CURRENT | MCL_FUTURE) granted
  bool pinned = false;                // on `cpu`
  std::vector<std::string> refusals;  // one sentence per refused part, with what to do

  // "SCHED_FIFO 80, memory locked, CPU 1", or "normal scheduling".
  std::string describe(const RealtimeRequest& request) const;
};

// Applies `request` to the calling thread (the one that will run the loop) and the process's
// memory.
RealtimeResult enter_realtime(const RealtimeRequest& request);

}  // namespace smc::deploy
