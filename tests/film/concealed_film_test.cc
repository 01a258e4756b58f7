// Concealed effects on rendered films (issue "Diagnose") where the film's
// noise decides what the digitised suite cannot show.
//
// The late parachutes: the truth's
// stabilising parachutes need 45 m of air path to inflate where the seat
// definition assumes 20 (`ejectid render --effect late_chutes`; the case says
// nothing of it). No library form is that: chute_spread (the fill curve
// averaged over a further air path: a different curve of the same story),
// chute_delay (a later start, mostly what the free thrusts can imitate on a
// 0-0 film) and chute_drag (a different drag, with a signature of its own).
// On this film (seed 201) chute_spread fits best on the likelihood ratio and
// the share of the mismatch left; it is named alone, and what it leaves (134
// samples at 1.5 times the noise) is not taken for a second effect.
//
// Rail friction against a bench test of the catapult: on film the friction
// is a weaker catapult (the film fixes T_I x (1 - friction) a thousand times
// more closely than a 1 % bench test fixes T_I, so 0.05 % of the friction's
// signature is its own, under the numerical floor), but a third of that is
// in the prior's row: with `--prior T_I_N=27000+-270` (the true catapult) the
// fit sits 4 sd below the prior and the friction is named.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::RunEjectid;

TEST(LateChutesFilm, TheBestFittingSpreadFillIsNamedAlone) {
  const fs::path dir = fs::temp_directory_path() / ("ejectid_late_chutes_" + std::to_string(getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(RunEjectid("render --seed 201 --effect late_chutes --out " + (dir / "film").string()), 0);
  ASSERT_EQ(RunEjectid("identify " + (dir / "film" / "case").string() + " --out " + (dir / "run").string()),
            0);
  std::ifstream in(dir / "run" / "report.json");
  const nlohmann::json d = nlohmann::json::parse(in).at("diagnosis");
  std::cout << d.at("verdict").get<std::string>() << "\n";
  std::set<std::string> named;
  double spread = 0, sigma = 0;
  for (const auto& a : d.at("effects_added")) {
    named.insert(a.at("id").get<std::string>());
    if (a.at("id") == "chute_spread") {
      spread = a.at("parameters").at(0).at("value").get<double>();
      sigma = a.at("parameters").at(0).at("sigma").get<double>();
    }
  }
  EXPECT_EQ(named, std::set<std::string>{"chute_spread"});
  // More gradual, and clearly so: the truth's fill takes 25 m more of air
  // path; the box average of the nominal curve that is closest to it spreads
  // it over some 20 m.
  EXPECT_GT(spread, 10.0);
  EXPECT_LT(spread, 40.0);
  EXPECT_GT(spread, 5 * sigma);
  // chute_drag and chute_delay were refitted and fitted worse.
  double drag_lr = -1, delay_lr = -1, spread_lr = -1;
  for (const auto& c : d.at("candidates")) {
    if (c.at("id") == "chute_drag") drag_lr = c.value("likelihood_ratio", -1.0);
    if (c.at("id") == "chute_delay") delay_lr = c.value("likelihood_ratio", -1.0);
    if (c.at("id") == "chute_spread") spread_lr = c.value("likelihood_ratio", -1.0);
  }
  EXPECT_GT(drag_lr, 0);
  EXPECT_GT(delay_lr, 0);
  EXPECT_GT(spread_lr, drag_lr);
  EXPECT_GT(spread_lr, delay_lr);
  fs::remove_all(dir);
}

// report.json's diagnosis of `ejectid identify CASE --out DIR EXTRA`.
nlohmann::json Diagnosis(const fs::path& case_dir, const fs::path& out, const std::string& extra) {
  EXPECT_EQ(RunEjectid("identify " + case_dir.string() + " --out " + out.string() + " " + extra), 0);
  std::ifstream in(out / "report.json");
  return nlohmann::json::parse(in).at("diagnosis");
}

std::set<std::string> Named(const nlohmann::json& d) {
  std::set<std::string> named;
  for (const auto& a : d.at("effects_added")) named.insert(a.at("id").get<std::string>());
  return named;
}

TEST(RailFrictionFilm, NamedAgainstABenchTestOfTheCatapultAndNotWithout) {
  const fs::path dir = fs::temp_directory_path() / ("ejectid_rail_friction_" + std::to_string(getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(RunEjectid("render --seed 201 --effect rail_friction --out " + (dir / "film").string()), 0);
  const fs::path case_dir = dir / "film" / "case";
  // Without the prior the film cannot tell it from a weaker catapult.
  const nlohmann::json without = Diagnosis(case_dir, dir / "without", "");
  EXPECT_TRUE(Named(without).empty()) << without.at("verdict");
  // With the bench test (and the record the first run digitised) it is
  // named, near the truth's 1200 N (4.4 % of 27000).
  const nlohmann::json with =
      Diagnosis(case_dir, dir / "with",
                "--digitised " + (dir / "without" / "digitised.csv").string() + " --prior T_I_N=27000+-270");
  std::cout << with.at("verdict").get<std::string>() << "\n";
  ASSERT_EQ(Named(with), std::set<std::string>{"rail_friction"});
  const nlohmann::json& a = with.at("effects_added").at(0);
  EXPECT_FALSE(a.value("prior_evidence", "").empty());
  const double share = a.at("parameters").at(0).at("value").get<double>();
  const double sigma = a.at("parameters").at(0).at("sigma").get<double>();
  std::cout << "friction " << share << " +- " << sigma << " of the catapult force (truth " << 1200.0 / 27000
            << ")\n";
  EXPECT_GT(share, 3 * sigma);
  EXPECT_NEAR(share, 1200.0 / 27000, 3 * sigma);
  fs::remove_all(dir);
}

}  // namespace
