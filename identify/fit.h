#pragma once
// Output-error maximum likelihood: the simulated x, z and pitch of point C
// against a digitised film, whitened by each sample's sigma (times a
// per-channel noise scale re-estimated from the residuals), with a Huber
// loss per sample against wild samples. Jacobians by autodiff through the
// templated simulator (one Jet pass per 16 free directions), shared by all
// residual blocks through a ceres::EvaluationCallback.

#include <array>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "digitised/digitised_csv.h"
#include "model/dynamics.h"
#include "model/seat_definition.h"

namespace ejectid::identify {

// The film's own nuisances, after the model's parameters in the global
// index space: t_model = time_scale * t_film + time_offset; measured x, z =
// simulated + offsets; measured pitch = simulated + bias.
enum FilmParam : int {
  kFilmTimeOffset,
  kFilmTimeScale,
  kFilmXOffset,
  kFilmZOffset,
  kFilmThetaBias,
  kNumFilmParams
};

// Global parameter index: [0, kNumParams) model parameters, then the film's
// nuisances, then 3 amplitudes (force x_es, force z_es, moment y_es) per
// localised load of the fallback.
int FilmIndex(FilmParam p);
int NumGlobal(int n_loads);

struct GlobalInfo {
  std::string name, unit;
  double lower, upper;
  double scale;  // typical size: the optimiser works in (p - p0) / scale
};
GlobalInfo InfoOf(int global, int n_loads);
// -1 when unknown.
int GlobalFromName(const std::string& name, int n_loads);

// A localised load of the fallback (a raised-cosine pulse, amplitudes free).
struct LocalLoad {
  double t_start_s, duration_s;
};

struct Values {
  model::ParamVector<double> model{};
  std::array<double, kNumFilmParams> film{0.0, 1.0, 0.0, 0.0, 0.0};
  std::vector<double> loads;  // 3 per LocalLoad
  double& operator[](int global);
  double operator[](int global) const;
};

// One film and what the model needs to simulate it.
struct Film {
  std::string case_id;
  const model::SeatDefinition* seat = nullptr;
  model::Flight flight;
  digitised::Record record;
  std::vector<int> used;  // indices of record.samples entering the fit
  std::array<double, 3> noise_scale{1.0, 1.0, 1.0};  // x, z, theta
  std::vector<LocalLoad> loads;
  std::vector<char> holdout;  // per used sample: 1 = left out of the fit
};

// Chooses the samples a fit uses: those before seat-man separation (the
// model's phase IV has no seat), suspect ones included with 3x sigma.
void SelectSamples(Film* film, const Values& nominal);

// Whitened residuals (3 per used sample: x, z, theta) and, when `dirs` is
// not empty, their Jacobian with respect to those global parameters (in
// physical units, one column per direction). A simulation that fails gives
// large residuals and a zero Jacobian, so the optimiser backs off.
struct Evaluation {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  std::vector<double> simulated;  // 3 per used sample, physical units
  bool sim_ok = true;
  std::string sim_message;
};
Evaluation Evaluate(const Film& film, const Values& values, const std::vector<int>& dirs);

struct FitOptions {
  int max_iterations = 40;
  double huber = 3.0;  // on a sample's whitened norm
  bool reestimate_noise = true;
  int multistart = 0;  // extra starts (Latin hypercube) beyond the nominal
  bool use_holdout = false;  // leave out samples marked in film.holdout
  // Gaussian priors (a residual each, reported as such): global -> (mean, sd).
  std::vector<std::pair<int, std::pair<double, double>>> priors;
};

struct FitResult {
  Values values;
  std::vector<int> free;
  bool converged = false;
  std::string message;
  double cost = 0;       // 1/2 sum of squared whitened residuals (no loss)
  int iterations = 0;
  int starts = 1, starts_agreed = 1;
  Evaluation eval;       // at the solution, with J over `free`
  Eigen::VectorXd weights;  // per residual: sqrt of the Huber weight
  std::array<double, 3> noise_scale{1, 1, 1};
};

FitResult Fit(Film& film, const Values& start, const std::vector<int>& free,
              const FitOptions& options);

}  // namespace ejectid::identify
