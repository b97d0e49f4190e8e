#include "smc/common/stale_scratch.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

// The PID of a process that has exited and been reaped: no process has it (until the kernel
// reuses it, which takes a wrap of the PID space).
pid_t dead_pid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

fs::path make_scratch(const fs::path& dir, const std::string& name, bool old) {
  const fs::path p = dir / name;
  fs::create_directories(p);
  std::ofstream(p / "plot.gp") << "set output 'x.png'\n";
  if (old) {
    fs::last_write_time(p, fs::file_time_type::clock::now() - std::chrono::hours(1));
  }
  return p;
}

}  // namespace

TEST(StaleScratch, OnlyOldDirectoriesOfProcessesThatAreGoneAreRemoved) {
  const fs::path dir = fs::temp_directory_path() / ("smc_stale_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string dead = std::to_string(dead_pid());
  const std::string self = std::to_string(::getpid());
  const std::string parent = std::to_string(::getppid());
  const fs::path gone = make_scratch(dir, "smc-gnuplot-" + dead + "-3", true);
  const fs::path gone_plain = make_scratch(dir, "smc-gnuplot-" + dead, true);
  const fs::path recent = make_scratch(dir, "smc-gnuplot-" + dead + "-4", false);
  const fs::path mine = make_scratch(dir, "smc-gnuplot-" + self + "-0", true);
  const fs::path alive = make_scratch(dir, "smc-gnuplot-" + parent + "-0", true);
  const fs::path other_prefix = make_scratch(dir, "smc-plot-" + dead, true);
  const fs::path not_a_pid = make_scratch(dir, "smc-gnuplot-" + dead + "x", true);
  const fs::path no_pid = make_scratch(dir, "smc-gnuplot-", true);

  // Not a real directory of this user: a symlink to one (its target untouched), a file.
  const fs::path target = make_scratch(dir, "target", true);
  const fs::path link = dir / ("smc-gnuplot-" + dead + "-7");
  fs::create_directory_symlink(target, link);
  const fs::path file = dir / ("smc-gnuplot-" + dead + "-8");
  std::ofstream(file) << "x";
  fs::last_write_time(file, fs::file_time_type::clock::now() - std::chrono::hours(1));
  // Another user's (when this test may give one away: as root).
  const fs::path theirs = make_scratch(dir, "smc-gnuplot-" + dead + "-9", true);
  const bool given_away = ::chown(theirs.c_str(), 65534, 65534) == 0;

  EXPECT_EQ(smc::remove_stale_scratch(dir, "smc-gnuplot-", std::chrono::seconds(600)),
            given_away ? 2 : 3);
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_TRUE(fs::exists(target / "plot.gp"));
  EXPECT_TRUE(fs::exists(file));
  if (given_away) {
    EXPECT_TRUE(fs::exists(theirs)) << "another user's";
  }
  EXPECT_FALSE(fs::exists(gone));
  EXPECT_FALSE(fs::exists(gone_plain));
  EXPECT_TRUE(fs::exists(recent)) << "younger than the age given";
  EXPECT_TRUE(fs::exists(mine)) << "the running process's own";
  EXPECT_TRUE(fs::exists(alive)) << "a live process's";
  EXPECT_TRUE(fs::exists(other_prefix));
  EXPECT_TRUE(fs::exists(not_a_pid));
  EXPECT_TRUE(fs::exists(no_pid));
  // A report's staging directory beside its output, by its own prefix.
  const fs::path staging = make_scratch(dir, ".report.tmp-" + dead, true);
  EXPECT_EQ(smc::remove_stale_scratch(dir, ".report.tmp-", std::chrono::seconds(600)), 1);
  EXPECT_FALSE(fs::exists(staging));
  // A directory that does not exist: nothing to do, no error.
  EXPECT_EQ(smc::remove_stale_scratch(dir / "absent", "smc-gnuplot-", std::chrono::seconds(0)), 0);
  fs::remove_all(dir);
}
