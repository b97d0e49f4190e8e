// Scratch directories a killed run left behind. A command killed by a signal it does not handle
// (SIGKILL, an unhandled SIGINT) cannot remove its scratch directories (the plots' gnuplot
// scripts in the temporary directory, a report's staging directory beside its output); the next
// run removes them instead.
#pragma once

#include <chrono>
#include <filesystem>
#include <string>

namespace smc {

// Removes every entry of `dir` named `prefix` + PID, optionally followed by '-' and anything
// (the names our scratch directories take: "smc-gnuplot-" + PID + "-" + counter), whose process
// no longer exists and that was last modified at least `min_age` ago (a process of another PID
// namespace sharing the directory, which this one cannot see, is not that old: scratch
// directories live for the seconds a plot or a report takes). Only real directories (not
// symlinks) owned by this user are touched; the running process's own are kept. Best effort:
// entries that cannot be read or removed are left. Returns how many were removed.
int remove_stale_scratch(const std::filesystem::path& dir, const std::string& prefix,
                         std::chrono::seconds min_age);

}  // namespace smc
