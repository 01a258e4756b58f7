#pragma once
// Tables on a uniform grid, interpolated by Catmull-Rom cubics in the scalar
// type T: the segment is chosen from the value part, the interpolation is
// done in T, so derivatives with respect to the argument survive (as in
// ceres/cubic_interpolation.h). No floor of a Jet.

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

  template <typename T>
  T operator()(const T& x) const {
    const int n = static_cast<int>(values_.size());
    const double u = (ValuePart(x) - x0_) / dx_;
    int i = static_cast<int>(std::floor(u));
    T local = (x - x0_) / dx_ - double(i);  // in [0, 1) by value
    if (periodic_) {
      // One division for the four neighbours: the hot loop calls this six
      // times per derivative.
      int k0 = (i - 1) % n;
      if (k0 < 0) k0 += n;
      const int k1 = k0 + 1 == n ? 0 : k0 + 1, k2 = k1 + 1 == n ? 0 : k1 + 1;
      const int k3 = k2 + 1 == n ? 0 : k2 + 1;
      return CatmullRom(values_[k0], values_[k1], values_[k2], values_[k3], local);
    }
    if (u <= 0) return T(values_.front());
    if (u >= n - 1) return T(values_.back());
    auto at = [&](int k) { return values_[std::min(std::max(k, 0), n - 1)]; };
    return CatmullRom(at(i - 1), at(i), at(i + 1), at(i + 2), local);
  }

  const std::vector<double>& values() const { return values_; }
  double x0() const { return x0_; }
  double dx() const { return dx_; }

 private:
  template <typename T>
  static T CatmullRom(double p0, double p1, double p2, double p3, const T& s) {
    const double a = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3;
    const double b = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
    const double c = 0.5 * (p2 - p0);
    return ((a * s + b) * s + c) * s + p1;
  }

  double x0_ = 0, dx_ = 1;
  std::vector<double> values_;
  bool periodic_ = false;
};

}  // namespace ejectid::model
