// Percentile bands from a covariance (model/bands.h): the percentile rule,
// what the draws do, interpolation in time.

#include "model/bands.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "common/input_error.h"
#include "model/run.h"

namespace ejectid::model {
namespace {

TEST(Percentile, WeibullPositions) {
  std::vector<double> v;
  for (int i = 1; i <= 99; ++i) v.push_back(i);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.05), 5.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.50), 50.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.95), 95.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.001), 1.0);  // clamped to the extremes
  EXPECT_DOUBLE_EQ(Percentile(v, 0.999), 99.0);
  EXPECT_DOUBLE_EQ(Percentile({1.0, 3.0}, 0.5), 2.0);  // pos 1.5: halfway
}

// For uniform draws the share of the distribution between the 5 and 95 %
// points is their difference; its mean must be 0.90 at small n too (the
// nearest-rank rule gives 17/21 = 0.81 at n = 20).
TEST(Percentile, FivetoNinetyFiveHoldsNinetyPercentOnAverage) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01;
  const int kRepeats = 20000, kN = 20;
  double sum = 0;
  for (int r = 0; r < kRepeats; ++r) {
    std::vector<double> v(kN);
    for (double& x : v) x = u01(rng);
    std::sort(v.begin(), v.end());
    sum += Percentile(v, 0.95) - Percentile(v, 0.05);
  }
  // sd of one difference ~0.07: the mean's sd is 5e-4.
  EXPECT_NEAR(sum / kRepeats, 0.90, 0.003);
}

// A covariance like a 0-0 fit's: nine parameters whose standard deviations
// span 8 orders (6e-5 s for t_I against 2000 N for T_II_0) and whose
// correlation matrix has eigenvalues down to 4e-6 (thrust knots that trade
// off). The square root must keep the best-determined combination's
// variance; one taken in the physical units loses it to round-off (eps x
// the largest variance, 4e6 N^2, in every eigenvalue: the band of x at
// 1.3 s of such a fit came out 9.5 mm wide instead of 0.75 mm).
TEST(CovarianceSquareRoot, KeepsNearNullDirectionsAcrossUnits) {
  const int k = 9;
  std::mt19937 rng(4);
  std::normal_distribution<double> n01;
  Eigen::MatrixXd A(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) A(i, j) = n01(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ();
  Eigen::VectorXd lambda(k);
  lambda << 4e-6, 2e-4, 1e-3, 0.1, 0.2, 1.0, 1.4, 2.5, 3.8;
  Eigen::MatrixXd R = Q * lambda.asDiagonal() * Q.transpose();
  const Eigen::VectorXd r_sd = R.diagonal().cwiseSqrt().cwiseInverse();
  R = r_sd.asDiagonal() * R * r_sd.asDiagonal();  // unit diagonal
  Eigen::VectorXd sd(k);
  sd << 15, 6e-5, 2000, 1000, 300, 77, 16, 0.47, 0.004;
  const Eigen::MatrixXd C = sd.asDiagonal() * R * sd.asDiagonal();
  // The best-determined combination: the smallest eigenvector of R, in units.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> er(R);
  const Eigen::VectorXd w = sd.cwiseInverse().asDiagonal() * er.eigenvectors().col(0);
  const double var = er.eigenvalues()(0);
  const Eigen::MatrixXd L = CovarianceSquareRoot(C);
  EXPECT_NEAR((L.transpose() * w).squaredNorm() / var, 1.0, 1e-6);
  const Eigen::MatrixXd LLt = L * L.transpose();
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) EXPECT_NEAR(LLt(i, j), C(i, j), 1e-12 * sd(i) * sd(j)) << i << "," << j;
  // The same square root taken in the physical units, for contrast.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> raw(C);
  const Eigen::MatrixXd Lraw = raw.eigenvectors() * raw.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  EXPECT_GT(std::abs((Lraw.transpose() * w).squaredNorm() / var - 1.0), 0.5);
}

struct BandSetup {
  SeatDefinition seat = BuiltinSeatDefinition("k36dm");
  Flight flight;
  ParamVector<double> mean;
  BandSetup() {
    flight.altitude_m = 2.6;
    mean = NominalParams(seat, 0.0);
  }
  FittedParams WithSigma(double sigma_ti) const {
    FittedParams f;
    f.values = mean;
    f.cov_names = {"T_I_N"};
    f.covariance = {{sigma_ti * sigma_ti}};
    return f;
  }
};

BandOptions Short(int samples) {
  BandOptions o;
  o.samples = samples;
  o.t_end_s = 0.5;
  o.dt_s = 0.01;
  return o;
}

TEST(DrawBands, ZeroCovarianceGivesTheMeanRun) {
  const BandSetup s;
  const Bands b = DrawBands(s.seat, s.WithSigma(0.0), s.mean, s.flight, Short(5));
  const DenseRun run = RunDense(s.seat, s.mean, s.flight, {}, 0.5, 0.01);
  ASSERT_EQ(b.t_s.size(), run.sim.samples.size());
  for (std::size_t t = 0; t < b.t_s.size(); ++t) {
    EXPECT_EQ(b.points[kBandZ][t].p05, run.sim.samples[t].p_WC(2));
    EXPECT_EQ(b.points[kBandZ][t].p95, run.sim.samples[t].p_WC(2));
  }
}

// Small parameter errors act linearly: the same draws with twice the sigma
// give a band twice as wide, around the mean run.
TEST(DrawBands, WidthScalesWithSigmaAndBracketsTheMeanRun) {
  const BandSetup s;
  const double sigma = 1e-3 * s.mean[kTI];
  const Bands b1 = DrawBands(s.seat, s.WithSigma(sigma), s.mean, s.flight, Short(40));
  const Bands b2 = DrawBands(s.seat, s.WithSigma(2 * sigma), s.mean, s.flight, Short(40));
  const DenseRun run = RunDense(s.seat, s.mean, s.flight, {}, 0.5, 0.01);
  const std::size_t t = 40;  // 0.4 s: in free flight, the catapult's effect grown
  ASSERT_LT(t, b1.t_s.size());
  const double w1 = b1.points[kBandZ][t].p95 - b1.points[kBandZ][t].p05;
  const double w2 = b2.points[kBandZ][t].p95 - b2.points[kBandZ][t].p05;
  EXPECT_GT(w1, 1e-4);
  EXPECT_NEAR(w2 / w1, 2.0, 0.02);
  EXPECT_LT(b1.points[kBandZ][t].p05, run.sim.samples[t].p_WC(2));
  EXPECT_GT(b1.points[kBandZ][t].p95, run.sim.samples[t].p_WC(2));
  EXPECT_EQ(b1.drawn, 40);
  EXPECT_EQ(b1.failed, 0);
}

TEST(BandsNote, NamesTheUndeterminedParametersAndRefusesNoCovariance) {
  const BandSetup s;
  FittedParams f = s.WithSigma(10.0);
  EXPECT_EQ(BandsNote(f, "fitted.json"), "");
  f.free = {"T_I_N", "eff_chute_drag"};
  f.undetermined = {"eff_chute_drag"};
  EXPECT_NE(BandsNote(f, "fitted.json").find("eff_chute_drag at the fitted value"), std::string::npos);
  f.cov_names.clear();
  f.covariance.clear();
  try {
    BandsNote(f, "fitted.json");
    FAIL() << "no covariance, yet bands allowed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fitted.json: covariance"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("undetermined: eff_chute_drag"), std::string::npos) << e.what();
  }
}

// An undetermined parameter is in no covariance row: every draw holds it
// at its fitted value.
TEST(DrawBands, HoldUndeterminedParametersAtTheirValue) {
  const BandSetup s;
  FittedParams f = s.WithSigma(1e-3 * s.mean[kTI]);
  f.free = {"T_I_N", "eff_chute_drag"};
  f.undetermined = {"eff_chute_drag"};
  FittedParams g = f;
  g.undetermined.clear();
  const Bands with = DrawBands(s.seat, f, s.mean, s.flight, Short(10));
  const Bands without = DrawBands(s.seat, g, s.mean, s.flight, Short(10));
  ASSERT_EQ(with.t_s.size(), without.t_s.size());
  for (std::size_t t = 0; t < with.t_s.size(); ++t)
    EXPECT_EQ(with.points[kBandZ][t].p95, without.points[kBandZ][t].p95);
}

TEST(DrawBands, EmptyCovarianceIsRefused) {
  const BandSetup s;
  FittedParams f;
  f.values = s.mean;
  EXPECT_THROW(DrawBands(s.seat, f, s.mean, s.flight, Short(3)), std::invalid_argument);
}

TEST(Bands, AtInterpolatesInTimeAndIsEmptyOutside) {
  Bands b;
  b.t_s = {0.0, 1.0};
  for (auto& q : b.points) q.resize(2);
  b.points[kBandX][0] = {0.0, 1.0, 2.0, 10};
  b.points[kBandX][1] = {2.0, 3.0, 6.0, 10};
  const auto p = b.At(kBandX, 0.25);
  ASSERT_TRUE(p.has_value());
  EXPECT_DOUBLE_EQ(p->p05, 0.5);
  EXPECT_DOUBLE_EQ(p->p50, 1.5);
  EXPECT_DOUBLE_EQ(p->p95, 3.0);
  EXPECT_FALSE(b.At(kBandX, -0.1).has_value());
  EXPECT_FALSE(b.At(kBandX, 1.1).has_value());
  EXPECT_FALSE(b.At(kBandZ, 0.5).has_value());  // no draws there
}

}  // namespace
}  // namespace ejectid::model
