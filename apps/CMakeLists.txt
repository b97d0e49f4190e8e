add_executable(smc smc/main.cpp smc/simulate_command.cpp smc/scenario.cpp
                   smc/identify_command.cpp smc/tune_command.cpp smc/gains_command.cpp smc/bus_command.cpp
                   smc/deploy_command.cpp smc/calibrate_command.cpp smc/excite_command.cpp smc/report_command.cpp
                   smc/io_options.cpp)
target_compile_definitions(smc PRIVATE SMC_VERSION="${PROJECT_VERSION}")
target_link_libraries(smc PRIVATE smc::report smc::deploy smc::dxl smc::tune smc::tune_world smc::identify smc::control smc::plant yaml-cpp CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt
                                  smc_warnings)
target_include_directories(smc PRIVATE smc)
install(TARGETS smc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
