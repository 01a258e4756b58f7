// The digitiser on the project renderer's second style, another range's
// footage (`ejectid render --style range`: colour MJPG, the spec's two
// 0.17 m targets on a light grey seat, six survey targets on plates placed
// irregularly, f = 2000 px from 62 m with k1/k2), end to end through
// build/ejectid and scored against the render's truth with the aims of
// issue 23 (tests/film/film_score.h).
//
// The film: seed 21, 0.3 s after ignition at 500 fps (160 frames at the
// full 1024 x 1280: the seat at rest, the catapult's stroke and its smoke,
// rail exit, the rocket's first 0.15 s): the camera stays at 62 m, the
// targets ~5.5 px in radius, and the seat climbs 5.5 m and turns 40 deg.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <string>

#include "case/case_file.h"
#include "tests/cli/cli_test_util.h"
#include "tests/film/film_score.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::ReadText;
using ejectid::testing::RunEjectid;

TEST(RangeFilm, ShortRangeStyleFilmMeetsTheAims) {
  const fs::path dir = fs::temp_directory_path() / ("ejectid_range_film_" + std::to_string(getpid()));
  fs::remove_all(dir);
  std::string err;
  ASSERT_EQ(
      RunEjectid("render --style range --seed 21 --duration 0.3 --out " + (dir / "film").string(), &err), 0)
      << err;
  // The case is the range's, not the default's.
  const ejectid::cases::Case c = ejectid::cases::ReadCase(dir / "film" / "case");
  EXPECT_EQ(c.film_file, "film.avi");
  ASSERT_EQ(c.targets.size(), 2u);
  EXPECT_DOUBLE_EQ(c.targets[0].radius_m, 0.17);
  ASSERT_TRUE(c.camera.has_value());
  ASSERT_GE(c.camera->dist.size(), 2u);
  EXPECT_LT(c.camera->dist[0], 0);
  EXPECT_EQ(c.survey.size(), 6u);
  ASSERT_EQ(RunEjectid("digitise " + (dir / "film" / "case").string() + " --out " + (dir / "dig").string() +
                           " --quiet",
                       &err),
            0)
      << err;
  const ejectid::testing::FilmScore s =
      ejectid::testing::ScoreFilm(dir / "film", dir / "dig" / "digitised.csv");
  std::cout << s.Report();
  ASSERT_GT(s.in_view, 150);
  EXPECT_EQ(s.unmatched, 0);
  EXPECT_LE(s.rms[0], 0.01);  // m
  EXPECT_LE(s.rms[1], 0.01);  // m
  EXPECT_LE(s.rms[2], 0.3);   // deg
  EXPECT_GE(s.measured_frac(), 0.95);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.norm_sd[k], 1.0, 0.3) << "channel " << k;
  EXPECT_EQ(s.far, 0);
  if (::testing::Test::HasFailure())
    std::cout << ReadText(dir / "dig" / "qa.txt");
  else
    fs::remove_all(dir);
}

}  // namespace
