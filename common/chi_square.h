// The chi-square distribution's tail, for the fit's and the diagnosis'
// tests: exact for 1 and 2 degrees of freedom, Wilson-Hilferty for more.
#pragma once

#include <cmath>

namespace ejectid {

// P(X > x) for X chi-square with `dof` degrees of freedom.
inline double ChiSquareSf(double x, int dof) {
  if (x <= 0) return 1.0;
  if (dof == 1) return std::erfc(std::sqrt(x / 2.0));
  if (dof == 2) return std::exp(-x / 2.0);
  const double k = dof;
  const double z = (std::cbrt(x / k) - (1 - 2 / (9 * k))) / std::sqrt(2 / (9 * k));
  return 0.5 * std::erfc(z / std::sqrt(2.0));
}

// The x with ChiSquareSf(x, dof) = p.
inline double ChiSquareQuantile(double p, int dof) {
  double lo = 0, hi = 1e4;
  for (int k = 0; k < 200 && hi - lo > 1e-9 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquareSf(mid, dof) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace ejectid
