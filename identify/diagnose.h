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

#include <array>
#include <string>
#include <vector>

#include "identify/covariance.h"
#include "identify/fit.h"
#include "model/simulator.h"
#include "nlohmann/json_fwd.hpp"

namespace ejectid::identify {

// The diagnosis' thresholds, one a line (docs/diagnosis.md gives the
// evidence for each); the defaults are the rules as documented.
struct DiagnosisOptions {
  // Locating the mismatch.
  int window_samples = 25;          // samples per mismatch window
  int long_mismatch_samples = 100;  // a window longer than this (samples) is not a null film's
  double remaining_rms = 2.0;  // a long window at this standardised RMS or more is a mismatch that remains
  int holdout_block_samples = 20;  // the held-out spans: blocks of this many samples ...
  int holdout_every = 5;           // ... one block in this many
  // Scoring and gating the candidates.
  double max_p = 1e-3;             // p-value a candidate's score must be below to be refitted
  double beyond_doubt_p = 1e-6;    // p-value of a score beyond doubt (~5 sigma): refitted without a window
  double own_signature = 0.1;      // own signature |S~|/|S| above which a candidate is distinguishable
  double min_own = 1e-3;           // own signature below which a candidate is indistinguishable ...
  double prior_own_share = 0.1;    // ... unless this share of its own lies in the priors' rows
  double prior_conflict_sd = 3.0;  // a fit this many sd from a prior from elsewhere contradicts it
  double prior_agreed_sd = 2.0;    // a prior-driven effect must bring the fit within this many sd of it
  int max_effects = 3;             // rounds of the diagnosis, each adding at most one effect
  int max_refits_per_round = 3;    // candidates refitted per round, best score first
  // Candidates seen at second order only (a turn out of the plane), scored
  // one scale away and so not on the first-order scores' footing: refitted
  // per round beside those, best score first.
  int max_second_order_refits = 2;
  // Refitting a candidate.
  int refit_iterations = 80;         // a refit's iterations before it is carried on (kCarryOnIterations)
  double start_band = 30;            // further refit starts at +- this many parameter scales (InfoOf)
  double enough_of_expected = 0.25;  // share of the score a refit must gain as LR to skip the further starts
  double rival_score = 0.5;      // a later candidate scoring this share of the round's first gets them too
  double explained_share = 0.9;  // share of the misfit beyond the noise a refit "explaining" it takes
  // Assessing a refit.
  double min_misfit_share = 0.25;      // share of the misfit beyond the noise an effect or load must take
  double min_sigma = 2.0;              // |value| / sigma an effect's parameters must reach (else held at 0)
  double named_left_share = 0.5;       // share of the mismatch an effect may leave
  double confounded_left_share = 0.1;  // share a mostly confounded effect or the fallback's load may leave
  double prior_heldout_slack =
      0.5;                // held-out cost a prior-driven effect may lose (one parameter's chance gain)
  double near_tie = 0.8;  // share of the kept effect's LR that names a rejected one as a near tie
  // What the film can show: an effect's smallest size named is the one its
  // score test flags with this probability (at the p its gate asks).
  double detect_power = 0.9;
  // The fallback's localised load.
  double pulse_step_s = 0.02;          // spacing of the pulses, s (each two steps wide)
  int max_pulses = 30;                 // pulses in the longest load described
  double seen_after_s = 0.1;           // a pulse ends at least this long before the record does, s
  double pulse_prior_force_Ns = 60;    // prior sd of a pulse's force amplitudes, N s
  double pulse_prior_moment_Nms = 30;  // prior sd of a pulse's moment amplitude, N m s
  int fallback_iterations = 200;       // iterations of the load's fit

  // True when every threshold is in its range (shares in (0, 1], counts > 0, ...).
  bool Check() const;
};

struct MismatchWindow {
  std::string channel;  // x_m, z_m, theta_deg
  double t_start_s, t_end_s;
  int phase;
  double rms_std;  // RMS of the standardised residual in the window
};

// How much a set of mismatch windows says beyond the noise: each window's
// length (s) times its standardised mean square in excess of 1, summed.
double MismatchSeverity(const std::vector<MismatchWindow>& windows);

// What became of a candidate effect (report.json's candidates[].decision).
enum class Decision { kCandidate, kNotTried, kIndistinguishable, kNotSignificant, kRejected, kAdded };
// "candidate", "not tried", "indistinguishable", "not significant", "rejected", "added".
const char* DecisionName(Decision d);
void to_json(nlohmann::json& j, Decision d);  // as its name

// Which test a refitted candidate failed (kNone: it passed them all or was not refitted).
enum class Rejection {
  kNone,
  kSimulationFailed,        // the refit's simulation failed
  kLikelihoodRatio,         // its likelihood ratio is below the critical value
  kBic,                     // BIC does not improve
  kMisfitShare,             // it takes too small a share of the misfit beyond the noise
  kSigma,                   // a parameter is within min_sigma of zero
  kNamedLeftShare,          // it does not take away half of the mismatch
  kPriorNotResolved,        // prior-driven, and the fit is still far from that prior
  kPriorLongMismatch,       // prior-driven, and a long mismatch appears with it
  kConfoundedLeftShare,     // mostly confounded, and it leaves too much of the mismatch
  kConfoundedLongMismatch,  // mostly confounded, and a long mismatch remains with it
  kHeldOut,                 // it does not predict the held-out spans better
  kOutranked,               // another candidate of its round explains more
};

struct CandidateScore {
  std::string id, physics;
  double score = 0, p_value = 1;
  // The score as if the residuals were white (before the coloured-residual
  // correction): what the refit's raw cost decrease is set against.
  double white_score = 0;
  double distinguishable_ratio = 0;  // |S~| / |S|
  bool distinguishable = false;
  // No first-order signature where it is zero (a roll, out of the plane of
  // C and pitch): scored one parameter scale away, and its refit, which
  // from zero sits on a saddle, is given the further starts.
  bool second_order = false;
  // What this film can show of the effect's first parameter alone (the
  // others held at zero), linearised at the first round's fit: its sigma
  // with the free parameters' signature taken out (coloured-residual
  // corrected), and the smallest |value - nominal| its score test flags
  // with probability detect_power at the p its first-round gate asks with
  // no mismatch to explain (max_p with a signature of its own,
  // beyond_doubt_p without). Both 0 when its first-order signature
  // vanishes or the film cannot tell it from the free parameters
  // (kIndistinguishable).
  double sigma_alone = 0;
  double smallest_named = 0;
  Decision decision = Decision::kCandidate;
  Rejection rejection = Rejection::kNone;  // when decision is kRejected after a refit
  std::string reason;                      // the decision in words
  double lr = -1;        // the refit's likelihood ratio (coloured-residual corrected); -1: not refitted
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
  std::string axis;             // "force along x_es", "force along z_es", "pitch moment about y_es"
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
// (none longer than DiagnosisOptions::long_mismatch_samples) that nothing
// explains, as a null film does. kEffects: effects added. kFallback: no
// effect, but a localised load explains the mismatch. kUnexplained: a
// mismatch beyond short windows remains and neither explains it: the model
// does not fit this film.
enum class Outcome { kAdequate, kEffects, kFallback, kUnexplained };
const char* OutcomeName(Outcome o);  // "adequate", "effects", "fallback", "unexplained"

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

// Windows of the residuals that the noise does not explain: a window
// (window_samples long, every fifth of it) whose whitened mean or mean
// square is beyond 5 or 6 sd of what the fit's noise gives, with that
// noise's correlation from frame to frame (fit.noise_correlation).
std::vector<MismatchWindow> LocateMismatch(const Film& film, const FitResult& fit,
                                           const model::EventTimes& events,
                                           const DiagnosisOptions& options = {});

// Sentences the verdict appends. VerdictNearTies: for each kept effect, the
// candidates refitted in its round and rejected whose likelihood ratio came
// within `near_tie` of its own ("The film barely tells A from B (...)") or
// beyond it ("B fits the film better than A (...) but is not kept: <why>").
// VerdictNotTestable: for an "adequate" verdict, the candidates whose
// signature is the free parameters' (had one acted, the fit took it).
// Empty when there is nothing to say.
std::string VerdictNearTies(const Diagnosis& d, double near_tie = DiagnosisOptions().near_tie);
std::string VerdictNotTestable(const Diagnosis& d);
// For an "adequate" verdict: each first-round candidate the film could
// name, with the smallest size it would (CandidateScore::smallest_named):
// what the film leaves room for. Empty when there is none.
std::string VerdictSmallestNamed(const Diagnosis& d, int n_loads, double power);
// A size of a parameter in the unit a test engineer reads: mm below 0.1 m,
// ms below 0.1 s, a relative change or frame-rate factor in %.
std::string SizeWords(const std::string& name, const std::string& unit, double size);
// The two-sided normal quantile z with P(|Z| > z) = p.
double TwoSidedZ(double p);
// The score statistic r' S (S'S)^-1 S' r of a candidate's signature columns
// `S` on residuals `res` (both already orthogonal to the free parameters'
// signature, as ScoreTest makes them), with the columns `given` taken out of
// both: what the candidate adds beside candidates already planned (the
// score of the two together is the given's plus this). 0 when `given` spans S.
double ScoreGiven(const Eigen::MatrixXd& S, const Eigen::VectorXd& res, const Eigen::MatrixXd& given);

// Refit starts for an effect's parameters `dirs` (global indices) from the
// values `at`: `at` itself, then each parameter alone moved by
// +-`start_band` of its scales (InfoOf), clipped to its bounds, duplicates
// dropped. The effects' nominal value can sit where the cost has a kink or
// a shallow local minimum (a parachute delay of exactly 0), from which a
// refit started there does not move (tests/diagnosis/refit_starts_test.cc).
std::vector<std::vector<double>> EffectStarts(const Values& at, const std::vector<int>& dirs, int n_loads,
                                              double start_band = DiagnosisOptions().start_band);

// One candidate's refit (RefitWithEffect).
struct EffectRefit {
  Values at;                // where the refit starts: the fit without the effect
  std::vector<int> free;    // the parameters fitted, `dirs` among them
  std::vector<int> dirs;    // the effect's parameters (global indices)
  FitOptions options;       // of each fit
  Eigen::VectorXd weights;  // per residual, for the weighted cost the starts are ranked by
  // The candidate's score as if the residuals were white: with it > 0 the
  // further starts are tried only when the refit from `at` gained less than
  // `enough_of_expected` of it as a likelihood ratio over `cost_at` (the
  // weighted cost at `at`); <= 0: every start.
  double expected_white_lr = 0;
  double cost_at = 0;
  // The nominal fit's own start (the seat definition's values): when the
  // best refit still costs more than `enough_cost`, or still sits
  // `prior_conflict_sd` or more from a prior (open forms bent to take up an
  // effect stay bent in a refit from the fitted values), one more from it (the
  // model's free parameters back at their definition values, the effects
  // added before, the localised loads and the effect's own as in `at`). A
  // large effect bends the nominal fit into a valley a refit from the fitted
  // values cannot leave (ConcealedEffects.ALargeNozzleOffsetIsNamedNotALocalisedLoad).
  // nullptr: no such start.
  const Values* definition = nullptr;
  double enough_cost = 0;
  double prior_conflict_sd = DiagnosisOptions().prior_conflict_sd;
  double start_band = DiagnosisOptions().start_band;                  // EffectStarts'
  double enough_of_expected = DiagnosisOptions().enough_of_expected;  // see expected_white_lr
  int threads = 1;  // starts fitted at once (those found not needed are cancelled)
};
// The refit from the EffectStarts starts (and the definition's), each
// carried on when it runs out of iterations; the best by the fit's own
// objective (the weighted cost and the priors').
// The result is the same whatever `threads`.
FitResult RefitWithEffect(Film& film, const EffectRefit& refit);

// `nominal`: a fit of `film` alone (one block of film nuisances).
// `definition`: that fit's start (the seat definition's values), for the
// refits of a candidate that the refit from the fitted values leaves
// unexplained (EffectRefit::definition); nullptr: none.
Diagnosis Diagnose(Film& film, const FitResult& nominal, const FitOptions& options,
                   const model::EventTimes& events, const Values* definition = nullptr,
                   const DiagnosisOptions& diagnosis = {});

}  // namespace ejectid::identify
