find_package(NLopt REQUIRED)
find_package(Threads REQUIRED)
smc_add_library(tune
  SOURCES src/scenario.cpp src/parametrization.cpp src/evaluator.cpp src/tuner.cpp
          src/batch.cpp src/batch_summary.cpp src/job.cpp src/distributed.cpp
  PUBLIC_DEPS smc::control Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE_DEPS smc::identify NLopt::nlopt fmt::fmt yaml-cpp)

# tune::world(): MPI or this process alone (SMC_WITH_MPI, top-level CMakeLists.txt). Linked
# by the smc program and the tests; not installed, so that the installed package does not
# depend on MPI.
if(SMC_WITH_MPI)
  add_library(smc_tune_world STATIC src/world_mpi.cpp)
  target_link_libraries(smc_tune_world PUBLIC smc::tune PRIVATE MPI::MPI_C fmt::fmt smc_warnings)
  # The C API only: mpi.h would otherwise bring the deprecated C++ bindings along.
  target_compile_definitions(smc_tune_world PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
else()
  add_library(smc_tune_world STATIC src/world_serial.cpp)
  target_link_libraries(smc_tune_world PUBLIC smc::tune PRIVATE smc_warnings)
endif()
add_library(smc::tune_world ALIAS smc_tune_world)
