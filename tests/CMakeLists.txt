find_package(GTest REQUIRED)
find_package(Ceres REQUIRED)
include(GoogleTest)

# smc_add_test(NAME SOURCES ... DEPS ... [SERIAL]): SERIAL for real-time tests, which must not
# share the two cores with other tests.
function(smc_add_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main smc_warnings)
  target_compile_definitions(${name} PRIVATE SMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(ARG_SERIAL)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

smc_add_test(common_tests SOURCES common/csv_test.cpp common/atomic_file_test.cpp
             common/io_guard_test.cpp common/strict_parse_test.cpp common/stale_scratch_test.cpp
             DEPS smc::common yaml-cpp nlohmann_json::nlohmann_json)
smc_add_test(plant_tests
  SOURCES plant/dynamics_test.cpp plant/bullet_agreement_test.cpp plant/servo_model_test.cpp
          plant/robot_description_test.cpp plant/trajectory_test.cpp plant/plant_test.cpp
  DEPS smc::plant PkgConfig::BULLET64 Ceres::ceres)
smc_add_test(control_tests
  SOURCES control/abnftsmc_test.cpp control/converter_test.cpp control/closed_loop_test.cpp
          control/fault_injection_test.cpp control/run_summary_test.cpp
          control/control_loop_test.cpp control/controller_registry_test.cpp
          control/gain_screen_test.cpp
  DEPS smc::control)

smc_add_test(identify_tests SOURCES identify/log_io_test.cpp identify/servo_fit_test.cpp
  identify/parameters_test.cpp identify/identification_file_test.cpp
  identify/identify_summary_test.cpp identify/cross_validation_test.cpp
  identify/arm_rollout_test.cpp identify/whole_arm_test.cpp
  identify/leverage_adjusted_score_test.cpp
  DEPS smc::identify Ceres::ceres)
# The derivative checks call the fit's internal residuals (identify/src/residuals.h).
target_include_directories(identify_tests PRIVATE ${PROJECT_SOURCE_DIR}/identify/src)

# Robot files that name identification files: plant, converter and controllers see the
# identified servo models (identify's writer makes the files).
smc_add_test(identified_robot_tests SOURCES plant/identified_robot_test.cpp
             DEPS smc::control smc::identify fmt::fmt)

# Allocation counting replaces the global allocator, so it lives in a binary of its own.
smc_add_test(plant_alloc_tests SOURCES plant/step_alloc_test.cpp DEPS smc::control PkgConfig::BULLET64)
# GCC cannot see that the replaced operator new pairs with the replaced delete.
target_compile_options(plant_alloc_tests PRIVATE -Wno-mismatched-new-delete)

# Command-line behaviour: exit codes and messages of the real binary.
add_test(NAME cli.simulate_help COMMAND smc simulate --help)
set_tests_properties(cli.simulate_help PROPERTIES PASS_REGULAR_EXPRESSION "--robot")
add_test(NAME cli.simulate_pendulum
         COMMAND smc simulate --robot pendulum1 --kp 200 --vin 7.4 --duration 2 --trajectory steps
                 --hold 0.5 --amplitude 0.2 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_pendulum.csv
                 --json ${CMAKE_CURRENT_BINARY_DIR}/cli_pendulum.json)
set_tests_properties(cli.simulate_pendulum PROPERTIES PASS_REGULAR_EXPRESSION "pendulum")
add_test(NAME cli.unknown_robot COMMAND smc simulate --robot no_such_robot --out /dev/null)
set_tests_properties(cli.unknown_robot PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.unknown_robot_message COMMAND smc simulate --robot no_such_robot)
set_tests_properties(cli.unknown_robot_message PROPERTIES
  PASS_REGULAR_EXPRESSION "no_such_robot: neither a preset")
add_test(NAME cli.missing_trajectory_file
         COMMAND smc simulate --robot cool3 --trajectory /nonexistent/traj.csv)
set_tests_properties(cli.missing_trajectory_file PROPERTIES
  PASS_REGULAR_EXPRESSION "--trajectory: '/nonexistent/traj.csv' is neither")
add_test(NAME cli.missing_trajectory_exit
         COMMAND smc simulate --robot cool3 --trajectory /nonexistent/traj.csv)
set_tests_properties(cli.missing_trajectory_exit PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_kp COMMAND smc simulate --robot pendulum1 --kp 20000)
set_tests_properties(cli.bad_kp PROPERTIES WILL_FAIL TRUE)

# Closed loop.
set(_out ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME cli.closed_loop_abnftsmc
         COMMAND smc simulate --robot cool3 --controller abnftsmc --duration 3
                 --out ${_out}/cl.csv --json ${_out}/cl.json --plot ${_out}/cl.png)
set_tests_properties(cli.closed_loop_abnftsmc PROPERTIES PASS_REGULAR_EXPRESSION "abnftsmc +[0-9.]+ mrad")
add_test(NAME cli.compare COMMAND smc compare --robot planar2 --duration 2 --json ${_out}/cmp.json)
# No oracle: the converter is told the assumed 2 ms latency (lookahead 2 + 1 ms), not the
# simulated plant's 5 ms.
add_test(NAME cli.simulate_converter_ignores_the_plants_latency
         COMMAND sh -c "$<TARGET_FILE:smc> simulate --robot planar2 --controller tdc --duration 1 --latency 0.005 --quiet --out ${_out}/lat.csv --json ${_out}/lat.json && grep -c '\"converter_lookahead_s\": 0.003' ${_out}/lat.json")
set_tests_properties(cli.simulate_converter_ignores_the_plants_latency PROPERTIES PASS_REGULAR_EXPRESSION "^1")
set_tests_properties(cli.compare PROPERTIES PASS_REGULAR_EXPRESSION "kinematic.*abnftsmc")
add_test(NAME cli.unknown_controller COMMAND smc simulate --controller pid)
set_tests_properties(cli.unknown_controller PROPERTIES
  PASS_REGULAR_EXPRESSION "unknown controller 'pid'")
add_test(NAME cli.unknown_controller_exit COMMAND smc simulate --controller pid)
set_tests_properties(cli.unknown_controller_exit PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.trajectory_beyond_limits
         COMMAND smc simulate --robot cool3 --controller tdc --amplitude 3.0)
set_tests_properties(cli.trajectory_beyond_limits PROPERTIES
  PASS_REGULAR_EXPRESSION "beyond the joint limits")
add_test(NAME cli.trajectory_beyond_limits_exit
         COMMAND smc simulate --robot cool3 --controller tdc --amplitude 3.0)
set_tests_properties(cli.trajectory_beyond_limits_exit PROPERTIES WILL_FAIL TRUE)
file(WRITE ${_out}/bad_gains.yaml "schema: smc-gains/1\ncontroller: abnftsmc\ngains: {gamma2: 2.3}\n")
add_test(NAME cli.bad_gains COMMAND smc simulate --controller abnftsmc --gains ${_out}/bad_gains.yaml)
set_tests_properties(cli.bad_gains PROPERTIES PASS_REGULAR_EXPRESSION
  "bad_gains.yaml:3: gains.gamma2: abnftsmc: gamma2.0. = 2.3, expected 1 < gamma2 < 2")
add_test(NAME cli.bad_gains_exit COMMAND smc simulate --controller abnftsmc --gains ${_out}/bad_gains.yaml)
set_tests_properties(cli.bad_gains_exit PROPERTIES WILL_FAIL TRUE)

# Identification.
set(_syn ${PROJECT_SOURCE_DIR}/datasets/synthetic)
set(_xl ${PROJECT_SOURCE_DIR}/datasets/xl330-pendulum/processed)
add_test(NAME cli.identify_synthetic
         COMMAND smc identify --model stribeck --logs ${_syn}/pendulum1_kp200_multisine.csv
                 ${_syn}/pendulum1_kp200_chirp.csv ${_syn}/pendulum1_kp400_multisine.csv
                 --holdout ${_syn}/pendulum1_kp400_steps.csv --out ${_out}/identify-synthetic
                 --json ${_out}/identify-synthetic.json)
set_tests_properties(cli.identify_synthetic PROPERTIES
  PASS_REGULAR_EXPRESSION "stribeck model, train MAE [0-9]\\.[0-9] mrad")
add_test(NAME cli.identify_xl330
         COMMAND smc identify --logs ${_xl}/2026-01-15_10h28m10.json ${_xl}/2026-01-15_10h28m42.json
                 --holdout ${_xl}/2026-01-15_10h29m14.json --out ${_out}/identify-xl330)
set_tests_properties(cli.identify_xl330 PROPERTIES PASS_REGULAR_EXPRESSION "load-dependent model")
add_test(NAME cli.identify_missing_log COMMAND smc identify --logs /nonexistent/log.csv)
set_tests_properties(cli.identify_missing_log PROPERTIES
  PASS_REGULAR_EXPRESSION "/nonexistent/log.csv: cannot open file")
add_test(NAME cli.identify_missing_log_exit COMMAND smc identify --logs /nonexistent/log.csv)
set_tests_properties(cli.identify_missing_log_exit PROPERTIES WILL_FAIL TRUE)
file(WRITE ${_out}/flat.csv "# kp.pendulum: 400\n# load_mass_kg: 0.49\n# load_length_m: 0.1\n# vin_v: 7.4\nt,q_cmd.pendulum,q.pendulum\n")
foreach(k RANGE 0 99)
  math(EXPR _ms "${k} * 5")
  file(APPEND ${_out}/flat.csv "${_ms}e-3,0.1,0.1\n")
endforeach()
add_test(NAME cli.identify_no_excitation COMMAND smc identify --logs ${_out}/flat.csv)
set_tests_properties(cli.identify_no_excitation PROPERTIES PASS_REGULAR_EXPRESSION "no excitation")
add_test(NAME cli.identify_no_excitation_exit COMMAND smc identify --logs ${_out}/flat.csv)
set_tests_properties(cli.identify_no_excitation_exit PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.identify_bad_model COMMAND smc identify --logs ${_syn}/pendulum1_kp200_steps.csv --model magic)
set_tests_properties(cli.identify_bad_model PROPERTIES PASS_REGULAR_EXPRESSION "--model: unknown model 'magic'")
add_test(NAME cli.identify_cool3_shoulder
         COMMAND smc identify --robot cool3 --joint shoulder --model stribeck --segment 4
                 --logs ${_syn}/cool3_shoulder_multisine.csv ${_syn}/cool3_shoulder_steps.csv
                 --out ${_out}/identify-cool3)
set_tests_properties(cli.identify_cool3_shoulder PROPERTIES
  PASS_REGULAR_EXPRESSION "stribeck model, train MAE [0-9]+\\.[0-9] mrad")

add_test(NAME identify.whole_arm_cli
         COMMAND ${PROJECT_SOURCE_DIR}/tests/identify/whole_arm_cli.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR} ${_out}/whole-arm-cli)
set_tests_properties(identify.whole_arm_cli PROPERTIES PASS_REGULAR_EXPRESSION "whole-arm cli: ok")

# Tuning.
smc_add_test(tune_tests SOURCES tune/tuner_test.cpp tune/job_test.cpp tune/seed_claim_test.cpp
             tune/distributed_test.cpp
             DEPS smc::tune smc::identify)
smc_add_test(deploy_tests SOURCES deploy/runtime_test.cpp deploy/calibrate_test.cpp
             deploy/recorder_test.cpp DEPS smc::deploy smc::identify SERIAL)
# The real-time loops allocate nothing: malloc and operator new counted on the loop's thread.
smc_add_test(runtime_alloc_tests SOURCES deploy/runtime_alloc_test.cpp support/alloc_counter.cpp
             DEPS smc::deploy SERIAL)
target_include_directories(runtime_alloc_tests PRIVATE support)
target_compile_options(runtime_alloc_tests PRIVATE -Wno-mismatched-new-delete)
smc_add_test(dxl_tests SOURCES dxl/protocol_test.cpp dxl/serial_port_test.cpp dxl/virtual_bus_test.cpp dxl/bus_client_test.cpp
  dxl/virtual_bus_rules_test.cpp dxl/bus_link_test.cpp
  DEPS smc::dxl)
add_test(NAME cli.tune_quick COMMAND smc tune --batch ${PROJECT_SOURCE_DIR}/tune/batches/quick.yaml
                                     --out ${_out}/tune-quick --json ${_out}/tune-quick.json)
set_tests_properties(cli.tune_quick PROPERTIES PASS_REGULAR_EXPRESSION "held out \\(2 scenarios\\)")
add_test(NAME tune.resume_after_sigkill
         COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/resume_after_kill.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR}/tests/tune/resume.yaml ${_out}/tune-resume)
# On MPI (docs/tune.md, "On MPI"): only with an MPI build and mpirun found.
find_program(SMC_MPIRUN NAMES mpirun mpiexec)
if(SMC_WITH_MPI AND SMC_MPIRUN)
  add_test(NAME tune.mpi_identical_gain_files
           COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/mpi_identical.sh $<TARGET_FILE:smc>
                   ${PROJECT_SOURCE_DIR}/tests/tune/mpi.yaml ${_out}/tune-mpi-identical)
  add_test(NAME tune.mpi_identical_sequential_search
           COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/mpi_identical.sh $<TARGET_FILE:smc>
                   ${PROJECT_SOURCE_DIR}/tune/batches/quick.yaml ${_out}/tune-mpi-quick)
  add_test(NAME tune.mpi_killed_rank_resumes
           COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/mpi_killed_rank.sh $<TARGET_FILE:smc>
                   ${PROJECT_SOURCE_DIR}/tests/tune/mpi.yaml ${_out}/tune-mpi-killed)
  # Rank 0 itself (the optimiser, the checkpoint, the files) killed mid-run.
  add_test(NAME tune.mpi_killed_rank0_resumes
           COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/mpi_killed_rank.sh $<TARGET_FILE:smc>
                   ${PROJECT_SOURCE_DIR}/tests/tune/mpi.yaml ${_out}/tune-mpi-killed0 0)
  # The example Slurm script, its srun a shim over mpirun (no Slurm here).
  add_test(NAME tune.slurm_example_script
           COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/slurm_script.sh $<TARGET_FILE:smc>
                   ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests/tune/mpi.yaml
                   ${_out}/tune-slurm)
  set_tests_properties(tune.mpi_identical_gain_files tune.mpi_identical_sequential_search
                       tune.mpi_killed_rank_resumes tune.mpi_killed_rank0_resumes
                       tune.slurm_example_script PROPERTIES
                       ENVIRONMENT "MPIRUN=${SMC_MPIRUN}" RUN_SERIAL TRUE)
endif()
add_test(NAME tune.gain_file_refusals
         COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/gain_file_refusals.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR}/tune/batches/quick.yaml ${_out}/tune-refusals)
# Identification feeds tuning: the servo spread of the scenarios comes from an identification.
set_tests_properties(cli.identify_synthetic PROPERTIES FIXTURES_SETUP identification_synthetic)
file(WRITE ${_out}/batch-with-identification.yaml
"schema: smc-batch/1
jobs:
  - name: fed
    robot: pendulum1
    controller: tdc
    identification: identify-synthetic/identification.yaml
    scenarios: {train: 2, holdout: 1, seed: 3, duration_s: 2, amplitude_rad: 0.3}
    optimizer: {global: GN_CRS2_LM, global_evaluations: 4, local: LN_BOBYQA, local_evaluations: 3, seed: 2}
")
add_test(NAME cli.tune_fed_by_identification
         COMMAND sh -c "$<TARGET_FILE:smc> tune --batch ${_out}/batch-with-identification.yaml --out ${_out}/tune-fed --quiet && grep -c 'identification_hash\\|logs_hash' ${_out}/tune-fed/fed.gains.yaml")
set_tests_properties(cli.tune_fed_by_identification PROPERTIES
  FIXTURES_REQUIRED identification_synthetic PASS_REGULAR_EXPRESSION "^2")
# The cool3 shoulder's identification feeds a robot file, its tuning and the gain file check.
set_tests_properties(cli.identify_cool3_shoulder PROPERTIES FIXTURES_SETUP identification_cool3)
add_test(NAME tune.identified_chain
         COMMAND ${PROJECT_SOURCE_DIR}/tests/tune/identified_chain.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR} ${_out}/identify-cool3/identification.yaml
                 ${_out}/identified-chain)
set_tests_properties(tune.identified_chain PROPERTIES FIXTURES_REQUIRED identification_cool3
  PASS_REGULAR_EXPRESSION "identified chain: ok")
add_test(NAME cli.virtual_bus_runs COMMAND smc virtual-bus --robot cool3 --link ${_out}/vbus --duration 0.3)
set_tests_properties(cli.virtual_bus_runs PROPERTIES PASS_REGULAR_EXPRESSION "3 servos \\(IDs 1 2 3\\)")
add_test(NAME deploy.cli_against_virtual_bus
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/deploy_cli.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR}/tune/gains/cool3-abnftsmc.gains.yaml ${_out}/deploy-cli)
set_tests_properties(deploy.cli_against_virtual_bus PROPERTIES RUN_SERIAL TRUE)
add_test(NAME deploy.bus_master_and_fault
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/bus_master_cli.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR}/tune/gains/cool3-abnftsmc.gains.yaml ${_out}/bus-master)
set_tests_properties(deploy.bus_master_and_fault PROPERTIES RUN_SERIAL TRUE)
add_test(NAME cli.deploy_missing_port
         COMMAND smc deploy --gains ${PROJECT_SOURCE_DIR}/tune/gains/cool3-abnftsmc.gains.yaml
                 --port /dev/no-such-port --out ${_out}/deploy-missing)
set_tests_properties(cli.deploy_missing_port PROPERTIES
  PASS_REGULAR_EXPRESSION "/dev/no-such-port: cannot open the serial port.*nothing was moved")
# Calibration: against the virtual bus end to end, and what is refused before the bus.
add_test(NAME deploy.calibrate_against_virtual_bus
         COMMAND ${PROJECT_SOURCE_DIR}/tests/deploy/calibrate_cli.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR} ${_out}/calibrate-cli)
set_tests_properties(deploy.calibrate_against_virtual_bus PROPERTIES RUN_SERIAL TRUE)
add_test(NAME cli.calibrate_preset
         COMMAND smc calibrate --port /dev/no-such-port --robot cool3 --out ${_out}/cal.yaml --yes)
set_tests_properties(cli.calibrate_preset PROPERTIES
  PASS_REGULAR_EXPRESSION "--robot: 'cool3' is a preset: it has no file to rewrite. Copy its two files")
add_test(NAME cli.calibrate_preset_exit
         COMMAND smc calibrate --port /dev/no-such-port --robot cool3 --out ${_out}/cal.yaml --yes)
set_tests_properties(cli.calibrate_preset_exit PROPERTIES WILL_FAIL TRUE)
# A robot file of our own (planar2 with its URDF by absolute path).
file(READ ${PROJECT_SOURCE_DIR}/plant/robots/planar2.yaml _planar2)
string(REGEX REPLACE "urdf: [^\n]*" "urdf: ${PROJECT_SOURCE_DIR}/plant/robots/planar2.urdf"
       _planar2 "${_planar2}")
file(WRITE ${_out}/cal-robot.yaml "${_planar2}")
add_test(NAME cli.calibrate_out_is_a_directory
         COMMAND smc calibrate --port /dev/no-such-port --robot ${_out}/cal-robot.yaml --out ${_out} --yes)
set_tests_properties(cli.calibrate_out_is_a_directory PROPERTIES
  PASS_REGULAR_EXPRESSION "--out: .* is a directory, not a regular file")
add_test(NAME cli.calibrate_missing_port
         COMMAND smc calibrate --port /dev/no-such-port --robot ${_out}/cal-robot.yaml
                 --out ${_out}/cal-out.yaml --yes)
set_tests_properties(cli.calibrate_missing_port PROPERTIES
  PASS_REGULAR_EXPRESSION "/dev/no-such-port: cannot open the serial port")
add_test(NAME cli.record_missing_port COMMAND smc record --robot pendulum1 --port /dev/no-such-port)
set_tests_properties(cli.record_missing_port PROPERTIES
  PASS_REGULAR_EXPRESSION "/dev/no-such-port: cannot open the serial port.*nothing was moved")

smc_add_test(report_tests SOURCES report/report_test.cpp DEPS smc::report smc::tune)
# The report: every stage's section and plot, bad input refused, and (when Chromium is
# installed, as in CI) the page rendered headless with the network off.
add_test(NAME report.from_stage_outputs
         COMMAND ${PROJECT_SOURCE_DIR}/tests/report/report_cli.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR} ${_out}/report-cli)

# The catalogue of refused input (docs/refused-input.md): every case run, its message checked,
# nothing written; fewer than 40 cases fail the test.
add_test(NAME refusals.catalogue
         COMMAND ${PROJECT_SOURCE_DIR}/tests/refusals/run_catalogue.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR})

# Crash safety: SIGKILL during every command that writes files leaves the previous file or
# the complete new one.
add_test(NAME crash.sigkill_leaves_old_or_complete_files
         COMMAND ${PROJECT_SOURCE_DIR}/tests/crash/sigkill_outputs.sh $<TARGET_FILE:smc>
                 ${PROJECT_SOURCE_DIR} ${_out}/crash)
set_tests_properties(crash.sigkill_leaves_old_or_complete_files PROPERTIES RUN_SERIAL TRUE)

# docs/cli.md is the help of every command, generated (scripts/gen-cli-docs.sh): in sync.
add_test(NAME docs.cli_reference_matches_help
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/gen-cli-docs.sh --check $<TARGET_FILE:smc>
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# The Python module (docs/python.md): pytest on each part, against the command line and the
# C++ (tests/python). One ctest entry per file so that they share the two cores; pytest's exit
# code 5 (no test collected) fails the entry like any other.
if(SMC_BUILD_PYTHON)
  # The C++ example that streams a reference to the runtime: the referee of test_deploy.py.
  add_executable(stream_reference_example ${PROJECT_SOURCE_DIR}/examples/consumer/stream_reference.cpp)
  target_link_libraries(stream_reference_example PRIVATE smc::deploy smc::dxl smc::control
                                                         smc::plant smc_warnings)
  foreach(part robot plant control identify whole_arm excite tune deploy interrupt stubs)
    add_test(NAME python.${part}
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                     ${PROJECT_SOURCE_DIR}/tests/python/test_${part}.py)
    set_tests_properties(python.${part} PROPERTIES
      TIMEOUT 900
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SMC_BIN=$<TARGET_FILE:smc>;SMC_SOURCE_DIR=${PROJECT_SOURCE_DIR};SMC_STREAM_REFERENCE=$<TARGET_FILE:stream_reference_example>;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  # The example runs end to end and writes its plots.
  add_test(NAME python.example_identify_and_tune
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
                   ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/identify_and_tune.py
                   --out ${_out}/identify-and-tune)
  set_tests_properties(python.example_identify_and_tune PROPERTIES
    TIMEOUT 900 PASS_REGULAR_EXPRESSION "written: .*tuned-vs-default.png, xl330-holdout.png")
endif()
