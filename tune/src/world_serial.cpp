// world() of a build without MPI (SMC_WITH_MPI off): this process alone. Started by mpirun or
// srun on several ranks, every rank would run the whole batch into the same files: refused.
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "smc/tune/distributed.h"

namespace smc::tune {

std::unique_ptr<Communicator> world() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* size = std::getenv(v);
    if (size && std::atoi(size) > 1) {
      throw std::runtime_error(std::string("started on ") + size + " ranks (" + v +
                               "), but this smc was built without MPI (SMC_WITH_MPI=OFF): "
                               "every rank would run the whole batch; rebuild with MPI "
                               "(libopenmpi-dev) or run one process");
    }
  }
  return std::make_unique<SerialCommunicator>();
}

}  // namespace smc::tune
