find_package(NLopt REQUIRED)
find_package(Threads REQUIRED)
smc_add_library(tune
  SOURCES src/scenario.cpp src/parametrization.cpp src/evaluator.cpp src/tuner.cpp
          src/batch.cpp src/batch_summary.cpp src/job.cpp
  PUBLIC_DEPS smc::control Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE_DEPS smc::identify NLopt::nlopt fmt::fmt yaml-cpp)
