#include "identify/identify.h"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "identify/effects.h"
#include "model/fitted_params.h"
#include "model/run.h"

namespace ejectid::identify {
namespace {

using nlohmann::json;
const char* kChannels[3] = {"x_m", "z_m", "theta_deg"};
const char* kPhaseNames[4] = {"I (rails)", "II (rotation on the lower rollers)", "III (free flight)",
                              "IV (descent)"};

std::vector<std::pair<std::string, double>> EventsOf(const model::SeatDefinition& seat,
                                                     const Values& v, const model::Flight& flight,
                                                     double t_end) {
  const model::DenseRun run = model::RunDense(seat, v.model, flight, {}, t_end, 0.01);
  std::vector<std::pair<std::string, double>> out;
  for (const auto& e : run.sim.events) out.push_back({e.name, e.t_s});
  return out;
}

json ParamJson(const std::string& name, const std::string& unit, double value, double sigma,
               double sigma_raw, double nominal, bool determined) {
  return json{{"name", name},        {"value", value},
              {"sigma", sigma},      {"unit", unit},
              {"sigma_raw", sigma_raw},
              {"ci95", {value - 1.96 * sigma, value + 1.96 * sigma}},
              {"nominal", nominal},  {"determined", determined}};
}

json RmsJson(const std::array<double, 3>& rms) {
  return json{{"x_m", rms[0]}, {"z_m", rms[1]}, {"theta_deg", rms[2]}};
}

void AppendResiduals(std::ostream& out, const std::string& label, const Film& film,
                     const FitResult& fit, const std::vector<std::pair<std::string, double>>& events) {
  auto phase_at = [&](double t) {
    auto at = [&](const char* n) {
      for (const auto& [name, te] : events)
        if (name == n) return te;
      return 1e9;
    };
    return t < at("upper_rollers_leave") ? 1 : t < at("rail_exit") ? 2 : t < at("seat_man_separation") ? 3 : 4;
  };
  for (std::size_t k = 0; k < film.used.size(); ++k) {
    const auto& m = film.record.samples[film.used[k]];
    const double meas[3] = {m.x_m, m.z_m, m.theta_deg};
    for (int c = 0; c < 3; ++c) {
      const double sim = fit.eval.simulated[3 * k + c];
      out << fmt::format("{},{:.6f},{},{:.6f},{:.6f},{:.6f},{:.4f},{}\n", label, m.t_s,
                         kChannels[c], meas[c], sim, sim - meas[c],
                         fit.eval.r(3 * k + c) * fit.weights(3 * k + c), phase_at(m.t_s));
    }
  }
}

}  // namespace

std::vector<std::string> DefaultFree(bool wind_unknown) {
  std::vector<std::string> free = {"T_I_N",    "t_I_s",    "T_II_0_N", "T_II_1_N",
                                   "T_II_2_N", "T_II_3_N", "T_II_4_N", "C_D",
                                   "CA_scale", "film_x_offset_m", "film_z_offset_m",
                                   "film_theta_bias_deg"};
  if (wind_unknown) free.push_back("wind_mps");
  return free;
}

IdentifyOutcome Identify(const IdentifyRequest& req) {
  IdentifyOutcome out;
  Film& film = out.film;
  film.case_id = req.case_id;
  film.seat = &req.seat;
  film.flight = req.flight;
  film.record = req.record;
  Values start;
  start.model = model::NominalParams(req.seat, req.declared_wind_mps.value_or(0.0));
  std::vector<std::string> names = req.free.empty() ? DefaultFree(!req.declared_wind_mps) : req.free;
  for (const auto& [name, value] : req.fix) {
    const int g = GlobalFromName(name, 0);
    if (g < 0) throw InputError("--fix", "unknown parameter '" + name + "' (see `ejectid effects`)");
    const GlobalInfo info = InfoOf(g, 0);
    if (!(value >= info.lower && value <= info.upper))
      throw InputError("--fix", fmt::format("{} = {} is outside [{}, {}] {}", name, value,
                                            info.lower, info.upper, info.unit));
    start[g] = value;
    names.erase(std::remove(names.begin(), names.end(), name), names.end());
  }
  std::vector<int> free;
  for (const auto& name : names) {
    const int g = GlobalFromName(name, 0);
    if (g < 0) throw InputError("--free", "unknown parameter '" + name + "' (see `ejectid effects`)");
    if (std::find(free.begin(), free.end(), g) == free.end()) free.push_back(g);
  }
  SelectSamples(&film, start);
  if (film.used.size() < 10)
    throw InputError("digitised", fmt::format("only {} samples fall in the modelled span "
                                              "(before seat-man separation); need at least 10",
                                              film.used.size()));
  FitOptions opt;
  opt.multistart = req.multistart;
  out.nominal = Fit(film, start, free, opt);
  // The first fit ended badly (not merely out of iterations on a model that
  // misses physics, which the diagnosis is for): try a Latin hypercube.
  if (!out.nominal.converged && req.multistart == 0 &&
      (!out.nominal.eval.sim_ok || out.nominal.iterations < opt.max_iterations)) {
    opt.multistart = 6;
    FitResult again = Fit(film, start, free, opt);
    if (again.cost < out.nominal.cost) out.nominal = again;
  }
  std::vector<std::string> fnames;
  std::vector<double> scales;
  for (int g : free) {
    fnames.push_back(InfoOf(g, 0).name);
    scales.push_back(InfoOf(g, 0).scale);
  }
  Eigen::MatrixXd Jw = out.nominal.eval.J;
  for (int i = 0; i < Jw.rows(); ++i) Jw.row(i) *= out.nominal.weights(i);
  out.uncertainty = ComputeUncertainty(Jw, out.nominal.eval.r.cwiseProduct(out.nominal.weights),
                                       fnames, scales);
  const double t_end = film.record.samples.back().t_s + 0.1;
  out.events = EventsOf(req.seat, out.nominal.values, req.flight, std::max(t_end, 0.2));
  if (req.diagnose && out.nominal.eval.sim_ok) {
    out.diagnosis = Diagnose(film, out.nominal, opt, out.events);
    out.diagnosed = true;
  } else {
    out.diagnosis.final_fit = out.nominal;
    out.diagnosis.mismatch = LocateMismatch(film, out.nominal, out.events);
    out.diagnosis.verdict = out.nominal.eval.sim_ok ? "Diagnosis not run (--no-diagnose)."
                                                   : "The fit failed: " + out.nominal.message;
  }
  const FitResult& fin = out.diagnosis.final_fit;
  std::vector<std::string> fin_names;
  std::vector<double> fin_scales;
  for (int g : fin.free) {
    fin_names.push_back(InfoOf(g, 0).name);
    fin_scales.push_back(InfoOf(g, 0).scale);
  }
  Eigen::MatrixXd Jf = fin.eval.J;
  for (int i = 0; i < Jf.rows(); ++i) Jf.row(i) *= fin.weights(i);
  out.final_uncertainty =
      ComputeUncertainty(Jf, fin.eval.r.cwiseProduct(fin.weights), fin_names, fin_scales);
  out.events = EventsOf(req.seat, fin.values, req.flight, std::max(t_end, 0.2));
  return out;
}

void WriteRunFolder(const IdentifyRequest& req, const IdentifyOutcome& out,
                    const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  const Film& film = out.film;
  const FitResult& nom = out.nominal;
  const FitResult& fin = out.diagnosis.final_fit;
  const Values nominal_values = [&] {
    Values v;
    v.model = model::NominalParams(req.seat, req.declared_wind_mps.value_or(0.0));
    return v;
  }();

  json report;
  report["format"] = "ejectid-report/1";
  report["case"] = req.case_id;
  report["seat"] = req.seat.name;
  report["flight"] = {{"speed_mps", req.flight.speed_mps},
                      {"alpha_deg", req.flight.alpha_deg},
                      {"pitch_deg", req.flight.pitch_deg},
                      {"bank_deg", req.flight.bank_deg},
                      {"altitude_m", req.flight.altitude_m},
                      {"wind_mps", req.declared_wind_mps ? json(*req.declared_wind_mps) : json()}};
  json fit;
  fit["converged"] = nom.converged;
  fit["message"] = nom.message;
  fit["n_obs"] = 3 * film.used.size();
  fit["rms"] = RmsJson(PhysicalRms(film, nom.eval));
  fit["noise_scale"] = RmsJson(nom.noise_scale);
  fit["iterations"] = nom.iterations;
  fit["multistart"] = {{"starts", nom.starts}, {"agreed", nom.starts_agreed}};
  json params = json::array();
  for (std::size_t k = 0; k < nom.free.size(); ++k) {
    const GlobalInfo info = InfoOf(nom.free[k], 0);
    params.push_back(ParamJson(info.name, info.unit, nom.values[nom.free[k]],
                               std::sqrt(std::max(out.uncertainty.cov(k, k), 0.0)),
                               std::sqrt(std::max(out.uncertainty.cov_raw(k, k), 0.0)),
                               nominal_values[nom.free[k]], out.uncertainty.determined[k] != 0));
  }
  fit["parameters"] = params;
  json fixed = json::array();
  for (int g = 0; g < model::kNumParams; ++g) {
    if (std::find(nom.free.begin(), nom.free.end(), g) != nom.free.end()) continue;
    const GlobalInfo info = InfoOf(g, 0);
    if (info.name.rfind("eff_", 0) == 0) continue;  // effects: the diagnosis' business
    fixed.push_back({{"name", info.name}, {"value", nom.values[g]}, {"unit", info.unit},
                     {"source", req.seat.sources[g]}});
  }
  fit["fixed"] = fixed;
  std::vector<std::string> names;
  for (int g : nom.free) names.push_back(InfoOf(g, 0).name);
  std::vector<std::vector<double>> corr(names.size(), std::vector<double>(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i)
    for (std::size_t j = 0; j < names.size(); ++j) corr[i][j] = out.uncertainty.correlation(i, j);
  fit["correlation"] = {{"names", names}, {"matrix", corr}};
  json und = json::array();
  for (const auto& d : out.uncertainty.undetermined)
    und.push_back({{"parameters", d.names}, {"direction", d.words}});
  fit["undetermined"] = und;
  report["fit"] = fit;

  const Diagnosis& dg = out.diagnosis;
  json diag;
  json mism = json::array();
  for (const auto& m : dg.mismatch)
    mism.push_back({{"channel", m.channel}, {"t_start_s", m.t_start_s}, {"t_end_s", m.t_end_s},
                    {"phase", std::string(kPhaseNames[std::clamp(m.phase, 1, 4) - 1])},
                    {"reason", fmt::format("standardised residual {:.1f} RMS where the noise "
                                           "explains 1",
                                           m.rms_std)}});
  diag["mismatch"] = mism;
  json added = json::array();
  for (const auto& a : dg.added) {
    json ps = json::array();
    for (std::size_t k = 0; k < a.params.size(); ++k) {
      const GlobalInfo info = InfoOf(a.params[k], 0);
      ps.push_back({{"name", info.name}, {"value", a.values[k]}, {"sigma", a.sigmas[k]},
                    {"unit", info.unit}});
    }
    added.push_back({{"id", a.id}, {"explanation", a.explanation}, {"parameters", ps},
                     {"rms_after", RmsJson(a.rms_after)}, {"delta_bic", a.delta_bic},
                     {"likelihood_ratio", a.lr}});
  }
  diag["effects_added"] = added;
  json cands = json::array();
  for (const auto& c : dg.candidates)
    cands.push_back({{"id", c.id}, {"physics", c.physics}, {"score", c.score},
                     {"p_value", c.p_value}, {"distinguishable", c.distinguishable},
                     {"own_signature", c.distinguishable_ratio}, {"decision", c.decision},
                     {"reason", c.reason}});
  diag["candidates"] = cands;
  if (dg.fallback.used)
    diag["fallback"] = {{"description", dg.fallback.description}, {"axis", dg.fallback.axis},
                        {"t_start_s", dg.fallback.t_start_s}, {"t_end_s", dg.fallback.t_end_s},
                        {"size", dg.fallback.size}, {"unit", dg.fallback.unit},
                        {"rms_after", RmsJson(dg.fallback.rms_after)}};
  diag["verdict"] = dg.verdict;
  diag["run"] = out.diagnosed;
  report["diagnosis"] = diag;
  json evs = json::array();
  for (const auto& [n, t] : out.events) evs.push_back({{"event", n}, {"t_s", t}});
  report["events"] = evs;

  // Final trajectory and loads.
  const double t_end = std::max(film.record.samples.back().t_s + 0.05, 0.5);
  const model::DenseRun nom_run = model::RunDense(req.seat, nom.values.model, req.flight, {}, t_end);
  const model::DenseRun fin_run = model::RunDense(req.seat, fin.values.model, req.flight, {}, t_end);
  double peak_nz = 0, peak_nx = 0, dri = 0, fin_min = 1e9, fin_t = 0;
  for (std::size_t i = 0; i < fin_run.sim.samples.size(); ++i) {
    const auto& s = fin_run.sim.samples[i];
    if (s.phase == model::Phase::kDescent) continue;
    peak_nz = std::max(peak_nz, std::abs(s.nz_g));
    peak_nx = std::max(peak_nx, std::abs(s.nx_g));
    dri = std::max(dri, fin_run.dri[i]);
    if (s.fin_distance_m < fin_min) {
      fin_min = s.fin_distance_m;
      fin_t = s.t_s;
    }
  }
  report["loads"] = {{"peak_nz_g", peak_nz}, {"peak_nx_g", peak_nx}, {"dri", dri},
                     {"fin_min_distance_m", fin_min}, {"fin_min_t_s", fin_t}};

  model::WriteTrajectoryCsv(nom_run, dir / "trajectory_nominal.csv");
  model::WriteTrajectoryCsv(fin_run, dir / "trajectory_final.csv");
  model::WriteEventsCsv(fin_run.sim, dir / "events.csv");
  WriteFileAtomically(dir / "residuals.csv", [&](std::ostream& os) {
    os << "fit,t_s,channel,measured,simulated,residual,standardised,phase\n";
    AppendResiduals(os, "nominal", film, nom, out.events);
    for (const auto& a : dg.added) AppendResiduals(os, "after_" + a.id, film, a.fit, out.events);
    AppendResiduals(os, "final", film, fin, out.events);
  });
  digitised::WriteDigitised(film.record, dir / "digitised.csv");

  model::FittedParams fitted;
  fitted.seat = req.seat.name;
  fitted.values = fin.values.model;
  for (int g : fin.free) fitted.free.push_back(InfoOf(g, 0).name);
  for (const auto& a : dg.added) fitted.effects.push_back(a.id);
  for (std::size_t i = 0; i < fin.free.size(); ++i) {
    if (fin.free[i] >= model::kNumParams) continue;  // film nuisances stay with the film
    fitted.cov_names.push_back(InfoOf(fin.free[i], 0).name);
  }
  for (std::size_t i = 0; i < fin.free.size(); ++i) {
    if (fin.free[i] >= model::kNumParams) continue;
    std::vector<double> row;
    for (std::size_t j = 0; j < fin.free.size(); ++j)
      if (fin.free[j] < model::kNumParams) row.push_back(out.final_uncertainty.cov(i, j));
    fitted.covariance.push_back(row);
  }
  model::WriteFittedParams(fitted, dir / "fitted.json");
  // report.json last: its presence marks a complete run folder.
  WriteFileAtomically(dir / "report.json", report.dump(2) + "\n");
}

}  // namespace ejectid::identify
