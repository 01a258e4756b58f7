// `ejectid simulate --params fitted.json --samples N` end to end (EJECTID_BIN):
// bands.csv written with ordered percentiles for every quantity, widening
// with the covariance, and refused without one.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>

#include "model/fitted_params.h"
#include "model/seat_definition.h"
#include "model/simulator.h"
#include "run_folder/run_folder.h"

namespace {

namespace fs = std::filesystem;
using namespace ejectid;

int RunEjectid(const std::string& args) {
  const char* bin = std::getenv("EJECTID_BIN");
  const std::string cmd = std::string(bin ? bin : "ejectid") + " " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

fs::path TempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("ejectid_bands_cli_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A fitted.json at the nominal values with sigma_TI on T_I_N.
fs::path WriteFitted(const fs::path& dir, double sigma_ti) {
  model::FittedParams f;
  f.seat = "k36dm";
  f.values = model::NominalParams(model::BuiltinSeatDefinition("k36dm"), 0.0);
  f.free = {"T_I_N"};
  f.cov_names = {"T_I_N"};
  f.covariance = {{sigma_ti * sigma_ti}};
  const fs::path file = dir / "fitted.json";
  model::WriteFittedParams(f, file);
  return file;
}

// Width p95 - p05 of each quantity at t.
std::map<std::string, double> WidthsAt(const fs::path& bands, double t) {
  std::map<std::string, double> w;
  for (const run_folder::BandRow& r : run_folder::ReadBandsCsv(bands))  // checks p05 <= p50 <= p95
    if (std::abs(r.t_s - t) < 1e-9) w[r.quantity] = r.p95 - r.p05;
  return w;
}

TEST(SimulateBands, WritesOrderedBandsThatWidenWithTheCovariance) {
  const fs::path d = TempDir("widen");
  const std::string common = " --samples 20 --t-end 0.6 --dt 0.01 --out ";
  ASSERT_EQ(
      RunEjectid("simulate --params " + WriteFitted(d, 100.0).string() + common + (d / "narrow").string()),
      0);
  fs::remove(d / "fitted.json");
  ASSERT_EQ(
      RunEjectid("simulate --params " + WriteFitted(d, 400.0).string() + common + (d / "wide").string()), 0);
  const auto narrow = WidthsAt(d / "narrow" / "bands.csv", 0.5);
  const auto wide = WidthsAt(d / "wide" / "bands.csv", 0.5);
  for (const char* q : {"x_m", "z_m", "theta_deg", "nx_g", "nz_g", "fin_distance_m"}) {
    ASSERT_TRUE(narrow.count(q)) << q;
    ASSERT_TRUE(wide.count(q)) << q;
  }
  // The same draws with four times the sigma: z (mostly the catapult's
  // impulse by 0.5 s) four times as wide, to first order.
  EXPECT_GT(narrow.at("z_m"), 0);
  EXPECT_NEAR(wide.at("z_m") / narrow.at("z_m"), 4.0, 0.2);
  fs::remove_all(d);
}

TEST(SimulateBands, AnEmptyCovarianceIsBadInput) {
  const fs::path d = TempDir("empty");
  model::FittedParams f;
  f.seat = "k36dm";
  f.values = model::NominalParams(model::BuiltinSeatDefinition("k36dm"), 0.0);
  model::WriteFittedParams(f, d / "fitted.json");
  EXPECT_EQ(RunEjectid("simulate --params " + (d / "fitted.json").string() +
                       " --samples 5 --t-end 0.2 --out " + (d / "out").string()),
            2);
  fs::remove_all(d);
}

}  // namespace
