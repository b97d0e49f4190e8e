smc_add_library(control
  SOURCES src/converter.cpp src/control_loop.cpp src/closed_loop.cpp src/run_summary.cpp
          src/gains_file.cpp src/gain_screen.cpp src/measurement_guard.cpp
          # one file per controller, listed in the registry (docs/control.md)
          src/controllers/registry.cpp src/controllers/tde_common.cpp
          src/controllers/kinematic.cpp src/controllers/pd_gravity.cpp
          src/controllers/computed_torque.cpp src/controllers/smc.cpp src/controllers/tdc.cpp
          src/controllers/ntsm_tde.cpp src/controllers/abnftsmc.cpp
  PUBLIC_DEPS smc::plant nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt yaml-cpp)
