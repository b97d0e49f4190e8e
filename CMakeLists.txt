cmake_minimum_required(VERSION 3.25)
project(smc VERSION 0.1.0 DESCRIPTION "Torque-level control for position-commanded servo arms"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SMC_WERROR "Treat compiler warnings as errors" OFF)
option(SMC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SMC_SANITIZE_THREAD "Build with ThreadSanitizer (preset tsan: the parallel tuner)" OFF)
option(SMC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SMC_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(SMC_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (preset fuzz, docs/fuzzing.md)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(urdfdom REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)  # under urdfdom: the URDF's extras
# MPI (Debian: libopenmpi-dev, openmpi-bin): `mpirun -np N smc tune` (docs/tune.md, "On MPI").
find_package(MPI COMPONENTS C QUIET)
option(SMC_WITH_MPI "Build smc tune for MPI (on when MPI is found)" ${MPI_C_FOUND})
if(SMC_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "SMC_WITH_MPI is ON but MPI was not found (Debian: libopenmpi-dev)")
endif()
message(STATUS "smc tune on MPI (SMC_WITH_MPI): ${SMC_WITH_MPI}")
# The Python module (Debian: pybind11-dev, python3-dev, python3-numpy; docs/python.md). Debian's
# own python3 by default (/usr/bin/python3: the one whose python3-numpy and python3-pytest the
# install script installs), not whichever python3 comes first on PATH; -DPython_EXECUTABLE=...
# picks another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the smc module")
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module QUIET)
set(smc_python_found OFF)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(pybind11_FOUND)
    set(smc_python_found ON)
  endif()
endif()
option(SMC_BUILD_PYTHON "Build the smc Python module (on when pybind11 and Python are found)"
       ${smc_python_found})
if(SMC_BUILD_PYTHON AND NOT smc_python_found)
  message(FATAL_ERROR "SMC_BUILD_PYTHON is ON but pybind11 or Python's headers were not found "
                      "(Debian: pybind11-dev python3-dev)")
endif()
message(STATUS "smc Python module (SMC_BUILD_PYTHON): ${SMC_BUILD_PYTHON}")

# Warnings for every target of the project (not for the dependencies' headers).
add_library(smc_warnings INTERFACE)
target_compile_options(smc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                              -Wno-sign-conversion)
if(SMC_WERROR)
  target_compile_options(smc_warnings INTERFACE -Werror)
endif()
if(SMC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SMC_SANITIZE_THREAD)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# smc_add_library(NAME SOURCES... DEPS ...): one library per folder, public headers in
# NAME/include/smc/NAME, exported as smc::NAME.
function(smc_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(smc_${name} ${ARG_SOURCES})
  add_library(smc::${name} ALIAS smc_${name})
  set_target_properties(smc_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME smc_${name})
  target_include_directories(smc_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(smc_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS}
                                           $<BUILD_INTERFACE:smc_warnings>)
  install(TARGETS smc_${name} EXPORT smcTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

add_subdirectory(common)
add_subdirectory(plant)
add_subdirectory(control)
add_subdirectory(identify)
add_subdirectory(tune)
add_subdirectory(dxl)
add_subdirectory(deploy)
add_subdirectory(report)
add_subdirectory(apps)
if(SMC_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SMC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(SMC_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Installable CMake package: find_package(smc) gives smc::common, smc::plant, ...
install(EXPORT smcTargets NAMESPACE smc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smc)
configure_package_config_file(cmake/smcConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/smcConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/smcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/smcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/smcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/smc)
