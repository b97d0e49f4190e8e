// The output guard (common/io_guard.h) and the bounded input reader (atomic_file.h read_file),
// on real files, links, FIFOs and devices.
#include "smc/common/io_guard.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "smc/common/atomic_file.h"
#include "smc/common/error.h"

namespace smc {
namespace {

namespace fs = std::filesystem;

OutputPath file(std::string what, std::string path, std::string may_replace = "") {
  return {std::move(what), std::move(path), OutputPath::Kind::kFile, std::move(may_replace), {}};
}
OutputPath directory(std::string what, std::string path, std::vector<std::string> writes = {}) {
  return {std::move(what), std::move(path), OutputPath::Kind::kDirectory, "", std::move(writes)};
}

class IoGuard : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("smc_io_guard_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    input_ = (dir_ / "in.csv").string();
    std::ofstream(input_) << "t,q\n0,0\n";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string at(const std::string& name) const { return (dir_ / name).string(); }
  // The message check_io throws, or "" when it accepts.
  static std::string refusal(const std::vector<InputPath>& in, const std::vector<OutputPath>& out) {
    try {
      check_io(in, out);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
  std::string input_;
};

TEST_F(IoGuard, AnOutputThatIsAnInputIsRefusedWhateverItsSpelling) {
  const std::vector<InputPath> in = {{"--logs", input_}};
  EXPECT_NE(
      refusal(in, {file("--json", input_)}).find("--json: " + input_ + " is also the input --logs"),
      std::string::npos);
  // Another spelling of the same path.
  const std::string spelled = (dir_ / "." / "sub" / ".." / "in.csv").string();
  fs::create_directories(dir_ / "sub");
  EXPECT_NE(refusal(in, {file("--json", spelled)}).find("is also the input --logs"),
            std::string::npos);
  // A hard link and a symlink to it.
  fs::create_hard_link(input_, at("hard.csv"));
  fs::create_symlink(input_, at("soft.csv"));
  EXPECT_NE(refusal(in, {file("--out", at("hard.csv"))}).find("is also the input"),
            std::string::npos);
  EXPECT_NE(refusal(in, {file("--out", at("soft.csv"))}).find("is also the input"),
            std::string::npos);
  // Unless the command edits that input on purpose.
  EXPECT_EQ(refusal({{"--robot", input_}}, {file("--out", input_, "--robot")}), "");
  // Another file is fine.
  EXPECT_EQ(refusal(in, {file("--json", at("summary.json"))}), "");
}

TEST_F(IoGuard, TwoOutputsOnOneFileAreRefused) {
  EXPECT_NE(refusal({}, {file("--out", at("x.csv")), file("--json", at("./x.csv"))})
                .find("--json: " + at("./x.csv") + " is also the output --out"),
            std::string::npos);
  EXPECT_EQ(refusal({}, {file("--out", at("x.csv")), file("--json", at("x.json"))}), "");
}

TEST_F(IoGuard, OutputsThatAreNotRegularFilesAreRefused) {
  EXPECT_NE(refusal({}, {file("--out", "/dev/null")}).find("/dev/null is a character device"),
            std::string::npos);
  ASSERT_EQ(::mkfifo(at("fifo").c_str(), 0600), 0);
  EXPECT_NE(refusal({}, {file("--out", at("fifo"))}).find("is a FIFO"), std::string::npos);
  EXPECT_NE(refusal({}, {file("--json", dir_.string())}).find("is a directory"), std::string::npos);
  fs::create_symlink(at("nowhere"), at("dangling"));
  EXPECT_NE(refusal({}, {file("--out", at("dangling"))}).find("does not resolve"),
            std::string::npos);
  fs::create_symlink("/dev/null", at("to-null"));
  EXPECT_NE(refusal({}, {file("--out", at("to-null"))}).find("a character device"),
            std::string::npos);
  // A directory output that is a file.
  EXPECT_NE(refusal({}, {directory("--out", input_)}).find("is a regular file, not a directory"),
            std::string::npos);
  // write_file_atomic refuses them too, and the device is still a device.
  EXPECT_THROW(write_file_atomic(at("fifo"), "x"), std::runtime_error);
  struct stat st {};
  ASSERT_EQ(::lstat(at("fifo").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST_F(IoGuard, FilesInADirectoryOutputUnderTheNamesItWritesAreRefused) {
  const std::string out = at("od");
  fs::create_directories(out);
  const std::vector<OutputPath> cmd = {directory("--out-dir", out, {"*.csv", "*.png"}),
                                       file("--json", at("od/smc.csv"))};
  EXPECT_NE(refusal({}, cmd).find("--json: " + at("od/smc.csv") + " is where --out-dir writes"),
            std::string::npos);
  // An input there under such a name, even when the directory does not exist yet.
  std::ofstream(at("od/traj.csv")) << "t,q_cmd.j\n0,0\n";
  EXPECT_NE(refusal({{"--trajectory", at("od/traj.csv")}}, {directory("--out-dir", out, {"*.csv"})})
                .find("--trajectory: " + at("od/traj.csv") + " lies in the output directory"),
            std::string::npos);
  // Other names, and files beside the directory, are fine.
  EXPECT_EQ(refusal({{"--trajectory", at("od/traj.txt")}},
                    {directory("--out-dir", out, {"*.csv"}), file("--json", at("od.json"))}),
            "");
  EXPECT_NE(refusal({}, {directory("--out", at("new"), {"identification.yaml"}),
                         file("--json", at("new/identification.yaml"))})
                .find("is where --out writes"),
            std::string::npos);
}

// What a directory output already holds under a name it writes must be replaceable as a file
// output is: a FIFO there, or a symlink to a device, is refused before the run (it was found
// only when the file was written, after the work: the arm had moved).
TEST_F(IoGuard, AFifoOrADeviceLinkUnderANameADirectoryOutputWritesIsRefused) {
  const std::string out = at("t3");
  fs::create_directories(out);
  ASSERT_EQ(::mkfifo(at("t3/quick.gains.yaml").c_str(), 0600), 0);
  EXPECT_NE(refusal({}, {directory("--out", out, {"*.gains.yaml"})})
                .find("--out: " + out + " writes *.gains.yaml there: " + at("t3/quick.gains.yaml") +
                      " is a FIFO, not a regular file"),
            std::string::npos);
  const std::string d6 = at("d6");
  fs::create_directories(d6);
  fs::create_symlink("/dev/null", at("d6/deploy.csv"));
  EXPECT_NE(refusal({}, {directory("--out", d6, {"deploy.csv"})}).find("a symlink to /dev/null"),
            std::string::npos);
  // Names it does not write are none of its business; a regular file there is replaced.
  EXPECT_EQ(refusal({}, {directory("--out", out, {"*.csv"})}), "");
  std::ofstream(at("d6/other.gains.yaml")) << "x\n";
  EXPECT_EQ(refusal({}, {directory("--out", d6, {"*.gains.yaml"})}), "");
}

TEST_F(IoGuard, ASymlinkToARegularFileIsWrittenThrough) {
  const std::string target = at("gains.yaml"), link = at("current.yaml");
  std::ofstream(target) << "old\n";
  fs::create_symlink(target, link);
  EXPECT_EQ(refusal({}, {file("file", link)}), "");
  write_file_atomic(link, "new\n");
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(read_file(target), "new\n");
  EXPECT_EQ(read_file(link), "new\n");
}

TEST_F(IoGuard, AnUnwritableOutputDirectoryIsRefusedBeforeTheRun) {
  if (::geteuid() == 0) GTEST_SKIP() << "root may write anywhere";
  fs::create_directories(dir_ / "locked");
  fs::permissions(dir_ / "locked", fs::perms::owner_read | fs::perms::owner_exec);
  const std::string why = refusal({}, {file("--out", at("locked/sub/run.csv"))});
  fs::permissions(dir_ / "locked", fs::perms::owner_all);
  EXPECT_NE(why.find("cannot be written: directory " + at("locked")), std::string::npos) << why;
  // Under a regular file: cannot be created.
  EXPECT_NE(refusal({}, {file("--out", input_ + "/run.csv")}).find("cannot be created"),
            std::string::npos);
}

TEST_F(IoGuard, TheSameInputTwiceIsRefusedByCheckDistinctInputs) {
  fs::create_hard_link(input_, at("again.csv"));
  try {
    check_distinct_inputs({{"--logs", input_}, {"--holdout", at("again.csv")}});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--holdout: " + at("again.csv") + " is the same file as"),
              std::string::npos);
  }
  EXPECT_NO_THROW(check_distinct_inputs({{"--logs", input_}, {"--logs", "missing.csv"}}));
}

TEST_F(IoGuard, ReadFileBoundsWhatItReads) {
  EXPECT_THROW(read_file("/dev/zero"), InputError);
  try {
    read_file("/dev/zero");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a device"), std::string::npos);
  }
  EXPECT_THROW(read_file(dir_.string()), InputError);
  // A regular file over the limit is refused by its size, a pipe by what it delivers.
  EXPECT_EQ(read_file(input_, 8), "t,q\n0,0\n");
  EXPECT_THROW(read_file(input_, 7), InputError);
  ASSERT_EQ(::mkfifo(at("pipe").c_str(), 0600), 0);
  const pid_t child = ::fork();
  if (child == 0) {
    std::ofstream(at("pipe")) << std::string(1000, 'x');
    ::_exit(0);
  }
  EXPECT_THROW(read_file(at("pipe"), 100), InputError);
  int status = 0;
  ::waitpid(child, &status, 0);
}

}  // namespace
}  // namespace smc
