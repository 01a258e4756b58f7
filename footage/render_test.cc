#include "footage/render.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/LU>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "case/case_file.h"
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

// The range style: colour MJPG in film.avi with the range's own case (the
// spec's two 0.17 m targets at y_es 0.31 m, six survey targets, k1/k2
// declared), and the truth's seat targets on quadrant targets in the film:
// around each true centre, opposite quarters alike and neighbours apart.
TEST(Render, RangeStyleIsColourMjpgWithItsOwnCase) {
  RenderOptions opt = RangeRenderOptions();
  opt.duration_s = 0.02;
  opt.shake_px = 0;
  const auto root = Render("range", opt);
  const cases::Case c = cases::ReadCase(root / "case");
  EXPECT_EQ(c.film_file, "film.avi");
  ASSERT_EQ(c.targets.size(), 2u);
  for (const cases::SeatTarget& t : c.targets) {
    EXPECT_DOUBLE_EQ(t.radius_m, 0.17);
    EXPECT_DOUBLE_EQ(t.y_es_m, 0.31);
  }
  EXPECT_EQ(c.survey.size(), 6u);
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_EQ(c.camera->dist, (std::vector<double>{-0.04, 0.016, 0, 0}));
  nlohmann::json film;
  std::ifstream(root / "truth" / "film.json") >> film;
  EXPECT_EQ(film["style"], "range");
  cv::VideoCapture cap((root / "case" / "film.avi").string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FOURCC)), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'));
  cv::Mat img;
  ASSERT_TRUE(cap.read(img));
  ASSERT_EQ(img.channels(), 3);
  const cv::Scalar sky = cv::mean(img(cv::Rect(0, 0, img.cols, 100)));
  EXPECT_GT(sky[0] - sky[2], 30) << "a blue sky (BGR) " << sky;
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  std::ifstream targets(root / "truth" / "targets.csv");
  std::string line;
  std::getline(targets, line);
  int checked = 0;
  while (std::getline(targets, line)) {
    char name[64];
    int frame = 0;
    double u = 0, v = 0, vis = 0;
    if (std::sscanf(line.c_str(), "%d,%63[^,],%lf,%lf,%lf", &frame, name, &u, &v, &vis) != 5 || frame != 0)
      continue;
    if (std::string(name) != "head" && std::string(name) != "base") continue;
    // The quarters' middles, 2.5 px out along the diagonals (~5.5 px radius).
    auto at = [&](double du, double dv) {
      return static_cast<double>(
          grey.at<uchar>(static_cast<int>(std::lround(v + dv)), static_cast<int>(std::lround(u + du))));
    };
    const double q1 = at(-1.8, -1.8), q2 = at(1.8, -1.8), q3 = at(1.8, 1.8), q4 = at(-1.8, 1.8);
    EXPECT_LT(std::abs(q1 - q3), 60) << name;
    EXPECT_LT(std::abs(q2 - q4), 60) << name;
    EXPECT_GT(std::abs(q1 + q3 - q2 - q4) / 2, 100) << name;
    ++checked;
  }
  EXPECT_EQ(checked, 2);
}

}  // namespace
}  // namespace ejectid::footage
