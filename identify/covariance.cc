#include "identify/covariance.h"

#include <cmath>

#include "Eigen/SVD"
#include "fmt/format.h"
#include "glog/logging.h"

namespace ejectid::identify {
namespace {

constexpr int kMaxLag = 60;

// Newey-West (Bartlett) lag weights up to the lag where the autocorrelation
// first crosses zero, at most kMaxLag.
std::vector<double> LagWeights(const std::vector<double>& acf) {
  int lag = 0;
  while (lag + 1 < static_cast<int>(acf.size()) && acf[lag + 1] > 0.05) ++lag;
  std::vector<double> w(lag + 1);
  for (int k = 0; k <= lag; ++k) w[k] = 1.0 - double(k) / (lag + 1);
  return w;
}

}  // namespace

std::vector<double> Autocorrelation(const Eigen::VectorXd& r, int channel, int max_lag) {
  std::vector<double> x;
  for (int i = channel; i < r.size(); i += 3) x.push_back(r(i));
  const int n = static_cast<int>(x.size());
  double mean = 0;
  for (double v : x) mean += v;
  mean /= std::max(n, 1);
  std::vector<double> acf(max_lag + 1, 0.0);
  double c0 = 0;
  for (double v : x) c0 += (v - mean) * (v - mean);
  if (c0 <= 0) return acf;
  for (int k = 0; k <= max_lag && k < n; ++k) {
    double c = 0;
    for (int i = 0; i + k < n; ++i) c += (x[i] - mean) * (x[i + k] - mean);
    acf[k] = c / c0;
  }
  return acf;
}

double ColouredVarianceFactor(const Eigen::VectorXd& a, const Eigen::VectorXd& r) {
  double white = 0, coloured = 0;
  for (int c = 0; c < 3; ++c) {
    const std::vector<double> w = LagWeights(Autocorrelation(r, c, kMaxLag));
    const std::vector<double> acf = Autocorrelation(r, c, static_cast<int>(w.size()) - 1);
    std::vector<double> ac;
    for (int i = c; i < a.size(); i += 3) ac.push_back(a(i));
    const int n = static_cast<int>(ac.size());
    double s0 = 0;
    for (double v : ac) s0 += v * v;
    white += s0;
    double s = s0;
    for (std::size_t k = 1; k < w.size(); ++k) {
      double sk = 0;
      for (int i = 0; i + static_cast<int>(k) < n; ++i) sk += ac[i] * ac[i + k];
      s += 2.0 * w[k] * acf[k] * sk;
    }
    coloured += s;
  }
  return white > 0 ? std::max(coloured / white, 1e-3) : 1.0;
}

namespace {

constexpr double kRankTol = 1e-7;  // singular values below this share of the largest are cut

// Adds one channel's rows of one record to the sandwich's meat: white
// (Jc'Jc), the stated slowly varying error's (a consider term) and the
// residuals' autocorrelation (Bartlett-weighted lags).
void AddChannelMeat(const Eigen::MatrixXd& Js, const Eigen::VectorXd& r_part, int a, int rows_in, int c,
                    const CorrelatedError* systematic, Eigen::MatrixXd& meat) {
  const int p = static_cast<int>(Js.cols());
  const std::vector<double> w = LagWeights(Autocorrelation(r_part, c, kMaxLag));
  const std::vector<double> acf = Autocorrelation(r_part, c, static_cast<int>(w.size()) - 1);
  std::vector<int> rows;
  for (int i = a + c; i < a + rows_in; i += 3) rows.push_back(i);
  const int n = static_cast<int>(rows.size());
  Eigen::MatrixXd Jc(n, p);
  for (int i = 0; i < n; ++i) Jc.row(i) = Js.row(rows[i]);
  meat += Jc.transpose() * Jc;
  if (systematic && systematic->sd.size() == Js.rows()) {
    Eigen::MatrixXd Jb(n, p);
    for (int i = 0; i < n; ++i) Jb.row(i) = systematic->sd(rows[i]) * Jc.row(i);
    Eigen::MatrixXd KJb = Eigen::MatrixXd::Zero(n, p);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        const double k =
            std::exp(-std::abs(systematic->t_s[rows[i]] - systematic->t_s[rows[j]]) / systematic->tau_s);
        if (k > 1e-6) KJb.row(i) += k * Jb.row(j);
      }
    meat += Jb.transpose() * KJb;
  }
  for (std::size_t k = 1; k < w.size() && static_cast<int>(k) < n; ++k) {
    const Eigen::MatrixXd cross = Jc.topRows(n - k).transpose() * Jc.bottomRows(n - k);
    meat += w[k] * acf[k] * (cross + cross.transpose());
  }
}

// The sandwich's meat, sum over lags of J' R J, per record and channel, plus
// the priors' white rows.
Eigen::MatrixXd SandwichMeat(const Eigen::MatrixXd& Js, const Eigen::MatrixXd& Ps, const Eigen::VectorXd& r,
                             const std::vector<int>& segments, const CorrelatedError* systematic) {
  std::vector<int> seg = segments;
  if (seg.size() < 2) seg = {0, static_cast<int>(Js.rows())};
  Eigen::MatrixXd meat = Ps.transpose() * Ps;
  for (std::size_t part = 0; part + 1 < seg.size(); ++part) {
    const int a = seg[part], rows_in = seg[part + 1] - seg[part];
    const Eigen::VectorXd r_part = r.segment(a, rows_in);
    for (int c = 0; c < 3; ++c) AddChannelMeat(Js, r_part, a, rows_in, c, systematic, meat);
  }
  return meat;
}

// Scaled covariances into natural units, the corrected sigma never below the
// white-noise one, exactly symmetric, and the correlations.
void SetCovariances(const Eigen::MatrixXd& cov_s, const Eigen::MatrixXd& cov_c,
                    const std::vector<double>& scales, Uncertainty& u) {
  const int p = static_cast<int>(cov_s.cols());
  const Eigen::VectorXd sd =
      scales.empty() ? Eigen::VectorXd() : Eigen::Map<const Eigen::VectorXd>(scales.data(), p);
  u.cov_raw = sd.asDiagonal() * cov_s * sd.asDiagonal();
  u.cov = sd.asDiagonal() * cov_c * sd.asDiagonal();
  for (int k = 0; k < p; ++k)
    if (u.cov(k, k) < u.cov_raw(k, k)) {
      const double f = std::sqrt(u.cov_raw(k, k) / std::max(u.cov(k, k), 1e-300));
      u.cov.row(k) *= f;
      u.cov.col(k) *= f;
    }
  u.cov = 0.5 * (u.cov + u.cov.transpose()).eval();  // exact symmetry, not round-off
  u.cov_raw = 0.5 * (u.cov_raw + u.cov_raw.transpose()).eval();
  u.correlation = Eigen::MatrixXd::Identity(p, p);
  for (int i = 0; i < p; ++i)
    for (int j = 0; j < p; ++j)
      if (u.cov(i, i) > 0 && u.cov(j, j) > 0)
        u.correlation(i, j) = u.cov(i, j) / std::sqrt(u.cov(i, i) * u.cov(j, j));
}

// Near-null directions: small singular values; name the parameters that
// carry them. Such a parameter is undetermined when the direction was cut
// (no sigma) or its sigma is larger than its own scale (1 % of its physical
// range): the singular values compare the parameters with each other, so a
// well-measured one (C_D to 2 % on a tumbling seat) can sit in a direction
// 1000 times weaker than the best-measured (the catapult's burn time to
// 40 us) and still be known as well as a test needs.
void MarkUndetermined(const Eigen::VectorXd& s, const Eigen::MatrixXd& V,
                      const std::vector<std::string>& names, const std::vector<double>& scales,
                      Uncertainty& u) {
  const int p = static_cast<int>(V.rows());
  const double smax = s.size() ? s(0) : 0;
  u.determined.assign(p, 1);
  u.cut.assign(p, 0);
  for (int k = 0; k < s.size(); ++k) {
    if (s(k) > 1e-3 * smax) continue;
    const bool cut = s(k) <= kRankTol * smax;
    Uncertainty::Direction d;
    std::vector<std::pair<double, int>> parts;
    for (int j = 0; j < p; ++j)
      if (std::abs(V(j, k)) > 0.3) parts.push_back({V(j, k), j});
    std::sort(parts.begin(), parts.end(),
              [](auto a, auto b) { return std::abs(a.first) > std::abs(b.first); });
    bool any_undetermined = false;
    for (auto [coef, j] : parts) {
      if (cut) u.cut[j] = 1;
      if (cut || std::sqrt(u.cov(j, j)) > scales[j]) {
        u.determined[j] = 0;
        any_undetermined = true;
      }
    }
    if (!any_undetermined) continue;  // every parameter in it measured well enough
    for (auto [coef, j] : parts) d.names.push_back(names[j]);
    if (d.names.size() == 1) {
      d.words = d.names[0] + " has almost no effect on this film";
    } else if (!d.names.empty()) {
      const bool same_sign = parts[0].first * parts[1].first > 0;
      d.words =
          fmt::format("{} and {} trade off: {} leaves the film almost unchanged", d.names[0], d.names[1],
                      same_sign ? "raising both together" : "raising one while lowering the other");
    }
    if (!d.names.empty()) u.undetermined.push_back(d);
  }
}

}  // namespace

Uncertainty ComputeUncertainty(const Eigen::MatrixXd& J, const Eigen::VectorXd& r,
                               const std::vector<std::string>& names, const std::vector<double>& scales,
                               const std::vector<int>& segments, const Eigen::MatrixXd& prior_rows,
                               const CorrelatedError* systematic) {
  const int p = static_cast<int>(J.cols());
  Uncertainty u;
  Eigen::MatrixXd Js = J;
  for (int k = 0; k < p; ++k) Js.col(k) *= scales[k];
  Eigen::MatrixXd Ps = prior_rows.rows() > 0 ? prior_rows : Eigen::MatrixXd::Zero(0, p);
  CHECK_EQ(Ps.cols(), p);
  for (int k = 0; k < p; ++k) Ps.col(k) *= scales[k];
  // Data rows and prior rows together: a prior determines a direction the
  // film alone may not.
  Eigen::MatrixXd Ja(Js.rows() + Ps.rows(), p);
  Ja << Js, Ps;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ja, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& s = svd.singularValues();
  const double smax = s.size() ? s(0) : 0;
  u.condition = s.size() && s(s.size() - 1) > 0 ? smax / s(s.size() - 1) : INFINITY;
  Eigen::VectorXd inv2 = Eigen::VectorXd::Zero(p);
  for (int k = 0; k < s.size(); ++k)
    if (s(k) > kRankTol * smax) inv2(k) = 1.0 / (s(k) * s(k));
  const Eigen::MatrixXd& V = svd.matrixV();
  const Eigen::MatrixXd cov_s = V * inv2.asDiagonal() * V.transpose();
  // Sandwich: (J'J)^+ (sum over lags of J' R J) (J'J)^+.
  const Eigen::MatrixXd cov_c = cov_s * SandwichMeat(Js, Ps, r, segments, systematic) * cov_s;
  SetCovariances(cov_s, cov_c, scales, u);
  MarkUndetermined(s, V, names, scales, u);
  return u;
}

}  // namespace ejectid::identify
