#pragma once
// Where the fitted nominal model and the film disagree, which left-out
// physics explains it, and the refit with it: locate (windowed chi-square
// of standardised residuals against the noise, with the residuals'
// autocorrelation), rank the library's effects by a score (Lagrange
// multiplier) test on the autodiff sensitivities after projecting out what
// the free parameters explain, refit the best, keep it only when it passes a
// likelihood-ratio test corrected for coloured residuals, improves BIC, is
// > 2 sigma from zero and predicts held-out data better; repeat; fall back
// to a short force and moment, placed where a scan of score tests over time
// finds it explains most, when no candidate explains it.

#include <string>
#include <vector>

#include "identify/covariance.h"
#include "identify/fit.h"

namespace ejectid::identify {

struct MismatchWindow {
  std::string channel;  // x_m, z_m, theta_deg
  double t_start_s, t_end_s;
  int phase;
  double rms_std;  // RMS of the standardised residual in the window
};

// How much a set of mismatch windows says beyond the noise: each window's
// length (s) times its standardised mean square in excess of 1, summed.
double MismatchSeverity(const std::vector<MismatchWindow>& windows);

struct CandidateScore {
  std::string id, physics;
  double score = 0, p_value = 1;
  // The score as if the residuals were white (before the coloured-residual
  // correction): what the refit's raw cost decrease is set against.
  double white_score = 0;
  double distinguishable_ratio = 0;  // |S~| / |S|
  bool distinguishable = false;
  std::string decision;  // added, rejected, not significant, indistinguishable
  std::string reason;
  double lr = -1;  // the refit's likelihood ratio (coloured-residual corrected); -1: not refitted
  int refit_round = -1;  // the round of that refit
  // The share of the mismatch before the refit that it left (MismatchSeverity);
  // -1: not measured.
  double left_share = -1;
};

struct AddedEffect {
  std::string id, explanation;
  std::string meaning;  // what it means for the seat (EffectMeaning)
  // When its evidence is a prior from elsewhere the film contradicted, not
  // the residuals: that prior and how far the fit sat from it before and after.
  std::string prior_evidence;
  std::vector<int> params;  // global indices
  std::vector<double> values, sigmas;
  std::array<double, 3> rms_after{};  // x m, z m, theta deg
  double delta_bic = 0, lr = 0;
  int round = 0;  // the diagnosis round that added it
  FitResult fit;  // the refit with it
};

// One component of the fallback's load, summed over its pulses.
struct LoadComponent {
  std::string axis;  // "force along x_es", "force along z_es", "pitch moment about y_es"
  double value = 0, sigma = 0;  // N s or N m s (nose up +)
  std::string unit;
};

struct Fallback {
  bool used = false;
  std::string description;
  double t_start_s = 0, t_end_s = 0;
  double t_centre_s = 0;  // the load's centre, weighted by its size
  // Those >= 2 sigma from zero, most significant first (at least one when
  // used; report.json's axis, size and unit are the first's).
  std::vector<LoadComponent> components;
  double left_share = 1;  // the share of the mismatch its fit leaves
  std::array<double, 3> rms_after{};
  FitResult fit;  // the fit with the load (residuals.csv's with_fallback_load), when used
  // Tried and not kept: why, in words ("a load at 0.80-1.00 s leaves 61 % of
  // the mismatch"); empty when used or not tried.
  std::string rejected_because;
};

// What the diagnosis concluded (report.json's diagnosis.outcome).
// kAdequate: the nominal fit leaves no mismatch, or only short windows
// (none longer than kLongMismatchSamples) that nothing explains, as a null
// film does. kEffects: effects added. kFallback: no effect, but a localised
// load explains the mismatch. kUnexplained: a mismatch beyond short windows
// remains and neither explains it: the model does not fit this film.
enum class Outcome { kAdequate, kEffects, kFallback, kUnexplained };
const char* OutcomeName(Outcome o);  // "adequate", "effects", "fallback", "unexplained"

// A mismatch window longer than this many samples is not a null film's
// (film suite, 500 fps: the six null films' longest was 74 samples, 0.148 s;
// the 497 fps camera's 181; the late parachutes' with two dropped frames
// missed by the digitiser, 755).
inline constexpr int kLongMismatchSamples = 100;

struct Diagnosis {
  std::vector<MismatchWindow> mismatch;
  std::vector<CandidateScore> candidates;  // from the first round
  std::vector<AddedEffect> added;
  Fallback fallback;
  FitResult final_fit;
  Outcome outcome = Outcome::kAdequate;
  std::string verdict;
};

// Physical RMS of the residuals (x m, z m, theta deg) of a fit.
std::array<double, 3> PhysicalRms(const Film& film, const Evaluation& e);

// Windows of the residuals that the noise does not explain.
std::vector<MismatchWindow> LocateMismatch(const Film& film, const FitResult& fit,
                                           const std::vector<std::pair<std::string, double>>& events);

// Sentences the verdict appends. VerdictNearTies: for each kept effect, the
// candidates refitted in its round and rejected whose likelihood ratio came
// within 80 % of its own ("The film barely tells A from B (...)") or beyond
// it ("B fits the film better than A (...) but is not kept: <why>").
// VerdictNotTestable: for an "adequate" verdict, the candidates whose
// signature is the free parameters' (had one acted, the fit took it).
// Empty when there is nothing to say.
std::string VerdictNearTies(const Diagnosis& d);
std::string VerdictNotTestable(const Diagnosis& d);

// Refit starts for an effect's parameters `dirs` (global indices) from the
// values `at`: `at` itself, then each parameter alone moved by +-30 of its
// scales (InfoOf), clipped to its bounds, duplicates dropped. The
// effects' nominal value can sit where the cost has a kink or a shallow local
// minimum (a parachute delay of exactly 0: docs/accuracy/diagnosis.md), from
// which a refit started there does not move.
std::vector<std::vector<double>> EffectStarts(const Values& at, const std::vector<int>& dirs,
                                              int n_loads);
// The refit with `free` (which includes `dirs`) from the EffectStarts
// starts with `options`; the best by the weighted cost (`weights`). With
// expected_lr > 0 (the candidate's score) the further starts are tried only
// when the refit from `at` gained less than a quarter of it over `cost_at`
// (the weighted cost at `at`); expected_lr <= 0: every start.
// With `definition` (the nominal fit's own start: the seat definition's
// values), when the best of those refits still costs more than
// `enough_cost`, one more from it: the model's free parameters (not the
// effects added before, nor the localised loads) back at their definition
// values, the effect's as in `at`. A large effect bends the nominal
// fit into a valley a refit from the fitted values cannot leave (a 30 mm
// nozzle offset refitted from them left 49 % of the mismatch; from the
// definition it is named at 30.1 +- 0.4 mm, pitch 9.31 -> 0.12 deg).
FitResult RefitWithEffect(Film& film, const Values& at, const std::vector<int>& free,
                          const std::vector<int>& dirs, const FitOptions& options,
                          const Eigen::VectorXd& weights, double expected_lr = 0, double cost_at = 0,
                          const Values* definition = nullptr, double enough_cost = 0);

// `nominal`: a fit of `film` alone (one block of film nuisances).
// `definition`: that fit's start (the seat definition's values), for the
// refits of a candidate that the refit from the fitted values leaves
// unexplained (RefitWithEffect); nullptr: none.
Diagnosis Diagnose(Film& film, const FitResult& nominal, const FitOptions& options,
                   const std::vector<std::pair<std::string, double>>& events,
                   const Values* definition = nullptr);

}  // namespace ejectid::identify
