#include "model/loads.h"

#include <cmath>

#include "model/flight.h"

namespace ejectid::model {

std::vector<double> DynamicResponseIndex(const std::vector<double>& t_s, const std::vector<double>& nz_g) {
  constexpr double kOmega = 52.9, kZeta = 0.224;
  std::vector<double> dri(t_s.size(), 0.0);
  double d = 0, v = 0;  // compression (m) and its rate
  auto f = [&](double dd, double vv, double a) {
    return std::pair<double, double>{vv, a - 2 * kZeta * kOmega * vv - kOmega * kOmega * dd};
  };
  for (std::size_t i = 1; i < t_s.size(); ++i) {
    const double t0 = t_s[i - 1];
    const double span = t_s[i] - t0;
    // RK4 sub-steps no longer than 0.2 ms keep the 8.4 Hz spine accurate.
    const int n = std::max(1, static_cast<int>(std::ceil(span / 2e-4)));
    const double h = span / n;
    auto accel = [&](double tt) {
      const double u = (tt - t0) / span;
      return kG0 * (nz_g[i - 1] + u * (nz_g[i] - nz_g[i - 1]));
    };
    for (int k = 0; k < n; ++k) {
      const double tt = t0 + k * h;
      auto [k1d, k1v] = f(d, v, accel(tt));
      auto [k2d, k2v] = f(d + 0.5 * h * k1d, v + 0.5 * h * k1v, accel(tt + 0.5 * h));
      auto [k3d, k3v] = f(d + 0.5 * h * k2d, v + 0.5 * h * k2v, accel(tt + 0.5 * h));
      auto [k4d, k4v] = f(d + h * k3d, v + h * k3v, accel(tt + h));
      d += h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    dri[i] = kOmega * kOmega * d / kG0;
  }
  return dri;
}

}  // namespace ejectid::model
