#include "run_folder/run_folder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/input_error.h"
#include "reports/testing/synthetic_run.h"

namespace ejectid::run_folder {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class RunFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ejectid_run_folder_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    reports::testing::WriteSyntheticRun(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

// The reader keeps every field the writer writes: written again, the text
// is the same byte for byte.
TEST_F(RunFolderTest, ReportJsonReadBackAndWrittenAgainIsTheSame) {
  const std::string text = Read(dir_ / "report.json");
  const RunReport r = ParseRunReport(text, "report.json");
  EXPECT_EQ(r.parameters.size(), 5u);
  EXPECT_EQ(r.candidates.size(), 4u);
  ASSERT_TRUE(r.flight);
  EXPECT_EQ(r.flight->altitude_m, 2.6);
  EXPECT_FALSE(r.flight->wind_mps);
  EXPECT_EQ(FormatRunReport(r), text);
}

TEST_F(RunFolderTest, EveryFieldOfAJointRunSurvivesTheRoundTrip) {
  RunReport r = ParseRunReport(Read(dir_ / "report.json"), "report.json");
  r.noise_scale = {{"x_m", 1.2}, {"z_m", 0.9}, {"theta_deg", std::nan("")}};
  r.systematic_error = SystematicError{0.0005, 0.0005, 0.02, 0.1};
  r.iterations = 17;
  r.priors = std::vector<PriorCheck>{{"T_I_N", 27000, 500, "N", 27400, 300, 1.1}};
  r.parameters[0].film = 1;
  r.parameters[0].film_case = "second";
  r.fixed[0].source = "weighed";
  r.candidates[0].own_signature = 0.8;
  r.candidates[0].likelihood_ratio = 120;
  r.diagnosis_scope = "the first film";
  r.diagnosis_run = true;
  r.outcome = "effects";
  FilmSummary f;
  f.index = 1;
  f.case_id = "second";
  f.flight = FlightSummary{100, 2, 3, 4, 30, 5.0};
  f.n_obs = 300;
  f.rms = {{"x_m", 0.01}};
  f.nuisances = {"film_x_offset_m[1]"};
  f.observation =
      Observation{"rigid fit in the plane to seat targets", std::vector<double>{1, -30, 2}, {"head", "back"}};
  f.mismatch = std::vector<MismatchWindow>{{"z_m", 0.1, 0.2, "I (rails)", "why"}};
  f.files = "films/1";
  r.films = {f};
  const std::string once = FormatRunReport(r);
  const RunReport back = ParseRunReport(once, "report.json");
  EXPECT_EQ(FormatRunReport(back), once);
  EXPECT_TRUE(std::isnan(back.noise_scale.at("theta_deg")));  // null, read as not computed
  ASSERT_EQ(back.films.size(), 1u);
  EXPECT_EQ(back.films[0].observation->targets.size(), 2u);
  EXPECT_EQ(back.parameters[0].film_case, "second");
}

TEST_F(RunFolderTest, ResidualsReadBackAndWrittenAgainAreTheSame) {
  const std::vector<ResidualRow> rows = ReadResidualsCsv(dir_ / "residuals.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_DOUBLE_EQ(rows[0].residual, rows[0].simulated - rows[0].measured);
  WriteResidualsCsv(rows, dir_ / "again.csv");
  EXPECT_EQ(Read(dir_ / "again.csv"), Read(dir_ / "residuals.csv"));
}

TEST(RunReportParse, BadFieldsOfAFilmAreNamed) {
  const std::string head = R"({"format": "ejectid-report/1", "case": "c", "fit": {"parameters": []}, )";
  try {
    ParseRunReport(head + R"("films": [{"case": "c"}]})", "r.json");
    FAIL() << "a film without an index was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("r.json: films[0].index"), std::string::npos) << e.what();
  }
  try {
    ParseRunReport(head + R"("films": [{"index": 0, "observation": {"camera_m": [1, 2]}}]})", "r.json");
    FAIL() << "a camera of two coordinates was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("films[0].observation.camera_m"), std::string::npos) << e.what();
  }
  try {
    ParseRunReport(R"({"format": "ejectid-report/1", "case": "c", "fit": {"parameters": [],
                    "priors": [{"name": "T_I_N", "mean": "big"}]}})",
                   "r.json");
    FAIL() << "a prior's mean as text was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fit.priors[0].mean"), std::string::npos) << e.what();
  }
}

TEST(RunReportParse, AnUnknownBoundIsNamed) {
  try {
    ParseRunReport(R"({"format": "ejectid-report/1", "case": "c", "fit": {"parameters": [
                    {"name": "T_I_N", "value": 1, "at_bound": "sideways"}]}})",
                   "r.json");
    FAIL() << "an unknown bound was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fit.parameters[0].at_bound"), std::string::npos) << e.what();
  }
  const RunReport r = ParseRunReport(R"({"format": "ejectid-report/1", "case": "c", "fit": {"parameters": [
      {"name": "a", "value": 1, "at_bound": null}, {"name": "b", "value": 1, "at_bound": "upper"},
      {"name": "c", "value": 1}]}})",
                                     "r.json");
  EXPECT_EQ(r.parameters[0].at_bound, Bound::kNone);
  EXPECT_EQ(r.parameters[1].at_bound, Bound::kUpper);
  EXPECT_FALSE(r.parameters[2].at_bound) << "not said";
}

// The digitiser's summary: its figures picked out, a line not known kept.
TEST(FilmQaParse, FiguresArePickedOutAndEveryLineKept) {
  const FilmQa q = ParseFilmQa(
      "calibration: 5 survey targets, residual RMS 0.250 px (max 0.600), 1.9 mm (max 4.2)\n"
      "frames: 100 read of 101 announced, 1 unreadable; 97 measured, 2 of them suspect\n"
      "dropped frames after: 2 23 61\n"
      "not measured:\n"
      "  target lost: 3 frames\n"
      "something new: 7\n");
  EXPECT_EQ(q.survey_targets, 5);
  EXPECT_EQ(q.calib_rms_mm, 1.9);
  EXPECT_EQ(q.measured, 97);
  EXPECT_EQ(q.dropped_after_frames, (std::vector<int>{23, 61}));
  ASSERT_EQ(q.not_measured.size(), 1u);
  EXPECT_EQ(q.not_measured[0].first, "target lost");
  EXPECT_EQ(q.lines.back(), "something new: 7");
}

}  // namespace
}  // namespace ejectid::run_folder
