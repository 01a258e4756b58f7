// ejectid envelope: forward simulations over a grid of flight conditions
// with the identified (or nominal) parameters; the paper's Figs. 20-25 as
// an HTML page plus CSV.

#include <fmt/format.h>

#include <iostream>
#include <sstream>

#include "cli/commands.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "model/bands.h"
#include "model/fitted_params.h"
#include "model/run.h"
#include "model/sweep.h"
#include "reports/envelope_report.h"
#include "run_folder/run_folder.h"

namespace ejectid::cli {
namespace {

std::vector<double> ParseList(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(option, "expected comma-separated numbers, got '" + item + "'");
    }
  }
  if (out.empty()) throw InputError(option, "no values");
  if (out.size() > 64) throw InputError(option, "at most 64 values");
  return out;
}

struct EnvelopeArgs {
  std::string params, seat, speeds = "0,50,100,200", banks = "0,30,60,90", out;
  double altitude = 100, wind = 0, t_end = 20;
  int samples = 0;
  unsigned seed = 1;
  bool force = false;
};

// What an earlier envelope left in `dir`: its table, page, and every
// condition's trajectory and bands (trajectory_v<speed>_bank<bank>.csv,
// bands_v<speed>_bank<bank>.csv).
std::vector<std::filesystem::path> EarlierOutputs(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> out = {"envelope.csv", "envelope.html"};
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if ((name.rfind("trajectory_v", 0) == 0 || name.rfind("bands_v", 0) == 0) &&
        name.find("_bank") != std::string::npos && e.path().extension() == ".csv")
      out.push_back(name);
  }
  return out;
}

// Each condition's 5/50/95 % bands over `a.samples` parameter sets drawn
// from the fitted covariance (parameter uncertainty only), the same draws
// (one seed) for every condition.
void WriteConditionBands(const model::SeatDefinition& seat, const model::FittedParams& fitted,
                         const model::ParamVector<double>& p, const std::vector<model::Flight>& flights,
                         const EnvelopeArgs& a, std::vector<reports::EnvelopeCondition>& conditions) {
  model::BandOptions opt;
  opt.samples = a.samples;
  opt.seed = a.seed;
  opt.t_end_s = a.t_end;
  opt.dt_s = 0.01;
  for (std::size_t i = 0; i < conditions.size(); ++i) {
    ProgressLine("envelope",
                 fmt::format("bands {} of {}: {}", i + 1, conditions.size(), conditions[i].label));
    const model::Bands bands = model::DrawBands(seat, fitted, p, flights[i], opt);
    if (bands.failed == bands.drawn)
      throw CommandFailed("every drawn parameter set failed to simulate at " + conditions[i].label);
    const std::string name = conditions[i].trajectory_csv.filename().string();
    conditions[i].bands_csv = conditions[i].trajectory_csv.parent_path() /
                              ("bands_" + name.substr(std::string("trajectory_").size()));
    model::WriteBandsCsv(bands, conditions[i].bands_csv);
  }
}

void RunEnvelope(const EnvelopeArgs& a) {
  const std::vector<double> speeds = ParseList(a.speeds, "--speeds");
  const std::vector<double> banks = ParseList(a.banks, "--banks");
  for (double v : speeds)
    if (v < 0 || v > 400) throw InputError("--speeds", fmt::format("{} m/s is outside [0, 400]", v));
  for (double b : banks)
    if (b < -180 || b > 180) throw InputError("--banks", fmt::format("{} deg is outside [-180, 180]", b));
  if (a.t_end <= 0 || a.t_end > 120) throw InputError("--t-end", "must be in (0, 120] s");
  model::SeatDefinition seat =
      a.seat.empty() ? model::BuiltinSeatDefinition("k36dm") : model::ReadSeatDefinition(a.seat);
  model::ParamVector<double> p = model::NominalParams(seat, a.wind);
  if (a.samples < 0 || a.samples > 2000) throw InputError("--samples", "must be in [0, 2000]");
  if (a.samples > 0 && a.params.empty())
    throw InputError("--samples", "needs --params fitted.json (its covariance)");
  model::FittedParams fitted;
  if (!a.params.empty()) {
    fitted = model::ReadFittedParams(a.params);
    if (a.samples > 0) {
      const std::string note = model::BandsNote(fitted, a.params);
      if (!note.empty()) std::cerr << "ejectid: note: " << note << "\n";
    }
    p = fitted.values;
    p[model::kWind] = a.wind;
  }
  PrepareOutputDir(a.out, a.force, EarlierOutputs(a.out));
  const std::filesystem::path dir(a.out);
  std::vector<reports::EnvelopeCondition> conditions;
  for (double b : banks)
    for (double v : speeds) {
      reports::EnvelopeCondition c;
      c.label = fmt::format("{:g} m/s, bank {:g} deg", v, b);
      c.speed_mps = v;
      c.bank_deg = b;
      c.altitude_m = a.altitude;
      c.trajectory_csv = dir / fmt::format("trajectory_v{:g}_bank{:g}.csv", v, b);
      conditions.push_back(c);
    }
  // Both cores: conditions are independent runs.
  std::vector<model::Flight> flights;
  for (const auto& c : conditions)
    flights.push_back(model::LevelFlight(seat.aircraft, c.speed_mps, c.altitude_m, c.bank_deg));
  auto write = [&](std::size_t i, const model::DenseRun& run) {
    run_folder::WriteTrajectoryCsv(run, conditions[i].trajectory_csv);
  };
  const std::vector<model::DenseRun> runs = model::SweepFlights(seat, p, flights, a.t_end, 0.01, 2, write);
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i].sim.status != model::SimStatus::kOk)
      throw CommandFailed("simulation failed: " + conditions[i].label + ": " + runs[i].sim.message);
  WriteFileAtomically(dir / "envelope.csv", [&](std::ostream& os) {
    os << "speed_mps,bank_deg,altitude_m,apex_z_m,apex_t_s,min_safe_height_m,fin_min_distance_m,"
          "fin_min_t_s,max_abs_y_m,peak_nz_g,peak_dri,trajectory\n";
    for (const auto& c : conditions) {
      const reports::EnvelopeSummary s = reports::SummariseTrajectory(c.trajectory_csv);
      os << fmt::format("{:g},{:g},{:g},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{}\n",
                        c.speed_mps, c.bank_deg, c.altitude_m, s.apex_z_m, s.apex_t_s, s.min_safe_height_m,
                        s.fin_min_distance_m, s.fin_min_t_s, s.max_abs_y_m, s.peak_nz_g, s.peak_dri,
                        c.trajectory_csv.filename().string());
    }
  });
  if (a.samples > 0) WriteConditionBands(seat, fitted, p, flights, a, conditions);
  reports::WriteEnvelopeReport(dir, conditions);
  std::cout << fmt::format("wrote {} conditions: {}/envelope.csv and {}/envelope.html\n", conditions.size(),
                           a.out, a.out);
}

}  // namespace

void RegisterEnvelope(CLI::App& app) {
  auto a = std::make_shared<EnvelopeArgs>();
  CLI::App* sub =
      app.add_subcommand("envelope",
                         "Sweep flight conditions with identified parameters (trajectory, pitch, fin "
                         "distance, lateral deviation, apex, minimum safe height)");
  sub->add_option("--params", a->params, "fitted.json (default: the seat's nominal values)");
  sub->add_option("--seat", a->seat, "seat definition YAML (default: built-in k36dm)");
  sub->add_option("--speeds", a->speeds, "aircraft speeds, m/s, comma-separated")->capture_default_str();
  sub->add_option("--banks", a->banks, "bank angles, deg, comma-separated")->capture_default_str();
  sub->add_option("--altitude", a->altitude, "height of C0 above ground, m")->capture_default_str();
  sub->add_option("--wind", a->wind, "headwind, m/s")->capture_default_str();
  sub->add_option("--t-end", a->t_end, "longest run, s (runs stop at the ground)")->capture_default_str();
  sub->add_option("--samples", a->samples,
                  "draw N parameter sets from --params' covariance: each condition's 5/50/95 % "
                  "bands (bands_v<speed>_bank<bank>.csv), drawn on the page");
  sub->add_option("--seed", a->seed, "seed of the draws")->capture_default_str();
  sub->add_option("--out", a->out, "output folder")->required();
  sub->add_flag("--force", a->force, "replace a previous sweep: its outputs are removed first");
  sub->callback([a] { RunEnvelope(*a); });
}

}  // namespace ejectid::cli
