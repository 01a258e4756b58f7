#include "footage/render.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/LU>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "common/input_error.h"

namespace ejectid::footage {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::filesystem::path Render(const std::string& name, const RenderOptions& opt) {
  const auto root = std::filesystem::temp_directory_path() /
                    ("ejectid_render_test_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(root);
  cases::FlightCondition flight;
  flight.altitude_m = 2.6;
  RenderFilm(DefaultCase(flight, opt), AnalyticZeroZeroPose, DefaultEvents(), opt, root / "case",
             root / "truth");
  return root;
}

RenderOptions Short() {
  RenderOptions opt;
  opt.duration_s = 0.04;
  opt.duplicate_rate = 0.15;  // so that a short film has some
  opt.drop_rate = 0.1;
  return opt;
}

TEST(Render, DeterministicForASeed) {
  const auto a = Render("a", Short()), b = Render("b", Short());
  EXPECT_EQ(Slurp(a / "truth" / "targets.csv"), Slurp(b / "truth" / "targets.csv"));
  EXPECT_EQ(Slurp(a / "case" / "case.yaml"), Slurp(b / "case" / "case.yaml"));
  cv::VideoCapture fa((a / "case" / "film.mkv").string(), cv::CAP_FFMPEG);
  cv::VideoCapture fb((b / "case" / "film.mkv").string(), cv::CAP_FFMPEG);
  cv::Mat ia, ib;
  int n = 0;
  while (fa.read(ia)) {
    ASSERT_TRUE(fb.read(ib));
    EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0) << "frame " << n;
    ++n;
  }
  EXPECT_GT(n, 20);
  RenderOptions other = Short();
  other.seed = 2;
  const auto d = Render("d", other);
  EXPECT_NE(Slurp(a / "truth" / "film.json"), Slurp(d / "truth" / "film.json"));
}

TEST(Render, TruthAccountsForEveryFrame) {
  const auto root = Render("count", Short());
  nlohmann::json film;
  std::ifstream(root / "truth" / "film.json") >> film;
  const int frames = film["frames"].get<int>();
  const int exposures = film["exposures"].get<int>();
  const int dups = static_cast<int>(film["duplicated_frames"].size());
  const int drops = static_cast<int>(film["dropped_exposures"].size());
  EXPECT_EQ(frames, exposures + dups - drops);
  EXPECT_GT(dups + drops, 0);
  cv::VideoCapture cap((root / "case" / "film.mkv").string(), cv::CAP_FFMPEG);
  cv::Mat img;
  int n = 0;
  while (cap.read(img)) ++n;
  EXPECT_EQ(n, frames);
  std::ifstream traj(root / "truth" / "trajectory.csv");
  std::string line;
  int rows = -1;
  while (std::getline(traj, line)) ++rows;
  EXPECT_EQ(rows, frames);
}

TEST(Render, TheSeatClimbsAndPitchesDown) {
  const SeatPose rest = AnalyticZeroZeroPose(-0.01), end = AnalyticZeroZeroPose(1.5);
  EXPECT_NEAR(PitchDeg(rest.R_WS), 16.0, 1e-9);
  EXPECT_GT(end.p_WC.z(), 25.0);
  EXPECT_LT(end.p_WC.z(), 40.0);
  const double rate =
      (PitchDeg(AnalyticZeroZeroPose(0.6).R_WS) - PitchDeg(AnalyticZeroZeroPose(0.5).R_WS)) / 0.1;
  EXPECT_NEAR(rate, -150.0, 5.0);
  EXPECT_NEAR(end.R_WS.determinant(), 1.0, 1e-12);
}

TEST(Render, BadOptionsAreInputErrors) {
  RenderOptions opt = Short();
  opt.fps = 0;
  EXPECT_THROW(Render("bad", opt), InputError);
  opt = Short();
  opt.camera.dist = {-0.04, 0.016, 0, 0, 0, 0.1};  // the camera model has no k4
  EXPECT_THROW(Render("bad_dist", opt), InputError);
}

// A lens given by k1 and k2 alone, as a range's calibration often is, is
// filmed as k1 k2 with no tangential terms (OpenCV's own undistortion takes
// no fewer than four values).
TEST(Render, RadialDistortionAloneIsALens) {
  RenderOptions opt = Short();
  opt.camera.dist = {-0.04, 0.016};
  const auto a = Render("k1k2", opt);
  opt.camera.dist = {-0.04, 0.016, 0, 0};
  const auto b = Render("k1k2p1p2", opt);
  EXPECT_EQ(Slurp(a / "truth" / "targets.csv"), Slurp(b / "truth" / "targets.csv"));
  cv::VideoCapture fa((a / "case" / "film.mkv").string(), cv::CAP_FFMPEG);
  cv::VideoCapture fb((b / "case" / "film.mkv").string(), cv::CAP_FFMPEG);
  cv::Mat ia, ib;
  ASSERT_TRUE(fa.read(ia) && fb.read(ib));
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0);
}

}  // namespace
}  // namespace ejectid::footage
