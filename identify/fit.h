#pragma once
// Output-error maximum likelihood: the simulated x, z and pitch of point C
// against a digitised film (or several fitted together), whitened by each
// sample's sigma (times a per-channel noise scale re-estimated from the
// residuals), with a Huber loss per sample against wild samples. Jacobians by autodiff through the
// templated simulator (one Jet pass per 8 free directions, the passes side by
// side on the cores; identify/jet.h), shared by all
// residual blocks through a ceres::EvaluationCallback.

#include <array>
#include <atomic>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "digitised/digitised_csv.h"
#include "model/dynamics.h"
#include "model/seat_definition.h"

namespace ejectid::identify {

// A film's own nuisances: t_model = time_scale * t_film + time_offset;
// measured x = simulated x + x offset + frame tilt * simulated z; measured
// z = simulated z * (1 + z scale) + z offset; measured pitch = simulated +
// bias. Tilt and z scale are the survey's calibration errors (the film's
// vertical not quite the true one, its metres not quite metres): over a
// 30 m climb they leave errors of C that grow with height and that the
// thrust would otherwise follow. Not in the default free set (on rendered
// films freeing them did not make the sigmas honest: docs/accuracy/bands.md);
// when freed they carry the Gaussian priors below, which every fit applies.
enum FilmParam : int {
  kFilmTimeOffset,
  kFilmTimeScale,
  kFilmXOffset,
  kFilmZOffset,
  kFilmThetaBias,
  kFilmFrameTilt,
  kFilmZScale,
  kNumFilmParams
};

// Prior sd of the frame's tilt (rad) and of its z scale: 1e-4 is 3 mm over a
// 30 m climb, a survey to a few mm. The digitiser's own calibration is
// better on the renderer's range (tilt-like errors of ~2e-5 on
// `ejectid render --seed 1`); the prior stands for a range survey the tool
// has not seen.
inline constexpr double kFrameTiltPriorSd = 1e-4;
inline constexpr double kZScalePriorSd = 1e-4;

// Global parameter index: [0, kNumParams) model parameters (shared by every
// film), then one block of kNumFilmParams nuisances per film (film 0 first),
// then 3 amplitudes (force x_es, force z_es, moment y_es) per localised load
// of the fallback. With one film this is the single-film layout, and film
// 0's block sits at the same indices whatever the number of films.
// Nuisance names: "film_time_offset_s" with one film, "film_time_offset_s[k]"
// (k = the film's index) with several.
int FilmIndex(FilmParam p, int film = 0);
int NumGlobal(int n_loads, int n_films = 1);
// The film whose nuisance `global` is; -1 for a model parameter or a load.
int FilmOf(int global, int n_films);

struct GlobalInfo {
  std::string name, unit;
  double lower, upper;
  double scale;  // typical size: the optimiser works in (p - p0) / scale
};
GlobalInfo InfoOf(int global, int n_loads, int n_films = 1);
// -1 when unknown.
int GlobalFromName(const std::string& name, int n_loads, int n_films = 1);

// A localised load of the fallback (a raised-cosine pulse, amplitudes free).
struct LocalLoad {
  double t_start_s, duration_s;
};

using FilmNuisances = std::array<double, kNumFilmParams>;
inline constexpr FilmNuisances kNominalFilm{0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0};

struct Values {
  model::ParamVector<double> model{};
  FilmNuisances film = kNominalFilm;       // film 0
  std::vector<FilmNuisances> other_films;  // films 1, 2, ... of a joint fit
  std::vector<double> loads;               // 3 per LocalLoad
  int n_films() const { return 1 + static_cast<int>(other_films.size()); }
  const FilmNuisances& film_at(int k) const { return k == 0 ? film : other_films[k - 1]; }
  FilmNuisances& film_at(int k) { return k == 0 ? film : other_films[k - 1]; }
  double& operator[](int global);
  double operator[](int global) const;
};

// A film's noise from frame to frame, per channel (x, z, theta): its
// correlation at lags 1, 2, ... samples, up to (not including) the lag
// kNoiseLag_s at which the noise scale is measured; empty: white.
using NoiseCorrelation = std::array<std::vector<double>, 3>;

// The lag at which the fit measures a film's noise: the digitiser's error
// on film is correlated over a few frames (ejectid's own on the oracle's
// films: its variogram levels off by 10 ms, where differences of
// neighbouring frames see 0.5-0.8 of its variance; docs/accuracy/identify.md),
// while a smooth misfit changes little over 10 ms.
inline constexpr double kNoiseLag_s = 0.01;

// How a film's noise runs along it beyond what its stated sigmas say: a
// factor on each channel's sigmas (beside the film-wide noise_scale), linear
// in time between the centres of the blocks it was measured in and constant
// beyond the first and last; a channel with no factors: 1 all along.
struct NoiseProfile {
  std::vector<double> t_s;                    // the blocks' centres
  std::array<std::vector<double>, 3> factor;  // x, z, theta: empty or one per t_s
  double At(int channel, double t) const;
  bool Empty() const { return factor[0].empty() && factor[1].empty() && factor[2].empty(); }
};

// The blocks of consecutive used samples in which the fit measures a
// channel's noise along the film: each spans at least kNoiseBlock_s and
// kNoiseBlockMinSamples plus two lags. A film of fewer than three is not
// measured along.
inline constexpr double kNoiseBlock_s = 0.2;
inline constexpr int kNoiseBlockMinSamples = 40;

// A channel's noise along a film (EstimateNoiseShape): per block its scale
// against the film's, from the second differences of the whitened residuals
// `lag` samples apart (robust, and blind to a misfit that is linear over two
// lags, as a missed impulse's is), and whether the blocks differ by more
// than their sampling spread allows beyond doubt (their log scales'
// chi-square at kNoiseShapeP): only then does the fit take `factor`. The
// spread counts the noise's correlation (`correlation`, as EstimateNoise
// gives it). Beyond doubt, not at 0.001: a profile taken where the sigmas
// were nearly right only reweights the form error the fit cannot follow.
inline constexpr double kNoiseShapeP = 1e-6;
struct NoiseShape {
  std::vector<double> t_s, factor;  // per block: its mean time, its scale over the film's
  double statistic = 0, critical = 0;
  bool varies = false;
};
NoiseShape EstimateNoiseShape(const std::vector<double>& t_s, const std::vector<double>& v, int lag,
                              const std::vector<double>& correlation);

// One film and what the model needs to simulate it.
struct Film {
  std::string case_id;
  int index = 0;  // its block of nuisances in the global index (0: the first film)
  const model::SeatDefinition* seat = nullptr;
  model::Flight flight;
  // The film's own declared headwind, used in place of the model's wind_mps
  // (which is the first film's); nullopt: the model's wind_mps.
  std::optional<double> wind_mps;
  digitised::Record record;
  std::vector<int> used;                             // indices of record.samples entering the fit
  std::array<double, 3> noise_scale{1.0, 1.0, 1.0};  // x, z, theta
  NoiseCorrelation noise_correlation;                // as the fit re-estimated it with noise_scale
  NoiseProfile noise_profile;                        // along the film, where the stated sigmas are off
  std::vector<LocalLoad> loads;                      // only in a single-film fit
  std::vector<char> holdout;                         // per used sample: 1 = left out of the fit
  // A slowly varying error of the record (x m, z m, theta deg; exponential
  // correlation over systematic_tau_s) that the fit's residuals cannot show,
  // because the model follows it: counted in the covariance only
  // (ComputeUncertainty's CorrelatedError). Zero: none stated.
  std::array<double, 3> systematic_sd{0.0, 0.0, 0.0};
  double systematic_tau_s = 0.1;
};

// The fit's lower bound of catapult_rise_s (the seat's may be 0, a step): the
// integrator resolves a rise this short (steps of tau / 2 from the stops'
// release), which ends within 2 mm of the step's run by 0.9 s
// (Simulator.AShortCatapultRiseTendsToTheStep). At 0 the rise has no
// derivative, and a fit that reached 0 stopped there on its parameter
// tolerance with the rest unfitted (OracleFilm.AStepCatapultIsFittedToTheFilmsNoise).
inline constexpr double kCatapultRiseFitLower_s = 1e-5;

// What `ejectid digitise` leaves of a slowly varying error of C on rendered
// film (its 0.1 s window means: 0.36-0.43 mm in x, 0.26-0.29 mm in z, and
// ~0.02 deg of pitch; docs/accuracy/digitise.md), rounded up: the default
// for a record it wrote.
inline constexpr std::array<double, 3> kEjectidDigitiserSystematicSd{5e-4, 5e-4, 0.02};
inline constexpr double kEjectidDigitiserSystematicTauS = 0.1;
// A series' noise as EstimateNoise measures it: its scale (the square
// root of its variogram at `lag` samples, robust) and its correlation at
// the lags below that, each 1 - variogram(h) / variogram(lag) clamped to
// [0, 1]; scale 0 when the series is too short to tell (8 + lag samples).
struct NoiseEstimate {
  double scale = 0;
  std::vector<double> correlation;  // lags 1 ... lag - 1
};
NoiseEstimate EstimateNoise(const std::vector<double>& v, int lag);

// True when the record's comments say ejectid digitised it.
bool DigitisedByEjectid(const digitised::Record& record);

// The model parameters the film is simulated with (its own wind, if any).
model::ParamVector<double> ModelParamsFor(const Film& film, const Values& values);

// Chooses the samples a fit uses: those before seat-man separation (the
// model's phase IV has no seat), suspect ones included with 3x sigma.
void SelectSamples(Film* film, const Values& nominal);

// Whitened residuals (3 per used sample: x, z, theta) and, when `dirs` is
// not empty, their Jacobian with respect to those global parameters (in
// physical units, one column per direction). A simulation that fails gives
// large residuals and a zero Jacobian, so the optimiser backs off. Several
// films: their rows one film after another (film_rows[k] is where film k's
// begin, film_rows.back() the total), each film simulated at its own flight
// condition; a film's rows depend on the model parameters and its own
// nuisances only (Jet passes are spent on those alone).
struct Evaluation {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  std::vector<double> simulated;  // 3 per used sample, physical units
  std::vector<int> film_rows;     // n_films + 1 row offsets
  bool sim_ok = true;
  std::string sim_message;
};
Evaluation Evaluate(const Film& film, const Values& values, const std::vector<int>& dirs);
Evaluation Evaluate(const std::vector<Film>& films, const Values& values, const std::vector<int>& dirs);

// The simulations this process has run for fits and evaluations: one
// double run per film and evaluation, and the Jet passes of its Jacobians.
// Counted from every thread; a stage's spend is the difference of two reads.
struct SimulationCount {
  long runs = 0, jet_passes = 0;
  SimulationCount operator-(const SimulationCount& o) const {
    return {runs - o.runs, jet_passes - o.jet_passes};
  }
};
SimulationCount SimulationsSoFar();
// The same, of the evaluations this thread asked for (a task's own spend).
SimulationCount SimulationsOnThisThread();

// A Gaussian prior on one parameter: a residual (value - mean) / sd the fit
// carries beside the samples'.
struct Prior {
  int global = 0;  // the parameter (InfoOf's numbering)
  double mean = 0;
  double sd = 1;  // in the parameter's natural unit, > 0
};

struct FitOptions {
  int max_iterations = 40;
  // Converged when the last kStallSteps successful steps together lowered
  // the cost (half the whitened chi-square) by less than this; 0: Ceres'
  // own tolerances alone. FitResult::message says which rule ended a fit.
  double stall_cost = 1e-3;
  // A solve that runs out of iterations, or whose steps collapse, with
  // parameters pressed on their bounds carries on with them held there
  // (fit.cc, Solve).
  bool hold_pressed_bounds = true;
  double huber = 3.0;  // on a sample's whitened norm
  bool reestimate_noise = true;
  int multistart = 0;        // extra starts (Latin hypercube) beyond the nominal
  bool use_holdout = false;  // leave out samples marked in film.holdout
  // Gaussian priors (a residual each, reported as such).
  std::vector<Prior> priors;
  // When not empty, a progress line per iteration ("<progress>, iteration 4,
  // cost 1.23e+03"; common/progress.h).
  std::string progress;
  // When it points to true, the fit stops at its next iteration (a
  // speculative fit found not to be needed; its result is not to be used).
  const std::atomic<bool>* cancel = nullptr;
};

struct FitResult {
  Values values;
  std::vector<int> free;
  bool converged = false;
  std::string message;
  double cost = 0;  // 1/2 sum of squared whitened residuals (no loss)
  // What the solver minimised at the solution: the Huber-weighted cost of
  // the samples and the priors' (the films' noise as the fit left it).
  double objective = 0;
  int iterations = 0;
  int starts = 1, starts_agreed = 1;
  Evaluation eval;                                  // at the solution, with J over `free`
  Eigen::VectorXd weights;                          // per residual: sqrt of the Huber weight
  std::array<double, 3> noise_scale{1, 1, 1};       // film 0's
  std::vector<std::array<double, 3>> noise_scales;  // per film
  NoiseCorrelation noise_correlation;               // film 0's
  std::vector<NoiseCorrelation> noise_correlations;  // per film
  NoiseProfile noise_profile;                        // film 0's
  std::vector<NoiseProfile> noise_profiles;          // per film
  // The Gaussian priors the fit applied (the options' and the frame's own).
  std::vector<Prior> priors;
};

// The priors on free parameters as whitened rows over `free` (one row each:
// 1 / sd in the parameter's column, natural units), for the covariance.
Eigen::MatrixXd PriorRows(const FitResult& fit);
// Their whitened residuals, (value - mean) / sd, in the same order.
Eigen::VectorXd PriorResiduals(const FitResult& fit);

// One film; updates film.noise_scale when the options re-estimate it.
FitResult Fit(Film& film, const Values& start, const std::vector<int>& free, const FitOptions& options);
// Several films together (films[k].index == k, start.n_films() == films.size()):
// the model parameters shared, each film's nuisances its own, the noise
// re-estimated per film and channel. With one film, the same as above.
FitResult Fit(std::vector<Film>& films, const Values& start, const std::vector<int>& free,
              const FitOptions& options);

// A fit that ran out of its iterations (a model that misses physics is a
// slow valley), carried on from where it stopped for up to `more_iterations`
// more, the noise it found kept (the films' noise_scale as it left them):
// the carried-on fit when it ends no worse, with the iterations of both;
// `stopped` itself when it had converged, failed, or stopped for another
// reason.
// How many more iterations the nominal fit and the diagnosis' refits are
// carried on for (beyond their own 40 and 80).
inline constexpr int kCarryOnIterations = 160;
FitResult CarryOn(Film& film, const FitResult& stopped, const std::vector<int>& free,
                  const FitOptions& options, int more_iterations);
FitResult CarryOn(std::vector<Film>& films, const FitResult& stopped, const std::vector<int>& free,
                  const FitOptions& options, int more_iterations);

// A fit ends as converged, stalled, when its last kStallSteps successful
// steps together lowered the cost by less than FitOptions::stall_cost.
inline constexpr std::size_t kStallSteps = 10;
// Whether costs after successive successful steps (the newest last) end in
// a stall: the last kStallSteps lowered the cost by less than stall_cost.
bool Stalled(const std::vector<double>& costs, double stall_cost);

// Film k's share of a joint fit (its residuals, weights and Jacobian rows,
// every column kept), as a FitResult over that film alone.
FitResult FilmSlice(const FitResult& joint, int k);

}  // namespace ejectid::identify
