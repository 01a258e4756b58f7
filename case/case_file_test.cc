#include "case/case_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "common/input_error.h"

namespace ejectid::cases {
namespace {

namespace fs = std::filesystem;

// The spec's example (docs/formats.md), with its `dist`
// placeholders replaced by numbers, since `[k1, ...]` only names them.
constexpr char kSpecExample[] = R"(format: ejectid-case/1
id: range-2018-03            # free text, used in reports
seat: k36dm                  # built-in seat definition, or `seat.yaml`
film:
  file: film.mkv
  fps: 500.0                 # nominal frame rate
  ignition_frame: 12.0       # frame (fractional allowed) at t = 0;
                             # omit it and the tool finds the flash
camera:                      # optional: OpenCV pinhole + distortion
  fx: 1450.0
  fy: 1450.0
  cx: 640.0
  cy: 360.0
  dist: [-0.1, 0.01, 0.0, 0.0, 0.0] # optional
survey:                      # >= 4 reference targets in the plane y = 0
  - {name: P1, x_m: -6.0, z_m: 0.0, radius_m: 0.35, u_px: 1101.0, v_px: 655.1}
  - {name: P2, x_m: 14.0, z_m: 0.0, radius_m: 0.35, u_px: 212.4, v_px: 650.2}
  - {name: P3, x_m: -6.0, z_m: 30.0, radius_m: 0.35}  # u_px/v_px optional:
  - {name: P4, x_m: 14.0, z_m: 30.0, radius_m: 0.35}  # a guess, a few px off
targets:                     # targets on the seat, seat axes, origin at C
  - {name: head, x_es_m: 0.10, y_es_m: 0.30, z_es_m: 0.95, radius_m: 0.06}
  - {name: base, x_es_m: 0.35, y_es_m: 0.30, z_es_m: 0.05, radius_m: 0.06}
flight:                      # the aircraft at the moment of ignition
  speed_mps: 0.0
  alpha_deg: 0.0
  pitch_deg: 0.0
  bank_deg: 0.0
  altitude_m: 2.6            # height of C0 above the ground at ignition
                             # (on the runway: the cockpit's height)
  wind_mps: null             # headwind if measured; null: unknown
atmosphere:                  # optional; ISA sea level when absent
  temperature_K: 288.15
  pressure_Pa: 101325.0
)";

// The same case with one line's text replaced (the first match of `from`).
std::string Edited(const std::string& from, const std::string& to) {
  std::string s = kSpecExample;
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// The message of the InputError that read() throws; a test failure if it
// throws none.
template <typename Read>
std::string InputErrorOf(const Read& read, const std::string& input) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for:\n" << input;
  return "";
}

std::string ErrorOf(const std::string& text) {
  return InputErrorOf([&] { ParseCase(text, "case.yaml"); }, text);
}

// The message names the file, the field, and says what is wrong.
#define EXPECT_ERROR(text, field_re, what_re)                                                           \
  do {                                                                                                  \
    const std::string msg = ErrorOf(text);                                                              \
    EXPECT_TRUE(std::regex_search(                                                                      \
        msg, std::regex(std::string("^case\\.yaml: ") + field_re + "( \\(line \\d+\\))?: " + what_re))) \
        << msg;                                                                                         \
  } while (0)

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ejectid_case_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(CaseFileTest, ParsesSpecExample) {
  const Case c = ParseCase(kSpecExample, "case.yaml");
  EXPECT_EQ(c.format, "ejectid-case/1");
  EXPECT_EQ(c.id, "range-2018-03");
  EXPECT_EQ(c.seat, "k36dm");
  EXPECT_EQ(c.film_file, "film.mkv");
  EXPECT_DOUBLE_EQ(c.fps, 500.0);
  ASSERT_TRUE(c.ignition_frame.has_value());
  EXPECT_DOUBLE_EQ(*c.ignition_frame, 12.0);
  ASSERT_TRUE(c.camera.has_value());
  EXPECT_DOUBLE_EQ(c.camera->cy, 360.0);
  EXPECT_EQ(c.camera->dist.size(), 5u);
  ASSERT_EQ(c.survey.size(), 4u);
  EXPECT_EQ(c.survey[1].name, "P2");
  EXPECT_DOUBLE_EQ(*c.survey[1].u_px, 212.4);
  EXPECT_FALSE(c.survey[2].u_px.has_value());
  ASSERT_EQ(c.targets.size(), 2u);
  EXPECT_DOUBLE_EQ(c.targets[0].z_es_m, 0.95);
  EXPECT_DOUBLE_EQ(c.flight.altitude_m, 2.6);
  EXPECT_FALSE(c.flight.wind_mps.has_value());
  ASSERT_TRUE(c.atmosphere.has_value());
  EXPECT_DOUBLE_EQ(c.atmosphere->pressure_Pa, 101325.0);
}

TEST(CaseFileTest, ParsesJson) {
  const Case c = ParseCase(R"({"format": "ejectid-case/1", "id": "j",
    "film": {"file": "frames", "fps": 1000},
    "survey": [{"name": "A", "x_m": 0, "z_m": 0, "radius_m": 0.3},
               {"name": "B", "x_m": 10, "z_m": 0, "radius_m": 0.3},
               {"name": "C", "x_m": 0, "z_m": 10, "radius_m": 0.3},
               {"name": "D", "x_m": 10, "z_m": 10, "radius_m": 0.3}],
    "targets": [{"name": "h", "x_es_m": 0, "y_es_m": 0.3, "z_es_m": 1, "radius_m": 0.05}],
    "flight": {"speed_mps": 120, "alpha_deg": 2, "pitch_deg": 3, "bank_deg": 0,
               "altitude_m": 500, "wind_mps": 4.5}})",
                           "case.yaml");
  EXPECT_EQ(c.seat, "k36dm");  // the default when left out
  EXPECT_DOUBLE_EQ(c.fps, 1000.0);
  EXPECT_FALSE(c.ignition_frame.has_value());
  EXPECT_FALSE(c.camera.has_value());
  EXPECT_FALSE(c.atmosphere.has_value());
  EXPECT_DOUBLE_EQ(*c.flight.wind_mps, 4.5);
}

TEST(CaseFileTest, WriteThenReadRoundTripsExactly) {
  Case c = ParseCase(kSpecExample, "case.yaml");
  c.id = "odd \"id\": with\\ colon";
  c.flight.wind_mps = -3.0 / 7.0;  // needs all 17 digits
  c.survey[0].x_m = 0.1 + 0.2;
  c.fps = 1.0 / 3.0;
  const fs::path dir = TempDir("round_trip");
  WriteCase(c, dir);
  const Case back = ReadCase(dir);
  EXPECT_EQ(back.dir, dir);
  EXPECT_EQ(back.id, c.id);
  EXPECT_EQ(back.fps, c.fps);
  EXPECT_EQ(back.ignition_frame, c.ignition_frame);
  EXPECT_EQ(back.camera->dist, c.camera->dist);
  ASSERT_EQ(back.survey.size(), c.survey.size());
  for (size_t i = 0; i < c.survey.size(); ++i) {
    EXPECT_EQ(back.survey[i].name, c.survey[i].name);
    EXPECT_EQ(back.survey[i].x_m, c.survey[i].x_m);
    EXPECT_EQ(back.survey[i].z_m, c.survey[i].z_m);
    EXPECT_EQ(back.survey[i].u_px, c.survey[i].u_px);
    EXPECT_EQ(back.survey[i].v_px, c.survey[i].v_px);
  }
  EXPECT_EQ(back.targets[1].x_es_m, c.targets[1].x_es_m);
  EXPECT_EQ(back.flight.wind_mps, c.flight.wind_mps);
  EXPECT_EQ(back.atmosphere->temperature_K, c.atmosphere->temperature_K);
  // The file path itself works as well as the folder.
  EXPECT_EQ(ReadCase(dir / "case.yaml").id, c.id);
  // No temporary is left beside it.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.is_regular_file();
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(CaseFileTest, RoundTripsWithoutOptionalParts) {
  Case c = ParseCase(kSpecExample, "case.yaml");
  c.camera.reset();
  c.atmosphere.reset();
  c.ignition_frame.reset();
  const fs::path dir = TempDir("optional");
  WriteCase(c, dir);
  const Case back = ReadCase(dir);
  EXPECT_FALSE(back.camera.has_value());
  EXPECT_FALSE(back.atmosphere.has_value());
  EXPECT_FALSE(back.ignition_frame.has_value());
  fs::remove_all(dir);
}

TEST(CaseFileTest, MissingFileNamesIt) {
  const fs::path dir = TempDir("missing");
  try {
    ReadCase(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), (dir / "case.yaml").string());
    EXPECT_EQ(e.reason(), "no such file");
  }
  fs::remove_all(dir);
}

TEST(CaseFileTest, RejectsEmptyFile) {
  EXPECT_EQ(ErrorOf(""), "case.yaml: empty file");
  EXPECT_EQ(ErrorOf("# only a comment\n"), "case.yaml: empty file");
}

TEST(CaseFileTest, RejectsNonMapTopLevel) {
  EXPECT_EQ(ErrorOf("- a\n- b\n"), "case.yaml: expected a map of fields at the top level");
}

TEST(CaseFileTest, RejectsYamlSyntaxNamingLine) {
  const std::string msg = ErrorOf("format: ejectid-case/1\nid: [unclosed\n");
  EXPECT_TRUE(std::regex_search(msg, std::regex("^case\\.yaml:\\d+: column \\d+: not valid YAML"))) << msg;
}

TEST(CaseFileTest, RejectsMissingFields) {
  EXPECT_ERROR(Edited("id: range-2018-03", ""), "id", "missing field");
  EXPECT_ERROR(Edited("  fps: 500.0", ""), "film\\.fps", "missing field");
  EXPECT_ERROR(Edited("  altitude_m: 2.6", ""), "flight\\.altitude_m", "missing field");
  EXPECT_ERROR(Edited(", radius_m: 0.35}  # u_px/v_px optional:", "}"), "survey\\[2\\]\\.radius_m",
               "missing field");
  EXPECT_ERROR(Edited("name: base, ", ""), "targets\\[1\\]\\.name", "missing field");
}

TEST(CaseFileTest, RejectsWrongTypes) {
  EXPECT_ERROR(Edited("x_m: -6.0, z_m: 30.0", "x_m: -6.0, z_m: high"), "survey\\[2\\]\\.z_m",
               "expected a number, got 'high'");
  EXPECT_ERROR(Edited("  fps: 500.0", "  fps: [500]"), "film\\.fps", "expected a number");
  EXPECT_ERROR(Edited("  file: film.mkv", "  file: {a: 1}"), "film\\.file", "expected text");
  EXPECT_ERROR(
      std::regex_replace(std::string(kSpecExample), std::regex("film:\n(  .*\n|\\s+#.*\n)*"), "film: 3\n"),
      "film", "expected a map of fields");
  EXPECT_ERROR(Edited("  dist: [-0.1, 0.01, 0.0, 0.0, 0.0]", "  dist: [-0.1, x, 0.0, 0.0, 0.0]"),
               "camera\\.dist\\[1\\]", "expected a number");
  EXPECT_ERROR(Edited("targets:", "targets: 7\nx:"), "x", "unknown field 'x'");
}

TEST(CaseFileTest, RejectsUnknownFieldsNamingTheKeyAndLine) {
  // A misspelt ignition frame must not read as absent (which would switch
  // the time base to the flash).
  const std::string msg = ErrorOf(Edited("  ignition_frame: 12.0", "  ignition_fram: 12.0"));
  EXPECT_EQ(msg.rfind("case.yaml: film.ignition_fram (line 7): unknown field 'ignition_fram'", 0), 0u) << msg;
  EXPECT_ERROR(Edited("flight:", "flihgt: {}\nflight:"), "flihgt", "unknown field 'flihgt'");
  EXPECT_ERROR(Edited("  fx: 1450.0", "  f: 1450.0"), "camera\\.f", "unknown field 'f'");
  EXPECT_ERROR(Edited("radius_m: 0.35, u_px: 212.4", "radius_m: 0.35, u: 212.4"), "survey\\[1\\]\\.u",
               "unknown field 'u'");
  EXPECT_ERROR(Edited("y_es_m: 0.30, z_es_m: 0.05", "y_m: 0.30, z_es_m: 0.05"), "targets\\[1\\]\\.y_m",
               "unknown field 'y_m'");
  EXPECT_ERROR(Edited("  wind_mps: null", "  wind: 3"), "flight\\.wind", "unknown field 'wind'");
  EXPECT_ERROR(Edited("  pressure_Pa: 101325.0", "  pressure_hPa: 1013.25"), "atmosphere\\.pressure_hPa",
               "unknown field");
  EXPECT_ERROR(Edited("  fx: 1450.0", "  ? [a]\n  : 1\n  fx: 1450.0"), "camera", "a key must be plain text");
}

TEST(CaseFileTest, ImageGuessesOfTheSurveyAreOptional) {
  std::string text = kSpecExample;
  text = std::regex_replace(text, std::regex(", u_px: [0-9.]+, v_px: [0-9.]+"), "");
  const Case c = ParseCase(text, "case.yaml");
  ASSERT_EQ(c.survey.size(), 4u);
  for (const SurveyTarget& t : c.survey) EXPECT_FALSE(t.u_px || t.v_px) << t.name;
  EXPECT_EQ(ParseCase(FormatCase(c), "again.yaml").survey[0].u_px, std::nullopt);
}

TEST(CaseFileTest, RejectsNanAndInf) {
  EXPECT_ERROR(Edited("  fps: 500.0", "  fps: .nan"), "film\\.fps", "'\\.nan' is not a finite number");
  EXPECT_ERROR(Edited("  cx: 640.0", "  cx: -.inf"), "camera\\.cx", "'-\\.inf' is not a finite number");
  EXPECT_ERROR(Edited("  wind_mps: null", "  wind_mps: nan"), "flight\\.wind_mps", "'nan' is not a finite");
  EXPECT_ERROR(Edited("  fps: 500.0", "  fps: 1e999"), "film\\.fps", "'1e999' is out of range");
}

TEST(CaseFileTest, RejectsOutOfRange) {
  EXPECT_ERROR(Edited("  fps: 500.0", "  fps: 0"), "film\\.fps", "must be > 0, got 0");
  EXPECT_ERROR(Edited("  fps: 500.0", "  fps: -25"), "film\\.fps", "must be > 0");
  EXPECT_ERROR(Edited("radius_m: 0.06}\n  - {name: base", "radius_m: 0}\n  - {name: base"),
               "targets\\[0\\]\\.radius_m", "must be > 0");
  EXPECT_ERROR(Edited("P2, x_m: 14.0, z_m: 0.0, radius_m: 0.35", "P2, x_m: 14.0, z_m: 0.0, radius_m: -1"),
               "survey\\[1\\]\\.radius_m", "must be > 0");
  EXPECT_ERROR(Edited("  fx: 1450.0", "  fx: 0"), "camera\\.fx", "must be > 0");
  EXPECT_ERROR(Edited("  altitude_m: 2.6", "  altitude_m: -5"), "flight\\.altitude_m",
               "must be in \\[0, 30000\\]");
  EXPECT_ERROR(Edited("  pressure_Pa: 101325.0", "  pressure_Pa: 0"), "atmosphere\\.pressure_Pa",
               "must be > 0");
  EXPECT_ERROR(Edited("  dist: [-0.1, 0.01, 0.0, 0.0, 0.0]", "  dist: [-0.1, 0.01]"), "camera\\.dist",
               "expected 4, 5, 8, 12 or 14 coefficients");
}

TEST(CaseFileTest, RejectsHugeValues) {
  EXPECT_ERROR(Edited("x_m: -6.0, z_m: 30.0", "x_m: -6.0e12, z_m: 30.0"), "survey\\[2\\]\\.x_m",
               "-6\\.0e12 is implausibly large");
}

TEST(CaseFileTest, RejectsFewerThanFourSurveyTargets) {
  EXPECT_ERROR(Edited("  - {name: P4, x_m: 14.0, z_m: 30.0, radius_m: 0.35}", ""), "survey",
               "needs at least 4 targets to calibrate the camera, got 3");
}

TEST(CaseFileTest, RejectsCollinearSurvey) {
  std::string s = Edited("P3, x_m: -6.0, z_m: 30.0", "P3, x_m: 2.0, z_m: 0.0");
  s.replace(s.find("P4, x_m: 14.0, z_m: 30.0"), 24, "P4, x_m: 30.0, z_m: 0.0");
  EXPECT_ERROR(s, "survey", "targets lie on one line");
}

TEST(CaseFileTest, RejectsDuplicateTargetNames) {
  EXPECT_ERROR(Edited("name: P4", "name: P1"), "survey\\[3\\]\\.name", "duplicate survey target name 'P1'");
}

TEST(CaseFileTest, RejectsNoSeatTargets) {
  EXPECT_ERROR(Edited("targets:                     # targets on the seat, seat axes, origin at C\n"
                      "  - {name: head, x_es_m: 0.10, y_es_m: 0.30, z_es_m: 0.95, radius_m: 0.06}\n"
                      "  - {name: base, x_es_m: 0.35, y_es_m: 0.30, z_es_m: 0.05, radius_m: 0.06}",
                      "targets: []"),
               "targets", "needs at least one seat target");
}

TEST(CaseFileTest, RejectsUnknownFormat) {
  EXPECT_ERROR(Edited("format: ejectid-case/1", "format: ejectid-case/9"), "format",
               "unsupported format 'ejectid-case/9'");
}

TEST(CaseFileTest, RejectsNonUtf8NamingLineAndColumn) {
  EXPECT_EQ(ErrorOf(Edited("id: range-2018-03", "id: range\xE9")),
            "case.yaml:2: column 10: not UTF-8 text (invalid byte)");
}

// yaml-cpp reads the escapes \N and \_ as the single bytes 0x85 and 0xA0,
// not UTF-8: refused, naming the field, instead of written out as a case
// that does not read back (found by tests/fuzz/case_fuzz); \u0085 reads.
TEST(CaseFileTest, RejectsEscapesThatAreNotUtf8NamingTheField) {
  EXPECT_ERROR(Edited("id: range-2018-03", R"(id: "range\N2018")"), "id",
               "its escapes give bytes that are not text");
  EXPECT_ERROR(Edited("id: range-2018-03", R"(id: "range\_2018")"), "id",
               "its escapes give bytes that are not text");
  const Case c = ParseCase(Edited("id: range-2018-03", R"(id: "range\u00852018")"), "case.yaml");
  EXPECT_EQ(c.id,
            "range\xC2\x85"
            "2018");
  EXPECT_EQ(ParseCase(FormatCase(c), "rewritten.yaml").id, c.id);
}

TEST(CaseFileTest, ReadsTimestamps) {
  const fs::path dir = TempDir("timestamps");
  std::ofstream(dir / "timestamps.csv") << "frame,t_s\r\n0,-0.024\r\n1,-0.022\r\n# gap\n5,-0.014\n";
  const std::vector<FrameTimestamp> ts = ReadTimestamps(dir / "timestamps.csv");
  ASSERT_EQ(ts.size(), 3u);
  EXPECT_EQ(ts[2].frame, 5);
  EXPECT_DOUBLE_EQ(ts[2].t_s, -0.014);
  fs::remove_all(dir);
}

// Every kind of bad timestamps.csv is an InputError naming the file and the
// line (and the field, where there is one).
TEST(CaseFileTest, TimestampsBadInputNamesFileAndLine) {
  const std::string f = "case/timestamps.csv";
  const auto error_of = [&](const std::string& text) {
    return InputErrorOf([&] { ParseTimestamps(text, f); }, text);
  };
  // Empty, or nothing but a header and comments.
  EXPECT_EQ(error_of(""), f + ": empty file");
  EXPECT_EQ(error_of(" \r\n\n"), f + ": empty file");
  EXPECT_EQ(error_of("frame,t_s\n# no rows\n"), f + ": no timestamps");
  // The header may be left out; one with other names is refused.
  EXPECT_EQ(error_of("frame,time\n0,0.1\n"), f + ":1: header: expected 'frame,t_s', got 'frame,time'");
  EXPECT_EQ(error_of("t_s,frame\n0.1,0\n"), f + ":1: header: expected 'frame,t_s', got 't_s,frame'");
  EXPECT_EQ(error_of("frame,t_s\nframe,t_s\n"), f + ":2: frame: expected a whole number, got 'frame'");
  // Text, NaN and infinities in a number.
  EXPECT_EQ(error_of("frame,t_s\n0,0.1\n1,0.2s\n"), f + ":3: t_s: expected a number, got '0.2s'");
  EXPECT_EQ(error_of("frame,t_s\none,0.1\n"), f + ":2: frame: expected a whole number, got 'one'");
  EXPECT_EQ(error_of("0,nan\n"), f + ":1: t_s: 'nan' is not a finite number");
  EXPECT_EQ(error_of("0,0.1\n1,-inf\n"), f + ":2: t_s: '-inf' is not a finite number");
  EXPECT_EQ(error_of("0,-1\n1,INFINITY\n"), f + ":2: t_s: 'INFINITY' is not a finite number");
  // Huge values.
  EXPECT_EQ(error_of("0,2e9\n"), f + ":1: t_s: 2e9 is implausibly large (|value| > 1e9)");
  EXPECT_EQ(error_of("0,1e400\n"), f + ":1: t_s: '1e400' is out of range");
  EXPECT_EQ(error_of("99999999999,0.1\n"), f + ":1: frame: 99999999999 is too large for a frame number");
  EXPECT_EQ(error_of("-3,0.1\n"), f + ":1: frame: must be >= 0, got -3");
  // Wrong field counts, fractional frames.
  EXPECT_EQ(error_of("0,0.1,7\n"), f + ":1: expected 2 fields (frame,t_s), got 3");
  EXPECT_EQ(error_of("0.5,0.1\n"), f + ":1: frame: expected a whole number, got '0.5'");
  // Times or frames that do not increase.
  EXPECT_EQ(error_of("frame,t_s\n0,0.1\n1,0.1\n"),
            f + ":3: t_s: 0.1 is not after the previous frame's; times must increase");
  EXPECT_EQ(error_of("0,0.1\n0,0.2\n"), f + ":2: frame: 0 does not follow frame 0; frames must increase");
  EXPECT_EQ(error_of("0,0.2\n1,0.1\n"),
            f + ":2: t_s: 0.1 is not after the previous frame's; times must increase");
  EXPECT_EQ(error_of("0,0.1\n# gap\n\n2,0.3\n1,0.4\n"),
            f + ":5: frame: 1 does not follow frame 2; frames must increase");
  // A truncated last line (no newline, a field or the time cut off).
  EXPECT_EQ(error_of("frame,t_s\n0,0.1\n1,"), f + ":3: t_s: empty, expected a number");
  EXPECT_EQ(error_of("frame,t_s\n0,0.1\n1"), f + ":3: expected 2 fields (frame,t_s), got 1");
  EXPECT_EQ(error_of("0,0.1\n1,0.2\n2,0.1"),
            f + ":3: t_s: 0.1 is not after the previous frame's; times must increase");
  // Bytes that are not UTF-8 text, NUL and other control bytes.
  EXPECT_EQ(error_of("frame,t_s\n0,0.1\xE9\n"), f + ":2: column 6: not UTF-8 text (invalid byte)");
  EXPECT_EQ(error_of("0,0.1\n1,0.2\xC0\xAF\n"), f + ":2: column 6: not UTF-8 text (invalid byte)");
  EXPECT_EQ(error_of(std::string("0,0.1\n1,0\0.2\n", 13)), f + ":2: column 4: not UTF-8 text (invalid byte)");
  EXPECT_EQ(error_of("0,0.1\n1,0.2\r5\n"), f + ":2: column 6: control character 0x0D");
  EXPECT_EQ(error_of("0,0.1\x1B[2J\n"), f + ":1: column 6: control character 0x1B");
}

TEST(CaseFileTest, TimestampsToleratesWhatSpreadsheetsWrite) {
  // A byte-order mark, a '+' sign, spaces around fields, CRLF, no header.
  const std::vector<FrameTimestamp> ts = ParseTimestamps(
      "\xEF\xBB\xBF"
      "0, -0.002\r\n 1 ,+0.0\r\n",
      "t.csv");
  ASSERT_EQ(ts.size(), 2u);
  EXPECT_EQ(ts[1].frame, 1);
  EXPECT_EQ(ts[0].t_s, -0.002);
  EXPECT_EQ(ts[1].t_s, 0.0);
}

// ReadTimestamps names the file by its path: missing, a folder, bad rows.
TEST(CaseFileTest, ReadTimestampsNamesThePath) {
  const fs::path dir = TempDir("bad_timestamps");
  const fs::path file = dir / "timestamps.csv";
  const std::string f = file.string();
  const auto error_of = [&] { return InputErrorOf([&] { ReadTimestamps(file); }, f); };
  EXPECT_EQ(error_of(), f + ": no such file");
  fs::create_directories(file);
  EXPECT_EQ(error_of(), f + ": is a folder, expected a file");
  fs::remove(file);
  std::ofstream(file) << "frame,t_s\n0,0.1\n1,inf\n";
  EXPECT_EQ(error_of(), f + ":3: t_s: 'inf' is not a finite number");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ejectid::cases
