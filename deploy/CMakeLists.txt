smc_add_library(deploy
  SOURCES src/runtime.cpp src/servo_bus.cpp src/stopped_error.cpp src/recorder.cpp src/bus_budget.cpp
          src/realtime.cpp src/reference_stream.cpp src/calibrate.cpp
  PUBLIC_DEPS smc::control smc::dxl nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt yaml-cpp)
