// Forwarding header, temporary: the plots live in the report library (smc/report/plot.h).
// Only apps/smc/identify_command.cpp still includes this (it is being changed on the
// identify-refactor branch); delete this file once it includes smc/report/plot.h.
#pragma once

#include "smc/report/plot.h"

namespace smc::app {
using report::have_gnuplot;
using report::run_gnuplot;
}  // namespace smc::app
