// Recovery on a rendered film (issue "Identify"): a seat whose catapult is
// 4 % weaker, whose rocket is 5 % stronger over its whole profile and whose
// pitch damping C_D is 10 % higher than the seat definition says is filmed
// (`ejectid render --seat`), the case then declares the nominal seat
// (k36dm), and `ejectid identify` digitises the film and fits it from the
// nominal values. Asserts the limits: T_I within 2 %, the T_II
// impulse within 3 %, every free parameter within 2.5 sigma of the truth,
// and C_D within 15 % when the fit determines it: on a 0-0 film it does
// not, on a tumbling seat's it does (below).

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::ReadText;
using ejectid::testing::RunEjectid;

// The off-nominal seat the film is rendered with.
const std::map<std::string, double> kTruth = {{"T_I_N", 25920},
                                              {"T_II_0_N", 31500},
                                              {"T_II_1_N", 34650},
                                              {"T_II_2_N", 25200},
                                              {"T_II_3_N", 6300},
                                              {"T_II_4_N", 2100},
                                              {"C_D", 2.2},
                                              {"t_I_s", 0.15},
                                              {"CA_scale", 1.0},
                                              {"film_x_offset_m", 0.0},
                                              {"film_z_offset_m", 0.0},
                                              {"film_theta_bias_deg", 0.0}};

// T_II impulse of the profile (trapezoid over the knots; T_II_5 = 0 and the
// burn time as declared), N s.
double Thrust2Impulse(const std::map<std::string, double>& v, double burn_s) {
  const std::array<double, 6> knots = {0.0, 0.05, 0.15, 0.35, 0.65, 1.0};
  std::array<double, 6> f{};
  for (int k = 0; k < 5; ++k) f[k] = v.at("T_II_" + std::to_string(k) + "_N");
  double j = 0;
  for (int k = 0; k + 1 < 6; ++k) j += 0.5 * (f[k] + f[k + 1]) * (knots[k + 1] - knots[k]) * burn_s;
  return j;
}

struct Recovered {
  std::map<std::string, double> value, sigma;
  std::map<std::string, bool> determined;
};

// Renders the off-nominal seat (kTruth put into k36dm.yaml, and
// `declared_lines` added after its C_D), declares the nominal seat with the
// same `declared_lines` (what the range knows), and fits the film with
// `ejectid identify --no-diagnose`. Checks the limits every film must meet:
// T_I within 2 %, the T_II impulse within 3 %, every free parameter within
// 2.5 sigma of the truth.
Recovered RecoverFromFilm(const std::string& label, const std::string& declared_lines) {
  Recovered out;
  const fs::path dir =
      fs::temp_directory_path() / ("ejectid_film_recovery_" + label + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string nominal = ReadText(fs::path(EJECTID_SOURCE_DIR) / "model" / "seats" / "k36dm.yaml");
  const std::regex after_cd("(\\n  C_D: [^\\n]*)");
  EXPECT_TRUE(std::regex_search(nominal, after_cd));
  // The seat definition with the true values put in.
  std::string seat = nominal;
  for (const auto& [name, value] : kTruth) {
    if (name.rfind("film_", 0) == 0 || name == "t_I_s" || name == "CA_scale") continue;
    const std::regex re("(\\n  " + name + ": \\{value:) [-0-9.e+]+");
    EXPECT_TRUE(std::regex_search(seat, re)) << name;
    seat = std::regex_replace(seat, re, "$1 " + std::to_string(value));
  }
  seat = std::regex_replace(seat, after_cd, "$1" + declared_lines);
  std::ofstream(dir / "true_seat.yaml") << seat;
  if (RunEjectid("render --seed 7 --seat " + (dir / "true_seat.yaml").string() + " --out " +
                 (dir / "film").string()) != 0) {
    ADD_FAILURE() << label << ": ejectid render failed";
    return out;
  }
  // The case declares the nominal seat: the fit must find the difference.
  std::ofstream(dir / "film" / "case" / "seat.yaml")
      << std::regex_replace(nominal, after_cd, "$1" + declared_lines);
  if (RunEjectid("identify " + (dir / "film" / "case").string() + " --no-diagnose --out " +
                 (dir / "run").string()) != 0) {
    ADD_FAILURE() << label << ": ejectid identify failed";
    return out;
  }
  const nlohmann::json report = nlohmann::json::parse(ReadText(dir / "run" / "report.json"));
  for (const auto& p : report.at("fit").at("parameters")) {
    out.value[p.at("name")] = p.at("value").get<double>();
    out.sigma[p.at("name")] = p.at("sigma").get<double>();
    out.determined[p.at("name")] = p.at("determined").get<bool>();
  }
  EXPECT_EQ(out.value.size(), kTruth.size());
  const double burn = 0.4;  // t_II_s of k36dm.yaml, not free (the ratio does not depend on it)
  const double j_true = Thrust2Impulse(kTruth, burn), j_fit = Thrust2Impulse(out.value, burn);
  std::cout << label << ": T_I " << out.value["T_I_N"] << " +- " << out.sigma["T_I_N"]
            << " N (truth 25920); T_II impulse " << j_fit << " N s (truth " << j_true << "); C_D "
            << out.value["C_D"] << " +- " << out.sigma["C_D"] << " (truth 2.2, "
            << (out.determined["C_D"] ? "determined" : "flagged undetermined") << ")\n";
  EXPECT_NEAR(out.value["T_I_N"], 25920, 0.02 * 25920);
  EXPECT_NEAR(j_fit, j_true, 0.03 * j_true);
  for (const auto& [name, truth] : kTruth) {
    const double z = (out.value[name] - truth) / out.sigma[name];
    std::cout << "  " << name << " " << out.value[name] << " +- " << out.sigma[name] << " (truth " << truth
              << ", z " << z << ")\n";
    EXPECT_LE(std::abs(z), 2.5) << name;
  }
  fs::remove_all(dir);
  return out;
}

TEST(FilmRecovery, OffNominalSeatRecoveredFromItsRenderedFilm) {
  const Recovered r = RecoverFromFilm("zero-zero", "");
  // C_D within 15 % only where the film determines it. A 0-0 film barely
  // sees the pitch damping: the fit flags C_D undetermined with a sigma of
  // ~0.47 (21 %), and its error was +13 %, +17 % and +14 % on three
  // digitiser versions (20 of 30 digitised records within 15 %:
  // damping_study), so the limit would be luck; the 2.5 sigma check holds
  // for it as for every parameter (README, docs/accuracy/identify.md).
  ASSERT_TRUE(r.determined.count("C_D"));
  if (r.determined.at("C_D")) {
    EXPECT_NEAR(r.value.at("C_D"), 2.2, 0.15 * 2.2);
  } else {
    std::cout << "C_D flagged undetermined: its 15 % limit is not asserted\n";
    EXPECT_GT(r.sigma.at("C_D"), 0.1 * 2.2);  // and its sigma says so
  }
}

// Where the film does see the damping: the rocket's line of action passes
// 30 mm aft of the centre of mass (a seat-manikin combination weighed
// before the test, so declared in both seat definitions), the seat tumbles
// at up to 6.4 rad/s instead of 3.9 and the damping moment, in Q^2, is
// 2.7 times larger. C_D must then be determined and within 15 %.
TEST(FilmRecovery, TumblingSeatGivesTheDampingWithin15Percent) {
  const Recovered r = RecoverFromFilm(
      "tumbling",
      "\n  eff_T2_offset_m: {value: -0.03, source: \"weighed: the rocket 30 mm aft of the centre of mass\"}");
  ASSERT_TRUE(r.determined.count("C_D"));
  EXPECT_TRUE(r.determined.at("C_D"));
  EXPECT_NEAR(r.value.at("C_D"), 2.2, 0.15 * 2.2);
  EXPECT_LT(r.sigma.at("C_D"), 0.075 * 2.2);  // 15 % is then at least two sigma
}

}  // namespace
