// ejectid identify: fit the model to a digitised film and diagnose what the
// model left out.

#include <fmt/format.h>

#include <iostream>
#include <sstream>

#include "cli/case_setup.h"
#include "cli/commands.h"
#include "cli/identify_run.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "footage/digitise.h"
#include "identify/identify.h"
#include "reports/calibration_report.h"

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

}  // namespace

std::string RunIdentifyCommand(const IdentifyArgs& a) {
  const footage::Case c = footage::ReadCase(a.case_dir);
  identify::IdentifyRequest req;
  req.case_id = c.id;
  req.seat = SeatFromCase(c);
  req.flight = FlightFromCase(c);
  req.declared_wind_mps = c.flight.wind_mps;
  req.diagnose = a.diagnose;
  req.multistart = a.multistart;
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
  if (!a.also.empty())
    throw CommandFailed("--also (several films in one fit) is not built yet");
  PrepareOutputDir(a.out, a.force);
  const std::filesystem::path out(a.out);
  if (a.digitised.empty()) {
    footage::DigitiseOptions dopt;
    dopt.frames_dir = out / "frames";
    std::filesystem::create_directories(dopt.frames_dir);
    std::cerr << "digitising " << c.dir.string() << " ...\n";
    footage::DigitiseResult dr = footage::Digitise(c, dopt);
    req.record = dr.record;
    WriteFileAtomically(out / "digitise_qa.txt", dr.qa.Summary());
  } else {
    req.record = digitised::ReadDigitised(a.digitised);
  }
  if (req.record.samples.empty()) throw InputError("digitised", "no samples");
  const identify::IdentifyOutcome outcome = identify::Identify(req);
  identify::WriteRunFolder(req, outcome, out);
  reports::WriteCalibrationReport(out);
  std::cout << fmt::format("report: {}\nverdict: {}\n", (out / "report.html").string(),
                           outcome.diagnosis.verdict);
  if (!outcome.nominal.converged)
    std::cout << "note: the nominal fit did not converge (" << outcome.nominal.message << ")\n";
  return outcome.diagnosis.verdict;
}

void RegisterIdentify(CLI::App& app) {
  auto a = std::make_shared<IdentifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "identify", "Fit the seat model to a digitised film, with uncertainty, and diagnose what "
                  "physics the model left out");
  sub->add_option("case_dir", a->case_dir, "case folder (case.yaml)")->required();
  sub->add_option("--digitised", a->digitised, "digitised CSV (default: digitise the film)");
  sub->add_option("--free", a->free, "comma-separated parameters to fit (default set otherwise)");
  sub->add_option("--fix", a->fix, "comma-separated NAME=VALUE held fixed");
  sub->add_option("--also", a->also, "more case folders fitted together");
  sub->add_option("--multistart", a->multistart, "extra starts (Latin hypercube)");
  sub->add_option("--out", a->out, "output folder")->required();
  sub->add_flag("--force", a->force, "overwrite a previous run's outputs");
  sub->add_flag("!--no-diagnose", a->diagnose, "fit only; skip the diagnosis");
  sub->callback([a] { RunIdentifyCommand(*a); });
}

}  // namespace ejectid::cli
