#pragma once
// Uncertainty of a fit: covariance from the whitened Jacobian by a dense
// SVD (rank-deficient directions truncated, not inverted), corrected for
// coloured residuals by a sandwich with the residuals' autocorrelation per
// channel (SIDPAC's `colores` idea, Newey-West weights), the correlation
// matrix, and the parameters the film cannot determine, named with the
// near-null direction in words.

#include <string>
#include <vector>

#include "Eigen/Core"
#include "identify/fit.h"

namespace ejectid::identify {

struct Uncertainty {
  Eigen::MatrixXd cov_raw;  // Cramer-Rao, white-noise assumption
  Eigen::MatrixXd cov;      // corrected for autocorrelated residuals
  Eigen::MatrixXd correlation;
  // Per free parameter: 0 when it carries a near-null direction of the
  // scaled Jacobian (singular value under 1e-3 of the largest) and that
  // direction was cut or its sigma exceeds its scale (1 % of its range).
  std::vector<char> determined;
  // Per free parameter: 1 when it carries a direction the SVD cut (as in
  // `determined`), along which the covariance holds nothing: no sigma.
  std::vector<char> cut;
  struct Direction {
    std::vector<std::string> names;
    std::string words;
  };
  std::vector<Direction> undetermined;  // those holding an undetermined parameter
  double condition = 0;                 // sigma_max / sigma_min of the scaled Jacobian
};

// A slowly varying error of the record that the residuals cannot show (the
// model follows it): per row its sd, whitened and weighted as the rows of J,
// and the row's time; rows of one channel of one record correlate as
// exp(-|t_i - t_j| / tau_s).
struct CorrelatedError {
  Eigen::VectorXd sd;
  std::vector<double> t_s;
  double tau_s = 0.1;
};

// `J` and `r` whitened (rows: 3 per sample, x z theta interleaved) and
// already weighted; `names` of the free columns; `scales` their typical sizes.
// `segments`: row offsets of independent records (a joint fit's films,
// Evaluation::film_rows), each with its own residual autocorrelation and no
// correlation between them; empty: one record. `prior_rows`: Gaussian
// priors as whitened rows over the same columns (FitResult's PriorRows),
// information added to the data's in both the bread and the meat.
// `systematic`: its covariance is added to the meat (a consider term: the
// estimates do not change, their spread does).
Uncertainty ComputeUncertainty(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                               const std::vector<std::string>& names, const std::vector<double>& scales,
                               const std::vector<int>& segments = {}, const Eigen::MatrixXd& prior_rows = {},
                               const CorrelatedError* systematic = nullptr);

// Residual autocorrelation per channel, lags 0..max_lag (normalised r(0)=1).
std::vector<double> Autocorrelation(const Eigen::VectorXd& r, int channel, int max_lag);

// Long-run variance factor of sum_i a_i r_i relative to white noise, for
// residuals r with the autocorrelation found per channel (>= 1 typically).
double ColouredVarianceFactor(const Eigen::VectorXd& a, const Eigen::VectorXd& r);

}  // namespace ejectid::identify
