// What a test engineer relies on from the command line, through the built
// executable (EJECTID_BIN): progress on a log file, --force replacing a run.

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::CaseFolder;
using ejectid::testing::ReadText;
using ejectid::testing::RunEjectid;
using ejectid::testing::WriteSmallCsv;
using ejectid::testing::ZeroZeroFlight;

std::string QuickIdentify(const fs::path& c, const std::string& extra) {
  return "identify " + c.string() + " --digitised " + (c / "rest.csv").string() +
         " --free T_I_N --no-diagnose --out " + (c / "out").string() + " " + extra;
}

// stderr is a file here, not a terminal: the stage lines still come, with
// their elapsed time, and no bar (no carriage return).
TEST(Progress, LinesAppearOnANonTerminalStderr) {
  const fs::path c = CaseFolder("progress", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  ASSERT_EQ(RunEjectid(QuickIdentify(c, ""), &err), 0) << err;
  EXPECT_NE(err.find("] identify: nominal fit: 1 film(s), "), std::string::npos) << err;
  EXPECT_NE(err.find("] identify: nominal fit done: "), std::string::npos) << err;
  EXPECT_NE(err.find("] identify: writing the run folder "), std::string::npos) << err;
  EXPECT_NE(err.find("] report: wrote "), std::string::npos) << err;
  EXPECT_EQ(err.rfind("ejectid: [", 0), 0u) << err;
  EXPECT_EQ(err.find('\r'), std::string::npos) << err;
  fs::remove_all(c);
}

TEST(Progress, QuietTurnsItOffAndGlobalFlagsFollowTheSubcommand) {
  const fs::path c = CaseFolder("quiet", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  ASSERT_EQ(RunEjectid(QuickIdentify(c, "--quiet"), &err), 0) << err;
  EXPECT_EQ(err.find("ejectid: ["), std::string::npos) << err;
  ASSERT_EQ(RunEjectid("--quiet " + QuickIdentify(c, "--force"), &err), 0) << err;
  EXPECT_EQ(err.find("ejectid: ["), std::string::npos) << err;
  EXPECT_EQ(RunEjectid(QuickIdentify(c, "--force --verbose --quiet"), &err), 0) << err;
  fs::remove_all(c);
}

}  // namespace

namespace {

// An earlier joint run left films/1 and a digitiser's frames; a single-film
// run with --force leaves none of its files, and nothing it did not write
// is touched.
TEST(Force, ReplacesTheEarlierRunAndNothingElse) {
  const fs::path c = CaseFolder("force", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  const fs::path out = c / "out";
  fs::create_directories(out / "films" / "1");
  fs::create_directories(out / "frames");
  std::ofstream(out / "films" / "1" / "residuals.csv") << "stale\n";
  std::ofstream(out / "frames" / "000010.png") << "stale";
  std::ofstream(out / "digitise_qa.txt") << "stale\n";
  std::ofstream(out / "notes.txt") << "the engineer's own\n";
  std::string err;
  ASSERT_EQ(RunEjectid(QuickIdentify(c, "--quiet"), &err), 2) << "a non-empty folder needs --force";
  ASSERT_EQ(RunEjectid(QuickIdentify(c, "--quiet --force"), &err), 0) << err;
  EXPECT_FALSE(fs::exists(out / "films")) << "a film of the earlier run";
  EXPECT_FALSE(fs::exists(out / "frames"));
  EXPECT_FALSE(fs::exists(out / "digitise_qa.txt")) << "this run read a CSV: no QA of its own";
  EXPECT_TRUE(fs::exists(out / "report.json"));
  EXPECT_EQ(ReadText(out / "notes.txt"), "the engineer's own\n");
  fs::remove_all(c);
}

TEST(Force, TheCaseFolderIsNeverTheOutput) {
  const fs::path c = CaseFolder("force_case", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "rest.csv").string() +
                           " --quiet --force --out " + c.string(), &err), 2);
  EXPECT_NE(err.find("is the case folder"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(c / "case.yaml"));
  fs::remove_all(c);
}

TEST(Force, EnvelopeDropsTheEarlierSweepsTrajectories) {
  const fs::path d = fs::temp_directory_path() / ("ejectid_cli_force_env_" + std::to_string(getpid()));
  fs::remove_all(d);
  ASSERT_EQ(RunEjectid("envelope --quiet --speeds 0,100 --banks 0 --t-end 2 --out " + d.string()), 0);
  ASSERT_TRUE(fs::exists(d / "trajectory_v100_bank0.csv"));
  ASSERT_EQ(RunEjectid("envelope --quiet --speeds 0 --banks 0 --t-end 2 --force --out " + d.string()), 0);
  EXPECT_FALSE(fs::exists(d / "trajectory_v100_bank0.csv"));
  EXPECT_TRUE(fs::exists(d / "trajectory_v0_bank0.csv"));
  fs::remove_all(d);
}

}  // namespace

