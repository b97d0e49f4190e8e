#!/usr/bin/env bash
# Installs the Debian packages smc-toolkit needs to build, test and run (Debian 12):
# compilers and libraries, gnuplot for the plots, clang and its runtime for the sanitizer builds and the fuzzers
# (scripts/fuzz.sh), Chromium for the headless check of the report (scripts/check-report.sh),
# Open MPI for `mpirun -np N smc tune` and its tests (docs/tune.md, "On MPI"), pybind11, numpy,
# pytest and matplotlib for the Python module, its tests and examples (docs/python.md).
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends \
  build-essential cmake ninja-build pkg-config git clang-format \
  libeigen3-dev libceres-dev libnlopt-cxx-dev libbullet-dev \
  libfmt-dev libyaml-cpp-dev libcli11-dev liburdfdom-dev libtinyxml-dev nlohmann-json3-dev \
  libgtest-dev libgmock-dev libbenchmark-dev gnuplot-nox \
  clang libclang-rt-14-dev chromium libopenmpi-dev openmpi-bin \
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib
