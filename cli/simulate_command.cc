// ejectid simulate: a forward run of the seat model.

#include <fmt/format.h>

#include <iostream>

#include "cli/case_setup.h"
#include "cli/commands.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "model/bands.h"
#include "model/fitted_params.h"
#include "model/run.h"
#include "reports/simulation_report.h"
#include "run_folder/run_folder.h"

namespace ejectid::cli {
namespace {

struct SimulateArgs {
  std::string case_file, seat_file, params_file, out;
  double speed = 0, altitude = kDefaultAltitudeM, bank = 0, wind = 0, t_end = 3.0, dt = 1e-3, step = 5e-4;
  int samples = 0;
  unsigned seed = 1;
  bool force = false;
};

// Percentile bands (5/50/95 %) of trajectory, pitch, loads and fin distance
// over `n` parameter sets drawn from the fitted covariance: parameter
// uncertainty only (model/bands.h).
void WriteBands(const model::SeatDefinition& seat, const model::FittedParams& fitted,
                const model::ParamVector<double>& mean, const model::Flight& flight, const SimulateArgs& a,
                const std::filesystem::path& file) {
  model::BandOptions opt;
  opt.samples = a.samples;
  opt.seed = a.seed;
  opt.t_end_s = a.t_end;
  opt.dt_s = a.dt;
  opt.step_s = a.step;
  const model::Bands bands = model::DrawBands(seat, fitted, mean, flight, opt);
  if (bands.failed == bands.drawn) throw CommandFailed("every drawn parameter set failed to simulate");
  model::WriteBandsCsv(bands, file);
  if (bands.failed > 0)
    std::cerr << fmt::format("ejectid: note: {} of {} drawn parameter sets did not simulate\n", bands.failed,
                             bands.drawn);
}

void RunSimulate(const SimulateArgs& a, const CLI::App& sub) {
  model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  double wind = a.wind;
  if (!a.case_file.empty()) {
    const cases::Case c = cases::ReadCase(a.case_file);
    seat = SeatFromCase(c);
    flight = FlightFromCase(c);
    wind = DeclaredWind(c);
  }
  if (!a.seat_file.empty()) seat = model::ReadSeatDefinition(a.seat_file);
  if (a.case_file.empty()) {
    flight = model::LevelFlight(seat.aircraft, a.speed, a.altitude, a.bank);
    if (model::LevelFlightIsStalled(seat.aircraft, a.speed, a.altitude))
      std::cerr << fmt::format("ejectid: note: {} m/s is below level-flight speed; alpha held at {} deg\n",
                               a.speed, seat.aircraft.alpha_max_deg);
  }
  model::ParamVector<double> p = model::NominalParams(seat, wind);
  model::FittedParams fitted;
  if (a.samples < 0 || a.samples > 10000) throw InputError("--samples", "must be in [0, 10000]");
  if (a.samples > 0 && a.params_file.empty())
    throw InputError("--samples", "needs --params fitted.json (its covariance)");
  if (!a.params_file.empty()) {
    fitted = model::ReadFittedParams(a.params_file);
    if (fitted.seat != seat.name)
      throw InputError(a.params_file + ": seat",
                       fmt::format("fitted for '{}', but this run's seat is '{}' ({}); give the "
                                   "seat it was fitted for with --seat or --case",
                                   fitted.seat, seat.name,
                                   !a.seat_file.empty()   ? "--seat " + a.seat_file
                                   : !a.case_file.empty() ? "the case's"
                                                          : "the built-in default"));
    p = fitted.values;
    if (sub.count("--wind") > 0) p[model::kWind] = wind;
  }
  if (a.t_end <= 0 || a.t_end > 600) throw InputError("--t-end", "must be in (0, 600] s");
  if (a.dt <= 0 || a.dt > 1) throw InputError("--dt", "must be in (0, 1] s");
  if (a.step <= 0 || a.step > 0.01) throw InputError("--step", "must be in (0, 0.01] s");
  const std::string bands_note = a.samples > 0 ? model::BandsNote(fitted, a.params_file) : "";
  if (!bands_note.empty()) std::cerr << "ejectid: note: " << bands_note << "\n";
  PrepareOutputDir(a.out, a.force, {"trajectory.csv", "events.csv", "bands.csv", "simulation.html"});
  ProgressLine("simulate", fmt::format("{} from 0 to {} s", seat.name, a.t_end));
  const model::DenseRun run = model::RunDense(seat, p, flight, {}, a.t_end, a.dt, a.step);
  if (run.sim.status != model::SimStatus::kOk) throw CommandFailed("simulation failed: " + run.sim.message);
  run_folder::WriteTrajectoryCsv(run, std::filesystem::path(a.out) / "trajectory.csv");
  run_folder::WriteEventsCsv(run.sim, std::filesystem::path(a.out) / "events.csv");
  if (a.samples > 0) {
    ProgressLine("simulate", fmt::format("bands: {} parameter sets drawn from {}", a.samples, a.params_file));
    WriteBands(seat, fitted, p, flight, a, std::filesystem::path(a.out) / "bands.csv");
  }
  reports::SimulationFacts facts{
      seat.name,        a.params_file.empty() ? "nominal (the seat definition's)" : a.params_file,
      flight.speed_mps, flight.altitude_m,
      flight.bank_deg,  p[model::kWind],
      bands_note};
  reports::WriteSimulationReport(a.out, facts);
  std::cout << fmt::format("wrote {}/trajectory.csv ({} samples), {}/events.csv and {}/simulation.html\n",
                           a.out, run.sim.samples.size(), a.out, a.out);
}

}  // namespace

void RegisterSimulate(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Integrate the seat-pilot model through its four phases (forward simulation)");
  CLI::Option* case_opt =
      sub->add_option("--case", args->case_file, "case.yaml (or its folder) for the flight condition");
  sub->add_option("--speed", args->speed, "aircraft speed, m/s (level flight trim)");
  sub->add_option("--altitude", args->altitude, "height of C0 above ground, m")->capture_default_str();
  sub->add_option("--bank", args->bank, "bank angle, deg (right wing down +)");
  sub->add_option("--wind", args->wind, "headwind, m/s");
  sub->add_option("--seat", args->seat_file, "seat definition YAML (default: built-in k36dm)");
  sub->add_option("--params", args->params_file,
                  "fitted.json from `ejectid identify` (its seat must be this run's)");
  sub->add_option("--t-end", args->t_end, "end of the run, s")->capture_default_str();
  sub->add_option("--dt", args->dt, "output interval, s")->capture_default_str();
  sub->add_option("--step", args->step, "integration step, s")->capture_default_str();
  sub->add_option("--samples", args->samples,
                  "draw N parameter sets from fitted.json's covariance: bands.csv (5/50/95 %). "
                  "Parameter uncertainty only: a band should hold the seat's true motion at an "
                  "instant 90 % of the time, not 90 % of a film's noisy samples");
  sub->add_option("--seed", args->seed, "seed of the draws")->capture_default_str();
  sub->add_option("--out", args->out, "output folder")->required();
  sub->add_flag("--force", args->force, "replace a previous run: its outputs are removed first");
  case_opt->excludes("--speed")->excludes("--altitude")->excludes("--bank");
  sub->callback([args, sub] { RunSimulate(*args, *sub); });
}

}  // namespace ejectid::cli
