smc_add_library(common
  SOURCES src/error.cpp src/atomic_file.cpp src/csv.cpp src/hash.cpp src/io_guard.cpp
          src/stale_scratch.cpp
  PUBLIC_DEPS fmt::fmt)
