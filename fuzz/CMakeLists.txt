# libFuzzer targets, one per parser (docs/fuzzing.md, scripts/fuzz.sh). Meant for the `fuzz`
# preset: clang, with the whole tree compiled with -fsanitize=fuzzer-no-link,address,undefined
# so the libraries carry coverage and sanitizer instrumentation; the targets themselves are
# linked with -fsanitize=fuzzer,address,undefined. With another compiler the targets get a
# small main() instead (standalone_main.cpp) that runs them on the files given, which replays
# the corpora and regression inputs without fuzzing.
add_custom_target(fuzz_all)

# smc_add_fuzzer(NAME DEPS ...): fuzz/NAME.cpp, corpus in fuzz/corpus/NAME, inputs that once
# crashed in fuzz/regressions/NAME.
function(smc_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} smc_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  else()
    target_sources(${name} PRIVATE standalone_main.cpp)
  endif()
  add_dependencies(fuzz_all ${name})
endfunction()

smc_add_fuzzer(fuzz_csv DEPS smc::common)
smc_add_fuzzer(fuzz_csv_log DEPS smc::identify)
smc_add_fuzzer(fuzz_pendulum_json DEPS smc::identify)
smc_add_fuzzer(fuzz_batch_yaml DEPS smc::tune)
smc_add_fuzzer(fuzz_identification_yaml DEPS smc::identify smc::tune)
smc_add_fuzzer(fuzz_gain_file DEPS smc::control)
smc_add_fuzzer(fuzz_robot_yaml DEPS smc::plant)
smc_add_fuzzer(fuzz_urdf DEPS smc::plant)
smc_add_fuzzer(fuzz_trajectory_csv DEPS smc::plant)
smc_add_fuzzer(fuzz_dxl_stream DEPS smc::dxl)
