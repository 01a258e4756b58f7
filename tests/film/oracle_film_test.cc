// The digitiser on film it did not render: a short, small film from the
// independent renderer (tests/oracle/film/render_film.py, written from the
// case format alone), digitised by build/ejectid and scored against that
// renderer's truth by tests/oracle/film/score_digitised.py with the
// range-b aims (C <= 1 cm RMS in x and z, pitch <= 0.3 deg RMS, >= 95 % of
// the frames with both targets in view measured, each normalised error sd
// within 1 +- 0.3, no frame 1 m off).
//
// The film: range-b style, seed 12, the first 100 frames (0.2 s at 500 fps:
// the seat at rest, the catapult's stroke and rail exit) at 768 x 960 px
// instead of 1024 x 1280, so that it renders in ~25 s; the seat's two
// targets are ~5.7 px in radius, as on the full film. Needs Debian's
// python3 with numpy and OpenCV (scripts/setup-debian.sh installs them).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::ReadText;
using ejectid::testing::RunEjectid;

const char* const kPython = "/usr/bin/python3";

// Exit code of a shell command, its output appended to `log`.
int RunLogged(const std::string& cmd, const fs::path& log) {
  const int status = std::system((cmd + " >>" + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(OracleFilm, ShortRangeBFilmMeetsTheAims) {
  const fs::path oracle = fs::path(EJECTID_SOURCE_DIR) / "tests" / "oracle" / "film";
  const fs::path dir = fs::temp_directory_path() / ("ejectid_oracle_film_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path log = dir / "log.txt";
  if (RunLogged(std::string(kPython) + " -c 'import cv2, numpy'", log) != 0)
    GTEST_SKIP() << kPython << " cannot import cv2 and numpy (apt-get install python3-opencv python3-numpy): "
                 << ReadText(log);
  const char* bin = std::getenv("EJECTID_BIN");
  ASSERT_NE(bin, nullptr);
  // The trajectory from ejectid simulate (black box), as make_films.sh makes it.
  ASSERT_EQ(RunLogged(std::string(kPython) + " " + (oracle / "make_traj.py").string() + " " +
                          (dir / "traj.csv").string() + " --t-end 1.6 --ejectid " + bin,
                      log),
            0)
      << ReadText(log);
  ASSERT_EQ(RunLogged(std::string(kPython) + " " + (oracle / "render_film.py").string() + " " +
                          (dir / "traj.csv").string() + " " + (dir / "case").string() +
                          " --style range-b --seed 12 --frames 100 --set 'size=[768,960]'",
                      log),
            0)
      << ReadText(log);
  std::string err;
  ASSERT_EQ(
      RunEjectid("digitise " + (dir / "case").string() + " --out " + (dir / "dig").string() + " --quiet",
                 &err),
      0)
      << err;
  const fs::path score = dir / "score.txt";
  const int rc = RunLogged(std::string(kPython) + " " + (oracle / "score_digitised.py").string() + " " +
                               (dir / "truth").string() + " " + (dir / "dig" / "digitised.csv").string() +
                               " --aims range-b",
                           score);
  const std::string scored = ReadText(score);
  std::cout << scored;
  // The score must have been made, not merely not have failed.
  ASSERT_NE(scored.find("measured"), std::string::npos) << scored;
  EXPECT_EQ(rc, 0) << "the range-b aims are not met:\n" << scored << "\n" << ReadText(dir / "dig" / "qa.txt");
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
