// `ejectid identify ... --also CASE_DIR` through the built executable
// (EJECTID_BIN): bad --also input refused with exit 2 and a message naming
// it, before anything is written.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace ejectid::testing {
namespace {

namespace fs = std::filesystem;

TEST(IdentifyAlso, BadDirectoryExitsTwoNamingIt) {
  const fs::path c = CaseFolder("also_bad", ZeroZeroFlight());
  WriteSmallCsv(c / "ok.csv");
  const fs::path out = c / "out";
  const std::string missing = (c / "no_such_case").string();
  std::string err;
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "ok.csv").string() + " --also " +
                           missing + " --out " + out.string(),
                       &err),
            2);
  EXPECT_NE(err.find(missing), std::string::npos) << err;
  EXPECT_NE(err.find("--also"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), err.size() - 1) << "one line: " << err;
  EXPECT_FALSE(fs::exists(out)) << "nothing written before the --also cases are checked";
  // The second of two, after a good one; and a folder without case.yaml.
  const fs::path empty = c / "empty";
  fs::create_directories(empty);
  for (const std::string& bad : {missing, empty.string()}) {
    EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "ok.csv").string() + " --also " +
                             c.string() + " --also " + bad + " --out " + out.string(),
                         &err),
              2);
    EXPECT_NE(err.find(bad), std::string::npos) << err;
  }
  EXPECT_FALSE(fs::exists(out / "report.json"));
  fs::remove_all(c);
}

TEST(IdentifyAlso, UnknownWindOrMismatchedCsvCountExitsTwo) {
  const fs::path c = CaseFolder("also_wind", ZeroZeroFlight());
  WriteSmallCsv(c / "ok.csv");
  const fs::path other = CaseFolder("also_wind_other", ZeroZeroFlight(/*wind=*/"null"));
  const fs::path out = c / "out";
  std::string err;
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "ok.csv").string() + " --also " +
                           other.string() + " --out " + out.string(),
                       &err),
            2);
  EXPECT_NE(err.find((other / "case.yaml").string()), std::string::npos) << err;
  EXPECT_NE(err.find("flight.wind_mps"), std::string::npos) << err;
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "ok.csv").string() + " --also " +
                           c.string() + " --also " + c.string() + " --also-digitised " +
                           (c / "ok.csv").string() + " --out " + out.string(),
                       &err),
            2);
  EXPECT_NE(err.find("--also-digitised"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out / "report.json"));
  fs::remove_all(c);
  fs::remove_all(other);
}

}  // namespace
}  // namespace ejectid::testing
