#pragma once
// Tables on a uniform grid, interpolated by Catmull-Rom cubics for a scalar
// type T: the segment and the cubic are evaluated on the value part and a
// Jet gets the cubic's slope times its dual part, so derivatives with respect
// to the argument survive (as in ceres/cubic_interpolation.h). No floor of a
// Jet.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace ejectid::model {

// The value of a scalar: itself for double, the `a` part of a ceres::Jet
// (model/ does not include Ceres; identify/ instantiates it for its Jet).
inline double ValuePart(double x) { return x; }
template <typename J>
double ValuePart(const J& x) {
  return x.a;
}
// Whether x carries no derivative: a double always, a Jet whose dual part
// is zero.
inline bool IsConstant(double) { return true; }
template <typename J>
bool IsConstant(const J& x) {
  return x.v.isZero(0.0);
}
// f(x) from f's value fx and slope dfx at x's value: x's dual part scaled
// once, where evaluating f in the Jet would carry it through every step.
inline double ChainRule(double, double fx, double) { return fx; }
template <typename J>
J ChainRule(const J& x, double fx, double dfx) {
  return J(fx, dfx * x.v);
}

class UniformTable {
 public:
  UniformTable() = default;
  // `values[i]` at x0 + i dx. A periodic table's period is values.size() dx
  // (the last point is not repeated); a clamped one holds its end values
  // beyond the grid (documented at its use).
  UniformTable(double x0, double dx, std::vector<double> values, bool periodic)
      : x0_(x0), dx_(dx), values_(std::move(values)), periodic_(periodic) {
    if (values_.size() < 4) throw std::invalid_argument("table needs >= 4 points");
  }

  // In T: the value and the slope at x's value, chained to x's derivative.
  template <typename T>
  T operator()(const T& x) const {
    double slope = 0;
    const double y = Evaluate(ValuePart(x), &slope);
    return ChainRule(x, y, slope);
  }

  const std::vector<double>& values() const { return values_; }
  double x0() const { return x0_; }
  double dx() const { return dx_; }

 private:
  // The table at x and, in *slope, its derivative (0 where it is clamped).
  double Evaluate(double x, double* slope) const {
    const int n = static_cast<int>(values_.size());
    const double u = (x - x0_) / dx_;
    const int i = static_cast<int>(std::floor(u));
    const double local = u - double(i);  // in [0, 1)
    if (periodic_) {
      // One division for the four neighbours: the hot loop calls this six
      // times per derivative.
      int k0 = (i - 1) % n;
      if (k0 < 0) k0 += n;
      const int k1 = k0 + 1 == n ? 0 : k0 + 1, k2 = k1 + 1 == n ? 0 : k1 + 1;
      const int k3 = k2 + 1 == n ? 0 : k2 + 1;
      return CatmullRom(values_[k0], values_[k1], values_[k2], values_[k3], local, slope);
    }
    *slope = 0;
    if (u <= 0) return values_.front();
    if (u >= n - 1) return values_.back();
    auto at = [&](int k) { return values_[std::min(std::max(k, 0), n - 1)]; };
    return CatmullRom(at(i - 1), at(i), at(i + 1), at(i + 2), local, slope);
  }

  // The cubic through p1 and p2 at s in [0, 1], and its derivative in x.
  double CatmullRom(double p0, double p1, double p2, double p3, double s, double* slope) const {
    const double a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3;
    const double b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
    const double c = 0.5 * (p2 - p0);
    *slope = ((3.0 * a * s + 2.0 * b) * s + c) / dx_;
    return ((a * s + b) * s + c) * s + p1;
  }

  double x0_ = 0, dx_ = 1;
  std::vector<double> values_;
  bool periodic_ = false;
};

}  // namespace ejectid::model
