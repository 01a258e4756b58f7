// The digitiser on the demo's own kind of film, end to end through
// build/ejectid: `render --effect headrest_charge` (the camera widened to
// keep the whole climb in view, so the seat's targets are ~2.4 px in radius
// and ~10 px apart once the seat is face down), then `digitise`, against the
// render's truth. A seed other than the demo's, so that the film is not the
// one the tracker was looked at on.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "digitised/digitised_csv.h"
#include "tests/cli/cli_test_util.h"
#include "tests/film/film_score.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::RunEjectid;

struct TruePose {
  double x, z, theta;
};

// truth/trajectory.csv: frame,t_s,x_m,z_m,theta_deg, one row per film frame.
std::map<int, TruePose> ReadTruth(const fs::path& file) {
  std::map<int, TruePose> out;
  for (const auto& r : ejectid::testing::ReadCsvRows(file))
    out[std::stoi(r.at(0))] = {std::stod(r.at(2)), std::stod(r.at(3)), std::stod(r.at(4))};
  return out;
}

class DemoFilm : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("ejectid_demo_film_" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    ASSERT_EQ(RunEjectid("render --effect headrest_charge --seed 3 --out " + (*dir_ / "film").string()), 0);
    ASSERT_EQ(
        RunEjectid("digitise " + (*dir_ / "film" / "case").string() + " --out " + (*dir_ / "dig").string()),
        0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path* dir_;
};
fs::path* DemoFilm::dir_ = nullptr;

TEST_F(DemoFilm, TracksTheSeatThroughItsWholeRotation) {
  const auto truth = ReadTruth(*dir_ / "film" / "truth" / "trajectory.csv");
  const auto rec = ejectid::digitised::ReadDigitised(*dir_ / "dig" / "digitised.csv");
  ASSERT_GT(truth.size(), 700u);
  // Every frame but the duplicates (5 in 763 on these films) and the odd
  // smoke-covered one.
  EXPECT_GE(rec.samples.size(), 0.95 * truth.size());
  double most_face_down = 0;
  double ss_pos = 0, ss_th = 0, ss_norm = 0;
  int n_ok = 0, n_norm = 0, beyond4 = 0;
  for (const auto& s : rec.samples) {
    const TruePose& p = truth.at(std::stoi(s.extra.at("frame")));
    most_face_down = std::min(most_face_down, p.theta);
    const double e[3] = {(s.x_m - p.x) / s.sigma_x_m, (s.z_m - p.z) / s.sigma_z_m,
                         (s.theta_deg - p.theta) / s.sigma_theta_deg};
    bool out = false;
    for (double v : e) {
      ss_norm += v * v;
      ++n_norm;
      out |= std::abs(v) > 4;
    }
    beyond4 += out;
    if (s.status != ejectid::digitised::SampleStatus::kOk) continue;
    ss_pos += std::pow(s.x_m - p.x, 2) + std::pow(s.z_m - p.z, 2);
    ss_th += std::pow(s.theta_deg - p.theta, 2);
    ++n_ok;
  }
  // The seat turns past face-down (-90 deg) to beyond -180 deg in 1.5 s;
  // the record must follow it there, not stop where the targets crowd.
  EXPECT_LT(most_face_down, -180.0);
  ASSERT_GT(n_ok, 300);
  EXPECT_LE(std::sqrt(ss_pos / n_ok), 0.01);  // m, C
  EXPECT_LE(std::sqrt(ss_th / n_ok), 0.5);    // deg; smaller targets than the report's film
  EXPECT_NEAR(std::sqrt(ss_norm / n_norm), 1.0, 0.3);
  EXPECT_LT(beyond4, 0.01 * rec.samples.size());
  std::cout << "samples " << rec.samples.size() << " of " << truth.size() << " frames, ok " << n_ok
            << ", C RMS " << std::sqrt(ss_pos / n_ok) << " m, pitch RMS " << std::sqrt(ss_th / n_ok)
            << " deg, normalised sd " << std::sqrt(ss_norm / n_norm) << ", beyond 4 sigma " << beyond4
            << ", most face-down " << most_face_down << " deg\n";
}

}  // namespace
