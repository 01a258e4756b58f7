#pragma once
// `ejectid identify` without the film: a digitised record and a case's
// flight in, the nominal fit, its uncertainty, the diagnosis and the run
// folder's files out (report.json, fitted.json, residuals.csv,
// trajectory_nominal.csv, trajectory_final.csv, events.csv, digitised.csv).

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "digitised/digitised_csv.h"
#include "identify/diagnose.h"
#include "model/flight.h"
#include "model/seat_definition.h"
#include "run_folder/run_folder.h"

namespace ejectid::identify {

// A further film fitted together with the first (`--also`): the same seat,
// its own flight condition, declared headwind and nuisances.
struct AlsoFilm {
  std::string case_id;
  std::string case_dir;  // for messages and report.json
  std::string source;    // where its record came from (a CSV, or "digitised from <film>")
  model::Flight flight;
  std::optional<double> declared_wind_mps;  // must be declared (an InputError otherwise)
  digitised::Record record;
};

// A parameter held at a value (`--fix NAME=VALUE`).
struct FixSpec {
  std::string name;
  double value = 0;
};

// What is known of a free parameter from elsewhere: a Gaussian prior.
struct PriorSpec {
  std::string name;
  double mean = 0, sd = 0;
};
// "NAME=MEAN+-SD" (`--prior`'s form); an InputError naming `where` otherwise.
// Whether NAME is a parameter and the numbers are in bounds, Identify checks.
PriorSpec ParsePriorSpec(const std::string& text, const std::string& where = "--prior");

struct IdentifyRequest {
  std::string case_id;
  std::string case_dir, source;  // optional, for report.json
  model::SeatDefinition seat;
  model::Flight flight;
  std::optional<double> declared_wind_mps;  // nullopt: unknown, freed
  digitised::Record record;
  std::vector<std::string> free;  // empty: the default set
  // With the default set: add chute_shape and chute_fill_m to it.
  bool free_chute_law = false;
  // With the default set: add every open form's terms (FormTerms) and every
  // seat value the seat file gives a tolerance (`sd`) for, each under its prior.
  bool free_forms = false;
  std::vector<FixSpec> fix;  // also removes from free
  // Each on a free parameter (an InputError otherwise); every fit, the
  // diagnosis' refits included, carries them.
  std::vector<PriorSpec> priors;
  bool diagnose = true;
  int multistart = 0;
  // More films fitted together with this one: the model parameters shared,
  // each film's nuisances its own (named "film_time_offset_s[k]", k = 1, 2, ... in
  // this order; the first film is k = 0). A plain film nuisance name in
  // `free`/`fix` stands for every film's.
  std::vector<AlsoFilm> also;
  // The records' slowly varying error (x m, z m, theta deg), counted in the
  // covariance with an exponential correlation over systematic_tau_s;
  // nullopt: ejectid's digitiser's (kEjectidDigitiserSystematicSd) for a
  // record it wrote, none for any other.
  std::optional<std::array<double, 3>> systematic_sd;
  double systematic_tau_s = kEjectidDigitiserSystematicTauS;
  // What the run was made from and by, for report.json; nullopt: not said.
  std::optional<run_folder::Trace> trace;
};

// The default free set of a nominal fit (12 parameters, 13 with the wind);
// with `chute_law` also the parachutes' fill shape and distance
// (chute_shape, chute_fill_m). Those two are not in it by default: on the
// own concealed-effects records they take up a 30 mm T_II offset's pitching
// (ConcealedEffects.ALargeNozzleOffsetIsNamedNotALocalisedLoad then names
// nothing), docs/accuracy/identify.md.
std::vector<std::string> DefaultFree(bool wind_unknown, bool chute_law = false, bool forms = false);
// The nuisance terms of the forms the paper leaves open (`--free-forms`): the
// parachutes' fill shape and distance, the catapult's rise and its push after
// rail exit, the pitching-moment table's offset and scale
// (docs/accuracy/identify.md).
std::vector<std::string> FormTerms();

// The parachutes' inflation law is not the paper's: when the fit frees its
// terms they carry Gaussian nuisance priors, applied when neither --prior
// nor the seat file's `sd` gives one: the parachutes' fill-curve shape (chute_shape,
// sd 1 covers the linear, smoothstep and square laws, docs/model.md) and
// their filling distance (chute_fill_m, an assumption in the seat file).
inline constexpr double kChuteShapePriorSd = 1.0;
inline constexpr double kChuteFillPriorSd_m = 5.0;
// The catapult's rise time constant where the seat file gives none (a step):
// a cartridge's pressure builds over milliseconds, 5 +- 5 ms covers a
// 10-25 ms build-up; the fit starts it there, since at a step its
// derivative is 0.
inline constexpr double kCatapultRisePriorMean_s = 0.005;
inline constexpr double kCatapultRisePriorSd_s = 0.005;
// The catapult's rise shape, 0 first-order to 1 S-shaped: the seat's
// value (0 where the seat file gives none) +- 1 leaves the film to choose.
inline constexpr double kCatapultRiseShapePriorSd = 1.0;
// The share of T_I after rail exit: 1 +- 0.5 spans venting at rail exit (0)
// to pushing until t_I (1).
inline constexpr double kCatapultExitPushPriorSd = 0.5;
// The pitching-moment table's offset and scale, freed with the open forms:
// a reference point of the moments 5 cm off the centre of mass moves C_m by
// ~0.04 C_A (d_es 1.24 m), as much as the table's own 0.05 amplitude.
inline constexpr double kCmOffsetFormsPriorSd = 0.05;
inline constexpr double kCmScaleFormsPriorSd = 0.5;
// (parameter, (mean, sd)) with the means from the seat definition; the C_m
// priors only with `forms`.
std::vector<Prior> NuisancePriors(const model::SeatDefinition& seat, bool forms = false);

struct IdentifyOutcome {
  Film film;                // the first film (what the diagnosis works on)
  std::vector<Film> films;  // every film of the fit, the first included
  FitResult nominal;        // joint over `films`: rows film after film
  // Several films: the diagnosis' start, a fit of the first film alone from
  // the joint solution (empty free set with one film).
  FitResult first_alone;
  std::vector<std::vector<MismatchWindow>> film_mismatch;  // per film, of the joint nominal fit
  Uncertainty uncertainty;                                 // of the nominal fit
  Uncertainty final_uncertainty;
  Diagnosis diagnosis;  // final_fit: joint over `films`
  bool diagnosed = false;
  model::EventTimes events;                    // of the final fit, first film
  std::vector<model::EventTimes> film_events;  // per film
};

// Throws InputError naming the option for an unknown --free/--fix/--prior name (or a
// prior on a parameter not free, its mean outside the bounds, its sd not > 0), or
// the digitised file when no sample falls in the modelled span.
//
// Several films: one joint nominal fit; the diagnosis then runs on the first
// film alone (its fit from the joint solution, candidates, refits), and the
// effects it keeps are refitted on every film together, which is the final
// fit. The other films' mismatch under the joint fits is reported per film.
IdentifyOutcome Identify(const IdentifyRequest& request);

// The verdict's sentences on the free parameters a fit left at a bound of
// their range (report.json's fit.parameters[].at_bound), one each, e.g.
// " C_D at its upper bound 10: the model is compensating for something.";
// empty when none is. A parameter pinned at its bound is the optimiser
// using it for a misfit its physics does not stand for, except where the
// bound is itself a form the term spans (the catapult's step, its venting at
// rail exit): FormsFitted says those. With `u` (the fit's uncertainty), a
// parameter whose 95 % interval is wider than its range is said as one the
// film does not place, not as strain.
std::string VerdictAtBounds(const FitResult& fit, int n_films, const Uncertainty* u = nullptr);

// The verdict's sentence on the open forms a fit freed (--free-forms,
// --free-chute-law), as the physics each value stands for, e.g. " Open forms
// as fitted: the catapult's force rose as a step; it stopped pushing at rail
// exit."; empty when none is free.
std::string FormsFitted(const FitResult& fit);

// A prior set against what the film says of its parameter: the fitted value
// and sigma (with the prior), and how far the film alone puts it from the
// prior's mean in their combined sigma (the film's own value and sigma
// recovered from the posterior's, a Gaussian approximation). A large
// `conflict_sigma` says that something the film sees acts against the
// prior: a catapult weaker on the film than on its bench test is a force on
// the rails the model lacks (rail friction) as much as a weak catapult.
struct PriorCheck {
  std::string name, unit;
  double mean = 0, sd = 0, value = 0, sigma = 0, conflict_sigma = 0;
};
std::vector<PriorCheck> CheckPriors(const IdentifyOutcome& outcome);

// Writes the run folder (atomically, file by file). The first film's files
// at the top; each further film k's residuals.csv, digitised.csv,
// events.csv and trajectory_final.csv in films/<k>/.
void WriteRunFolder(const IdentifyRequest& request, const IdentifyOutcome& outcome,
                    const std::filesystem::path& dir);

}  // namespace ejectid::identify
