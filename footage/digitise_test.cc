#include "footage/digitise.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "common/input_error.h"
#include "footage/camera_model.h"
#include "footage/film_reader.h"
#include "footage/render.h"
#include "footage/seat_drawing.h"
#include "footage/survey_finder.h"

namespace ejectid::footage {
namespace {

struct TruthTarget {
  double u, v, visible;
};
struct TruthFrame {
  double t_s, x_m, z_m, theta_deg;
};

struct Truth {
  std::map<int, TruthFrame> frames;
  std::map<std::pair<int, std::string>, TruthTarget> targets;
  nlohmann::json film;
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

Truth ReadTruth(const std::filesystem::path& dir) {
  Truth t;
  std::ifstream traj(dir / "trajectory.csv");
  std::string line;
  std::getline(traj, line);
  while (std::getline(traj, line)) {
    const auto f = Split(line);
    t.frames[std::stoi(f[0])] = {std::stod(f[1]), std::stod(f[2]), std::stod(f[3]), std::stod(f[4])};
  }
  std::ifstream tg(dir / "targets.csv");
  std::getline(tg, line);
  while (std::getline(tg, line)) {
    const auto f = Split(line);
    t.targets[{std::stoi(f[0]), f[1]}] = {std::stod(f[2]), std::stod(f[3]), std::stod(f[4])};
  }
  std::ifstream film(dir / "film.json");
  film >> t.film;
  return t;
}

struct Rendered {
  cases::Case c;
  Truth truth;
  DigitiseResult result;
};

// `declared_shift`: frames added to case.yaml's ignition frame before digitising.
Rendered RenderAndDigitise(const std::string& name, RenderOptions opt, double declared_shift = 0,
                           const std::function<SeatPose(double)>& pose_at = AnalyticZeroZeroPose) {
  const auto root = std::filesystem::temp_directory_path() /
                    ("ejectid_digitise_test_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(root);
  cases::FlightCondition flight;
  flight.altitude_m = 2.6;
  RenderFilm(DefaultCase(flight, opt), pose_at, DefaultEvents(), opt, root / "case", root / "truth");
  Rendered r;
  r.c = cases::ReadCase(root / "case");
  if (r.c.ignition_frame) *r.c.ignition_frame += declared_shift;
  r.truth = ReadTruth(root / "truth");
  r.result = Digitise(r.c, DigitiseOptions{});
  std::filesystem::remove_all(root);
  return r;
}

// Centre errors of seat targets measured on frames where the truth says
// the target is in full view.
std::vector<double> CentreErrors(const Rendered& r, std::vector<double>* frac_u = nullptr) {
  std::vector<double> err;
  for (const FrameResult& f : r.result.frames) {
    if (!f.read || f.duplicate) continue;
    for (size_t j = 0; j < r.c.targets.size(); ++j) {
      const TargetDetection& d = f.targets[j];
      if (!d.measured) continue;
      const TruthTarget& t = r.truth.targets.at({f.frame, r.c.targets[j].name});
      if (t.visible < 0.98) continue;
      err.push_back(std::hypot(d.px.x() - t.u, d.px.y() - t.v));
      if (frac_u) {
        frac_u->push_back(d.px.x() - std::floor(d.px.x()));
        frac_u->push_back(d.px.y() - std::floor(d.px.y()));
      }
    }
  }
  return err;
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / std::max<size_t>(1, v.size()));
}

TEST(DigitiseClean, TargetCentresWithinATenthOfAPixel) {
  RenderOptions opt = CleanRenderOptions();
  opt.duration_s = 0.5;
  const Rendered r = RenderAndDigitise("clean", opt);
  const std::vector<double> err = CentreErrors(r);
  ASSERT_GT(err.size(), 400u);
  std::cout << "clean film: centre error " << Rms(err) << " px RMS (" << err.size()
            << " centres), calibration " << r.result.qa.calib_rms_px << " px RMS\n";
  EXPECT_LE(Rms(err), 0.10);
  EXPECT_LT(r.result.qa.calib_rms_px, 0.1);
}

// The full 1.5 s film with everything real film has, rendered once: the
// checks of docs/accuracy/digitise.md share it (one process under ctest).
const Rendered* r_ = nullptr;

void CheckTargetCentresWithinAQuarterPixel() {
  const std::vector<double> err = CentreErrors(*r_);
  ASSERT_GT(err.size(), 2000u);
  std::cout << "realistic film: centre error " << Rms(err) << " px RMS (" << err.size() << " centres)\n";
  EXPECT_LE(Rms(err), 0.25);
}

void CheckNoPixelLocking() {
  std::vector<double> frac;
  CentreErrors(*r_, &frac);
  // Fractional parts in 10 bins: each within 30 % of an even share, and a
  // chi-square far below what a pile-up near 0.5 or 0 gives.
  std::vector<int> bins(10, 0);
  for (double f : frac) bins[std::min(9, static_cast<int>(f * 10))]++;
  const double expected = frac.size() / 10.0;
  double chi2 = 0;
  for (int b : bins) {
    EXPECT_NEAR(b, expected, 0.3 * expected);
    chi2 += (b - expected) * (b - expected) / expected;
  }
  EXPECT_LT(chi2, 30.0);  // 9 dof; 0.1 % point is 27.9, a pile-up gives hundreds
}

// Truth of the frame a sample came from.
const TruthFrame& TruthOf(const Rendered& r, const digitised::Sample& s) {
  return r.truth.frames.at(std::stoi(s.extra.at("frame")));
}

void CheckPositionAndPitchOfC() {
  std::vector<double> ex, ez, eth;
  for (const digitised::Sample& s : r_->result.record.samples) {
    if (s.status != digitised::SampleStatus::kOk) continue;
    const TruthFrame& t = TruthOf(*r_, s);
    ex.push_back(s.x_m - t.x_m);
    ez.push_back(s.z_m - t.z_m);
    eth.push_back(s.theta_deg - t.theta_deg);
  }
  ASSERT_GT(ex.size(), 500u);
  std::vector<double> pos;
  for (size_t i = 0; i < ex.size(); ++i) pos.push_back(std::hypot(ex[i], ez[i]));
  std::cout << "C: " << 1e3 * Rms(pos) << " mm RMS (x " << 1e3 * Rms(ex) << ", z " << 1e3 * Rms(ez)
            << "), pitch " << Rms(eth) << " deg RMS over " << ex.size() << " ok samples\n";
  EXPECT_LE(Rms(pos), 0.01);
  EXPECT_LE(Rms(eth), 0.3);
}

// The error of C that the fit cannot average away: its mean over 0.1 s
// windows (50 frames). Per-frame noise averages out there; what is left is
// what moves slowly (survey calibration, template or shake biases) and
// would look like motion to the fit. Before the survey targets were centred
// by the anti-aliased model fit it was 1.7 mm (x) and 1.1 mm (z) RMS on
// the demo's film (docs/accuracy/digitise.md).
void CheckNoSlowlyVaryingBiasOfC() {
  std::map<int, std::array<double, 3>> bins;  // window -> n, sum ex, sum ez
  for (const digitised::Sample& s : r_->result.record.samples) {
    if (s.status != digitised::SampleStatus::kOk) continue;
    const TruthFrame& t = TruthOf(*r_, s);
    auto& b = bins[static_cast<int>(std::floor(t.t_s / 0.1))];
    b[0] += 1;
    b[1] += s.x_m - t.x_m;
    b[2] += s.z_m - t.z_m;
  }
  double n = 0, sx = 0, sz = 0;
  for (const auto& [w, b] : bins) {
    if (b[0] < 10) continue;
    n += b[0];
    sx += b[0] * std::pow(b[1] / b[0], 2);
    sz += b[0] * std::pow(b[2] / b[0], 2);
  }
  ASSERT_GT(n, 500);
  const double rms_x = std::sqrt(sx / n), rms_z = std::sqrt(sz / n);
  std::cout << "0.1 s window means of the error of C, RMS: x " << 1e3 * rms_x << " mm, z " << 1e3 * rms_z
            << " mm; survey calibration " << r_->result.qa.calib_rms_px << " px RMS\n";
  EXPECT_LE(rms_x, 0.001);
  EXPECT_LE(rms_z, 0.001);
  EXPECT_LE(r_->result.qa.calib_rms_px, 0.04);
}

void CheckTimesMatchTheFramesShown() {
  int checked = 0;
  for (const digitised::Sample& s : r_->result.record.samples) {
    EXPECT_NEAR(s.t_s, TruthOf(*r_, s).t_s, 0.6 / 500.0) << "frame " << s.extra.at("frame");
    ++checked;
  }
  EXPECT_GT(checked, 500);
}

void CheckHonestSigmas() {
  std::vector<double> nz;
  int beyond4 = 0;
  for (const digitised::Sample& s : r_->result.record.samples) {
    const TruthFrame& t = TruthOf(*r_, s);
    for (double e : {(s.x_m - t.x_m) / s.sigma_x_m, (s.z_m - t.z_m) / s.sigma_z_m,
                     (s.theta_deg - t.theta_deg) / s.sigma_theta_deg}) {
      nz.push_back(e);
      beyond4 += std::abs(e) > 4;
    }
  }
  double mean = 0, var = 0;
  for (double e : nz) mean += e / nz.size();
  for (double e : nz) var += (e - mean) * (e - mean) / (nz.size() - 1);
  std::cout << "normalised errors: sd " << std::sqrt(var) << ", " << beyond4 << " of " << nz.size()
            << " beyond 4 sigma\n";
  EXPECT_NEAR(std::sqrt(var), 1.0, 0.3);
  EXPECT_LT(beyond4, 0.01 * nz.size());
}

void CheckHeavySmokeLeftOutOrSuspect() {
  std::map<int, const digitised::Sample*> by_frame;
  for (const auto& s : r_->result.record.samples) by_frame[std::stoi(s.extra.at("frame"))] = &s;
  int heavy = 0;
  for (const auto& [frame, truth] : r_->truth.frames) {
    bool smoky = false;
    for (const cases::SeatTarget& t : r_->c.targets)
      smoky = smoky || r_->truth.targets.at({frame, t.name}).visible < 0.5;
    if (!smoky) continue;
    ++heavy;
    auto it = by_frame.find(frame);
    if (it != by_frame.end()) {
      EXPECT_EQ(it->second->status, digitised::SampleStatus::kSuspect) << "frame " << frame;
    }
  }
  EXPECT_GT(heavy, 5);  // the film does have smoke
}

void CheckDuplicateAndDroppedFramesDetected() {
  std::vector<int> dup_truth = r_->truth.film["duplicated_frames"].get<std::vector<int>>();
  EXPECT_EQ(r_->result.qa.duplicate_frames, dup_truth);
  std::vector<int> drop_truth;
  for (const auto& d : r_->truth.film["dropped_exposures"]) drop_truth.push_back(d["after_frame"].get<int>());
  EXPECT_EQ(r_->result.qa.dropped_after_frames, drop_truth);
  EXPECT_FALSE(dup_truth.empty() && drop_truth.empty());
}

TEST(DigitiseRealistic, MeetsTheAccuracyReport) {
  const Rendered r = RenderAndDigitise("realistic", RenderOptions{});
  r_ = &r;
  {
    SCOPED_TRACE("TargetCentresWithinAQuarterPixel");
    CheckTargetCentresWithinAQuarterPixel();
  }
  {
    SCOPED_TRACE("NoPixelLocking");
    CheckNoPixelLocking();
  }
  {
    SCOPED_TRACE("PositionAndPitchOfC");
    CheckPositionAndPitchOfC();
  }
  {
    SCOPED_TRACE("NoSlowlyVaryingBiasOfC");
    CheckNoSlowlyVaryingBiasOfC();
  }
  {
    SCOPED_TRACE("TimesMatchTheFramesShown");
    CheckTimesMatchTheFramesShown();
  }
  {
    SCOPED_TRACE("HonestSigmas");
    CheckHonestSigmas();
  }
  {
    SCOPED_TRACE("HeavySmokeLeftOutOrSuspect");
    CheckHeavySmokeLeftOutOrSuspect();
  }
  {
    SCOPED_TRACE("DuplicateAndDroppedFramesDetected");
    CheckDuplicateAndDroppedFramesDetected();
  }
  r_ = nullptr;
}

// A declared ignition 1.5 frames after the flash is noted, in the QA and in
// the record's comments (which identify's verdict repeats); the true one is not.
TEST(DigitiseIgnition, ADeclaredIgnitionTheFlashContradictsIsNoted) {
  RenderOptions opt;
  opt.duration_s = 0.05;
  auto noted = [](const Rendered& r) {
    int n = 0;
    for (const std::string& c : r.result.record.comments)
      n += c.rfind(digitised::kFlashDisagreesComment, 0) == 0 &&
           c.find("declared time base is suspect") != std::string::npos;
    return n;
  };
  const Rendered right = RenderAndDigitise("flash_right", opt);
  ASSERT_TRUE(right.result.qa.flash_ignition_frame.has_value());
  EXPECT_NEAR(*right.result.qa.flash_ignition_frame, right.truth.film["ignition_frame"].get<double>(), 0.5);
  EXPECT_EQ(noted(right), 0);
  const Rendered late = RenderAndDigitise("flash_late", opt, 1.5);
  EXPECT_EQ(noted(late), 1);
  bool in_qa = false;
  for (const std::string& n : late.result.qa.notes)
    in_qa = in_qa || n.find("declared time base is suspect") != std::string::npos;
  EXPECT_TRUE(in_qa);
}

TEST(DigitiseIgnition, FoundFromTheFlash) {
  RenderOptions opt;
  opt.duration_s = 0.05;
  opt.write_ignition_frame = false;
  const Rendered r = RenderAndDigitise("flash", opt);
  EXPECT_TRUE(r.result.qa.ignition_from_flash);
  EXPECT_NEAR(r.result.qa.ignition_frame, r.truth.film["ignition_frame"].get<double>(), 1.0);
}

TEST(DigitiseBadInput, MissingFilmIsAnInputError) {
  cases::FlightCondition flight;
  cases::Case c = DefaultCase(flight, RenderOptions{});
  c.dir = std::filesystem::temp_directory_path() / "ejectid_no_such_case";
  EXPECT_THROW(Digitise(c, DigitiseOptions{}), InputError);
}

class DigitiseDamaged : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::filesystem::temp_directory_path() / ("ejectid_digitise_damaged_" + std::to_string(getpid()));
    std::filesystem::remove_all(root_);
    RenderOptions opt = CleanRenderOptions();
    opt.width_px = 1024;
    opt.duration_s = 0.06;
    cases::FlightCondition flight;
    flight.altitude_m = 2.6;
    RenderFilm(DefaultCase(flight, opt), AnalyticZeroZeroPose, DefaultEvents(), opt, root_ / "case",
               root_ / "truth");
    c_ = cases::ReadCase(root_ / "case");
  }
  void TearDown() override { std::filesystem::remove_all(root_); }
  std::filesystem::path root_;
  cases::Case c_;
};

TEST_F(DigitiseDamaged, UnreadableFilmIsAnInputError) {
  std::ofstream(root_ / "case" / "film.mkv", std::ios::trunc) << "not a film at all";
  EXPECT_THROW(Digitise(c_, DigitiseOptions{}), InputError);
}

TEST_F(DigitiseDamaged, TruncatedFilmGivesTheFramesRead) {
  const auto film = root_ / "case" / "film.mkv";
  const auto size = std::filesystem::file_size(film);
  std::filesystem::resize_file(film, size / 2);
  const DigitiseResult r = Digitise(c_, DigitiseOptions{});
  EXPECT_GT(r.qa.frames_read, 5);
  EXPECT_LT(r.qa.frames_read, 35);
  EXPECT_FALSE(r.record.samples.empty());
}

TEST_F(DigitiseDamaged, TooFewSurveyTargets) {
  c_.survey.resize(3);
  EXPECT_THROW(Digitise(c_, DigitiseOptions{}), InputError);
}

TEST_F(DigitiseDamaged, DegenerateSurvey) {
  for (size_t i = 0; i < c_.survey.size(); ++i) {
    c_.survey[i].x_m = 1.0 * i;
    c_.survey[i].z_m = 2.0 * i;
  }
  EXPECT_THROW(Digitise(c_, DigitiseOptions{}), InputError);
}

TEST_F(DigitiseDamaged, CorruptFramesInTheMiddleAreReportedNotFatal) {
  const auto film = root_ / "case" / "film.mkv";
  const auto size = std::filesystem::file_size(film);
  {
    std::fstream f(film, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 2));
    const std::string garbage(30000, '\x5a');
    f.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  DigitiseResult r;
  try {
    r = Digitise(c_, DigitiseOptions{});
  } catch (const InputError&) {
    return;  // acceptable: a clear error
  }
  EXPECT_GT(r.qa.frames_read, 5);
  EXPECT_FALSE(r.record.samples.empty());
}

TEST_F(DigitiseDamaged, CaseWithAMissingFieldIsAnInputError) {
  const auto yaml = root_ / "case" / "case.yaml";
  std::ifstream in(yaml);
  std::ostringstream kept;
  std::string line;
  while (std::getline(in, line))
    if (line.find("fps:") == std::string::npos) kept << line << "\n";
  in.close();
  std::ofstream(yaml, std::ios::trunc) << kept.str();
  EXPECT_THROW(cases::ReadCase(root_ / "case"), InputError);
}

// Survey guesses far from the targets: the calibration stage fails, and
// says so with each target's search and the first frame drawn.
TEST_F(DigitiseDamaged, ASurveyNotFoundFailsAtCalibrationWithItsQa) {
  for (cases::SurveyTarget& s : c_.survey) *s.u_px += 40;
  DigitiseOptions opt;
  opt.first_frame_file = root_ / "first_frame.png";
  try {
    Digitise(c_, opt);
    FAIL() << "digitised with the survey guesses 40 px off";
  } catch (const DigitiseFailed& e) {
    EXPECT_EQ(e.stage(), DigitiseStage::kCalibration);
    EXPECT_EQ(std::string(e.what()).rfind("calibration: only ", 0), 0u) << e.what();
    ASSERT_TRUE(e.partial);
    EXPECT_EQ(e.partial->qa.survey.size(), c_.survey.size());
    EXPECT_NE(e.partial->qa.Summary().find("NOT FOUND within"), std::string::npos) << e.partial->qa.Summary();
  }
  EXPECT_TRUE(std::filesystem::exists(opt.first_frame_file));
}

// Seat targets the film does not show where the case puts them: the seat
// at rest is not found, and the QA says where it was looked for.
TEST_F(DigitiseDamaged, ASeatNotAtItsTargetsFailsAtRestSayingWhereItLooked) {
  for (cases::SeatTarget& t : c_.targets) t.z_es_m -= 0.3;
  DigitiseOptions opt;
  opt.rest_pitch_deg = 16;
  try {
    Digitise(c_, opt);
    FAIL() << "found the seat with its targets 0.3 m off";
  } catch (const DigitiseFailed& e) {
    EXPECT_EQ(e.stage(), DigitiseStage::kSeatAtRest);
    EXPECT_EQ(std::string(e.what()).rfind("seat at rest: ", 0), 0u) << e.what();
    ASSERT_TRUE(e.partial);
    EXPECT_EQ(e.partial->qa.rest_targets.size(), c_.targets.size());
    EXPECT_DOUBLE_EQ(e.partial->qa.rest_pitch_lo_deg, 6);
    EXPECT_EQ(e.partial->qa.survey_found, static_cast<int>(c_.survey.size()));
  }
}

// The seat is searched for near the pitch the case gives, in either
// quadrant phase: inverted targets are found, and the search stays within
// the window.
TEST_F(DigitiseDamaged, TheSeatAtRestIsFoundNearTheExpectedPitch) {
  DigitiseOptions opt;
  opt.rest_pitch_deg = 20;
  const DigitiseResult r = Digitise(c_, opt);
  EXPECT_DOUBLE_EQ(r.qa.rest_pitch_deg, 16);
  EXPECT_DOUBLE_EQ(r.qa.rest_pitch_lo_deg, 10);
  for (const RestTargetQa& t : r.qa.rest_targets) EXPECT_FALSE(t.inverted) << t.name;
  EXPECT_EQ(r.qa.measured, static_cast<int>(r.record.samples.size()));
  EXPECT_GT(r.qa.measured, 20);
}

// The survey found without typed-in guesses, from a camera position 2 m
// off: each target within half a pixel of where the calibration puts it.
TEST_F(DigitiseDamaged, TheSurveyIsFoundFromARoughCameraPosition) {
  FilmReader film(c_.dir / c_.film_file);
  cv::Mat gray;
  ASSERT_TRUE(film.Next(&gray));
  const DigitiseResult reference = Digitise(c_, DigitiseOptions{});
  cases::Case blind = c_;
  for (cases::SurveyTarget& s : blind.survey) s.u_px.reset(), s.v_px.reset();
  const FoundSurvey found = FindSurvey(blind, gray, RenderOptions{}.camera.p_WK + Eigen::Vector3d(1.5, -1, 1),
                                       0, SurveyFinderOptions{});
  EXPECT_TRUE(found.not_found.empty());
  ASSERT_EQ(reference.qa.survey.size(), found.c.survey.size());
  for (size_t i = 0; i < found.c.survey.size(); ++i) {
    ASSERT_TRUE(found.c.survey[i].u_px && found.c.survey[i].v_px) << found.c.survey[i].name;
    const Eigen::Vector2d q(*found.c.survey[i].u_px, *found.c.survey[i].v_px);
    EXPECT_LT((q - reference.qa.survey[i].px).norm(), 0.5) << found.c.survey[i].name;
  }
  // A camera on the survey's own plane cannot see it.
  EXPECT_THROW(FindSurvey(blind, gray, Eigen::Vector3d(1, 0, 8), 0, SurveyFinderOptions{}), InputError);
}

TEST_F(DigitiseDamaged, OverlayAndFramesAreWritten) {
  DigitiseOptions opt;
  opt.overlay_file = root_ / "out" / "overlay.avi";
  opt.frames_dir = root_ / "out" / "frames";
  std::filesystem::create_directories(root_ / "out");
  int calls = 0;
  const DigitiseResult r = Digitise(c_, opt, [&calls](int, int) { ++calls; });
  EXPECT_GT(std::filesystem::file_size(opt.overlay_file), 1000u);
  int pngs = 0;
  for (const auto& e : std::filesystem::directory_iterator(opt.frames_dir))
    pngs += e.path().extension() == ".png";
  EXPECT_GE(pngs, 3);
  EXPECT_EQ(calls, r.qa.frames_read);
}

// A drop next to a frame where a target was lost (smoke, a low match): the
// step across it is measured on the targets both frames saw; otherwise such
// a drop goes unseen and every later time is a frame late.
TEST(DigitiseDrops, ADropBesideAFrameThatLostATargetIsFound) {
  RenderOptions opt;
  opt.duration_s = 0.6;
  opt.drop_rate = 0.03;  // five drops on this seed, none in a row
  const Rendered r = RenderAndDigitise("drops", opt);
  std::vector<int> drop_truth;
  for (const auto& d : r.truth.film["dropped_exposures"]) drop_truth.push_back(d["after_frame"].get<int>());
  EXPECT_EQ(r.result.qa.dropped_after_frames, drop_truth);
  // The film has such a drop (else the test would not test it).
  std::map<int, const FrameResult*> by_frame;
  for (const FrameResult& f : r.result.frames) by_frame[f.frame] = &f;
  int beside_a_lost_target = 0;
  for (int after : drop_truth) {
    const auto a = by_frame.find(after), b = by_frame.find(after + 1);
    if (a == by_frame.end() || b == by_frame.end() || !a->second->measured || !b->second->measured) continue;
    bool differ = false;
    for (std::size_t j = 0; j < a->second->targets.size(); ++j)
      differ = differ || a->second->targets[j].measured != b->second->targets[j].measured;
    beside_a_lost_target += differ;
  }
  EXPECT_GT(beside_a_lost_target, 0) << drop_truth.size() << " drops";
}

// The analytic 0-0 flight with the seat rolled about its longitudinal axis
// (left side down), from 0 at 0.1 s to 30 deg at 0.6 s, as a blow at rail
// exit turns it out of the film's plane.
SeatPose RolledZeroZeroPose(double t_s) {
  SeatPose p = AnalyticZeroZeroPose(t_s);
  const double roll_deg = std::clamp(60.0 * (t_s - 0.1), 0.0, 30.0);
  p.R_WS = p.R_WS * Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return p;
}

// A seat rolled out of the plane no longer fits the digitiser's rigid
// outline in it: the level of the planar fit's residuals grows with the
// roll. What it reports of the rolled seat (the planar reading, which
// identify models: identify/apparent_pose.h) is still as noisy as the
// targets' centres, and that is what a sample's sigma must say: here it
// stays within 2x of its level before the roll. Following the planar
// level instead, x's and z's sigma grow 28x and 51x here, and the
// pitch's is 3.7 deg, 104x its scatter. That scatter, from second
// differences over consecutive frames (variance 6 sigma^2), is printed, not
// held to: it sees only the frame-to-frame part of the noise, not the
// targets' slowly varying errors (the survey's, the shake's, a rolled
// target's foreshortened look).
TEST(DigitiseRolled, SigmaStaysAtTheTargetsNoiseNotThePlanarMisfit) {
  RenderOptions opt;
  opt.duration_s = 0.8;
  opt.duplicate_rate = 0;  // consecutive frames throughout
  opt.drop_rate = 0;
  const Rendered r = RenderAndDigitise("rolled", opt, 0, RolledZeroZeroPose);
  std::map<int, const digitised::Sample*> rolled;
  std::array<std::vector<double>, 3> before, after;
  for (const digitised::Sample& s : r.result.record.samples) {
    const std::array<double, 3> sigma{s.sigma_x_m, s.sigma_z_m, s.sigma_theta_deg};
    if (s.t_s > 0.35) rolled[std::stoi(s.extra.at("frame"))] = &s;
    for (int ch = 0; ch < 3; ++ch) {
      if (s.t_s > 0.35) after[ch].push_back(sigma[ch]);
      if (s.t_s < 0.1) before[ch].push_back(sigma[ch]);
    }
  }
  ASSERT_GT(rolled.size(), 150u);
  ASSERT_GT(before[0].size(), 40u);
  std::vector<double> d2;
  for (const auto& [frame, s] : rolled) {
    const auto prev = rolled.find(frame - 1), next = rolled.find(frame + 1);
    if (prev != rolled.end() && next != rolled.end())
      d2.push_back(prev->second->theta_deg - 2 * s->theta_deg + next->second->theta_deg);
  }
  std::cout << "pitch's frame-to-frame scatter rolled 15-30 deg: " << Rms(d2) / std::sqrt(6.0) << " deg\n";
  const char* names[3] = {"x (m)", "z (m)", "pitch (deg)"};
  for (int ch = 0; ch < 3; ++ch) {
    const double ratio = Rms(after[ch]) / Rms(before[ch]);
    std::cout << names[ch] << ": stated sigma " << Rms(before[ch]) << " before the roll, " << Rms(after[ch])
              << " rolled 15-30 deg (" << ratio << "x)\n";
    EXPECT_GT(ratio, 0.5) << names[ch];
    EXPECT_LT(ratio, 2.0) << names[ch];
  }
}

TEST(DigitiseTimestamps, TimesComeFromTheTimeCodes) {
  RenderOptions opt;
  opt.duration_s = 0.1;
  opt.write_timestamps = true;
  opt.duplicate_rate = 0.05;
  opt.drop_rate = 0.05;
  const Rendered r = RenderAndDigitise("stamps", opt);
  ASSERT_GT(r.result.record.samples.size(), 40u);
  for (const digitised::Sample& s : r.result.record.samples)
    EXPECT_NEAR(s.t_s, TruthOf(r, s).t_s, 1e-6) << "frame " << s.extra.at("frame");
}

TEST(DigitiseNoIntrinsics, FocalLengthFromTheSurvey) {
  RenderOptions opt;
  opt.duration_s = 0.1;
  opt.write_intrinsics = false;
  const Rendered r = RenderAndDigitise("nointrinsics", opt);
  EXPECT_TRUE(r.result.qa.focal_estimated);
  EXPECT_NEAR(r.result.qa.focal_px, opt.camera.focal_px, 0.05 * opt.camera.focal_px);
}

// Tracks of a seat with two target sizes (two of 0.17 m, two of 0.08 m, as
// the oracle's range-c seat) from a camera 64 m off (f = 2000 px), made
// from the true pixels with a known noise per size: 400 frames of the
// analytic 0-0 flight, the survey at its true pixels in case.yaml.
struct SizedTracks {
  cases::Case c;
  std::vector<TrackPoint> tracks;
  std::map<int, Eigen::Vector3d> truth;  // frame -> x, z, theta
};
SizedTracks TracksOfTwoSizes(double large_noise_px, double small_noise_px, double small_radius_m) {
  SizedTracks s;
  PinholeCamera cam;
  cam.fx = cam.fy = 2000;
  cam.cx = 511.5;
  cam.cy = 639.5;
  cam.p_WK = {3.0, 64.0, -0.8};
  cam.R_KW = LookAt(cam.p_WK, {0.5, 0.0, 14.0});
  cases::Case& c = s.c;
  cases::FlightCondition flight;
  flight.altitude_m = 2.6;
  c = DefaultCase(flight, RangeRenderOptions());  // its survey: six targets placed irregularly
  c.id = "two-sizes";
  // The film is not in the folder: the survey's pixels are taken as measured.
  c.dir = std::filesystem::temp_directory_path() / ("ejectid_two_sizes_" + std::to_string(getpid()));
  c.ignition_frame = 10;
  c.camera = cases::CameraIntrinsics{cam.fx, cam.fy, cam.cx, cam.cy, {}};
  for (cases::SurveyTarget& t : c.survey) {
    const Eigen::Vector2d px = cam.Project({t.x_m, 0, t.z_m});
    t.u_px = px.x();
    t.v_px = px.y();
  }
  // The range case's head and base (0.17 m, SeatTargetsRange), and two more.
  c.targets.push_back({"side_hi", 0.10, kRangeSideY, 0.58, small_radius_m});
  c.targets.push_back({"side_lo", -0.06, kRangeSideY, 0.20, small_radius_m});
  std::mt19937 rng(5);
  std::normal_distribution<double> unit(0, 1);
  for (int f = 0; f < 400; ++f) {
    const SeatPose p = AnalyticZeroZeroPose((f - *c.ignition_frame) / c.fps);
    s.truth[f] = {p.p_WC.x(), p.p_WC.z(), PitchDeg(p.R_WS)};
    for (const cases::SeatTarget& t : c.targets) {
      const Eigen::Vector2d px = cam.Project(p.p_WC + p.R_WS * Eigen::Vector3d(t.x_es_m, t.y_es_m, t.z_es_m));
      const double sd = t.radius_m > 0.12 ? large_noise_px : small_noise_px;
      TrackPoint tp;
      tp.frame = f;
      tp.target = t.name;
      tp.u_px = px.x() + sd * unit(rng);
      tp.v_px = px.y() + sd * unit(rng);
      s.tracks.push_back(tp);
    }
  }
  return s;
}

// The sd of (measured - truth) / sigma per channel (about its mean).
Eigen::Vector3d NormalisedSd(const SizedTracks& s, const digitised::Record& r) {
  std::vector<Eigen::Vector3d> z;
  for (const digitised::Sample& smp : r.samples) {
    const Eigen::Vector3d& t = s.truth.at(std::stoi(smp.extra.at("frame")));
    z.emplace_back((smp.x_m - t.x()) / smp.sigma_x_m, (smp.z_m - t.y()) / smp.sigma_z_m,
                   (smp.theta_deg - t.z()) / smp.sigma_theta_deg);
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), ss = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : z) mean += v / static_cast<double>(z.size());
  for (const Eigen::Vector3d& v : z) ss += (v - mean).cwiseAbs2();
  return (ss / static_cast<double>(z.size() - 1)).cwiseSqrt();
}

// Targets of two sizes with different noise: each size's level comes out
// near its own noise (qa.size_noise, docs/accuracy/digitise.md "Sigma"),
// and the sigmas built from them are honest; one level pooled over all
// four targets would overstate the large targets', which fix most of the
// pose.
TEST(DigitiseSizeNoise, EachTargetSizeGetsItsOwnLevel) {
  const SizedTracks s = TracksOfTwoSizes(0.05, 0.15, 0.08);
  const DigitiseResult r = DigitiseTracks(s.c, s.tracks, "tracks.csv", DigitiseOptions{});
  ASSERT_GT(r.record.samples.size(), 390u) << r.qa.Summary();
  ASSERT_EQ(r.qa.size_noise.size(), 2u) << r.qa.Summary();
  // Numbered from the smallest radius up.
  EXPECT_DOUBLE_EQ(r.qa.size_noise[0].radius_m, 0.08);
  EXPECT_EQ(r.qa.size_noise[0].targets, (std::vector<std::string>{"side_hi", "side_lo"}));
  EXPECT_NEAR(r.qa.size_noise[0].noise_px, 0.15, 0.15 * 0.1);
  EXPECT_NEAR(r.qa.size_noise[1].noise_px, 0.05, 0.05 * 0.15);
  const Eigen::Vector3d sd = NormalisedSd(s, r.record);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sd[k], 1.0, 0.15) << "channel " << k << ": " << sd.transpose();
  // The pooled level lies between the two and is no size's own.
  EXPECT_GT(r.qa.sigma_px, 0.07);
  EXPECT_LT(r.qa.sigma_px, 0.14);
  std::cout << "levels " << r.qa.size_noise[0].noise_px << " px (0.08 m), " << r.qa.size_noise[1].noise_px
            << " px (0.17 m), pooled " << r.qa.sigma_px << " px; normalised sd " << sd.transpose() << "\n";
}

// One noise for all targets: the levels per size agree with the pooled
// one, and so do the sigmas, which are then those of the same tracks with
// all four targets one size (one level, pooled).
TEST(DigitiseSizeNoise, OneNoiseForAllSizesGivesThePooledSigmas) {
  const SizedTracks two = TracksOfTwoSizes(0.1, 0.1, 0.08);
  const SizedTracks one = TracksOfTwoSizes(0.1, 0.1, 0.17);
  const DigitiseResult r2 = DigitiseTracks(two.c, two.tracks, "tracks.csv", DigitiseOptions{});
  const DigitiseResult r1 = DigitiseTracks(one.c, one.tracks, "tracks.csv", DigitiseOptions{});
  ASSERT_EQ(r1.qa.size_noise.size(), 1u);
  ASSERT_EQ(r2.qa.size_noise.size(), 2u);
  EXPECT_NEAR(r1.qa.size_noise[0].noise_px, 0.1, 0.01);
  EXPECT_NEAR(r1.qa.sigma_px, 0.1, 0.01);
  for (const SizeNoiseQa& q : r2.qa.size_noise) EXPECT_NEAR(q.noise_px, r1.qa.sigma_px, 0.1 * r1.qa.sigma_px);
  ASSERT_EQ(r1.record.samples.size(), r2.record.samples.size());
  // The same pixels: the poses are equal, the sigmas within the levels' sampling.
  for (size_t i = 0; i < r1.record.samples.size(); ++i) {
    const digitised::Sample &a = r1.record.samples[i], &b = r2.record.samples[i];
    ASSERT_EQ(a.extra.at("frame"), b.extra.at("frame"));
    EXPECT_NEAR(b.x_m, a.x_m, 1e-9);
    EXPECT_NEAR(b.sigma_x_m / a.sigma_x_m, 1.0, 0.15) << "frame " << a.extra.at("frame");
    EXPECT_NEAR(b.sigma_z_m / a.sigma_z_m, 1.0, 0.15) << "frame " << a.extra.at("frame");
    EXPECT_NEAR(b.sigma_theta_deg / a.sigma_theta_deg, 1.0, 0.15) << "frame " << a.extra.at("frame");
  }
  const Eigen::Vector3d sd = NormalisedSd(one, r1.record);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(sd[k], 1.0, 0.15) << "channel " << k << ": " << sd.transpose();
}

}  // namespace
}  // namespace ejectid::footage
