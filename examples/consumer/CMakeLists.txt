# A project outside the tree that uses the installed toolkit:
#   cmake --install build/release --prefix /tmp/smc
#   cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH=/tmp/smc && cmake --build build/consumer
cmake_minimum_required(VERSION 3.25)
project(smc_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(smc 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE smc::control)
# A program feeding the deployment runtime a reference every period (lockstep, no hardware).
add_executable(stream_reference stream_reference.cpp)
target_link_libraries(stream_reference PRIVATE smc::deploy)
