// ejectid identify: fit the model to a digitised film and diagnose what the
// model left out.

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/case_setup.h"
#include "cli/commands.h"
#include "cli/identify_run.h"
#include "cli/trace.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "footage/digitise.h"
#include "identify/identify.h"
#include "model/simulator.h"
#include "reports/calibration_report.h"
#include "run_folder/run_folder.h"

namespace ejectid::cli {
namespace {

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

// A further case of a joint fit, checked before anything is written: a
// case folder whose seat is the first case's and whose headwind is declared.
cases::Case ReadAlsoCase(const std::string& dir, const model::SeatDefinition& seat) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError("--also", dir + ": not a case folder (no such directory)");
  if (!std::filesystem::exists(std::filesystem::path(dir) / "case.yaml", ec))
    throw InputError("--also", dir + ": not a case folder (no case.yaml)");
  const cases::Case c = cases::ReadCase(dir);
  const std::string file = (c.dir / "case.yaml").string();
  const model::SeatDefinition other = SeatFromCase(c);
  if (other.name != seat.name || model::NominalParams(other, 0.0) != model::NominalParams(seat, 0.0))
    throw InputError(file + ": seat", fmt::format("'{}' is not the first case's seat '{}': the "
                                                  "films of a joint fit share one seat",
                                                  other.name, seat.name));
  if (!c.flight.wind_mps)
    throw InputError(file + ": flight.wind_mps",
                     "null (unknown) is allowed only for the first case of a joint fit; an "
                     "--also case must declare its headwind");
  return c;
}

// The case's digitised record: read from `csv`, or ("-") its film digitised
// with the frames and the QA summary written into `dir`. *source says which.
digitised::Record RecordOf(const cases::Case& c, const std::string& csv, const std::filesystem::path& dir,
                           std::string* source) {
  if (csv != "-") {
    *source = csv;
    return digitised::ReadDigitised(csv);
  }
  footage::DigitiseOptions dopt;
  dopt.rest_pitch_deg = SeatFromCase(c).values[model::kSeatAngle] + c.flight.pitch_deg;
  dopt.frames_dir = dir / "frames";
  std::filesystem::create_directories(dopt.frames_dir);
  ProgressLine("digitise", "calibrating the camera on the survey of " + c.dir.string());
  footage::DigitiseResult dr = [&] {
    ProgressCounter frames("digitise", "frames");
    return footage::Digitise(c, dopt, [&frames](int done, int total) { frames.Update(done, total); });
  }();
  ProgressLine("digitise", fmt::format("calibration {:.2f} px ({:.1f} mm) RMS; {} of {} frames measured, "
                                       "{} suspect",
                                       dr.qa.calib_rms_px, dr.qa.calib_rms_mm, dr.qa.measured,
                                       dr.qa.frames_expected, dr.qa.suspect));
  WriteFileAtomically(dir / "digitise_qa.txt", dr.qa.Summary());
  *source = "digitised from " + (c.dir / c.film_file).string();
  return dr.record;
}

// The files a case's part of the run read: case.yaml, a seat file in the
// case folder, timestamps.csv, and the film (`csv` "-") or the record.
void AddCaseInputs(const cases::Case& c, const std::string& csv,
                   std::vector<std::pair<std::string, std::filesystem::path>>* inputs) {
  const std::string of = " (" + c.id + ")";
  inputs->push_back({"case.yaml" + of, c.dir / "case.yaml"});
  std::error_code ec;
  if (std::filesystem::is_regular_file(c.dir / c.seat, ec)) inputs->push_back({"seat" + of, c.dir / c.seat});
  if (csv != "-") {
    inputs->push_back({"digitised record" + of, csv});
    return;
  }
  inputs->push_back({"film" + of, c.dir / c.film_file});
  if (std::filesystem::exists(c.dir / "timestamps.csv", ec))
    inputs->push_back({"timestamps" + of, c.dir / "timestamps.csv"});
}

std::vector<std::pair<std::string, std::filesystem::path>> TraceInputs(
    const cases::Case& c, const std::string& csv, const std::vector<cases::Case>& also,
    const std::vector<std::string>& also_csv) {
  std::vector<std::pair<std::string, std::filesystem::path>> inputs;
  AddCaseInputs(c, csv, &inputs);
  for (std::size_t i = 0; i < also.size(); ++i)
    AddCaseInputs(also[i], also_csv.empty() ? "-" : also_csv[i], &inputs);
  return inputs;
}

// --force empties a run folder's frames/ and films/: never the case's own.
void RefuseOutputInCase(const std::filesystem::path& out, const cases::Case& c) {
  std::error_code ec;
  if (std::filesystem::exists(out, ec) && std::filesystem::equivalent(out, c.dir, ec))
    throw InputError(
        "--out", out.string() + " is the case folder " + c.dir.string() + "; write the run folder elsewhere");
}

}  // namespace

std::string RunIdentifyCommand(const IdentifyArgs& a) {
  const cases::Case c = cases::ReadCase(a.case_dir);
  identify::IdentifyRequest req;
  req.case_id = c.id;
  req.seat = SeatFromCase(c);
  req.flight = FlightFromCase(c);
  req.declared_wind_mps = c.flight.wind_mps;
  req.diagnose = a.diagnose;
  req.free_chute_law = a.free_chute_law;
  req.free_forms = a.free_forms;
  req.multistart = a.multistart;
  if (!a.systematic.empty()) {
    const auto& v = a.systematic;
    if (v.size() != 4 || !(v[0] >= 0 && v[1] >= 0 && v[2] >= 0 && v[3] > 0) ||
        !(v[0] < 1 && v[1] < 1 && v[2] < 10 && v[3] < 100))
      throw InputError("--systematic",
                       "expected X_M,Z_M,THETA_DEG,TAU_S: three sds >= 0 (under 1 m, 1 m, "
                       "10 deg) and a correlation time > 0 s (under 100 s)");
    req.systematic_sd = std::array<double, 3>{v[0], v[1], v[2]};
    req.systematic_tau_s = v[3];
  }
  for (const auto& name : SplitList(a.free)) req.free.push_back(name);
  for (const auto& kv : SplitList(a.fix)) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw InputError("--fix", "expected NAME=VALUE, got '" + kv + "'");
    try {
      req.fix.push_back({kv.substr(0, eq), std::stod(kv.substr(eq + 1))});
    } catch (const std::exception&) {
      throw InputError("--fix", "expected a number in '" + kv + "'");
    }
  }
  for (const auto& kv : SplitList(a.prior)) req.priors.push_back(identify::ParsePriorSpec(kv));
  // Every --also case is checked before the output folder is touched.
  if (!a.also_digitised.empty() && a.also_digitised.size() != a.also.size())
    throw InputError("--also-digitised",
                     fmt::format("{} file(s) for {} --also case(s): give one per --also, in the "
                                 "same order ('-' digitises that case's film)",
                                 a.also_digitised.size(), a.also.size()));
  std::vector<cases::Case> also_cases;
  for (const auto& dir : a.also) also_cases.push_back(ReadAlsoCase(dir, req.seat));
  req.case_dir = c.dir.string();
  for (const cases::Case& in : also_cases) RefuseOutputInCase(a.out, in);
  RefuseOutputInCase(a.out, c);
  PrepareOutputDir(a.out, a.force, run_folder::RunFolderOutputs());
  const std::filesystem::path out(a.out);
  req.record = RecordOf(c, a.digitised.empty() ? "-" : a.digitised, out, &req.source);
  if (req.record.samples.empty()) throw InputError("digitised", "no samples");
  for (std::size_t i = 0; i < also_cases.size(); ++i) {
    const cases::Case& ac = also_cases[i];
    identify::AlsoFilm f;
    f.case_id = ac.id;
    f.case_dir = ac.dir.string();
    f.flight = FlightFromCase(ac);
    f.declared_wind_mps = ac.flight.wind_mps;
    f.record = RecordOf(ac, a.also_digitised.empty() ? "-" : a.also_digitised[i],
                        out / "films" / std::to_string(i + 1), &f.source);
    if (f.record.samples.empty()) throw InputError(f.source, "no samples");
    req.also.push_back(std::move(f));
  }
  req.trace =
      MakeTrace(TraceInputs(c, a.digitised.empty() ? "-" : a.digitised, also_cases, a.also_digitised));
  const identify::IdentifyOutcome outcome = identify::Identify(req);
  identify::WriteRunFolder(req, outcome, out);
  reports::WriteCalibrationReport(out);
  std::cout << fmt::format("report: {}\nverdict: {}\n", (out / "report.html").string(),
                           outcome.diagnosis.verdict);
  if (!outcome.nominal.converged)
    std::cout << "note: the nominal fit did not converge (" << outcome.nominal.message << ")\n";
  for (const identify::PriorCheck& c : identify::CheckPriors(outcome))
    if (c.conflict_sigma >= 3)
      std::cout << fmt::format(
          "note: the film puts {} {:.1f} sigma from its prior ({:.6g} +- {:.3g} {}; fitted with it "
          "{:.6g} +- {:.3g}): something the film sees acts against what the prior says\n",
          c.name, c.conflict_sigma, c.mean, c.sd, c.unit, c.value, c.sigma);
  return outcome.diagnosis.verdict;
}

void RegisterIdentify(CLI::App& app) {
  auto a = std::make_shared<IdentifyArgs>();
  CLI::App* sub =
      app.add_subcommand("identify",
                         "Fit the seat model to a digitised film, with uncertainty, and diagnose what "
                         "physics the model left out");
  sub->add_option("case_dir", a->case_dir, "case folder (case.yaml)")->required();
  sub->add_option("--digitised", a->digitised, "digitised CSV (default: digitise the film)");
  sub->add_option("--free", a->free,
                  "comma-separated parameters to fit (default set otherwise); with --also a "
                  "film_* name frees every film's, film_*[k] film k's only");
  sub->add_option("--fix", a->fix, "comma-separated NAME=VALUE held fixed (film_* names as for --free)");
  sub->add_option("--prior", a->prior,
                  "comma-separated NAME=MEAN+-SD: what is known of a free parameter from "
                  "elsewhere (a bench test of the catapult, say), a Gaussian prior the fit "
                  "carries as a residual; listed in report.json's fit.priors");
  sub->add_option("--also", a->also,
                  "a further case folder fitted together with CASE_DIR (repeat for more): the "
                  "seat's parameters shared, each film's nuisances (film_*[k], k = 1, 2, ... in "
                  "this order; CASE_DIR is k = 0) and flight condition its own; its case.yaml "
                  "must name the same seat and declare its wind. Its film is digitised unless "
                  "--also-digitised gives its CSV")
      ->expected(1)
      ->take_all();
  sub->add_option("--also-digitised", a->also_digitised,
                  "digitised CSV of the --also case in the same position (repeat once per "
                  "--also; '-' digitises that case's film)")
      ->expected(1)
      ->take_all();
  sub->add_option("--multistart", a->multistart, "extra starts (Latin hypercube)");
  sub->add_option("--systematic", a->systematic,
                  "the records' slowly varying error, counted in the sigmas: X_M,Z_M,THETA_DEG,TAU_S "
                  "(default: 0.0005,0.0005,0.02,0.1 for a record ejectid digitised, none otherwise; "
                  "0,0,0,1: none)")
      ->delimiter(',')
      ->expected(4);
  sub->add_option("--out", a->out, "output folder")->required();
  sub->add_flag("--force", a->force,
                "replace a previous run in --out: its run-folder files are removed first");
  sub->add_flag("!--no-diagnose", a->diagnose, "fit only; skip the diagnosis");
  sub->add_flag("--free-chute-law", a->free_chute_law,
                "add the stabilising parachutes' fill-curve shape and filling distance "
                "(chute_shape, chute_fill_m) to the default free set, under their nuisance "
                "priors: for a film whose parachutes may follow another inflation law");
  sub->add_flag(
      "--free-forms", a->free_forms,
      "add every open form's nuisance terms (the parachutes' fill shape and distance, "
      "the catapult's rise time, rise shape and push after rail exit, the pitching-moment table's offset "
      "and scale) and every seat value the "
      "seat file gives an sd to the default free set, each under its prior: for a film "
      "from physics this model did not write");
  sub->callback([a] { RunIdentifyCommand(*a); });
}

}  // namespace ejectid::cli
