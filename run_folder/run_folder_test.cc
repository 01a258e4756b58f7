#include "run_folder/run_folder.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/input_error.h"
#include "model/seat_definition.h"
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
  r.noise_correlation = {{"x_m", {0.5, 0.25, 0.1, 0.0}}, {"z_m", {}}, {"theta_deg", {0.3}}};
  r.noise_profile = RunReport::NoiseProfile{{0.1, 0.3, 0.5}, {{"z_m", {1.4, 1.0, 0.3}}}};
  r.systematic_error = SystematicError{0.0005, 0.0005, 0.02, 0.1};
  r.iterations = 17;
  r.priors = std::vector<PriorCheck>{{"T_I_N", 27000, 500, "N", 27400, 300, 1.1}};
  r.parameters[0].film = 1;
  r.parameters[0].film_case = "second";
  r.fixed[0].source = "weighed";
  r.candidates[0].own_signature = 0.8;
  r.candidates[0].likelihood_ratio = 120;
  r.candidates[0].detectable = Detectable{"eff_mass_kg", "kg", 4.4, 27.1};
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
  EXPECT_EQ(back.noise_correlation.at("x_m"), (std::vector<double>{0.5, 0.25, 0.1, 0.0}));
  EXPECT_TRUE(back.noise_correlation.at("z_m").empty());
  ASSERT_TRUE(back.noise_profile.has_value());
  EXPECT_EQ(back.noise_profile->t_s, (std::vector<double>{0.1, 0.3, 0.5}));
  EXPECT_EQ(back.noise_profile->factor.at("z_m"), (std::vector<double>{1.4, 1.0, 0.3}));
  EXPECT_EQ(back.noise_profile->factor.count("x_m"), 0u);
  ASSERT_EQ(back.films.size(), 1u);
  EXPECT_EQ(back.films[0].observation->targets.size(), 2u);
  EXPECT_EQ(back.parameters[0].film_case, "second");
  ASSERT_TRUE(back.candidates[0].detectable);
  EXPECT_EQ(back.candidates[0].detectable->parameter, "eff_mass_kg");
  EXPECT_EQ(back.candidates[0].detectable->smallest_named, 27.1);
}

TEST_F(RunFolderTest, ResidualsReadBackAndWrittenAgainAreTheSame) {
  const std::vector<ResidualRow> rows = ReadResidualsCsv(dir_ / "residuals.csv");
  ASSERT_FALSE(rows.empty());
  EXPECT_DOUBLE_EQ(rows[0].residual, rows[0].simulated - rows[0].measured);
  WriteResidualsCsv(rows, dir_ / "again.csv");
  EXPECT_EQ(Read(dir_ / "again.csv"), Read(dir_ / "residuals.csv"));
}

// One owner for the trajectory and events CSVs: what the writer puts down
// from a run through all four phases, the reader gives back, sample for
// sample, to the writer's precision; the descent's attitude stays empty.
TEST_F(RunFolderTest, ATrajectoryAndItsEventsWrittenFromARunAreReadBack) {
  const model::SeatDefinition def = model::BuiltinSeatDefinition("k36dm");
  const model::DenseRun run =
      model::RunDense(def, model::NominalParams(def, 0.0), model::Flight{}, {}, 8.0, 0.01);
  WriteTrajectoryCsv(run, dir_ / "trajectory.csv");
  WriteEventsCsv(run.sim, dir_ / "events.csv");
  const std::vector<TrajectoryRow> rows = ReadTrajectoryCsv(dir_ / "trajectory.csv");
  ASSERT_EQ(rows.size(), run.sim.samples.size());
  bool saw_descent = false;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const model::Sample<double>& s = run.sim.samples[i];
    EXPECT_NEAR(rows[i].t_s, s.t_s, 5e-5);
    EXPECT_EQ(rows[i].phase, std::to_string(static_cast<int>(s.phase)));
    EXPECT_NEAR(rows[i].x_m, s.p_WC(0), 5e-6);
    EXPECT_NEAR(rows[i].z_m, s.p_WC(2), 5e-6);
    EXPECT_NEAR(rows[i].nz_g, s.nz_g, 5e-5);
    if (s.phase == model::Phase::kDescent) {
      saw_descent = true;
      EXPECT_TRUE(std::isnan(rows[i].theta_deg)) << "t " << s.t_s;
    } else {
      EXPECT_NEAR(rows[i].theta_deg, s.theta_rad * 180.0 / M_PI, 5e-5);
    }
  }
  EXPECT_TRUE(saw_descent) << "the run should reach seat-man separation by 8 s";
  const std::vector<Event> events = ReadEventsCsv(dir_ / "events.csv");
  ASSERT_EQ(events.size(), run.sim.events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i].event, run.sim.events[i].name);
    EXPECT_NEAR(events[i].t_s, run.sim.events[i].t_s, 5e-7);
  }
}

// A trajectory CSV another tool wrote badly is named by file, line and column.
TEST_F(RunFolderTest, ABadTrajectoryCsvIsNamedByLineAndColumn) {
  const std::string header =
      "t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,vz_mps,nx_g,nz_g,fin_distance_m,dri\n";
  const std::string good = "0.0000,0,0,0,0,16,0,0,0,0,0,0,0,0\n";
  auto error_of = [&](const std::string& text) {
    const fs::path f = dir_ / "bad_trajectory.csv";
    std::ofstream(f, std::ios::binary) << text;
    try {
      ReadTrajectoryCsv(f);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("t_s,phase,x_m\n0,0,1\n").find("bad_trajectory.csv"), std::string::npos);
  const std::string x_bad = error_of(header + good + "0.0010,0,abc,0,0,16,0,0,0,0,0,0,0,0\n");
  EXPECT_NE(x_bad.find(":3"), std::string::npos) << x_bad;
  EXPECT_NE(x_bad.find("x_m"), std::string::npos) << x_bad;
  const std::string t_back = error_of(header + good + good);
  EXPECT_NE(t_back.find("not increasing"), std::string::npos) << t_back;
  EXPECT_NE(error_of(header + "0.0000,0,0,0,0,16,0,0,0,0,0,0,0\n"), "no error");  // a field short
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

// What a film can show of a candidate: each field checked and named.
TEST(RunReportParse, BadFieldsOfWhatACandidateCouldShowAreNamed) {
  const std::string head = R"({"format": "ejectid-report/1", "case": "c", "fit": {"parameters": []},
      "diagnosis": {"candidates": [{"id": "mass", "detectable": )";
  auto error_of = [&](const std::string& detectable) {
    try {
      ParseRunReport(head + detectable + "}]}}", "r.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of(R"({"parameter": "eff_mass_kg", "unit": "kg", "sigma": 4})")
                .find("r.json: diagnosis.candidates[0].detectable.smallest_named"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"parameter": "eff_mass_kg", "unit": "kg", "sigma": "4", "smallest_named": 20})")
                .find("diagnosis.candidates[0].detectable.sigma"),
            std::string::npos);
  EXPECT_NE(error_of("7").find("diagnosis.candidates[0].detectable"), std::string::npos);
  EXPECT_EQ(error_of("null"), "no error");  // not said
}

// The error ParseRunReport gives for a report whose fit has `key` set to
// `value` (JSON text); "no error" when it reads.
std::string FitKeyError(const std::string& key, const std::string& value) {
  try {
    ParseRunReport(R"({"format": "ejectid-report/1", "case": "c", "fit": {"parameters": [], ")" + key +
                       "\": " + value + "}}",
                   "r.json");
  } catch (const InputError& e) {
    return std::string(e.what());
  }
  return std::string("no error");
}

TEST(RunReportParse, BadNoiseCorrelationsAreNamed) {
  auto error_of = [](const std::string& corr) { return FitKeyError("noise_correlation", corr); };
  EXPECT_NE(error_of("[0.5]").find("r.json: fit.noise_correlation: expected an object"), std::string::npos);
  EXPECT_NE(error_of(R"({"x_m": 0.5})").find("fit.noise_correlation.x_m: expected an array"), std::string::npos);
  EXPECT_NE(error_of(R"({"x_m": [0.5, "a"]})").find("fit.noise_correlation.x_m[1]: expected a number"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"x_m": [1.5]})").find("fit.noise_correlation.x_m[0]: correlation 1.5 outside [0, 1]"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"x_m": [0.5, 0.2], "z_m": []})"), "no error");
  EXPECT_EQ(error_of("null"), "no error");  // not said
}

TEST(RunReportParse, BadNoiseProfilesAreNamed) {
  auto error_of = [](const std::string& along) { return FitKeyError("noise_profile", along); };
  EXPECT_NE(error_of("[1]").find("r.json: fit.noise_profile: expected an object"), std::string::npos);
  EXPECT_NE(error_of(R"({"x_m": [1]})").find("fit.noise_profile.t_s: missing"), std::string::npos);
  EXPECT_NE(error_of(R"({"t_s": [0.1, 0.1], "x_m": [1, 1]})").find("fit.noise_profile.t_s[1]: times must increase"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"t_s": [0.1, 0.3], "x_m": [1]})").find("fit.noise_profile.x_m: 1 factors for 2 times"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"t_s": [0.1, 0.3], "z_m": [1, 0]})").find("fit.noise_profile.z_m[1]: factor 0 is not"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"t_s": [0.1, "a"]})").find("fit.noise_profile.t_s[1]: expected a number"),
            std::string::npos);
  EXPECT_EQ(error_of(R"({"t_s": [0.1, 0.3], "x_m": [1.5, 0.5]})"), "no error");
  EXPECT_EQ(error_of("null"), "no error");  // not said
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
