// The error of a deployment or recording that fails once torque is being switched on.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "smc/plant/log.h"

namespace smc::deploy {

// An error after torque was switched on (a servo refusing torque on, a failing port, ...),
// thrown once the servos were told to switch off (torque off, watchdog disarmed): unlike the
// set-up errors, something may have moved. It carries what that stop could confirm and the log
// of the run up to the error (marked "stopped"), so that the caller reports the truth and keeps
// the log.
class StoppedError : public std::runtime_error {
 public:
  StoppedError(const std::string& what, std::string shutdown,
               std::shared_ptr<const plant::ServoLog> log = {})
      : std::runtime_error(what),
        shutdown_(std::make_shared<const std::string>(std::move(shutdown))),
        log_(std::move(log)) {}
  // What the stop confirmed (ServoBus StopReport::describe()): "torque off and watchdog
  // disarmed, acknowledged by servo ID 1, 2, 3", or which servos did not and what stops them.
  const std::string& shutdown() const { return *shutdown_; }
  // The log up to the error; null when the run had not started logging.
  const plant::ServoLog* log() const { return log_.get(); }

 private:
  std::shared_ptr<const std::string> shutdown_;  // shared: copying an exception must not throw
  std::shared_ptr<const plant::ServoLog> log_;
};

// Marks `log` as cut short: metadata `stopped` (why) and `stop` (the kind,
// stop_reason_token()).
void mark_cut_short(plant::ServoLog& log, const std::string& kind, const std::string& why);

}  // namespace smc::deploy
