#pragma once
// How often percentile bands (model/bands.h) contain reference values: the
// true trajectory (against the parameter-only band) or a film's digitised
// samples (against the band widened by their measurement noise).

#include <vector>

#include "model/bands.h"

namespace ejectid::testing {

struct Count {
  int inside = 0, total = 0;
  double Fraction() const { return total > 0 ? double(inside) / total : 0.0; }
  Count& operator+=(const Count& o) {
    inside += o.inside;
    total += o.total;
    return *this;
  }
};

// Values v[i] at times t[i] against the 5-95 % band of `quantity`
// (interpolated in time): inside when p05 <= v <= p95. Points outside the
// band's span, or where it has no band, are not counted.
Count CountInside(const model::Bands& bands, int quantity, const std::vector<double>& t,
                  const std::vector<double>& v);

// The predictive band of a measurement: the parameter band shifted by the
// film's offset and widened by independent Gaussian noise of sd sigma[i],
// half-widths in quadrature: p50 + offset +- sqrt(((p95 - p05) / 2)^2 +
// (1.645 sigma)^2). Exact for a Gaussian parameter band.
Count CountInsidePredictive(const model::Bands& bands, int quantity, const std::vector<double>& t,
                            const std::vector<double>& v, const std::vector<double>& sigma, double offset);

// The true value's error from the band's median in units of the band's
// implied standard deviation, (p95 - p05) / (2 * 1.645): ~N(0, 1) at any
// one instant when the band is honest. Same points as CountInside, less
// those where the band has no width (at ignition every draw agrees).
std::vector<double> Standardised(const model::Bands& bands, int quantity, const std::vector<double>& t,
                                 const std::vector<double>& v);

}  // namespace ejectid::testing
