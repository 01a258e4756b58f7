// End-to-end checks of the forward-simulation commands through the built
// executable (EJECTID_BIN): outputs written, bad input refused with exit 2.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

int RunEjectid(const std::string& args) {
  const char* bin = std::getenv("EJECTID_BIN");
  const std::string cmd = std::string(bin ? bin : "ejectid") + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ejectid_cli_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

int CountLines(const fs::path& f) {
  std::ifstream in(f);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST(Simulate, WritesTrajectoryAndEvents) {
  const fs::path d = TempDir("sim");
  ASSERT_EQ(RunEjectid("simulate --t-end 1 --out " + d.string()), 0);
  EXPECT_EQ(CountLines(d / "trajectory.csv"), 1002);  // header + 0..1 s every 1 ms
  EXPECT_GE(CountLines(d / "events.csv"), 6);
  // A second run into the same folder needs --force.
  EXPECT_EQ(RunEjectid("simulate --t-end 1 --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("simulate --t-end 1 --force --out " + d.string()), 0);
  fs::remove_all(d);
}

TEST(Simulate, BadInputExitsTwo) {
  const fs::path d = TempDir("simbad");
  EXPECT_EQ(RunEjectid("simulate --t-end -1 --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("simulate --samples 10 --out " + d.string()), 2);  // needs --params
  EXPECT_EQ(RunEjectid("simulate --params /nonexistent/fitted.json --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("simulate --seat /nonexistent/seat.yaml --out " + d.string()), 2);
  fs::remove_all(d);
}

TEST(Envelope, SweepsConditionsIntoCsvAndHtml) {
  const fs::path d = TempDir("env");
  ASSERT_EQ(RunEjectid("envelope --speeds 0,200 --banks 0,90 --t-end 6 --out " + d.string()), 0);
  EXPECT_EQ(CountLines(d / "envelope.csv"), 5);
  EXPECT_TRUE(fs::exists(d / "envelope.html"));
  fs::remove_all(d);
}

TEST(Envelope, BadListsExitTwo) {
  const fs::path d = TempDir("envbad");
  EXPECT_EQ(RunEjectid("envelope --speeds 0,fast --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("envelope --banks 500 --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("envelope --speeds 0 --t-end 0 --out " + d.string()), 2);
  fs::remove_all(d);
}

}  // namespace
