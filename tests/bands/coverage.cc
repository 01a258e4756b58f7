#include "tests/bands/coverage.h"

#include <cmath>

namespace ejectid::testing {

namespace {
constexpr double kZ90 = 1.6448536269514722;  // the 95 % point of N(0, 1)
}

Count CountInside(const model::Bands& bands, int quantity, const std::vector<double>& t,
                  const std::vector<double>& v) {
  Count c;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto b = bands.At(quantity, t[i]);
    if (!b) continue;
    ++c.total;
    c.inside += b->p05 <= v[i] && v[i] <= b->p95;
  }
  return c;
}

Count CountInsidePredictive(const model::Bands& bands, int quantity, const std::vector<double>& t,
                            const std::vector<double>& v, const std::vector<double>& sigma, double offset) {
  Count c;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto b = bands.At(quantity, t[i]);
    if (!b) continue;
    const double half = std::hypot(0.5 * (b->p95 - b->p05), kZ90 * sigma[i]);
    ++c.total;
    c.inside += std::abs(v[i] - (b->p50 + offset)) <= half;
  }
  return c;
}

std::vector<double> Standardised(const model::Bands& bands, int quantity, const std::vector<double>& t,
                                 const std::vector<double>& v) {
  std::vector<double> u;
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto b = bands.At(quantity, t[i]);
    if (!b) continue;
    const double sd = (b->p95 - b->p05) / (2 * kZ90);
    if (sd > 0) u.push_back((v[i] - b->p50) / sd);
  }
  return u;
}

}  // namespace ejectid::testing
