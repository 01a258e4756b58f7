// What a test engineer relies on from the command line, through the built
// executable (EJECTID_BIN): progress on a log file, --force replacing a
// run, the forward simulation's and the envelope's bands, report.json's
// bounds and trace, batch and compare.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli/cli_test_util.h"

namespace {

namespace fs = std::filesystem;

using ejectid::testing::CaseFolder;
using ejectid::testing::ReadText;
using ejectid::testing::RunEjectid;
using ejectid::testing::WriteSmallCsv;
using ejectid::testing::ZeroZeroFlight;

std::string QuickIdentify(const fs::path& c, const std::string& extra) {
  return "identify " + c.string() + " --digitised " + (c / "rest.csv").string() +
         " --free T_I_N --no-diagnose --out " + (c / "out").string() + " " + extra;
}

// stderr is a file here, not a terminal: the stage lines still come, with
// their elapsed time, and no bar (no carriage return).
TEST(Progress, LinesAppearOnANonTerminalStderr) {
  const fs::path c = CaseFolder("progress", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  ASSERT_EQ(RunEjectid(QuickIdentify(c, ""), &err), 0) << err;
  EXPECT_NE(err.find("] identify: nominal fit: 1 film(s), "), std::string::npos) << err;
  EXPECT_NE(err.find("] identify: nominal fit done: "), std::string::npos) << err;
  EXPECT_NE(err.find("] identify: writing the run folder "), std::string::npos) << err;
  EXPECT_NE(err.find("] report: wrote "), std::string::npos) << err;
  EXPECT_EQ(err.rfind("ejectid: [", 0), 0u) << err;
  EXPECT_EQ(err.find('\r'), std::string::npos) << err;
  fs::remove_all(c);
}

TEST(Progress, QuietTurnsItOffAndGlobalFlagsFollowTheSubcommand) {
  const fs::path c = CaseFolder("quiet", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  ASSERT_EQ(RunEjectid(QuickIdentify(c, "--quiet"), &err), 0) << err;
  EXPECT_EQ(err.find("ejectid: ["), std::string::npos) << err;
  ASSERT_EQ(RunEjectid("--quiet " + QuickIdentify(c, "--force"), &err), 0) << err;
  EXPECT_EQ(err.find("ejectid: ["), std::string::npos) << err;
  EXPECT_EQ(RunEjectid(QuickIdentify(c, "--force --verbose --quiet"), &err), 0) << err;
  fs::remove_all(c);
}

}  // namespace

namespace {

// An earlier joint run left films/1 and a digitiser's frames; a single-film
// run with --force leaves none of its files, and nothing it did not write
// is touched.
TEST(Force, ReplacesTheEarlierRunAndNothingElse) {
  const fs::path c = CaseFolder("force", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  const fs::path out = c / "out";
  fs::create_directories(out / "films" / "1");
  fs::create_directories(out / "frames");
  std::ofstream(out / "films" / "1" / "residuals.csv") << "stale\n";
  std::ofstream(out / "frames" / "000010.png") << "stale";
  std::ofstream(out / "digitise_qa.txt") << "stale\n";
  std::ofstream(out / "notes.txt") << "the engineer's own\n";
  std::string err;
  ASSERT_EQ(RunEjectid(QuickIdentify(c, "--quiet"), &err), 2) << "a non-empty folder needs --force";
  ASSERT_EQ(RunEjectid(QuickIdentify(c, "--quiet --force"), &err), 0) << err;
  EXPECT_FALSE(fs::exists(out / "films")) << "a film of the earlier run";
  EXPECT_FALSE(fs::exists(out / "frames"));
  EXPECT_FALSE(fs::exists(out / "digitise_qa.txt")) << "this run read a CSV: no QA of its own";
  EXPECT_TRUE(fs::exists(out / "report.json"));
  EXPECT_EQ(ReadText(out / "notes.txt"), "the engineer's own\n");
  fs::remove_all(c);
}

TEST(Force, TheCaseFolderIsNeverTheOutput) {
  const fs::path c = CaseFolder("force_case", ZeroZeroFlight());
  WriteSmallCsv(c / "rest.csv");
  std::string err;
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "rest.csv").string() +
                           " --quiet --force --out " + c.string(),
                       &err),
            2);
  EXPECT_NE(err.find("is the case folder"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(c / "case.yaml"));
  fs::remove_all(c);
}

TEST(Force, EnvelopeDropsTheEarlierSweepsTrajectories) {
  const fs::path d = fs::temp_directory_path() / ("ejectid_cli_force_env_" + std::to_string(getpid()));
  fs::remove_all(d);
  ASSERT_EQ(RunEjectid("envelope --quiet --speeds 0,100 --banks 0 --t-end 2 --out " + d.string()), 0);
  ASSERT_TRUE(fs::exists(d / "trajectory_v100_bank0.csv"));
  ASSERT_EQ(RunEjectid("envelope --quiet --speeds 0 --banks 0 --t-end 2 --force --out " + d.string()), 0);
  EXPECT_FALSE(fs::exists(d / "trajectory_v100_bank0.csv"));
  EXPECT_TRUE(fs::exists(d / "trajectory_v0_bank0.csv"));
  fs::remove_all(d);
}

}  // namespace

namespace {

int CountOf(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A run folder whose fitted.json has a covariance (T_I_N's, from the
// nominal seat's own first 0.25 s as a record, `free` fitted): what
// `simulate --params` and `envelope --params` read.
fs::path FittedRun(const std::string& name, const std::string& free = "T_I_N") {
  const fs::path c = CaseFolder(name, ZeroZeroFlight());
  EXPECT_EQ(RunEjectid("simulate --quiet --t-end 0.3 --dt 0.002 --out " + (c / "nominal").string()), 0);
  std::istringstream traj(ReadText(c / "nominal" / "trajectory.csv"));
  std::ofstream rec(c / "nominal.csv");
  rec << "# ejectid-digitised/1\nt_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status\n";
  std::string line;
  std::getline(traj, line);  // t_s,phase,x_m,y_m,z_m,theta_deg,...
  while (std::getline(traj, line)) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) f.push_back(field);
    if (std::stod(f[0]) <= 0.25)
      rec << f[0] << "," << f[2] << "," << f[4] << "," << f[5] << ",0.005,0.005,0.3,ok\n";
  }
  rec.close();
  EXPECT_EQ(RunEjectid("identify " + c.string() + " --digitised " + (c / "nominal.csv").string() +
                       " --free " + free + " --no-diagnose --quiet --out " + (c / "out").string()),
            0);
  return c;
}

TEST(Simulate, WritesAPageOfEveryPlotAtTheRenderDefaults) {
  const fs::path d = fs::temp_directory_path() / ("ejectid_cli_simpage_" + std::to_string(getpid()));
  fs::remove_all(d);
  ASSERT_EQ(RunEjectid("simulate --quiet --t-end 1.5 --out " + d.string()), 0);
  const std::string html = ReadText(d / "simulation.html");
  for (const char* id : {"sim_zx", "sim_x", "sim_z", "sim_pitch", "sim_loads", "sim_dri"})
    EXPECT_EQ(CountOf(html, std::string("data-plot=\"") + id + "\""), 1) << id;
  EXPECT_EQ(CountOf(html, "data:image/svg+xml;base64,"), 6) << "every plot drawn";
  EXPECT_NE(html.find("C0 2.6 m above the ground"), std::string::npos) << "render's altitude";
  EXPECT_EQ(html.find("5–95 % band"), std::string::npos) << "no draws, no bands";
  fs::remove_all(d);
}

TEST(Simulate, SamplesDrawBandsOnThePage) {
  const fs::path c = FittedRun("simbands");
  const fs::path d = c / "sim";
  ASSERT_EQ(RunEjectid("simulate --quiet --t-end 1 --samples 12 --params " +
                       (c / "out" / "fitted.json").string() + " --out " + d.string()),
            0);
  const std::string html = ReadText(d / "simulation.html");
  EXPECT_TRUE(fs::exists(d / "bands.csv"));
  EXPECT_NE(html.find("5–95 % over the parameter draws"), std::string::npos);
  EXPECT_EQ(CountOf(html, "data:image/svg+xml;base64,"), 6);
  fs::remove_all(c);
}

// The seat-man separation, seconds after the record's 0.25 s, is free but
// undetermined: fitted.json lists it apart from T_I_N's covariance, and the
// bands drawn from that file hold it at its value and say so.
TEST(Simulate, SamplesHoldAnUndeterminedParameterAndSaySo) {
  const fs::path c = FittedRun("simundet", "T_I_N,t_sep_s");
  const nlohmann::json j = nlohmann::json::parse(ReadText(c / "out" / "fitted.json"));
  EXPECT_EQ(j["undetermined"], nlohmann::json({"t_sep_s"})) << j;
  EXPECT_EQ(j["covariance"]["names"], nlohmann::json({"T_I_N"})) << j;
  std::string err;
  ASSERT_EQ(RunEjectid("simulate --t-end 0.5 --samples 5 --params " + (c / "out" / "fitted.json").string() +
                           " --out " + (c / "sim").string(),
                       &err),
            0)
      << err;
  EXPECT_NE(err.find("note: the bands hold t_sep_s at the fitted value: undetermined by the film"),
            std::string::npos)
      << err;
  EXPECT_TRUE(fs::exists(c / "sim" / "bands.csv"));
  EXPECT_NE(ReadText(c / "sim" / "simulation.html").find("the bands hold t_sep_s at the fitted value"),
            std::string::npos)
      << "the page says so too";
  fs::remove_all(c);
}

TEST(Simulate, ParamsOfAnotherSeatAreRefusedNamingBoth) {
  const fs::path c = FittedRun("simseat");
  std::string fitted = ReadText(c / "out" / "fitted.json");
  const nlohmann::json j = nlohmann::json::parse(fitted);
  const std::string seat = j["seat"].get<std::string>();
  nlohmann::json other = j;
  other["seat"] = "ACES-II";
  std::ofstream(c / "other.json") << other.dump(2);
  std::string err;
  EXPECT_EQ(
      RunEjectid("simulate --params " + (c / "other.json").string() + " --out " + (c / "sim").string(), &err),
      2);
  EXPECT_NE(err.find("'ACES-II'"), std::string::npos) << err;
  EXPECT_NE(err.find("'" + seat + "'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(c / "sim" / "trajectory.csv"));
  fs::remove_all(c);
}

}  // namespace

namespace {

TEST(Envelope, SamplesDrawEachConditionsBands) {
  const fs::path c = FittedRun("envbands");
  const fs::path d = c / "env";
  ASSERT_EQ(RunEjectid("envelope --quiet --speeds 0,100 --banks 0 --t-end 2 --samples 8 --params " +
                       (c / "out" / "fitted.json").string() + " --out " + d.string()),
            0);
  EXPECT_TRUE(fs::exists(d / "bands_v0_bank0.csv"));
  EXPECT_TRUE(fs::exists(d / "bands_v100_bank0.csv"));
  const std::string html = ReadText(d / "envelope.html");
  for (const char* id :
       {"condition_bands_z_m", "condition_bands_theta_deg", "condition_bands_fin_distance_m"})
    EXPECT_EQ(CountOf(html, std::string("data-plot=\"") + id + "\""), 1) << id;
  EXPECT_EQ(html.find("Plot not drawn"), std::string::npos);
  EXPECT_EQ(RunEjectid("envelope --quiet --samples 8 --out " + (c / "env2").string()), 2) << "needs --params";
  fs::remove_all(c);
}

}  // namespace

namespace {

// Two cases through batch (their records given, so no film is needed): a
// run folder each, and one summary row each naming its fitted parameters.
TEST(Batch, RunsEveryCaseAndSummarisesThem) {
  const fs::path a = CaseFolder("batch_a", ZeroZeroFlight());
  const fs::path b = CaseFolder("batch_b", ZeroZeroFlight());
  WriteSmallCsv(a / "rest.csv");
  WriteSmallCsv(b / "rest.csv");
  const fs::path out = a.parent_path() / ("ejectid_cli_batch_out_" + std::to_string(getpid()));
  fs::remove_all(out);
  std::string err;
  ASSERT_EQ(RunEjectid("batch " + a.string() + " " + b.string() +
                           " --digitised rest.csv --free T_I_N "
                           "--no-diagnose --out " +
                           out.string(),
                       &err),
            0)
      << err;
  EXPECT_TRUE(fs::exists(out / "batch_a" / "report.html"));
  EXPECT_TRUE(fs::exists(out / "batch_b" / "report.json"));
  const std::string csv = ReadText(out / "summary.csv");
  EXPECT_EQ(CountOf(csv, "\n"), 3) << csv;
  EXPECT_NE(csv.find("batch_a,ok,"), std::string::npos) << csv;
  EXPECT_NE(csv.find("batch_b,ok,"), std::string::npos) << csv;
  EXPECT_EQ(CountOf(csv, "T_I_N="), 2) << csv;
  EXPECT_NE(ReadText(out / "summary.html").find("<td>batch_b</td>"), std::string::npos);
  EXPECT_NE(err.find("] batch: 2 of 2 done"), std::string::npos) << err;

  // The two runs compared: a row for T_I_N in sigmas, trajectories and residuals overlaid.
  const fs::path page = out / "compare.html";
  ASSERT_EQ(RunEjectid("compare " + (out / "batch_a").string() + " " + (out / "batch_b").string() +
                       " --out " + page.string()),
            0);
  const std::string html = ReadText(page);
  EXPECT_NE(html.find("<td class=\"text\">T_I_N</td>"), std::string::npos);
  EXPECT_NE(html.find("+0.0 σ"), std::string::npos) << "the same record fitted twice";
  for (const char* id : {"compare_zx", "compare_pitch", "compare_residuals_x_m", "compare_residuals_z_m",
                         "compare_residuals_theta_deg"})
    EXPECT_EQ(CountOf(html, std::string("data-plot=\"") + id + "\""), 1) << id;
  EXPECT_EQ(html.find("Plot not drawn"), std::string::npos);
  EXPECT_EQ(RunEjectid("compare " + (out / "batch_a").string() + " " + (out / "batch_b").string() +
                       " --out " + page.string()),
            2)
      << "an existing page needs --force";
  fs::remove_all(out);
  fs::remove_all(a);
  fs::remove_all(b);
}

// batch hands identify's fit options to every case: with --free-forms each
// run frees the open forms' terms (the catapult's rise among them).
TEST(Batch, HandsTheFitsOptionsToEveryCase) {
  const fs::path a = CaseFolder("batch_forms", ZeroZeroFlight());
  WriteSmallCsv(a / "rest.csv");
  const fs::path out = a.parent_path() / ("ejectid_cli_batch_forms_out_" + std::to_string(getpid()));
  fs::remove_all(out);
  std::string err;
  ASSERT_EQ(RunEjectid("batch " + a.string() + " --digitised rest.csv --free-forms --no-diagnose --out " +
                           out.string(),
                       &err),
            0)
      << err;
  const nlohmann::json r = nlohmann::json::parse(ReadText(out / "batch_forms" / "report.json"));
  EXPECT_NE(r["trace"]["command_line"].get<std::string>().find(" --free-forms"), std::string::npos)
      << r["trace"];
  bool rise_free = false;
  for (const auto& p : r["fit"]["parameters"]) rise_free |= p["name"] == "catapult_rise_s";
  EXPECT_TRUE(rise_free) << r["fit"]["parameters"];
  fs::remove_all(out);
  fs::remove_all(a);
}

}  // namespace

namespace {

std::string Sha256Sum(const fs::path& file) {
  const fs::path out = file.parent_path() / "sha.txt";
  if (std::system(("sha256sum '" + file.string() + "' > '" + out.string() + "'").c_str()) != 0) return "";
  return ReadText(out).substr(0, 64);
}

// report.json says where each fitted value sits against its bounds, and
// traces the run to its tool, command line and inputs.
TEST(Identify, ReportJsonFlagsBoundsAndTracesItsInputs) {
  const fs::path c = FittedRun("trace");
  const nlohmann::json r = nlohmann::json::parse(ReadText(c / "out" / "report.json"));
  ASSERT_EQ(r["fit"]["parameters"].size(), 1u);
  const nlohmann::json& p = r["fit"]["parameters"][0];
  ASSERT_TRUE(p.contains("at_bound"));
  EXPECT_TRUE(p["at_bound"].is_null() || p["at_bound"] == "lower" || p["at_bound"] == "upper") << p;
  const nlohmann::json& t = r["trace"];
  EXPECT_EQ(t["tool"], "ejectid 0.1");
  EXPECT_FALSE(t["commit"].get<std::string>().empty());
  EXPECT_NE(t["command_line"].get<std::string>().find(" identify " + c.string()), std::string::npos) << t;
  EXPECT_EQ(t["date_utc"].get<std::string>().size(), 20u) << t;  // 2026-12-22T05:40:00Z
  std::map<std::string, std::string> sha;
  for (const auto& i : t["inputs"]) sha[i["path"].get<std::string>()] = i["sha256"].get<std::string>();
  ASSERT_EQ(sha.size(), 2u) << t;
  EXPECT_EQ(sha[(c / "case.yaml").string()], Sha256Sum(c / "case.yaml"));
  EXPECT_EQ(sha[(c / "nominal.csv").string()], Sha256Sum(c / "nominal.csv"));
  const std::string html = ReadText(c / "out" / "report.html");
  EXPECT_NE(html.find(Sha256Sum(c / "nominal.csv")), std::string::npos) << "the report shows the hashes";
  fs::remove_all(c);
}

}  // namespace
