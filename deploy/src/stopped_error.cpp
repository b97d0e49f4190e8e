#include "smc/deploy/stopped_error.h"

#include <algorithm>

namespace smc::deploy {

void mark_cut_short(plant::ServoLog& log, const std::string& kind, const std::string& why) {
  std::string line = why;  // a metadata value is one line
  std::replace(line.begin(), line.end(), '\n', ' ');
  log.metadata["stopped"] = line;
  log.metadata["stop"] = kind;
}

}  // namespace smc::deploy
