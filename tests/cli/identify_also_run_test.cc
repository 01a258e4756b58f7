// A joint fit through the executable: two cases at different flight
// conditions, their digitised CSVs made from `ejectid simulate` with
// Gaussian noise (the second with a known film time offset), fitted with
// `identify A --also B --also-digitised B.csv`. The run folder holds both
// films, the HTML report builds, and fitted.json drives `simulate --params`.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <vector>

#include "tests/cli/cli_test_util.h"

namespace ejectid::testing {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

// `simulate --case` of the case, sampled every 2 ms, as a digitised CSV with
// x, z 5 mm and pitch 0.3 deg of noise; film time = model time - offset.
void DigitisedFromSimulation(const fs::path& case_dir, double offset_s, unsigned seed, const fs::path& csv) {
  const fs::path sim = case_dir / "sim";
  ASSERT_EQ(
      RunEjectid("simulate --case " + case_dir.string() + " --t-end 1.5 --dt 0.002 --out " + sim.string()),
      0);
  std::ifstream in(sim / "trajectory.csv");
  std::string line;
  std::getline(in, line);
  std::map<std::string, int> col;
  const auto header = Split(line);
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = static_cast<int>(i);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  std::ofstream out(csv);
  out << "# ejectid-digitised/1\nt_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,"
         "status\n";
  int rows = 0;
  while (std::getline(in, line)) {
    const auto f = Split(line);
    out << std::setprecision(10) << std::stod(f[col["t_s"]]) - offset_s << ","
        << std::stod(f[col["x_m"]]) + 0.005 * n01(rng) << "," << std::stod(f[col["z_m"]]) + 0.005 * n01(rng)
        << "," << std::stod(f[col["theta_deg"]]) + 0.3 * n01(rng) << ",0.005,0.005,0.3,ok\n";
    ++rows;
  }
  ASSERT_GT(rows, 700);
}

TEST(IdentifyAlsoRun, JointRunFolderHoldsEveryFilm) {
  const fs::path a = CaseFolder("joint_a", ZeroZeroFlight());
  const fs::path b =
      CaseFolder("joint_b",
                 "{speed_mps: 100.0, alpha_deg: 10.0, pitch_deg: 10.0, bank_deg: 0.0, altitude_m: 200.0, "
                 "wind_mps: 3.0}");
  DigitisedFromSimulation(a, 0.0, 1, a / "run.csv");
  DigitisedFromSimulation(b, 0.004, 2, b / "run.csv");
  const fs::path out = a / "out";
  std::string err;
  ASSERT_EQ(RunEjectid("identify " + a.string() + " --digitised " + (a / "run.csv").string() + " --also " +
                           b.string() + " --also-digitised " + (b / "run.csv").string() +
                           " --free T_I_N,t_I_s,T_II_0_N,T_II_1_N,T_II_2_N,T_II_3_N,T_II_4_N,C_D,"
                           "CA_scale,film_x_offset_m,film_z_offset_m,film_theta_bias_deg,"
                           "film_time_offset_s[1] --no-diagnose --out " +
                           out.string(),
                       &err),
            0)
      << err;
  std::ifstream in(out / "report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  ASSERT_EQ(r["films"].size(), 2u);
  EXPECT_EQ(r["films"][1]["case"], "joint_b");
  EXPECT_EQ(r["films"][1]["digitised"], (b / "run.csv").string());
  EXPECT_EQ(r["films"][1]["flight"]["speed_mps"], 100.0);
  std::map<std::string, nlohmann::json> params;
  for (const auto& p : r["fit"]["parameters"]) params[p["name"].get<std::string>()] = p;
  for (const char* name : {"film_x_offset_m[0]", "film_x_offset_m[1]", "film_time_offset_s[1]"})
    EXPECT_EQ(params.count(name), 1u) << name;
  EXPECT_EQ(params.count("film_time_offset_s[0]"), 0u);  // only film 1's was freed
  const auto& dt = params["film_time_offset_s[1]"];
  EXPECT_LE(std::abs(dt["value"].get<double>() - 0.004), 3 * dt["sigma"].get<double>()) << dt;
  EXPECT_EQ(dt["film_case"], "joint_b");
  EXPECT_TRUE(fs::exists(out / "report.html"));
  EXPECT_TRUE(fs::exists(out / "films" / "1" / "residuals.csv"));
  EXPECT_TRUE(fs::exists(out / "films" / "1" / "trajectory_final.csv"));
  // The identified seat runs forward at the second case's condition.
  EXPECT_EQ(RunEjectid("simulate --params " + (out / "fitted.json").string() + " --case " + b.string() +
                       " --t-end 1 --out " + (b / "forward").string()),
            0);
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
}  // namespace ejectid::testing
