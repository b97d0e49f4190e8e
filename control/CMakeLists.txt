smc_add_library(control
  SOURCES src/converter.cpp src/controllers.cpp src/control_loop.cpp src/closed_loop.cpp src/run_summary.cpp src/gains_file.cpp
          src/measurement_guard.cpp
  PUBLIC_DEPS smc::plant nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt yaml-cpp)
