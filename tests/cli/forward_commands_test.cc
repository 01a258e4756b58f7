// End-to-end checks of the forward-simulation commands through the built
// executable (EJECTID_BIN): outputs written, bad input refused with exit 2.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::CaseFolder;
using ejectid::testing::ReadText;
using ejectid::testing::RunEjectid;
using ejectid::testing::WriteSmallCsv;
using ejectid::testing::ZeroZeroFlight;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("ejectid_cli_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  return d;
}

int CountLines(const fs::path& f) {
  std::ifstream in(f);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST(Simulate, WritesTrajectoryAndEvents) {
  const fs::path d = TempDir("sim");
  ASSERT_EQ(RunEjectid("simulate --t-end 1 --out " + d.string()), 0);
  EXPECT_EQ(CountLines(d / "trajectory.csv"), 1002);  // header + 0..1 s every 1 ms
  EXPECT_GE(CountLines(d / "events.csv"), 6);
  // A second run into the same folder needs --force.
  EXPECT_EQ(RunEjectid("simulate --t-end 1 --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("simulate --t-end 1 --force --out " + d.string()), 0);
  fs::remove_all(d);
}

TEST(Simulate, BadInputExitsTwo) {
  const fs::path d = TempDir("simbad");
  EXPECT_EQ(RunEjectid("simulate --t-end -1 --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("simulate --samples 10 --out " + d.string()), 2);  // needs --params
  EXPECT_EQ(RunEjectid("simulate --params /nonexistent/fitted.json --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("simulate --seat /nonexistent/seat.yaml --out " + d.string()), 2);
  fs::remove_all(d);
}

TEST(Envelope, SweepsConditionsIntoCsvAndHtml) {
  const fs::path d = TempDir("env");
  ASSERT_EQ(RunEjectid("envelope --speeds 0,200 --banks 0,90 --t-end 6 --out " + d.string()), 0);
  EXPECT_EQ(CountLines(d / "envelope.csv"), 5);
  EXPECT_TRUE(fs::exists(d / "envelope.html"));
  fs::remove_all(d);
}

TEST(Envelope, BadListsExitTwo) {
  const fs::path d = TempDir("envbad");
  EXPECT_EQ(RunEjectid("envelope --speeds 0,fast --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("envelope --banks 500 --out " + d.string()), 2);
  EXPECT_EQ(RunEjectid("envelope --speeds 0 --t-end 0 --out " + d.string()), 2);
  fs::remove_all(d);
}

}  // namespace

namespace {

// A minimal case folder (no film needed with --digitised).
fs::path MinimalCase(const std::string& name) {
  return ejectid::testing::CaseFolder(name, ejectid::testing::ZeroZeroFlight());
}

void WriteCsv(const fs::path& f, const std::string& rows) {
  std::ofstream(f) << "# ejectid-digitised/1\nt_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,"
                      "sigma_theta_deg,status\n"
                   << rows;
}

TEST(Identify, BadDigitisedInputExitsTwo) {
  const fs::path c = MinimalCase("idbad");
  const fs::path out = c / "out";
  WriteCsv(c / "text.csv", "0.000,0.0,0.0,sixteen,0.01,0.01,0.3,ok\n");
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "text.csv").string() +
                       " --force --out " + out.string()),
            2);
  WriteCsv(c / "order.csv", "0.002,0,0,16,0.01,0.01,0.3,ok\n0.001,0,0,16,0.01,0.01,0.3,ok\n");
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "order.csv").string() +
                       " --force --out " + out.string()),
            2);
  WriteCsv(c / "empty.csv", "");
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "empty.csv").string() +
                       " --force --out " + out.string()),
            2);
  EXPECT_FALSE(fs::exists(out / "report.json"));
  fs::remove_all(c);
}

// `ejectid digitise` reads timestamps.csv before any frame, so a folder of
// frames that are never decoded is film enough to reach it.
TEST(Digitise, BadTimestampsExitTwoNamingFileAndLine) {
  const fs::path c = MinimalCase("digbadstamps");
  {
    std::string yaml = ReadText(c / "case.yaml");
    const std::string film = "file: film.mkv";
    ASSERT_NE(yaml.find(film), std::string::npos);
    yaml.replace(yaml.find(film), film.size(), "file: frames");
    std::ofstream(c / "case.yaml") << yaml;
  }
  fs::create_directories(c / "frames");
  std::ofstream(c / "frames" / "000000.png") << "not decoded";
  const std::string stamps = (c / "timestamps.csv").string();
  // --quiet: no progress lines, so the error is all of stderr.
  const std::string cmd =
      "digitise " + c.string() + " --quiet --no-overlay --force --out " + (c / "out").string();
  const struct {
    std::string text, message;
  } cases[] = {
      {"frame,t_s\n0,0.000\n1,0.002\n2,0.002\n",
       stamps + ":4: t_s: 0.002 is not after the previous frame's; times must increase"},
      {"frame,t_s\n0,0.000\n1,two\n", stamps + ":3: t_s: expected a number, got 'two'"},
      {"frame,t_s\n0,nan\n", stamps + ":2: t_s: 'nan' is not a finite number"},
      {"frame,t_s\n0,0.0\xFF\n", stamps + ":2: column 6: not UTF-8 text (invalid byte)"},
      {"", stamps + ": empty file"},
  };
  for (const auto& bad : cases) {
    std::ofstream(c / "timestamps.csv", std::ios::binary | std::ios::trunc) << bad.text;
    std::string err;
    EXPECT_EQ(RunEjectid(cmd, &err), 2) << bad.text;
    EXPECT_EQ(err, "ejectid: error: " + bad.message + "\n") << bad.text;
  }
  EXPECT_FALSE(fs::exists(c / "out" / "digitised.csv"));
  fs::remove_all(c);
}

// `identify` on a 40-sample record of a seat at rest, once per value of
// `option` (with `extra` options): each exits 2 naming the option, before
// report.json is written.
void ExpectEachValueRefused(const std::string& case_name, const std::string& option,
                            std::initializer_list<const char*> values, const std::string& extra = "") {
  const fs::path c = MinimalCase(case_name);
  std::string rows;
  for (int i = 0; i < 40; ++i) rows += std::to_string(0.002 * i) + ",0,0,16,0.01,0.01,0.3,ok\n";
  WriteCsv(c / "ok.csv", rows);
  for (const char* bad : values) {
    std::string err;
    EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "ok.csv").string() + " " + extra +
                             " " + option + " " + bad + " --force --out " + (c / "out").string(),
                         &err),
              2)
        << option << " " << bad;
    EXPECT_NE(err.find(option), std::string::npos) << option << " " << bad << ": " << err;
    EXPECT_FALSE(fs::exists(c / "out" / "report.json")) << option << " " << bad;
  }
  fs::remove_all(c);
}

TEST(Identify, AnEffectTheSeatDeclaresIsListedAsFixed) {
  // A seat definition may declare an effect parameter (a rocket known to
  // miss the centre of mass): it is part of the fitted model, so report.json
  // lists it among the fixed values; effects left at zero are not listed.
  const fs::path c = CaseFolder("declared_effect", ZeroZeroFlight(), "seat.yaml");
  std::string seat = ReadText(fs::path(EJECTID_SOURCE_DIR) / "model" / "seats" / "k36dm.yaml");
  const std::size_t aero = seat.find("\naero:");
  ASSERT_NE(aero, std::string::npos);
  seat.insert(aero, "\n  eff_T2_offset_m: {value: -0.03, source: \"weighed before the test\"}");
  std::ofstream(c / "seat.yaml") << seat;
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  ASSERT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "rest.csv").string() +
                           " --free T_I_N --no-diagnose --out " + (c / "out").string(),
                       &err),
            0)
      << err;
  const nlohmann::json r = nlohmann::json::parse(ReadText(c / "out" / "report.json"));
  std::map<std::string, double> fixed;
  for (const auto& p : r["fit"]["fixed"]) fixed[p["name"].get<std::string>()] = p["value"].get<double>();
  ASSERT_EQ(fixed.count("eff_T2_offset_m"), 1u);
  EXPECT_EQ(fixed["eff_T2_offset_m"], -0.03);
  EXPECT_EQ(fixed.count("eff_hr_pitch_impulse_Nms"), 0u);
  EXPECT_EQ(fixed.count("m_pilot_kg"), 1u);
  fs::remove_all(c);
}

TEST(Identify, FreeChuteLawAndASeatToleranceAreFittedUnderPriors) {
  // --free-chute-law adds the parachutes' fill shape and distance to the
  // default set with their nuisance priors; a seat value's sd is a prior
  // when --free frees it, and ignored while the parameter is fixed.
  const fs::path c = CaseFolder("chute_law", ZeroZeroFlight(), "seat.yaml");
  std::string seat = ReadText(fs::path(EJECTID_SOURCE_DIR) / "model" / "seats" / "k36dm.yaml");
  const std::string from = "m_pilot_kg: {value: 78,";
  const std::size_t at = seat.find(from);
  ASSERT_NE(at, std::string::npos);
  seat.replace(at, from.size(), "m_pilot_kg: {value: 78, sd: 2,");
  std::ofstream(c / "seat.yaml") << seat;
  WriteSmallCsv(c / "rest.csv");
  auto priors_of = [&](const std::string& options) {
    std::string err;
    EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "rest.csv").string() + " " +
                             options + " --no-diagnose --force --out " + (c / "out").string(),
                         &err),
              0)
        << err;
    const nlohmann::json r = nlohmann::json::parse(ReadText(c / "out" / "report.json"));
    std::map<std::string, std::pair<double, double>> priors;
    for (const auto& p : r["fit"]["priors"])
      priors[p["name"].get<std::string>()] = {p["mean"].get<double>(), p["sd"].get<double>()};
    return priors;
  };
  auto p = priors_of("--free-chute-law");
  ASSERT_EQ(p.count("chute_shape"), 1u);
  EXPECT_EQ(p["chute_shape"], std::make_pair(0.0, 1.0));
  ASSERT_EQ(p.count("chute_fill_m"), 1u);
  EXPECT_EQ(p["chute_fill_m"], std::make_pair(20.0, 5.0));
  EXPECT_EQ(p.count("m_pilot_kg"), 0u);  // not free
  p = priors_of("--free T_I_N,m_pilot_kg");
  ASSERT_EQ(p.count("m_pilot_kg"), 1u);
  EXPECT_EQ(p["m_pilot_kg"], std::make_pair(78.0, 2.0));
  EXPECT_EQ(p.count("chute_shape"), 0u);
  fs::remove_all(c);
}

TEST(Identify, UnknownFreeParameterExitsTwo) {
  ExpectEachValueRefused("idfree", "--free", {"T_I_N,warp_factor"});
  ExpectEachValueRefused("idfix", "--fix", {"T_I_N=-5", "warp_factor=1"});
}

TEST(Identify, BadSystematicErrorExitsTwoNamingTheOption) {
  ExpectEachValueRefused("idsys", "--systematic",
                         {"0.001,0.001,0.02", "-0.001,0.001,0.02,0.1", "0.001,0.001,0.02,0",
                          "0.001,x,0.02,0.1", "nan,0.001,0.02,0.1", "5,0.001,0.02,0.1"});
}

// --prior NAME=MEAN+-SD: a malformed one, an unknown name, a parameter not
// free, a mean out of its bounds or an sd that is not positive.
TEST(Identify, BadPriorExitsTwoNamingTheOption) {
  ExpectEachValueRefused(
      "idprior", "--prior",
      {"T_I_N", "T_I_N=27000", "T_I_N=abc+-5", "T_I_N=27000+-0", "T_I_N=27000+--5", "T_I_N=27000+-5x",
       "T_I_N=27000+-nan", "warp_factor=1+-1", "T_I_N=-5+-1", "eff_rail_friction=0+-0.1"},
      "--no-diagnose");
}

// identify on a record that sees neither free parameter (a seat at rest for
// 80 ms: the catapult's force and the parachutes' drag) lists both as
// undetermined in fitted.json, with no covariance rows (T_I_N's sigma of
// 1.5e6 N is over its whole range, and its variance beyond what the reader
// takes; the drag's direction is cut, a zero variance that would read as
// known exactly); simulate --params runs from
// that file, and --samples, with nothing to draw, is refused before any
// output, naming them.
TEST(Identify, FittedJsonOfAnUndeterminedFitSimulates) {
  const fs::path c = CaseFolder("undetermined", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  ASSERT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "rest.csv").string() +
                           " --free T_I_N,eff_chute_drag --no-diagnose --out " + (c / "out").string(),
                       &err),
            0)
      << err;
  const nlohmann::json f = nlohmann::json::parse(ReadText(c / "out" / "fitted.json"));
  EXPECT_EQ(f["undetermined"], nlohmann::json({"T_I_N", "eff_chute_drag"})) << f;
  EXPECT_TRUE(f["covariance"]["names"].empty()) << f;
  const nlohmann::json r = nlohmann::json::parse(ReadText(c / "out" / "report.json"));
  for (const auto& p : r["fit"]["parameters"]) EXPECT_FALSE(p["determined"].get<bool>()) << p;
  const std::string params = " --params " + (c / "out" / "fitted.json").string();
  ASSERT_EQ(RunEjectid("simulate --t-end 0.5" + params + " --out " + (c / "sim").string(), &err), 0) << err;
  EXPECT_EQ(CountLines(c / "sim" / "trajectory.csv"), 502);
  EXPECT_EQ(
      RunEjectid("simulate --t-end 0.5 --samples 5" + params + " --out " + (c / "bands").string(), &err), 2);
  EXPECT_NE(err.find("fitted.json: covariance: empty: the film determined none of the free parameters "
                     "(undetermined: T_I_N, eff_chute_drag)"),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(c / "bands" / "trajectory.csv"));
  fs::remove_all(c);
}

}  // namespace

namespace {

// A frame dropped early on the rails (after frame 23 of `render --seed 211`,
// 25 ms after ignition, where the seat moves ~6 mm a frame) is found: missed,
// it put every later time a frame early, which the diagnosis then named
// `time_base` (now `time_offset`) on a null film (film suite, seed 211).
TEST(Digitise, AFrameDroppedEarlyOnTheRailsIsFound) {
  const fs::path d = TempDir("earlydrop");
  ASSERT_EQ(RunEjectid("render --out " + d.string() + " --seed 211 --duration 0.2"), 0);
  const std::string truth = ReadText(d / "truth" / "film.json");
  ASSERT_NE(truth.find("\"after_frame\": 23,"), std::string::npos) << "the render's drops moved";
  ASSERT_EQ(RunEjectid("digitise " + (d / "case").string() + " --no-overlay --out " + (d / "out").string()),
            0);
  const std::string qa = ReadText(d / "out" / "qa.txt");
  EXPECT_NE(qa.find("dropped frames after: 1 23\n"), std::string::npos) << qa;
  fs::remove_all(d);
}

// `import` of a tool's tracks (the truth's pixels of a rendered film whose
// camera dropped the exposure after frame 23, which the tracks number
// over as the film's frame index) with frame 40's rows left out. As a frame
// index, the gap is a frame not tracked, and no drop is looked for; as the
// camera's frame counter (--frame-counter), it is a drop after 39; with the
// case's time codes the film's timing decides: frame 40 is in the film (not
// tracked, not a drop) and the step after frame 23 is the drop. Frame 40 is
// absent from the record every time.
TEST(Import, DroppedFramesFromTheFrameCounterOrTheTimeCodes) {
  const fs::path d = TempDir("importdrop");
  ASSERT_EQ(RunEjectid("render --quiet --out " + d.string() + " --seed 211 --duration 0.2"), 0);
  ASSERT_NE(ReadText(d / "truth" / "film.json").find("\"after_frame\": 23,"), std::string::npos)
      << "the render's drops moved";
  std::istringstream truth(ReadText(d / "truth" / "targets.csv"));
  std::ofstream tracks(d / "tracks.csv");
  tracks << "frame,target,u_px,v_px\n";
  std::string line;
  std::getline(truth, line);  // frame,target,u_px,v_px,visible_fraction
  while (std::getline(truth, line))
    if (std::stoi(line) != 40) tracks << line.substr(0, line.rfind(',')) << "\n";
  tracks.close();
  const std::string import = "import " + (d / "case").string() + " --tracks " + (d / "tracks.csv").string() +
                             " --force --out " + (d / "out").string();
  // The frames of digitised.csv's samples (its `frame` column).
  auto sampled_frames = [&] {
    std::istringstream in(ReadText(d / "out" / "digitised.csv"));
    std::string row, header;
    while (std::getline(in, header) && header.rfind('#', 0) == 0) {
    }
    std::vector<std::string> columns;
    std::stringstream hs(header);
    for (std::string c; std::getline(hs, c, ',');) columns.push_back(c);
    const auto col = std::find(columns.begin(), columns.end(), "frame") - columns.begin();
    std::map<int, double> frames;  // frame -> t_s
    while (std::getline(in, row)) {
      std::vector<std::string> f;
      std::stringstream rs(row);
      for (std::string c; std::getline(rs, c, ',');) f.push_back(c);
      if (static_cast<std::size_t>(col) < f.size()) frames[std::stoi(f[col])] = std::stod(f[0]);
    }
    return frames;
  };
  std::string err;
  ASSERT_EQ(RunEjectid(import, &err), 0) << err;
  std::string qa = ReadText(d / "out" / "qa.txt");
  EXPECT_NE(qa.find("dropped frames after: 0\n"), std::string::npos) << qa;
  EXPECT_NE(qa.find("dropped frames: not looked for"), std::string::npos) << qa;
  std::map<int, double> frames = sampled_frames();
  EXPECT_EQ(frames.count(40), 0u) << "a frame not measured is absent";
  EXPECT_EQ(frames.count(39), 1u);
  EXPECT_EQ(frames.count(41), 1u);

  ASSERT_EQ(RunEjectid(import + " --frame-counter", &err), 0) << err;
  qa = ReadText(d / "out" / "qa.txt");
  EXPECT_NE(qa.find("dropped frames after: 1 39\n"), std::string::npos) << qa;
  frames = sampled_frames();
  EXPECT_EQ(frames.count(40), 0u);
  ASSERT_EQ(frames.count(41), 1u);
  EXPECT_NEAR(frames[41], (41 - 10.65) / 500, 1e-9) << "the counter's time";

  // The film's time codes: the truth's time of every frame.
  std::istringstream traj(ReadText(d / "truth" / "trajectory.csv"));
  std::ofstream stamps(d / "case" / "timestamps.csv");
  stamps << "frame,t_s\n";
  std::map<int, double> truth_t;
  std::getline(traj, line);  // frame,t_s,x_m,...
  while (std::getline(traj, line)) {
    const std::size_t a = line.find(','), b = line.find(',', a + 1);
    stamps << line.substr(0, b) << "\n";
    truth_t[std::stoi(line)] = std::stod(line.substr(a + 1, b - a - 1));
  }
  stamps.close();
  ASSERT_EQ(RunEjectid(import, &err), 0) << err;
  qa = ReadText(d / "out" / "qa.txt");
  EXPECT_NE(qa.find("dropped frames after: 1 23\n"), std::string::npos) << qa;
  frames = sampled_frames();
  EXPECT_EQ(frames.count(40), 0u);
  ASSERT_EQ(frames.count(24), 1u);
  EXPECT_NEAR(frames[24], truth_t[24], 1e-9) << "the time code's time, a frame after the numbering's";
  fs::remove_all(d);
}

}  // namespace
