smc_add_library(dxl SOURCES src/protocol.cpp src/control_table.cpp src/serial_port.cpp src/virtual_bus.cpp
          src/bus_client.cpp src/simulated_line.cpp src/termios2.cpp src/bus_link.cpp
  PUBLIC_DEPS smc::plant PRIVATE_DEPS fmt::fmt)
