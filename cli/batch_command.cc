// ejectid batch CASES... --out DIR: digitise -> identify -> report over many
// case folders, two at a time (one per core), then one summary of them all.

#include <fmt/format.h>
#include <sys/wait.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include "case/case_file.h"
#include "cli/commands.h"
#include "cli/trace.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "reports/html.h"
#include "reports/report_style.h"
#include "run_folder/run_folder.h"

namespace ejectid::cli {
namespace {

namespace fs = std::filesystem;

struct BatchArgs {
  std::vector<std::string> cases;
  std::string out, digitised, free;
  int jobs = 2;
  bool force = false, diagnose = true, free_chute_law = false, free_forms = false;
};

struct CaseRun {
  cases::Case c;
  fs::path run_dir, log;
  int exit_code = -1;
};

// `ejectid identify` on one case, its output in the case's run folder and log.
std::string IdentifyCommandLine(const BatchArgs& a, const CaseRun& r) {
  std::string cmd = ShellQuoted(SelfExe()) + " identify " + ShellQuoted(r.c.dir.string()) + " --out " +
                    ShellQuoted(r.run_dir.string()) + " --quiet";
  if (a.force) cmd += " --force";
  if (!a.diagnose) cmd += " --no-diagnose";
  if (!a.free.empty()) cmd += " --free " + ShellQuoted(a.free);
  if (a.free_chute_law) cmd += " --free-chute-law";
  if (a.free_forms) cmd += " --free-forms";
  if (!a.digitised.empty()) cmd += " --digitised " + ShellQuoted((r.c.dir / a.digitised).string());
  return cmd + " >" + ShellQuoted(r.log.string()) + " 2>&1";
}

// Runs every case's identify, `jobs` at a time.
void RunAll(const BatchArgs& a, std::vector<CaseRun>& runs) {
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  auto worker = [&] {
    for (std::size_t i; (i = next++) < runs.size();) {
      const int status = std::system(IdentifyCommandLine(a, runs[i]).c_str());
      runs[i].exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      ProgressLine("batch",
                   fmt::format("{} of {} done: {} ({})", ++done, runs.size(), runs[i].c.id,
                               runs[i].exit_code == 0 ? "ok" : "failed, see " + runs[i].log.string()));
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::min<int>(a.jobs, static_cast<int>(runs.size())); ++k) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
}

// One case's row: what the diagnosis said, the effects kept, every fitted
// parameter with its sigma, the nominal fit's RMS.
struct SummaryRow {
  std::string case_id, status, outcome, verdict, effects, parameters;
  run_folder::ChannelValues rms;
};

SummaryRow Summarise(const CaseRun& r) {
  SummaryRow row{
      r.c.id, r.exit_code == 0 ? "ok" : fmt::format("failed (exit {})", r.exit_code), "", "", "", "", {}};
  if (r.exit_code != 0 || !fs::exists(r.run_dir / "report.json")) return row;
  std::ifstream in(r.run_dir / "report.json");
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  const run_folder::RunReport rep = run_folder::ParseRunReport(text, (r.run_dir / "report.json").string());
  row.outcome = rep.outcome;
  row.verdict = rep.verdict;
  std::vector<std::string> effects, params;
  for (const auto& e : rep.effects_added) effects.push_back(e.id);
  for (const auto& p : rep.parameters)
    params.push_back(fmt::format("{}={:.6g}+-{:.3g}", p.name, p.value, p.sigma.value_or(NAN)));
  row.effects = fmt::format("{}", fmt::join(effects, ";"));
  row.parameters = fmt::format("{}", fmt::join(params, ";"));
  row.rms = rep.rms;
  return row;
}

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

double RmsOf(const SummaryRow& r, const char* channel) {
  const auto it = r.rms.find(channel);
  return it == r.rms.end() ? NAN : it->second;
}

void WriteSummaries(const fs::path& dir, const std::vector<SummaryRow>& rows) {
  WriteFileAtomically(dir / "summary.csv", [&](std::ostream& os) {
    os << "case,status,outcome,effects,rms_x_m,rms_z_m,rms_theta_deg,parameters,verdict\n";
    for (const auto& r : rows)
      os << fmt::format("{},{},{},{},{:.6g},{:.6g},{:.6g},{},{}\n", CsvField(r.case_id), CsvField(r.status),
                        CsvField(r.outcome), CsvField(r.effects), RmsOf(r, "x_m"), RmsOf(r, "z_m"),
                        RmsOf(r, "theta_deg"), CsvField(r.parameters), CsvField(r.verdict));
  });
  std::string h = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>Batch: {} cases"
      "</title>\n<style>\n{}</style>\n</head>\n<body>\n<h1>Batch of {} cases</h1>\n<table><tr><th>Case"
      "</th><th>Status</th><th>Outcome</th><th>Effects</th><th>RMS x (m)</th><th>RMS z (m)</th>"
      "<th>RMS θ (deg)</th><th>Parameters</th><th>Verdict</th></tr>\n",
      rows.size(), reports::kReportCss, rows.size());
  for (const auto& r : rows)
    h += fmt::format(
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{:.3g}</td>"
        "<td class=\"num\">{:.3g}</td><td class=\"num\">{:.3g}</td><td>{}</td><td>{}</td></tr>\n",
        reports::HtmlEscape(r.case_id), reports::HtmlEscape(r.status), reports::HtmlEscape(r.outcome),
        reports::HtmlEscape(r.effects), RmsOf(r, "x_m"), RmsOf(r, "z_m"), RmsOf(r, "theta_deg"),
        reports::HtmlEscape(r.parameters), reports::HtmlEscape(r.verdict));
  WriteFileAtomically(dir / "summary.html", h + "</table>\n</body>\n</html>\n");
}

void RunBatch(const BatchArgs& a) {
  if (a.jobs < 1 || a.jobs > 16) throw InputError("--jobs", "must be in [1, 16]");
  std::vector<CaseRun> runs;
  for (const auto& dir : a.cases) {
    CaseRun r;
    r.c = cases::ReadCase(dir);
    for (const auto& other : runs)
      if (other.c.id == r.c.id)
        throw InputError(dir, fmt::format("case id '{}' is also {}'s: each case needs its own run folder",
                                          r.c.id, other.c.dir.string()));
    r.run_dir = fs::path(a.out) / r.c.id;
    r.log = fs::path(a.out) / (r.c.id + ".log");
    runs.push_back(std::move(r));
  }
  std::vector<fs::path> outputs = {"summary.csv", "summary.html"};
  for (const auto& r : runs) outputs.push_back(r.log.filename());
  PrepareOutputDir(a.out, a.force, outputs);
  ProgressLine("batch", fmt::format("{} cases, {} at a time", runs.size(), a.jobs));
  RunAll(a, runs);
  std::vector<SummaryRow> rows;
  for (const auto& r : runs) rows.push_back(Summarise(r));
  WriteSummaries(a.out, rows);
  int failed = 0;
  for (const auto& r : runs) failed += r.exit_code != 0;
  std::cout << fmt::format("{}/summary.csv and {}/summary.html: {} cases, {} failed\n", a.out, a.out,
                           runs.size(), failed);
  if (failed > 0)
    throw CommandFailed(fmt::format("{} of {} cases failed (their logs in {})", failed, runs.size(), a.out));
}

}  // namespace

void RegisterBatch(CLI::App& app) {
  auto a = std::make_shared<BatchArgs>();
  CLI::App* sub =
      app.add_subcommand("batch",
                         "Digitise, identify and report many case folders, two at a time; summary.csv and "
                         "summary.html");
  sub->add_option("CASES", a->cases, "case folders (case.yaml and the film)")->required();
  sub->add_option("--out", a->out, "output folder: a run folder per case id, the summaries")->required();
  sub->add_option("--digitised", a->digitised,
                  "a record's file name inside each case folder, used instead of digitising its film");
  sub->add_option("--free", a->free, "as identify's --free, for every case");
  sub->add_flag("--free-chute-law", a->free_chute_law, "as identify's --free-chute-law, for every case");
  sub->add_flag("--free-forms", a->free_forms, "as identify's --free-forms, for every case");
  sub->add_option("--jobs", a->jobs, "cases run at once")->capture_default_str();
  sub->add_flag("!--no-diagnose", a->diagnose, "fit only; skip the diagnosis");
  sub->add_flag("--force", a->force, "replace an earlier batch (and each case's run folder)");
  sub->callback([a] { RunBatch(*a); });
}

}  // namespace ejectid::cli
