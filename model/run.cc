#include "model/run.h"

#include <fmt/format.h>

#include <cmath>

#include "model/loads.h"

namespace ejectid::model {

DenseRun RunDense(const SeatDefinition& def, const ParamVector<double>& p, const Flight& flight,
                  const std::vector<ExtraLoad<double>>& extra, double t_end_s, double dt_s, double step_s) {
  std::vector<double> times;
  const int n = static_cast<int>(std::floor(t_end_s / dt_s + 1e-9));
  for (int i = 0; i <= n; ++i) times.push_back(i * dt_s);
  SimOptions opt;
  opt.step_s = step_s;
  opt.t_end_s = t_end_s;
  opt.loads = true;
  DenseRun run;
  run.sim = Simulate<double>(def, p, flight, extra, times, opt);
  std::vector<double> t, nz;
  for (const auto& s : run.sim.samples) {
    t.push_back(s.t_s);
    nz.push_back(s.phase == Phase::kDescent ? 0.0 : s.nz_g);
  }
  run.dri = DynamicResponseIndex(t, nz);
  return run;
}

EulerDeg EulerFromRotation(const Mat3<double>& r) {
  constexpr double kRad = 180.0 / M_PI;
  EulerDeg e;
  e.psi = std::atan2(r(1, 0), r(0, 0)) * kRad;
  e.theta = std::asin(std::max(-1.0, std::min(1.0, r(2, 0)))) * kRad;
  e.phi = std::atan2(r(2, 1), r(2, 2)) * kRad;
  return e;
}

}  // namespace ejectid::model
