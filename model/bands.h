#pragma once
// Percentile bands of a forward run from the fitted covariance
// (`ejectid simulate --params fitted.json --samples N`): N parameter sets
// drawn from N(fitted values, covariance of the free parameters), each
// simulated, and the 5/50/95 % points of every quantity at every output
// time.
//
// The bands are of the *model's* motion and carry the parameter
// uncertainty only: no measurement noise of any film. If the model is right
// and the covariance honest, the band contains the seat's true motion at
// any one instant with 90 % probability over repeated films. It does not
// contain 90 % of one film's digitised samples (their noise is not in it,
// docs/accuracy/bands.md), nor 90 % of one run's instants (the error of a
// fit is one parameter error, correlated over the whole run).

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "model/fitted_params.h"
#include "model/flight.h"
#include "model/params.h"
#include "model/seat_definition.h"
#include "model/simulator.h"

namespace ejectid::model {

enum BandQuantity : int { kBandX, kBandZ, kBandTheta, kBandNx, kBandNz, kBandFin, kNumBandQuantities };
// The names in bands.csv: x_m, z_m, theta_deg, nx_g, nz_g, fin_distance_m.
const char* BandQuantityName(int quantity);

struct BandPoint {
  double p05 = 0, p50 = 0, p95 = 0;
  int draws = 0;  // how many draws had the seat at this time (fewer than 3: no band)
};

struct Bands {
  std::vector<double> t_s;
  std::array<std::vector<BandPoint>, kNumBandQuantities> points;  // [quantity][time]
  int drawn = 0, failed = 0;  // parameter sets drawn, and those that did not simulate
  // Linear in time between output times; nullopt outside them or where
  // either neighbour has no band.
  std::optional<BandPoint> At(int quantity, double t_s) const;
};

struct BandOptions {
  int samples = 100;
  unsigned seed = 1;
  double t_end_s = 3.0, dt_s = 1e-3, step_s = kDefaultStep_s;
};

// L with L L' = cov, through the correlation matrix: D E sqrt(max(Lambda, 0)),
// D the standard deviations, E Lambda E' the correlation matrix's
// eigendecomposition (negative eigenvalues are round-off). The parameters'
// units differ by orders of magnitude (N against s); an eigendecomposition in
// those units carries round-off of eps times the largest variance into every
// eigenvalue, which swamps the small ones and tilts the near-null directions
// (two thrust knots that trade off drawn as if they did not).
Eigen::MatrixXd CovarianceSquareRoot(const Eigen::MatrixXd& cov);

// Before a run draws bands from `fitted` (read from `file`): throws
// InputError naming `file`'s covariance when it is empty (and the
// undetermined parameters, when those are why); returns the note naming the
// undetermined parameters the draws hold at their fitted values, their
// uncertainty not in the bands ("" when there are none).
std::string BandsNote(const FittedParams& fitted, const std::string& file);

// Draws `options.samples` parameter sets: mean + L z (CovarianceSquareRoot
// of fitted.covariance), z standard normal, each value clamped to its
// parameter's bounds; the rest of `mean` unchanged. Seat quantities only: samples in the descent
// phase are left out. Throws std::invalid_argument when the covariance is empty.
Bands DrawBands(const SeatDefinition& seat, const FittedParams& fitted, const ParamVector<double>& mean,
                const Flight& flight, const BandOptions& options);

// The percentile `f` (0..1) of sorted values by the Weibull plotting
// position f (n + 1), linear between order statistics and clamped to the
// extremes: for independent draws the expected share of the distribution
// between the 5 and 95 % points is then 90 % whatever n (the nearest-rank
// rule gives 88 % at n = 100).
double Percentile(const std::vector<double>& sorted, double f);

// bands.csv: t_s,quantity,p05,p50,p95 (quantity by quantity, times
// increasing; times with fewer than 3 draws left out).
void WriteBandsCsv(const Bands& bands, const std::filesystem::path& file);

}  // namespace ejectid::model
