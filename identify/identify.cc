#include "identify/identify.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "digitised/digitised_csv.h"
#include "identify/effects.h"
#include "model/fitted_params.h"
#include "model/run.h"
#include "run_folder/run_folder.h"

namespace ejectid::identify {
namespace {

const char* kChannels[3] = {"x_m", "z_m", "theta_deg"};
const char* kPhaseNames[4] = {"I (rails)", "II (rotation on the lower rollers)", "III (free flight)",
                              "IV (descent)"};

model::EventTimes EventsOf(const model::SeatDefinition& seat, const model::ParamVector<double>& p,
                           const model::Flight& flight, double t_end) {
  const model::DenseRun run = model::RunDense(seat, p, flight, {}, t_end, 0.01);
  return run.sim.events;
}

run_folder::ChannelValues RmsValues(const std::array<double, 3>& rms) {
  return {{"x_m", rms[0]}, {"z_m", rms[1]}, {"theta_deg", rms[2]}};
}

// RMS over every film's samples of a joint fit.
std::array<double, 3> JointRms(const std::vector<Film>& films, const FitResult& fit) {
  std::array<double, 3> sum{0, 0, 0};
  std::array<double, 3> n{0, 0, 0};
  for (int k = 0; k < static_cast<int>(films.size()); ++k) {
    const std::array<double, 3> rms = PhysicalRms(films[k], FilmSlice(fit, k).eval);
    for (int c = 0; c < 3; ++c)
      if (std::isfinite(rms[c])) {
        sum[c] += rms[c] * rms[c] * films[k].used.size();
        n[c] += films[k].used.size();
      }
  }
  for (int c = 0; c < 3; ++c) sum[c] = n[c] > 0 ? std::sqrt(sum[c] / n[c]) : NAN;
  return sum;
}

// One row per sample and channel of `film` under `fit`, labelled `label`.
void AppendResiduals(std::vector<run_folder::ResidualRow>& rows, const std::string& label, const Film& film,
                     const FitResult& fit, const model::EventTimes& events) {
  auto phase_at = [&](double t) {
    auto at = [&](const char* n) {
      for (const auto& [name, te] : events)
        if (name == n) return te;
      return 1e9;
    };
    return t < at("upper_rollers_leave")   ? 1
           : t < at("rail_exit")           ? 2
           : t < at("seat_man_separation") ? 3
                                           : 4;
  };
  for (std::size_t k = 0; k < film.used.size(); ++k) {
    const auto& m = film.record.samples[film.used[k]];
    const double meas[3] = {m.x_m, m.z_m, m.theta_deg};
    for (int c = 0; c < 3; ++c) {
      const double sim = fit.eval.simulated[3 * k + c];
      rows.push_back({label, m.t_s, kChannels[c], meas[c], sim, sim - meas[c],
                      fit.eval.r(3 * k + c) * fit.weights(3 * k + c), std::to_string(phase_at(m.t_s))});
    }
  }
}

}  // namespace

std::vector<std::string> FormTerms() {
  return {"chute_shape",        "chute_fill_m", "catapult_rise_s", "catapult_rise_shape",
          "catapult_exit_push", "Cm_offset",    "Cm_scale"};
}

std::vector<std::string> DefaultFree(bool wind_unknown, bool chute_law, bool forms) {
  std::vector<std::string> free = {"T_I_N",    "t_I_s",           "T_II_0_N",        "T_II_1_N",
                                   "T_II_2_N", "T_II_3_N",        "T_II_4_N",        "C_D",
                                   "CA_scale", "film_x_offset_m", "film_z_offset_m", "film_theta_bias_deg"};
  if (forms) {
    for (const std::string& name : FormTerms()) free.push_back(name);
  } else if (chute_law) {
    free.push_back("chute_shape");
    free.push_back("chute_fill_m");
  }
  if (wind_unknown) free.push_back("wind_mps");
  return free;
}

std::vector<Prior> NuisancePriors(const model::SeatDefinition& seat, bool forms) {
  const double rise = seat.values[model::kCatapultRise];
  std::vector<Prior> priors = {
      {model::kChuteShape, seat.values[model::kChuteShape], kChuteShapePriorSd},
      {model::kChuteFill, seat.values[model::kChuteFill], kChuteFillPriorSd_m},
      {model::kCatapultRise, rise > 0 ? rise : kCatapultRisePriorMean_s, kCatapultRisePriorSd_s},
      {model::kCatapultRiseShape, seat.values[model::kCatapultRiseShape], kCatapultRiseShapePriorSd},
      {model::kCatapultExitPush, seat.values[model::kCatapultExitPush], kCatapultExitPushPriorSd}};
  if (forms) {
    priors.push_back({model::kCmOffset, seat.values[model::kCmOffset], kCmOffsetFormsPriorSd});
    priors.push_back({model::kCmScale, seat.values[model::kCmScale], kCmScaleFormsPriorSd});
  }
  return priors;
}

namespace {

// Global indices a --free/--fix name stands for: a model parameter, one
// film's nuisance ("film_x_offset_m[1]" with several films) or, for a plain
// nuisance name with several films, every film's. Empty when unknown.
std::vector<int> Resolve(const std::string& name, int n_films) {
  const int g = GlobalFromName(name, 0, n_films);
  if (g >= 0) return {g};
  std::vector<int> out;
  const int g1 = GlobalFromName(name, 0, 1);
  if (n_films > 1 && FilmOf(g1, 1) == 0)
    for (int k = 0; k < n_films; ++k)
      out.push_back(FilmIndex(static_cast<FilmParam>(g1 - FilmIndex(kFilmTimeOffset)), k));
  return out;
}

// The films' stated slowly varying errors, per row of the fit (whitened as
// the rows are); nullopt when no film states one.
std::optional<CorrelatedError> SystematicOf(const std::vector<Film>& films, const FitResult& fit) {
  CorrelatedError e;
  const int rows = static_cast<int>(fit.eval.r.size());
  e.sd = Eigen::VectorXd::Zero(rows);
  e.t_s.assign(rows, 0.0);
  bool any = false;
  for (std::size_t k = 0; k < films.size() && k + 1 < fit.eval.film_rows.size(); ++k) {
    const Film& f = films[k];
    const int a = fit.eval.film_rows[k];
    const std::array<double, 3>& ns = k < fit.noise_scales.size() ? fit.noise_scales[k] : f.noise_scale;
    const NoiseProfile& along = k < fit.noise_profiles.size() ? fit.noise_profiles[k] : f.noise_profile;
    for (std::size_t i = 0; i < f.used.size() && a + 3 * static_cast<int>(i) + 2 < rows; ++i) {
      const digitised::Sample& m = f.record.samples[f.used[i]];
      const double inflate = m.status == digitised::SampleStatus::kSuspect ? 3.0 : 1.0;
      const double sig[3] = {m.sigma_x_m, m.sigma_z_m, m.sigma_theta_deg};
      for (int c = 0; c < 3; ++c) {
        const int row = a + 3 * static_cast<int>(i) + c;
        e.sd(row) = f.systematic_sd[c] / (sig[c] * inflate * ns[c] * along.At(c, m.t_s));
        e.t_s[row] = m.t_s;
        any = any || f.systematic_sd[c] > 0;
      }
    }
    e.tau_s = f.systematic_tau_s;
  }
  if (!any) return std::nullopt;
  return e;
}

Uncertainty UncertaintyOf(const FitResult& fit, const std::vector<Film>& films) {
  const int n_films = static_cast<int>(films.size());
  std::vector<std::string> names;
  std::vector<double> scales;
  for (int g : fit.free) {
    names.push_back(InfoOf(g, 0, n_films).name);
    scales.push_back(InfoOf(g, 0, n_films).scale);
  }
  Eigen::MatrixXd Jw = fit.eval.J;
  for (int i = 0; i < Jw.rows(); ++i) Jw.row(i) *= fit.weights(i);
  const std::optional<CorrelatedError> sys = SystematicOf(films, fit);
  return ComputeUncertainty(Jw, fit.eval.r.cwiseProduct(fit.weights), names, scales, fit.eval.film_rows,
                            PriorRows(fit), sys ? &*sys : nullptr);
}

}  // namespace

PriorSpec ParsePriorSpec(const std::string& text, const std::string& where) {
  const auto eq = text.find('='), pm = text.find("+-");
  if (eq == std::string::npos || pm == std::string::npos || pm < eq)
    throw InputError(where, "expected NAME=MEAN+-SD, got '" + text + "'");
  PriorSpec p;
  p.name = text.substr(0, eq);
  std::size_t used_mean = 0, used_sd = 0;
  try {
    const std::string mean = text.substr(eq + 1, pm - eq - 1), sd = text.substr(pm + 2);
    p.mean = std::stod(mean, &used_mean);
    p.sd = std::stod(sd, &used_sd);
    if (used_mean != mean.size() || used_sd != sd.size()) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw InputError(where, "expected numbers in '" + text + "' (NAME=MEAN+-SD)");
  }
  return p;
}

std::vector<PriorCheck> CheckPriors(const IdentifyOutcome& out) {
  std::vector<PriorCheck> checks;
  const FitResult& nom = out.nominal;
  const int n_films = std::max(nom.values.n_films(), 1);
  for (const Prior& prior : nom.priors) {
    const int g = prior.global;
    const auto it = std::find(nom.free.begin(), nom.free.end(), g);
    if (it == nom.free.end()) continue;
    const int k = static_cast<int>(it - nom.free.begin());
    const GlobalInfo info = InfoOf(g, 0, n_films);
    PriorCheck c;
    c.name = info.name;
    c.unit = info.unit;
    c.mean = prior.mean;
    c.sd = prior.sd;
    c.value = nom.values[g];
    c.sigma = k < out.uncertainty.cov.rows() ? std::sqrt(std::max(out.uncertainty.cov(k, k), 0.0)) : 0.0;
    // Posterior precision = the film's + the prior's (one parameter, Gaussian).
    const double film_precision = c.sigma > 0 ? 1 / (c.sigma * c.sigma) - 1 / (c.sd * c.sd) : 0;
    if (film_precision > 0) {
      const double film_var = 1 / film_precision;
      const double film_value = (c.value / (c.sigma * c.sigma) - c.mean / (c.sd * c.sd)) * film_var;
      c.conflict_sigma = std::abs(film_value - c.mean) / std::sqrt(film_var + c.sd * c.sd);
    }
    checks.push_back(c);
  }
  return checks;
}

namespace {

// One Film per case: the first from the request itself, each --also case's
// with its own flight and declared wind.
std::vector<Film> FilmsOf(const IdentifyRequest& req) {
  const int n_films = 1 + static_cast<int>(req.also.size());
  std::vector<Film> films(n_films);
  for (int k = 0; k < n_films; ++k) {
    Film& film = films[k];
    film.index = k;
    film.seat = &req.seat;
    if (k == 0) {
      film.case_id = req.case_id;
      film.flight = req.flight;
      film.record = req.record;
      continue;  // the model's wind_mps: declared, or freed when unknown
    }
    const AlsoFilm& also = req.also[k - 1];
    if (!also.declared_wind_mps)
      throw InputError(also.case_dir.empty() ? also.case_id : also.case_dir,
                       "flight.wind_mps: null (unknown) is allowed only for the first case of a "
                       "joint fit; an --also case must declare its headwind");
    film.case_id = also.case_id;
    film.flight = also.flight;
    film.wind_mps = also.declared_wind_mps;
    film.record = also.record;
  }
  // Each film's slowly varying digitiser error: as the request states it, or
  // ejectid's own digitiser's for a record it wrote, or none.
  for (Film& film : films) {
    film.systematic_sd = req.systematic_sd                 ? *req.systematic_sd
                         : DigitisedByEjectid(film.record) ? kEjectidDigitiserSystematicSd
                                                           : std::array<double, 3>{0.0, 0.0, 0.0};
    film.systematic_tau_s = req.systematic_tau_s;
  }
  return films;
}

// The parameters --fix holds, set in `start`.
std::vector<int> ApplyFixes(const IdentifyRequest& req, int n_films, Values& start) {
  std::vector<int> fixed;
  for (const FixSpec& fix : req.fix) {
    const std::vector<int> gs = Resolve(fix.name, n_films);
    if (gs.empty()) throw InputError("--fix", "unknown parameter '" + fix.name + "' (see `ejectid effects`)");
    for (int g : gs) {
      const GlobalInfo info = InfoOf(g, 0, n_films);
      if (!(fix.value >= info.lower && fix.value <= info.upper))
        throw InputError("--fix", fmt::format("{} = {} is outside [{}, {}] {}", fix.name, fix.value,
                                              info.lower, info.upper, info.unit));
      start[g] = fix.value;
      fixed.push_back(g);
    }
  }
  return fixed;
}

// The free globals: --free's names (or the default set) less the fixed.
std::vector<int> FreeOf(const IdentifyRequest& req, int n_films, const std::vector<int>& fixed) {
  std::vector<std::string> names =
      req.free.empty() ? DefaultFree(!req.declared_wind_mps, req.free_chute_law, req.free_forms) : req.free;
  if (req.free.empty() && req.free_forms)
    for (int i = 0; i < model::kNumParams; ++i)
      if (req.seat.sd[i] > 0) names.emplace_back(model::ParamInfos()[i].name);
  std::vector<int> free;
  for (const auto& name : names) {
    const std::vector<int> gs = Resolve(name, n_films);
    if (gs.empty()) throw InputError("--free", "unknown parameter '" + name + "' (see `ejectid effects`)");
    for (int g : gs)
      if (std::find(free.begin(), free.end(), g) == free.end() &&
          std::find(fixed.begin(), fixed.end(), g) == fixed.end())
        free.push_back(g);
  }
  return free;
}

// Each film's samples in the modelled span; at least 10 of them.
void SelectEverySample(const IdentifyRequest& req, const Values& start, std::vector<Film>& films) {
  for (std::size_t k = 0; k < films.size(); ++k) {
    SelectSamples(&films[k], start);
    if (films[k].used.size() >= 10) continue;
    const std::string where =
        k == 0 ? "digitised"
               : (req.also[k - 1].source.empty() ? req.also[k - 1].case_id : req.also[k - 1].source);
    throw InputError(where, fmt::format("only {} samples fall in the modelled span "
                                        "(before seat-man separation); need at least 10",
                                        films[k].used.size()));
  }
}

// --prior's priors, each on a free parameter and inside its bounds.
std::vector<Prior> RequestedPriors(const IdentifyRequest& req, int n_films, const std::vector<int>& free) {
  std::vector<Prior> priors;
  for (const PriorSpec& p : req.priors) {
    const std::vector<int> gs = Resolve(p.name, n_films);
    if (gs.empty()) throw InputError("--prior", "unknown parameter '" + p.name + "' (see `ejectid effects`)");
    for (int g : gs) {
      const GlobalInfo info = InfoOf(g, 0, n_films);
      if (std::find(free.begin(), free.end(), g) == free.end())
        throw InputError("--prior", fmt::format("{} is not free in this fit (add it to --free, or "
                                                "leave it out of --fix)",
                                                info.name));
      if (!(p.mean >= info.lower && p.mean <= info.upper))
        throw InputError("--prior", fmt::format("{}: mean {} is outside [{}, {}] {}", p.name, p.mean,
                                                info.lower, info.upper, info.unit));
      if (!(p.sd > 0) || !std::isfinite(p.sd))
        throw InputError("--prior", fmt::format("{}: sd {} is not a positive number", p.name, p.sd));
      priors.push_back({g, p.mean, p.sd});
    }
  }
  return priors;
}

// Every prior the fits carry: --prior's; then, for a free parameter --prior
// leaves alone, the seat file's tolerance (value +- sd), else the nominal
// model's nuisance prior.
std::vector<Prior> PriorsOf(const IdentifyRequest& req, int n_films, const std::vector<int>& free) {
  std::vector<Prior> priors = RequestedPriors(req, n_films, free);
  auto has_prior = [&](int g) {
    return std::any_of(priors.begin(), priors.end(), [g](const Prior& q) { return q.global == g; });
  };
  for (int g : free) {
    if (g >= model::kNumParams || has_prior(g) || !(req.seat.sd[g] > 0)) continue;
    priors.push_back({g, req.seat.values[g], req.seat.sd[g]});
  }
  for (const Prior& prior : NuisancePriors(req.seat, req.free_forms))
    if (std::find(free.begin(), free.end(), prior.global) != free.end() && !has_prior(prior.global))
      priors.push_back(prior);
  return priors;
}

// The nominal fit, carried to convergence: a Latin hypercube where the first
// fit ended badly, then on from where it stopped.
FitResult FitNominal(std::vector<Film>& films, const Values& start, const std::vector<int>& free,
                     FitOptions opt) {
  std::size_t n_samples = 0;
  for (const Film& f : films) n_samples += f.used.size();
  ProgressLine("identify", fmt::format("nominal fit: {} film(s), {} samples, {} free parameters",
                                       films.size(), n_samples, free.size()));
  FitResult nominal = Fit(films, start, free, opt);
  // Ended badly (not merely out of iterations on a model that misses
  // physics, which the diagnosis is for).
  if (!nominal.converged && opt.multistart == 0 &&
      (!nominal.eval.sim_ok || nominal.iterations < opt.max_iterations)) {
    opt.multistart = 6;
    ProgressLine("identify",
                 "the nominal fit ended badly (" + nominal.message + "): trying again from 6 starts");
    FitResult again = Fit(films, start, free, opt);
    if (again.cost < nominal.cost) nominal = again;
  }
  // Out of iterations (a model that misses physics is a slow valley): carry
  // on, the noise it found kept. The diagnosis measures every likelihood
  // ratio from this fit, and a refit that merely finished converging would
  // otherwise count as evidence for the effect it freed.
  nominal = CarryOn(films, nominal, free, opt, kCarryOnIterations);
  ProgressLine("identify", fmt::format("nominal fit done: {} iterations, {}", nominal.iterations,
                                       nominal.converged ? "converged" : "not converged"));
  return nominal;
}

// Each film's events under `v`, in `out.film_events`, the first's in `out.events`.
void SetEvents(const IdentifyRequest& req, const Values& v, IdentifyOutcome& out) {
  out.film_events.clear();
  for (const Film& film : out.films) {
    const double t_end = film.record.samples.back().t_s + 0.1;
    out.film_events.push_back(EventsOf(req.seat, ModelParamsFor(film, v), film.flight, std::max(t_end, 0.2)));
  }
  out.events = out.film_events[0];
}

// Of a joint fit, the first film alone (the diagnosis' start), fitted from
// the joint solution with its own nuisances and the shared parameters free.
FitResult FirstFilmAlone(IdentifyOutcome& out, const std::vector<int>& free, FitOptions opt) {
  const int n_films = static_cast<int>(out.films.size());
  Values v0 = out.nominal.values;
  v0.other_films.clear();
  std::vector<int> free0;
  for (int g : free)
    if (FilmOf(g, n_films) <= 0) free0.push_back(g);  // model parameters and film 0's
  opt.multistart = 0;
  return Fit(out.film, v0, free0, opt);
}

// The diagnosis of the first film from `diag_start`, or the verdict saying
// why it was not run.
void DiagnoseFirstFilm(const IdentifyRequest& req, const Values& start, const FitResult& diag_start,
                       const FitOptions& opt, IdentifyOutcome& out) {
  if (req.diagnose && diag_start.eval.sim_ok) {
    Values definition = start;  // the nominal fit's own start, of the first film
    definition.other_films.clear();
    ProgressLine("identify", "diagnosis: scoring the candidate effects against the residuals");
    out.diagnosis = Diagnose(out.film, diag_start, opt, out.events, &definition);
    out.diagnosed = true;
    ProgressLine("identify", fmt::format("diagnosis done: {} ({} effect(s) added)",
                                         OutcomeName(out.diagnosis.outcome), out.diagnosis.added.size()));
    return;
  }
  out.diagnosis.final_fit = diag_start;
  out.diagnosis.mismatch = LocateMismatch(out.film, diag_start, out.events);
  out.diagnosis.verdict =
      diag_start.eval.sim_ok ? "Diagnosis not run (--no-diagnose)." : "The fit failed: " + diag_start.message;
}

// What the verdict adds from outside the diagnosis: what the digitiser saw of
// the time base (its flash against the declared ignition, evidence the
// residuals cannot give: the free catapult parameters absorb a shifted time
// base on a single film), and the parameters at their bounds and the open
// forms as the model the verdict names fitted them: the nominal one, or the
// one with the effects the diagnosis added (an effect the nominal fit lacked
// bends the forms, which it then no longer needs).
void AddVerdictNotes(IdentifyOutcome& out) {
  const std::string flash = digitised::kFlashDisagreesComment;
  for (const std::string& c : out.film.record.comments)
    if (c.rfind(flash, 0) == 0)
      out.diagnosis.verdict += " The film's own flash disagrees with the declared ignition (" +
                               c.substr(flash.size()) + "); the fitted t_I_s and T_I take up such an offset.";
  const bool nominal = out.diagnosis.added.empty();
  const FitResult& told = nominal ? out.nominal : out.diagnosis.final_fit;
  out.diagnosis.verdict += VerdictAtBounds(told, static_cast<int>(out.films.size()),
                                           nominal ? &out.uncertainty : &out.final_uncertainty);
  out.diagnosis.verdict += FormsFitted(told);
}

// With several films the final fit is joint: the nominal one, or refitted
// with the effects the diagnosis kept (their parameters are model parameters
// or film 0's nuisances, whose indices are the same in both layouts).
FitResult FinalJointFit(IdentifyOutcome& out, const std::vector<int>& free, FitOptions opt) {
  if (out.diagnosis.added.empty()) return out.nominal;
  Values v = out.nominal.values;
  std::vector<int> free_j = free;
  for (const AddedEffect& a : out.diagnosis.added)
    for (std::size_t k = 0; k < a.params.size(); ++k) {
      v[a.params[k]] = a.values[k];
      if (std::find(free_j.begin(), free_j.end(), a.params[k]) == free_j.end()) free_j.push_back(a.params[k]);
    }
  opt.multistart = 0;
  opt.reestimate_noise = false;  // keep the noise the nominal fit found
  opt.max_iterations = 80;
  ProgressLine("identify", "final fit: the kept effects refitted on every film together");
  return Fit(out.films, v, free_j, opt);
}

}  // namespace

IdentifyOutcome Identify(const IdentifyRequest& req) {
  IdentifyOutcome out;
  out.films = FilmsOf(req);
  const int n_films = static_cast<int>(out.films.size());
  Values start;
  start.model = model::NominalParams(req.seat, req.declared_wind_mps.value_or(0.0));
  start.other_films.assign(n_films - 1, kNominalFilm);
  const std::vector<int> fixed = ApplyFixes(req, n_films, start);
  const std::vector<int> free = FreeOf(req, n_films, fixed);
  SelectEverySample(req, start, out.films);
  FitOptions opt;
  opt.multistart = req.multistart;
  opt.progress = "nominal fit";
  opt.priors = PriorsOf(req, n_films, free);
  // A step catapult's rise has no derivative: a freed rise starts where its prior is.
  for (const Prior& prior : opt.priors)
    if (prior.global == model::kCatapultRise && !(start.model[model::kCatapultRise] > 0))
      start.model[model::kCatapultRise] = prior.mean;

  out.nominal = FitNominal(out.films, start, free, opt);
  out.uncertainty = UncertaintyOf(out.nominal, out.films);
  SetEvents(req, out.nominal.values, out);
  for (int k = 0; k < n_films; ++k)
    out.film_mismatch.push_back(LocateMismatch(out.films[k], FilmSlice(out.nominal, k), out.film_events[k]));

  out.film = out.films[0];
  if (n_films > 1) out.first_alone = FirstFilmAlone(out, free, opt);
  DiagnoseFirstFilm(req, start, n_films > 1 ? out.first_alone : out.nominal, opt, out);
  if (n_films > 1) out.diagnosis.final_fit = FinalJointFit(out, free, opt);
  out.final_uncertainty = UncertaintyOf(out.diagnosis.final_fit, out.films);
  AddVerdictNotes(out);
  SetEvents(req, out.diagnosis.final_fit.values, out);
  return out;
}

namespace {

// What every step of writing the run folder reads: the request, the outcome
// and the names of the fit's parameters.
struct RunContext {
  RunContext(const IdentifyRequest& request, const IdentifyOutcome& outcome)
      : req(request), out(outcome), n_films(std::max<int>(1, static_cast<int>(outcome.films.size()))) {
    nominal_values.model = model::NominalParams(req.seat, req.declared_wind_mps.value_or(0.0));
    nominal_values.other_films.assign(n_films - 1, kNominalFilm);
  }
  GlobalInfo Info(int g) const { return InfoOf(g, 0, n_films); }
  // The case film k comes from (0: the request's own).
  std::string CaseOf(int k) const { return k == 0 ? req.case_id : req.also[k - 1].case_id; }
  std::optional<double> DeclaredWindOf(int k) const {
    return k == 0 ? req.declared_wind_mps : out.films[k].wind_mps;
  }

  const IdentifyRequest& req;
  const IdentifyOutcome& out;
  const int n_films;
  Values nominal_values;
};

run_folder::FlightSummary FlightSummaryOf(const model::Flight& f, const std::optional<double>& wind) {
  return {f.speed_mps, f.alpha_deg, f.pitch_deg, f.bank_deg, f.altitude_m, wind};
}

std::vector<run_folder::MismatchWindow> MismatchOf(const std::vector<MismatchWindow>& windows) {
  std::vector<run_folder::MismatchWindow> out;
  for (const auto& m : windows)
    out.push_back({m.channel, m.t_start_s, m.t_end_s, kPhaseNames[std::clamp(m.phase, 1, 4) - 1],
                   fmt::format("standardised residual {:.1f} RMS where the noise explains 1", m.rms_std)});
  return out;
}

// Where `value` sits against its parameter's bounds. The optimiser leaves a
// parameter whose bound is active on it, up to the round-off of its
// scaling: within a millionth of the parameter's typical size.
run_folder::Bound BoundOf(double value, const GlobalInfo& info) {
  const double tolerance = 1e-6 * info.scale;
  if (value <= info.lower + tolerance) return run_folder::Bound::kLower;
  if (value >= info.upper - tolerance) return run_folder::Bound::kUpper;
  return run_folder::Bound::kNone;
}

}  // namespace

std::string FormsFitted(const FitResult& fit) {
  auto is_free = [&](int g) { return std::find(fit.free.begin(), fit.free.end(), g) != fit.free.end(); };
  std::vector<std::string> said;
  if (is_free(model::kCatapultRise)) {
    const double tau_ms = 1e3 * fit.values[model::kCatapultRise];
    const double shape = fit.values[model::kCatapultRiseShape];
    // On its fit bound (kCatapultRiseFitLower_s) or a seat's 0.
    if (BoundOf(fit.values[model::kCatapultRise], InfoOf(model::kCatapultRise, 0)) == run_folder::Bound::kLower)
      said.push_back("the catapult's force rose as a step");
    else if (!is_free(model::kCatapultRiseShape) || shape <= 0.1)
      said.push_back(fmt::format("the catapult's force rose with a {:.1f} ms time constant", tau_ms));
    else if (shape >= 0.9)
      said.push_back(fmt::format(
          "the catapult's force rose S-shaped, as a linear ramp over {:.1f} ms would (third-order, {:.1f} ms)",
          2 * tau_ms, tau_ms));
    else
      said.push_back(fmt::format(
          "the catapult's force rose with a {:.1f} ms time constant, {:.0f} % of the way from first-order to "
          "S-shaped (a linear ramp over {:.1f} ms)",
          tau_ms, 100 * shape, 2 * tau_ms));
  }
  if (is_free(model::kCatapultExitPush)) {
    const double e = fit.values[model::kCatapultExitPush];
    const std::string it = said.empty() ? "the catapult" : "it";  // the rise named it first
    said.push_back(e <= 0.1   ? it + " stopped pushing at rail exit"
                   : e >= 0.9 ? it + " pushed on after rail exit until t_I"
                              : fmt::format("after rail exit {} pushed at {:.0f} % until t_I (a stroke that "
                                            "ends before t_I)",
                                            it, 100 * e));
  }
  {
    std::vector<std::string> moved;
    for (int g = model::kTIIKnot1Shift; g <= model::kTIIKnot4Shift; ++g) {
      const double shift = fit.values[g];
      if (!is_free(g) || !(std::abs(shift * fit.values[model::kTIIDuration]) >= 0.002)) continue;
      const int k = g - model::kTIIKnot1Shift + 1;
      moved.push_back(fmt::format("knot {} {:+.0f} ms", k, 1e3 * shift * fit.values[model::kTIIDuration]));
    }
    if (!moved.empty())
      said.push_back(fmt::format("T_II's profile kinked at other times than its table's ({})",
                                 fmt::join(moved, ", ")));
    const double smooth = fit.values[model::kTIISmooth];
    if (is_free(model::kTIISmooth) && smooth >= 0.9)
      said.push_back("T_II ran along the smooth curve through its knots (a cubic spline), not straight between");
    else if (is_free(model::kTIISmooth) && smooth > 0.1)
      said.push_back(fmt::format(
          "T_II ran {:.0f} % of the way from straight between its knots to the cubic spline through them",
          100 * smooth));
  }
  if (is_free(model::kChuteShape)) {
    const double s = fit.values[model::kChuteShape];
    if (s <= -0.5)
      said.push_back("the parachutes inflated along an earlier curve than the model's smoothstep");
    if (s >= 0.5) said.push_back("the parachutes inflated along a later curve than the model's smoothstep");
  }
  if (said.empty()) return "";
  std::string out = " Open forms as fitted: " + said[0];
  for (std::size_t i = 1; i < said.size(); ++i) out += "; " + said[i];
  return out + ".";
}

std::string VerdictAtBounds(const FitResult& fit, int n_films, const Uncertainty* u) {
  std::string out;
  for (std::size_t k = 0; k < fit.free.size(); ++k) {
    const int g = fit.free[k];
    const GlobalInfo info = InfoOf(g, 0, n_films);
    const run_folder::Bound b = BoundOf(fit.values[g], info);
    if (b == run_folder::Bound::kNone) continue;
    const bool lower = b == run_folder::Bound::kLower;
    // A step catapult and one that vents at rail exit are forms, not strain.
    if (lower && (g == model::kCatapultRise || g == model::kCatapultExitPush)) continue;
    // First-order and S-shaped, straight and a spline: their ranges are the forms'.
    if (g == model::kCatapultRiseShape || g == model::kTIISmooth) continue;
    const std::string unit = info.unit.empty() || info.unit == "-" ? "" : " " + info.unit;
    const double bound = lower ? info.lower : info.upper;
    // A parameter whose 95 % interval is wider than its whole range is one
    // the film does not place: the fit wandered to the bound, nothing
    // strained it there.
    const double sigma = u && k < static_cast<std::size_t>(u->cov.rows()) && !(k < u->cut.size() && u->cut[k])
                             ? std::sqrt(std::max(u->cov(k, k), 0.0))
                             : 0;
    if (4 * sigma > info.upper - info.lower)
      out += fmt::format(
          " {} ended at its {} bound {:g}{}, but this film does not place it within its range {:g} to {:g} "
          "(sigma {:.2g}).",
          info.name, lower ? "lower" : "upper", bound, unit, info.lower, info.upper, sigma);
    else
      out += fmt::format(" {} at its {} bound {:g}{}: the model is compensating for something.", info.name,
                         lower ? "lower" : "upper", bound, unit);
  }
  return out;
}

namespace {

// fit.parameters: the nominal fit's free parameters with their sigmas.
std::vector<run_folder::ParameterEstimate> FreeParametersOf(const RunContext& ctx) {
  const FitResult& nom = ctx.out.nominal;
  const Uncertainty& u = ctx.out.uncertainty;
  std::vector<run_folder::ParameterEstimate> params;
  for (std::size_t k = 0; k < nom.free.size(); ++k) {
    const int g = nom.free[k];
    const GlobalInfo info = ctx.Info(g);
    run_folder::ParameterEstimate p;
    p.name = info.name;
    p.unit = info.unit;
    p.value = nom.values[g];
    const double sigma = std::sqrt(std::max(u.cov(k, k), 0.0));
    p.sigma = sigma;
    p.sigma_raw = std::sqrt(std::max(u.cov_raw(k, k), 0.0));
    p.ci95_lo = p.value - 1.96 * sigma;
    p.ci95_hi = p.value + 1.96 * sigma;
    p.nominal = ctx.nominal_values[g];
    // A sigma over the whole range is no measurement, whichever direction carries it.
    p.determined = u.determined[k] != 0 && sigma <= info.upper - info.lower;
    p.at_bound = BoundOf(p.value, info);
    const int owner = FilmOf(g, ctx.n_films);
    if (ctx.n_films > 1 && owner >= 0) {  // which film's nuisance
      p.film = owner;
      p.film_case = ctx.CaseOf(owner);
    }
    params.push_back(std::move(p));
  }
  return params;
}

// fit.fixed: the model parameters held, with where their values come from.
std::vector<run_folder::FixedParameter> FixedParametersOf(const RunContext& ctx) {
  const FitResult& nom = ctx.out.nominal;
  std::vector<run_folder::FixedParameter> fixed;
  for (int g = 0; g < model::kNumParams; ++g) {
    if (std::find(nom.free.begin(), nom.free.end(), g) != nom.free.end()) continue;
    const GlobalInfo info = ctx.Info(g);
    // Effects are the diagnosis' business; one the seat definition declares
    // (or --fix sets) non-zero is part of the model fitted, and listed.
    if (info.name.rfind("eff_", 0) == 0 && nom.values[g] == 0.0) continue;
    fixed.push_back({info.name, nom.values[g], info.unit, ctx.req.seat.sources[g]});
  }
  return fixed;
}

// report.json's fit: the nominal fit, its noise, priors and uncertainty.
void FillFit(const RunContext& ctx, run_folder::RunReport& report) {
  const IdentifyOutcome& out = ctx.out;
  const Film& film = out.film;
  const FitResult& nom = out.nominal;
  report.converged = nom.converged;
  report.fit_message = nom.message;
  std::size_t n_used = 0;
  for (const Film& f : out.films) n_used += f.used.size();
  if (out.films.empty()) n_used = film.used.size();
  report.n_obs = static_cast<int>(3 * n_used);  // every film's
  report.rms = RmsValues(out.films.size() > 1 ? JointRms(out.films, nom) : PhysicalRms(film, nom.eval));
  report.noise_scale = RmsValues(nom.noise_scale);  // the first film's; per film in films[]
  // Measured with the noise (empty when the fit kept the stated noise or its lag is one sample).
  bool any_correlation = false;
  for (const std::vector<double>& lags : nom.noise_correlation) any_correlation = any_correlation || !lags.empty();
  if (any_correlation)
    for (int c = 0; c < 3; ++c) report.noise_correlation[kChannels[c]] = nom.noise_correlation[c];
  if (!nom.noise_profile.Empty()) {
    run_folder::RunReport::NoiseProfile along{nom.noise_profile.t_s, {}};
    for (int c = 0; c < 3; ++c)
      if (!nom.noise_profile.factor[c].empty()) along.factor[kChannels[c]] = nom.noise_profile.factor[c];
    report.noise_profile = along;
  }
  // The first film's stated slowly varying error, in the sigmas (0: none).
  report.systematic_error = run_folder::SystematicError{film.systematic_sd[0], film.systematic_sd[1],
                                                        film.systematic_sd[2], film.systematic_tau_s};
  report.iterations = nom.iterations;
  report.multistart_starts = nom.starts;
  report.multistart_agreed = nom.starts_agreed;
  report.parameters = FreeParametersOf(ctx);
  report.fixed = FixedParametersOf(ctx);
  // The Gaussian priors the fit carried (the --prior ones and the frame's own).
  report.priors.emplace();
  for (const PriorCheck& c : CheckPriors(out))
    report.priors->push_back({c.name, c.mean, c.sd, c.unit, c.value, c.sigma, c.conflict_sigma});
  run_folder::Correlation corr;
  for (int g : nom.free) corr.names.push_back(ctx.Info(g).name);
  const std::size_t n = corr.names.size();
  corr.matrix.assign(n, std::vector<double>(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) corr.matrix[i][j] = out.uncertainty.correlation(i, j);
  report.correlation = std::move(corr);
  for (const auto& d : out.uncertainty.undetermined) report.undetermined.push_back({d.names, d.words});
}

run_folder::EffectAdded EffectAddedOf(const RunContext& ctx, const AddedEffect& a) {
  run_folder::EffectAdded e;
  e.id = a.id;
  e.explanation = a.explanation;
  e.meaning = a.meaning;
  e.prior_evidence = a.prior_evidence;
  for (std::size_t k = 0; k < a.params.size(); ++k) {
    const GlobalInfo info = ctx.Info(a.params[k]);
    run_folder::ParameterEstimate p;
    p.name = info.name;
    p.value = a.values[k];
    p.sigma = a.sigmas[k];
    p.unit = info.unit;
    e.parameters.push_back(std::move(p));
  }
  e.rms_after = RmsValues(a.rms_after);
  e.delta_bic = a.delta_bic;
  e.likelihood_ratio = a.lr;
  return e;
}

run_folder::Candidate CandidateOf(const CandidateScore& c) {
  run_folder::Candidate out;
  out.id = c.id;
  out.physics = c.physics;
  out.score = c.score;
  out.p_value = c.p_value;
  out.distinguishable = c.distinguishable;
  out.own_signature = c.distinguishable_ratio;
  out.decision = DecisionName(c.decision);
  out.reason = c.reason;
  if (c.lr >= 0) out.likelihood_ratio = c.lr;  // refitted candidates only
  if (c.left_share >= 0) out.mismatch_left_share = c.left_share;
  if (c.smallest_named > 0) {
    const std::string& first = FindEffect(c.id)->params.front();
    const GlobalInfo info = InfoOf(GlobalFromName(first, 0), 0);  // a model or film parameter
    out.detectable = run_folder::Detectable{info.name, info.unit, c.sigma_alone, c.smallest_named};
  }
  return out;
}

run_folder::Fallback FallbackOf(const Fallback& f) {
  run_folder::Fallback out;
  const LoadComponent& first = f.components.front();
  out.description = f.description;
  out.axis = first.axis;
  out.unit = first.unit;
  out.size = first.value;
  out.t_start_s = f.t_start_s;
  out.t_end_s = f.t_end_s;
  out.t_centre_s = f.t_centre_s;
  for (const auto& c : f.components) out.components.push_back({c.axis, c.value, c.sigma, c.unit});
  out.mismatch_left_share = f.left_share;
  out.rms_after = RmsValues(f.rms_after);
  return out;
}

// report.json's diagnosis: mismatch, effects kept, every candidate, fallback, verdict.
void FillDiagnosis(const RunContext& ctx, run_folder::RunReport& report) {
  const Diagnosis& dg = ctx.out.diagnosis;
  report.has_diagnosis = true;
  report.mismatch = MismatchOf(dg.mismatch);
  if (ctx.n_films > 1)
    report.diagnosis_scope = fmt::format(
        "the first film ({}) of the {} fitted together: its mismatch, candidates and refits are "
        "those of the first film fitted alone from the joint solution; an effect kept there is "
        "refitted on every film together (the final fit). Each film's mismatch under the joint "
        "nominal fit is in films[].mismatch.",
        ctx.req.case_id, ctx.n_films);
  for (const auto& a : dg.added) report.effects_added.push_back(EffectAddedOf(ctx, a));
  for (const auto& c : dg.candidates) report.candidates.push_back(CandidateOf(c));
  if (dg.fallback.used) report.fallback = FallbackOf(dg.fallback);
  report.verdict = dg.verdict;
  report.diagnosis_run = ctx.out.diagnosed;
  if (ctx.out.diagnosed) report.outcome = OutcomeName(dg.outcome);
}

// Peak loads, DRI and the closest approach to the fin over the final run,
// phases I-III (under the parachute the pilot is not the seat's business).
run_folder::Loads LoadsOf(const model::DenseRun& run) {
  double peak_nz = 0, peak_nx = 0, dri = 0, fin_min = 1e9, fin_t = 0;
  for (std::size_t i = 0; i < run.sim.samples.size(); ++i) {
    const auto& s = run.sim.samples[i];
    if (s.phase == model::Phase::kDescent) continue;
    peak_nz = std::max(peak_nz, std::abs(s.nz_g));
    peak_nx = std::max(peak_nx, std::abs(s.nx_g));
    dri = std::max(dri, run.dri[i]);
    if (s.fin_distance_m < fin_min) {
      fin_min = s.fin_distance_m;
      fin_t = s.t_s;
    }
  }
  return {peak_nz, peak_nx, dri, fin_min, fin_t};
}

// films[k]: what film k is, how the fits match it, where its files are.
run_folder::FilmSummary FilmSummaryOf(const RunContext& ctx, int k) {
  const Film& f = ctx.out.films[k];
  const FitResult& nom = ctx.out.nominal;
  run_folder::FilmSummary s;
  s.index = k;
  s.case_id = f.case_id;
  s.flight = FlightSummaryOf(f.flight, ctx.DeclaredWindOf(k));
  s.n_obs = static_cast<int>(3 * f.used.size());
  s.rms = RmsValues(PhysicalRms(f, FilmSlice(nom, k).eval));
  s.rms_final = RmsValues(PhysicalRms(f, FilmSlice(ctx.out.diagnosis.final_fit, k).eval));
  s.noise_scale =
      RmsValues(k < static_cast<int>(nom.noise_scales.size()) ? nom.noise_scales[k] : nom.noise_scale);
  for (int g : nom.free)
    if (FilmOf(g, ctx.n_films) == k) s.nuisances.push_back(ctx.Info(g).name);
  // What the record's x, z, theta are, so what the model was compared with.
  run_folder::Observation obs;
  if (f.record.pose) {
    obs.kind = "rigid fit in the plane to seat targets";
    const auto& cam = f.record.pose->camera_W;
    obs.camera_m = std::vector<double>(cam.begin(), cam.end());
    for (const digitised::PoseTarget& t : f.record.pose->targets) obs.targets.push_back(t.name);
  } else {
    obs.kind = "C and pitch";
  }
  s.observation = std::move(obs);
  s.case_dir = k == 0 ? ctx.req.case_dir : ctx.req.also[k - 1].case_dir;
  s.digitised = k == 0 ? ctx.req.source : ctx.req.also[k - 1].source;
  if (k < static_cast<int>(ctx.out.film_mismatch.size())) s.mismatch = MismatchOf(ctx.out.film_mismatch[k]);
  if (k > 0) s.files = (std::filesystem::path("films") / std::to_string(k)).string();
  return s;
}

// The first film's files: both trajectories, the final events, every
// fit's residuals and the record itself.
void WriteFirstFilmFiles(const RunContext& ctx, const model::DenseRun& nom_run,
                         const model::DenseRun& fin_run, const std::filesystem::path& dir) {
  const Film& film = ctx.out.film;
  const Diagnosis& dg = ctx.out.diagnosis;
  const auto& events = ctx.out.events;
  run_folder::WriteTrajectoryCsv(nom_run, dir / "trajectory_nominal.csv");
  run_folder::WriteTrajectoryCsv(fin_run, dir / "trajectory_final.csv");
  run_folder::WriteEventsCsv(fin_run.sim, dir / "events.csv");
  std::vector<run_folder::ResidualRow> rows;
  AppendResiduals(rows, "nominal", film, ctx.out.nominal, events);
  for (const auto& a : dg.added) AppendResiduals(rows, "after_" + a.id, film, a.fit, events);
  if (dg.fallback.used) AppendResiduals(rows, "with_fallback_load", film, dg.fallback.fit, events);
  AppendResiduals(rows, "final", film, dg.final_fit, events);
  run_folder::WriteResidualsCsv(rows, dir / "residuals.csv");
  digitised::WriteDigitised(film.record, dir / "digitised.csv");
}

// A further film k's files, in films/<k>/: its residuals under the joint
// nominal and final fits, its record, its final trajectory and events.
void WriteFurtherFilmFiles(const RunContext& ctx, int k, const std::filesystem::path& dir) {
  const Film& f = ctx.out.films[k];
  const FitResult& fin = ctx.out.diagnosis.final_fit;
  const std::filesystem::path fdir = dir / "films" / std::to_string(k);
  std::filesystem::create_directories(fdir);
  const auto& events_k = ctx.out.film_events[k];
  std::vector<run_folder::ResidualRow> rows;
  AppendResiduals(rows, "nominal", f, FilmSlice(ctx.out.nominal, k), events_k);
  AppendResiduals(rows, "final", f, FilmSlice(fin, k), events_k);
  run_folder::WriteResidualsCsv(rows, fdir / "residuals.csv");
  digitised::WriteDigitised(f.record, fdir / "digitised.csv");
  const double t_end_k = std::max(f.record.samples.back().t_s + 0.05, 0.5);
  const model::DenseRun run_k =
      model::RunDense(ctx.req.seat, ModelParamsFor(f, fin.values), f.flight, {}, t_end_k);
  run_folder::WriteTrajectoryCsv(run_k, fdir / "trajectory_final.csv");
  run_folder::WriteEventsCsv(run_k.sim, fdir / "events.csv");
}

// fitted.json: the final fit's model parameters and their covariance, but
// for those with no sigma to draw from, listed apart as undetermined: a
// parameter on a direction the SVD cut, or with a sigma over its whole
// physical range (the record bounds it less than its bounds do). A weak
// but finite sigma stays in the covariance (film nuisances stay with the
// film).
model::FittedParams FittedOf(const RunContext& ctx) {
  const FitResult& fin = ctx.out.diagnosis.final_fit;
  const Uncertainty& u = ctx.out.final_uncertainty;
  model::FittedParams fitted;
  fitted.seat = ctx.req.seat.name;
  fitted.values = fin.values.model;
  for (int g : fin.free) fitted.free.push_back(ctx.Info(g).name);
  for (const auto& a : ctx.out.diagnosis.added) fitted.effects.push_back(a.id);
  auto model_param = [&](std::size_t k) { return fin.free[k] < model::kNumParams; };
  auto has_sigma = [&](std::size_t k) {
    const GlobalInfo info = ctx.Info(fin.free[k]);
    return !u.cut[k] && std::sqrt(std::max(u.cov(k, k), 0.0)) <= info.upper - info.lower;
  };
  auto in_covariance = [&](std::size_t k) { return model_param(k) && has_sigma(k); };
  for (std::size_t i = 0; i < fin.free.size(); ++i) {
    if (model_param(i) && !has_sigma(i)) fitted.undetermined.push_back(ctx.Info(fin.free[i]).name);
    if (!in_covariance(i)) continue;
    fitted.cov_names.push_back(ctx.Info(fin.free[i]).name);
    std::vector<double> row;
    for (std::size_t j = 0; j < fin.free.size(); ++j)
      if (in_covariance(j)) row.push_back(u.cov(i, j));
    fitted.covariance.push_back(row);
  }
  return fitted;
}

}  // namespace

void WriteRunFolder(const IdentifyRequest& req, const IdentifyOutcome& out,
                    const std::filesystem::path& dir) {
  ProgressLine("identify", "writing the run folder " + dir.string());
  const RunContext ctx(req, out);
  run_folder::RunReport report;
  report.case_id = req.case_id;
  report.seat = req.seat.name;
  report.flight = FlightSummaryOf(req.flight, req.declared_wind_mps);
  report.trace = req.trace;
  FillFit(ctx, report);
  FillDiagnosis(ctx, report);
  for (const auto& [n, t] : out.events) report.events.push_back({n, t});

  const double t_end = std::max(out.film.record.samples.back().t_s + 0.05, 0.5);
  const model::DenseRun nom_run = model::RunDense(req.seat, out.nominal.values.model, req.flight, {}, t_end);
  const model::DenseRun fin_run =
      model::RunDense(req.seat, out.diagnosis.final_fit.values.model, req.flight, {}, t_end);
  report.loads = LoadsOf(fin_run);
  WriteFirstFilmFiles(ctx, nom_run, fin_run, dir);
  for (int k = 0; k < static_cast<int>(out.films.size()); ++k) {
    report.films.push_back(FilmSummaryOf(ctx, k));
    if (k > 0) WriteFurtherFilmFiles(ctx, k, dir);
  }
  model::WriteFittedParams(FittedOf(ctx), dir / "fitted.json");
  // report.json last: its presence marks a complete run folder.
  run_folder::WriteRunReport(report, dir / "report.json");
}

}  // namespace ejectid::identify
