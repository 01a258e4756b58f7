#include "reports/calibration_report.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/input_error.h"
#include "reports/testing/synthetic_run.h"

namespace ejectid::reports {
namespace {
namespace fs = std::filesystem;

class CalibrationReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "ejectid-report-test-XXXXXX").string();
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
  static void Write(const fs::path& file, const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
  }
  // Runs the writer and returns the InputError's `where`, or "" if none.
  std::string WhereItFails() {
    try {
      WriteCalibrationReport(dir_);
    } catch (const InputError& e) {
      return e.where();
    }
    return "";
  }

  fs::path dir_;
};

// Attribute values of every `attribute="..."` in `html` (std::regex would
// recurse through the megabytes of base64 and overflow the stack).
std::vector<std::string> AttributeValues(const std::string& html, const std::string& attribute) {
  std::vector<std::string> out;
  const std::string key = attribute + "=\"";
  for (size_t at = html.find(key); at != std::string::npos; at = html.find(key, at)) {
    at += key.size();
    out.push_back(html.substr(at, html.find('"', at) - at));
  }
  return out;
}

std::set<std::string> Captures(const std::string& html, const std::string& attribute) {
  const auto values = AttributeValues(html, attribute);
  return {values.begin(), values.end()};
}

std::string Base64Decode(const std::string& in) {
  static const std::string kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned buffer = 0;
  int bits = 0;
  for (char c : in) {
    const size_t v = kAlphabet.find(c);
    if (v == std::string::npos) break;  // padding
    buffer = buffer << 6 | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>(buffer >> bits & 0xff);
    }
  }
  return out;
}

TEST_F(CalibrationReportTest, FullRunHasEverySectionAndPlot) {
  testing::WriteSyntheticRun(dir_);
  WriteCalibrationReport(dir_);
  const std::string html = Read(dir_ / "report.html");

  EXPECT_NE(html.find("misses a nose-down kick at headrest release"), std::string::npos);
  EXPECT_NE(html.find("synthetic-ground-01"), std::string::npos);
  EXPECT_NE(html.find("K-36DM"), std::string::npos);
  EXPECT_NE(html.find("headwind not measured"), std::string::npos);
  for (const char* section :
       {"run", "qa", "film", "residuals", "parameters", "assumptions", "films", "effects", "loads", "trace"})
    EXPECT_NE(html.find(fmt::format("<section id=\"{}\">", section)), std::string::npos) << section;
  const std::set<std::string> expected_plots = {"film_x",
                                                "film_z",
                                                "film_pitch",
                                                "trajectory_zx",
                                                "residuals_nominal",
                                                "residuals_after_headrest_impulse",
                                                "residuals_final",
                                                "correlation",
                                                "thrust",
                                                "loads_n",
                                                "loads_dri",
                                                "fin_distance"};
  EXPECT_EQ(Captures(html, "data-plot"), expected_plots);
  EXPECT_EQ(Captures(html, "data-frame").size(), 3u);
  EXPECT_EQ(html.find("Plot not drawn"), std::string::npos);
  EXPECT_EQ(html.find("not available"), std::string::npos);

  // Each plot is a real SVG, and the heat map names its parameters.
  const std::vector<std::string> ids = AttributeValues(html, "data-plot");
  const std::vector<std::string> sources = AttributeValues(html, "src");
  std::vector<std::string> svgs;
  const std::string svg_prefix = "data:image/svg+xml;base64,";
  for (const auto& src : sources)
    if (src.rfind(svg_prefix, 0) == 0) svgs.push_back(Base64Decode(src.substr(svg_prefix.size())));
  ASSERT_EQ(svgs.size(), ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    EXPECT_NE(svgs[i].find("<svg"), std::string::npos) << ids[i];
    EXPECT_NE(svgs[i].find("</svg>"), std::string::npos) << ids[i];
    EXPECT_NE(svgs[i].find("<path"), std::string::npos) << ids[i] << " has no curves";
  }
  auto svg_of = [&](const std::string& id) {
    return svgs[std::find(ids.begin(), ids.end(), id) - ids.begin()];
  };
  EXPECT_NE(svg_of("correlation").find("Iy_kgm2"), std::string::npos);
  EXPECT_NE(svg_of("film_pitch").find("headrest_release"), std::string::npos);
  EXPECT_NE(svg_of("loads_dri").find("short-duration limit 15"), std::string::npos);

  // The numbers behind the plots.
  for (const char* text :
       {"T_I_N", "CdS_m2", "[2.687e+04, 2.809e+04]", "+330 (+1.2 %), +1.1σ", "Iy_kgm2</b>, <b>Cm_q",
        "the film fixes only their ratio", "m_seat_kg", "7 of 8 starts agreed", "drogue_early",
        "badge rejected", "indistinguishable", "a constant extra lift", "headrest_impulse_Nms", "rail_exit",
        "Nearest approach to the fin"})
    EXPECT_NE(html.find(text), std::string::npos) << text;
  // report.json's determined: false is shown as such.
  EXPECT_NE(html.find("<tr class=\"undetermined\"><td>Iy_kgm2</td>"), std::string::npos);
  EXPECT_NE(html.find("<tr class=\"determined\"><td>T_I_N</td>"), std::string::npos);

  // What a signature needs: the film's QA, the fit's assumptions, every
  // film of the joint fit, the rail-exit state and the trace to the inputs.
  for (const char* text :
       {"residual RMS 0.412 px (max 0.731), 3.1 mm (max 5.6)", "318 measured, 6 of them suspect",
        "after frame 23", "seat hidden by smoke: 3", "frame 10.02 (found from the flash)",
        "the flash puts ignition 0.4 frames after", "26000 ± 500 N", "<b>conflict</b> 3.4 σ",
        "Noise scale found", "<td class=\"num\">1.3</td>", "<b>Cm_q</b> (upper)", "at its upper bound",
        "synthetic-ground-02", "film_x_offset_m[1]", "Speed of C", "Pitch rate", "0123456789ab",
        "ejectid identify case --out run",
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"})
    EXPECT_NE(html.find(text), std::string::npos) << text;

  // Self-contained: nothing to fetch.
  for (const char* attribute : {"src", "href"})
    for (const auto& value : AttributeValues(html, attribute))
      EXPECT_TRUE(value.rfind("data:", 0) == 0 || value.rfind("#", 0) == 0)
          << attribute << "=" << value.substr(0, 80);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("@media print"), std::string::npos);
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos)
        << "temporary left behind: " << entry.path();
}

TEST_F(CalibrationReportTest, RunWithOptionalPartsMissingStillBuilds) {
  testing::SyntheticRunOptions options;
  options.with_optional_parts = false;
  testing::WriteSyntheticRun(dir_, options);
  WriteCalibrationReport(dir_);
  const std::string html = Read(dir_ / "report.html");
  for (const char* text :
       {"Verdict: not available", "<th>Seat</th><td>not available", "Event timeline: not available",
        "Film frames (frames/*.png): not available", "Correlation matrix: not available",
        "Candidate effects: not available", "Load summary (report.json: loads): not available",
        "Load and fin-distance plots (trajectory_final.csv): not available"})
    EXPECT_NE(html.find(text), std::string::npos) << text;
  // The film and residuals are still plotted, the model from residuals.csv.
  const std::set<std::string> plots = Captures(html, "data-plot");
  for (const char* plot :
       {"film_x", "film_z", "film_pitch", "trajectory_zx", "residuals_nominal", "residuals_final"})
    EXPECT_TRUE(plots.count(plot)) << plot;
  EXPECT_FALSE(plots.count("loads_n"));
  EXPECT_FALSE(plots.count("correlation"));
}

// A diagnosis that kept nothing because nothing explains the mismatch must
// not read as "the nominal model was kept" alone.
TEST_F(CalibrationReportTest, AnUnexplainedMismatchIsNotReportedAsAFit) {
  testing::WriteSyntheticRun(dir_);
  nlohmann::json report = nlohmann::json::parse(Read(dir_ / "report.json"));
  report["diagnosis"]["effects_added"] = nlohmann::json::array();
  report["diagnosis"].erase("fallback");
  report["diagnosis"]["outcome"] = "unexplained";
  Write(dir_ / "report.json", report.dump());
  WriteCalibrationReport(dir_);
  const std::string html = Read(dir_ / "report.html");
  EXPECT_NE(html.find("but it does not fit this film"), std::string::npos);
  EXPECT_EQ(html.find("None: the nominal model was kept.</p>"), std::string::npos);
}

TEST_F(CalibrationReportTest, MalformedReportJsonIsNamed) {
  testing::WriteSyntheticRun(dir_);
  Write(dir_ / "report.json", "{\"format\": \"ejectid-report/1\", \"case\": ");
  EXPECT_NE(WhereItFails().find("report.json"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "report.html"));
}

TEST_F(CalibrationReportTest, WrongFieldTypeNamesTheField) {
  testing::WriteSyntheticRun(dir_);
  std::string json = Read(dir_ / "report.json");
  const std::string from = "\"value\": 19850.0";
  ASSERT_NE(json.find(from), std::string::npos);
  json.replace(json.find(from), from.size(), "\"value\": \"big\"");
  Write(dir_ / "report.json", json);
  const std::string where = WhereItFails();
  EXPECT_NE(where.find("report.json"), std::string::npos) << where;
  EXPECT_NE(where.find("fit.parameters[1].value"), std::string::npos) << where;
}

TEST_F(CalibrationReportTest, MissingRequiredPartsAreNamed) {
  testing::WriteSyntheticRun(dir_);
  fs::remove(dir_ / "residuals.csv");
  EXPECT_NE(WhereItFails().find("residuals.csv"), std::string::npos);
  testing::WriteSyntheticRun(dir_);
  fs::remove(dir_ / "report.json");
  EXPECT_NE(WhereItFails().find("report.json"), std::string::npos);
  testing::WriteSyntheticRun(dir_);
  Write(dir_ / "report.json", "{\"format\": \"ejectid-report/1\", \"case\": \"c\"}");
  EXPECT_NE(WhereItFails().find("report.json: fit"), std::string::npos);
}

TEST_F(CalibrationReportTest, MalformedCsvNamesFileAndLine) {
  testing::WriteSyntheticRun(dir_);
  std::string csv = Read(dir_ / "residuals.csv");
  const size_t line3 = csv.find('\n', csv.find('\n', csv.find('\n') + 1) + 1) + 1;
  csv.insert(line3, "final,0.5,z_m,abc,1,1,1,rocket\n");
  Write(dir_ / "residuals.csv", csv);
  EXPECT_NE(WhereItFails().find("residuals.csv:4"), std::string::npos);

  testing::WriteSyntheticRun(dir_);
  Write(dir_ / "trajectory_final.csv", "t_s,phase,x_m\n0,rocket,1\n");
  EXPECT_NE(WhereItFails().find("trajectory_final.csv"), std::string::npos);
}

TEST_F(CalibrationReportTest, CorrelationOfWrongShapeIsNamed) {
  testing::WriteSyntheticRun(dir_);
  std::string json = Read(dir_ / "report.json");
  const std::string from = "\"names\": [";
  json.replace(json.find(from), from.size(), "\"names\": [\"extra\", ");
  Write(dir_ / "report.json", json);
  EXPECT_NE(WhereItFails().find("fit.correlation.matrix"), std::string::npos);
}

// What identify writes when parts of a fit fail: NaN as JSON null, and the
// attitude left blank under the parachute. The report shows gaps, not errors.
TEST_F(CalibrationReportTest, NullsAndBlankAttitudeAreShownAsGaps) {
  testing::WriteSyntheticRun(dir_);
  std::string json = Read(dir_ / "report.json");
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"\"value\": 19850.0", "\"value\": null"}, {"0.97", "null"}}) {
    ASSERT_NE(json.find(from), std::string::npos) << from;
    json.replace(json.find(from), from.size(), to);
  }
  Write(dir_ / "report.json", json);
  std::istringstream in(Read(dir_ / "trajectory_final.csv"));
  std::string line, csv;
  std::getline(in, line);
  csv = line + "\n";
  while (std::getline(in, line)) {
    if (std::stod(line) > 1.5) {  // t_s,phase,x,y,z,<theta,phi,psi blank>,...
      std::vector<std::string> f;
      std::stringstream fields(line);
      for (std::string field; std::getline(fields, field, ',');) f.push_back(field);
      f[5] = f[6] = f[7] = "";
      line.clear();
      for (size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
    }
    csv += line + "\n";
  }
  Write(dir_ / "trajectory_final.csv", csv);
  WriteCalibrationReport(dir_);
  const std::string html = Read(dir_ / "report.html");
  EXPECT_NE(html.find("<td>T_II_N</td><td class=\"num\">–</td>"), std::string::npos);
  EXPECT_EQ(html.find("Plot not drawn"), std::string::npos);
  EXPECT_EQ(html.find(">nan<"), std::string::npos);
}

}  // namespace
}  // namespace ejectid::reports
