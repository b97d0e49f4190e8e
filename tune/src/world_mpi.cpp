// world() of a build with MPI: the MPI C API behind Communicator. Only the calling (main)
// thread talks MPI (MPI_THREAD_FUNNELED); errors are returned (MPI_ERRORS_RETURN), not fatal,
// so that a failed call says which call and on which rank.
#include <fmt/format.h>
#include <mpi.h>

#include <chrono>
#include <cstdlib>
#include <stdexcept>

#include "smc/tune/distributed.h"

namespace smc::tune {
namespace {

class MpiCommunicator final : public Communicator {
 public:
  MpiCommunicator() {
    int provided = 0;
    if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw std::runtime_error("MPI_Init_thread failed");
    MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    char version[MPI_MAX_LIBRARY_VERSION_STRING];
    int length = 0;
    MPI_Get_library_version(version, &length);
    library_ = std::string(version, static_cast<std::size_t>(length));
    library_ = library_.substr(0, library_.find_first_of(",\n"));
  }
  ~MpiCommunicator() override { MPI_Finalize(); }
  MpiCommunicator(const MpiCommunicator&) = delete;
  MpiCommunicator& operator=(const MpiCommunicator&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  bool distributed() const override { return true; }

  void broadcast(std::string& bytes) override {
    const auto t0 = std::chrono::steady_clock::now();
    int n = static_cast<int>(bytes.size());
    check(MPI_Bcast(&n, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
    bytes.resize(static_cast<std::size_t>(n));
    check(MPI_Bcast(bytes.data(), n, MPI_CHAR, 0, MPI_COMM_WORLD), "MPI_Bcast");
    account(t0, 2, sizeof n + bytes.size());
  }

  std::vector<double> gather(const std::vector<double>& mine,
                             const std::vector<int>& counts) override {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<int> displacements(counts.size(), 0);
    for (std::size_t r = 1; r < counts.size(); ++r)
      displacements[r] = displacements[r - 1] + counts[r - 1];
    std::vector<double> all;
    if (rank_ == 0) all.resize(static_cast<std::size_t>(displacements.back() + counts.back()));
    check(MPI_Gatherv(mine.data(), static_cast<int>(mine.size()), MPI_DOUBLE, all.data(),
                      counts.data(), displacements.data(), MPI_DOUBLE, 0, MPI_COMM_WORLD),
          "MPI_Gatherv");
    account(t0, 1, (rank_ == 0 ? all.size() : mine.size()) * sizeof(double));
    return all;
  }

  [[noreturn]] void abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);
  }

  std::string description() const override { return "MPI (" + library_ + ")"; }

 private:
  void check(int rc, const char* call) const {
    if (rc == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(rc, text, &length);
    throw CommunicationError(
        fmt::format("{} failed on rank {} of {}: {} (another rank has probably died)", call, rank_,
                    size_, std::string(text, static_cast<std::size_t>(length))));
  }
  void account(std::chrono::steady_clock::time_point t0, int calls, std::size_t bytes) {
    stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats_.calls += calls;
    stats_.bytes += static_cast<long long>(bytes);
  }

  int rank_ = 0, size_ = 1;
  std::string library_;
};

// Started by an MPI launcher: Open MPI's mpirun, or a PMI/PMIx one (srun).
bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"}) {
    if (std::getenv(v)) return true;
  }
  return false;
}

}  // namespace

std::unique_ptr<Communicator> world() {
  if (!launched_by_mpi()) return std::make_unique<SerialCommunicator>();
  return std::make_unique<MpiCommunicator>();
}

}  // namespace smc::tune
