#include "reports/envelope_report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <sstream>

#include "common/input_error.h"
#include "reports/testing/synthetic_run.h"

namespace ejectid::reports {
namespace {
namespace fs = std::filesystem;

class EnvelopeReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "ejectid-envelope-test-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::string Read(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path dir_;
};

TEST_F(EnvelopeReportTest, SummaryOfAKnownTrajectory) {
  const fs::path csv = dir_ / "t.csv";
  std::ofstream(csv) << "t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,vz_mps,nx_g,"
                        "nz_g,fin_distance_m,dri\n"
                        "0.0,rocket,0,0,0,16,0,0,0,0,0,12,8.0,3\n"
                        "0.5,ballistic,1,-0.4,6.5,0,0,0,0,0,0,1,5.5,17\n"
                        "1.0,ballistic,2,0.3,-2.5,-20,0,0,0,0,0,0,9.0,2\n";
  const EnvelopeSummary s = SummariseTrajectory(csv);
  EXPECT_DOUBLE_EQ(s.apex_z_m, 6.5);
  EXPECT_DOUBLE_EQ(s.apex_t_s, 0.5);
  EXPECT_DOUBLE_EQ(s.lowest_z_m, -2.5);
  EXPECT_DOUBLE_EQ(s.min_safe_height_m, 2.5);
  EXPECT_DOUBLE_EQ(s.fin_min_distance_m, 5.5);
  EXPECT_DOUBLE_EQ(s.fin_min_t_s, 0.5);
  EXPECT_DOUBLE_EQ(s.max_abs_y_m, 0.4);
  EXPECT_DOUBLE_EQ(s.peak_nz_g, 12);
  EXPECT_DOUBLE_EQ(s.peak_dri, 17);
}

TEST_F(EnvelopeReportTest, SweepHasEveryPlotAndTheInvertedSeatNeedsHeight) {
  const auto conditions = testing::WriteSyntheticEnvelope(dir_);
  WriteEnvelopeReport(dir_, conditions);
  const std::string html = Read(dir_ / "envelope.html");
  std::set<std::string> plots;
  for (size_t at = html.find("data-plot=\""); at != std::string::npos; at = html.find("data-plot=\"", at + 1))
    plots.insert(html.substr(at + 11, html.find('"', at + 11) - at - 11));
  const std::set<std::string> expected = {
      "envelope_zx",           "envelope_pitch", "envelope_fin",
      "envelope_lateral",      "envelope_apex",  "envelope_min_safe_height",
      "band_x_rel_aircraft_m", "band_z_m",       "band_theta_deg"};
  EXPECT_EQ(plots, expected);
  EXPECT_EQ(html.find("Plot not drawn"), std::string::npos);
  for (const auto& c : conditions) EXPECT_NE(html.find(c.label), std::string::npos) << c.label;

  // Upright, the seat rises: no height needed. Inverted, it is driven down.
  const EnvelopeSummary upright = SummariseTrajectory(conditions[0].trajectory_csv);
  const EnvelopeSummary inverted = SummariseTrajectory(conditions[2].trajectory_csv);
  ASSERT_EQ(conditions[2].bank_deg, 180.0);
  EXPECT_GT(upright.apex_z_m, 10.0);
  EXPECT_EQ(upright.min_safe_height_m, 0.0);
  EXPECT_GT(inverted.min_safe_height_m, 10.0);
  // Banked 90°, the seat leaves sideways.
  ASSERT_EQ(conditions[1].bank_deg, 90.0);
  EXPECT_GT(SummariseTrajectory(conditions[1].trajectory_csv).max_abs_y_m, 5.0);
}

TEST_F(EnvelopeReportTest, MalformedInputsAreNamed) {
  auto conditions = testing::WriteSyntheticEnvelope(dir_);
  std::ofstream(dir_ / "bands.csv") << "t_s,quantity,p05,p50,p95\n0.1,z_m,3,2,4\n";
  try {
    WriteEnvelopeReport(dir_, conditions);
    ADD_FAILURE() << "unordered percentiles accepted";
  } catch (const InputError& e) {
    EXPECT_NE(e.where().find("bands.csv:2"), std::string::npos) << e.where();
  }
  fs::remove(conditions[1].trajectory_csv);
  try {
    WriteEnvelopeReport(dir_, conditions);
    ADD_FAILURE() << "missing trajectory accepted";
  } catch (const InputError& e) {
    EXPECT_NE(e.where().find(conditions[1].trajectory_csv.filename().string()), std::string::npos);
  }
  EXPECT_THROW(WriteEnvelopeReport(dir_, {}), InputError);
  EXPECT_FALSE(fs::exists(dir_ / "envelope.html"));
}

}  // namespace
}  // namespace ejectid::reports
