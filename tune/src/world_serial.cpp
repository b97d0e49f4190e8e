// world() of a build without MPI (SMC_WITH_MPI off): always this process alone.
#include "smc/tune/distributed.h"

namespace smc::tune {

std::unique_ptr<Communicator> world() {
  return std::make_unique<SerialCommunicator>();
}

}  // namespace smc::tune
