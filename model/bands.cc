#include "model/bands.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "model/run.h"

namespace ejectid::model {

const char* BandQuantityName(int quantity) {
  static const char* const kNames[kNumBandQuantities] = {"x_m",  "z_m",  "theta_deg",
                                                         "nx_g", "nz_g", "fin_distance_m"};
  return kNames[quantity];
}

double Percentile(const std::vector<double>& sorted, double f) {
  const std::size_t n = sorted.size();
  if (n == 0) return NAN;
  const double pos = f * static_cast<double>(n + 1);  // 1-based order statistic
  if (pos <= 1) return sorted.front();
  if (pos >= static_cast<double>(n)) return sorted.back();
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const double w = pos - static_cast<double>(i);
  return (1 - w) * sorted[i - 1] + w * sorted[i];
}

std::optional<BandPoint> Bands::At(int quantity, double t) const {
  if (t_s.size() < 2 || t < t_s.front() || t > t_s.back()) return std::nullopt;
  std::size_t i = static_cast<std::size_t>(std::upper_bound(t_s.begin(), t_s.end(), t) - t_s.begin());
  i = std::clamp<std::size_t>(i, 1, t_s.size() - 1);
  const BandPoint& a = points[quantity][i - 1];
  const BandPoint& b = points[quantity][i];
  if (a.draws < 3 || b.draws < 3) return std::nullopt;
  const double w = (t - t_s[i - 1]) / (t_s[i] - t_s[i - 1]);
  BandPoint p;
  p.p05 = (1 - w) * a.p05 + w * b.p05;
  p.p50 = (1 - w) * a.p50 + w * b.p50;
  p.p95 = (1 - w) * a.p95 + w * b.p95;
  p.draws = std::min(a.draws, b.draws);
  return p;
}

Eigen::MatrixXd CovarianceSquareRoot(const Eigen::MatrixXd& cov) {
  const int k = static_cast<int>(cov.rows());
  Eigen::VectorXd sd(k);
  for (int i = 0; i < k; ++i) sd(i) = std::sqrt(std::max(cov(i, i), 0.0));
  Eigen::MatrixXd corr = Eigen::MatrixXd::Identity(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      if (i != j && sd(i) > 0 && sd(j) > 0) corr(i, j) = cov(i, j) / (sd(i) * sd(j));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(corr);
  return sd.asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

std::string BandsNote(const FittedParams& fitted, const std::string& file) {
  const std::string undetermined = fmt::format("{}", fmt::join(fitted.undetermined, ", "));
  if (fitted.cov_names.empty())
    throw InputError(file + ": covariance",
                     fitted.undetermined.empty()
                         ? "empty; --samples needs one"
                         : "empty: the film determined none of the free parameters (undetermined: " +
                               undetermined + "), so --samples has nothing to draw");
  if (fitted.undetermined.empty()) return "";
  return fmt::format(
      "the bands hold {} at the fitted value: undetermined by the film, with no sigma, so the "
      "bands leave out that uncertainty",
      undetermined);
}

Bands DrawBands(const SeatDefinition& seat, const FittedParams& fitted, const ParamVector<double>& mean,
                const Flight& flight, const BandOptions& o) {
  const int k = static_cast<int>(fitted.cov_names.size());
  if (k == 0) throw std::invalid_argument("DrawBands: empty covariance");
  Eigen::MatrixXd cov(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) cov(i, j) = fitted.covariance[i][j];
  const Eigen::MatrixXd L = CovarianceSquareRoot(cov);
  std::vector<int> index;
  for (const auto& n : fitted.cov_names) index.push_back(ParamFromName(n));
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> n01;
  Bands bands;
  std::vector<std::vector<std::vector<double>>> values(kNumBandQuantities);  // quantity, time, draw
  for (int d = 0; d < o.samples; ++d) {
    Eigen::VectorXd z(k);
    for (int i = 0; i < k; ++i) z(i) = n01(rng);
    const Eigen::VectorXd delta = L * z;
    ParamVector<double> p = mean;
    for (int i = 0; i < k; ++i) {
      const auto& info = ParamInfos()[index[i]];
      p[index[i]] = std::clamp(mean[index[i]] + delta(i), info.lower, info.upper);
    }
    ++bands.drawn;
    const DenseRun run = RunDense(seat, p, flight, {}, o.t_end_s, o.dt_s, o.step_s);
    if (run.sim.status != SimStatus::kOk) {
      ++bands.failed;
      continue;
    }
    if (bands.t_s.empty()) {
      for (const auto& s : run.sim.samples) bands.t_s.push_back(s.t_s);
      for (auto& q : values) q.resize(bands.t_s.size());
    }
    const std::size_t n = std::min(bands.t_s.size(), run.sim.samples.size());  // a draw may land earlier
    for (std::size_t t = 0; t < n; ++t) {
      const auto& s = run.sim.samples[t];
      if (s.phase == Phase::kDescent) continue;  // the seat's quantities only
      const double v[kNumBandQuantities] = {s.p_WC(0), s.p_WC(2), s.theta_rad * 180.0 / M_PI,
                                            s.nx_g,    s.nz_g,    s.fin_distance_m};
      for (int q = 0; q < kNumBandQuantities; ++q) values[q][t].push_back(v[q]);
    }
  }
  for (int q = 0; q < kNumBandQuantities; ++q) {
    bands.points[q].resize(bands.t_s.size());
    for (std::size_t t = 0; t < bands.t_s.size(); ++t) {
      std::vector<double>& v = values[q][t];
      BandPoint& b = bands.points[q][t];
      b.draws = static_cast<int>(v.size());
      if (v.size() < 3) continue;
      std::sort(v.begin(), v.end());
      b.p05 = Percentile(v, 0.05);
      b.p50 = Percentile(v, 0.50);
      b.p95 = Percentile(v, 0.95);
    }
  }
  return bands;
}

void WriteBandsCsv(const Bands& bands, const std::filesystem::path& file) {
  WriteFileAtomically(file, [&](std::ostream& os) {
    os << "t_s,quantity,p05,p50,p95\n";
    for (int q = 0; q < kNumBandQuantities; ++q)
      for (std::size_t t = 0; t < bands.t_s.size(); ++t) {
        const BandPoint& b = bands.points[q][t];
        if (b.draws < 3) continue;
        os << fmt::format("{:.4f},{},{:.6g},{:.6g},{:.6g}\n", bands.t_s[t], BandQuantityName(q), b.p05, b.p50,
                          b.p95);
      }
  });
}

}  // namespace ejectid::model
