# The HTML report of the pipeline's stage outputs (`smc report`), its gnuplot plots, and the
# plots other commands write (smc simulate --plot, the tuner's convergence plot).
smc_add_library(report
  SOURCES src/report.cpp src/html.cpp src/plot.cpp src/stage.cpp src/inputs.cpp
          src/identification_section.cpp src/tuning_section.cpp src/compare_section.cpp
          src/deploy_section.cpp
  PUBLIC_DEPS smc::control
  PRIVATE_DEPS smc::identify smc::tune smc::deploy smc::common fmt::fmt nlohmann_json::nlohmann_json)
