// The late parachutes on a rendered film (issue "Diagnose"): the truth's
// stabilising parachutes need 45 m of air path to inflate where the seat
// definition assumes 20 (`ejectid render --effect late_chutes`; the case says
// nothing of it). Neither library form is that: chute_delay (a later start,
// mostly what the free thrusts can imitate on a 0-0 film) and chute_drag (a
// different drag, with a signature of its own). On this film (seed 201)
// chute_delay fits better on the likelihood ratio and the share of the
// mismatch left, both leaving a long window; it is named, and chute_drag is
// not named in its place just for having a signature of its own.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::RunEjectid;

TEST(LateChutesFilm, TheBetterFittingLaterStartIsNamedOverADifferentDrag) {
  const fs::path dir = fs::temp_directory_path() / ("ejectid_late_chutes_" + std::to_string(getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(RunEjectid("render --seed 201 --effect late_chutes --out " + (dir / "film").string()), 0);
  ASSERT_EQ(RunEjectid("identify " + (dir / "film" / "case").string() + " --out " + (dir / "run").string()), 0);
  std::ifstream in(dir / "run" / "report.json");
  const nlohmann::json d = nlohmann::json::parse(in).at("diagnosis");
  std::cout << d.at("verdict").get<std::string>() << "\n";
  std::set<std::string> named;
  double delay = 0, sigma = 0;
  for (const auto& a : d.at("effects_added")) {
    named.insert(a.at("id").get<std::string>());
    if (a.at("id") == "chute_delay") {
      delay = a.at("parameters").at(0).at("value").get<double>();
      sigma = a.at("parameters").at(0).at("sigma").get<double>();
    }
  }
  EXPECT_EQ(named, std::set<std::string>{"chute_delay"});
  // Later, and clearly so: the parachutes took hold some 0.4 s late.
  EXPECT_GT(delay, 0.1);
  EXPECT_GT(delay, 5 * sigma);
  // chute_drag was refitted and fitted worse.
  double drag_lr = -1, delay_lr = -1;
  for (const auto& c : d.at("candidates")) {
    if (c.at("id") == "chute_drag") drag_lr = c.value("likelihood_ratio", -1.0);
    if (c.at("id") == "chute_delay") delay_lr = c.value("likelihood_ratio", -1.0);
  }
  EXPECT_GT(drag_lr, 0);
  EXPECT_GT(delay_lr, drag_lr);
  fs::remove_all(dir);
}

}  // namespace
