#include "model/run.h"

#include <fmt/format.h>

#include <cmath>

#include "common/atomic_write.h"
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

void WriteTrajectoryCsv(const DenseRun& run, const std::filesystem::path& file) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,vz_mps,nx_g,nz_g,"
           "fin_distance_m,dri\n";
    for (std::size_t i = 0; i < run.sim.samples.size(); ++i) {
      const Sample<double>& s = run.sim.samples[i];
      out << fmt::format("{:.4f},{},{:.5f},{:.5f},{:.5f},", s.t_s, static_cast<int>(s.phase), s.p_WC(0),
                         s.p_WC(1), s.p_WC(2));
      if (s.phase == Phase::kDescent) {
        out << ",,,";
      } else {
        const EulerDeg e = EulerFromRotation(s.R_WS);
        out << fmt::format("{:.4f},{:.4f},{:.4f},", s.theta_rad * 180.0 / M_PI, e.phi, e.psi);
      }
      out << fmt::format("{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n", s.v_WG(0), s.v_WG(2), s.nx_g, s.nz_g,
                         s.fin_distance_m, run.dri[i]);
    }
  });
}

void WriteEventsCsv(const SimResult<double>& sim, const std::filesystem::path& file) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "event,t_s\n";
    for (const auto& e : sim.events) out << fmt::format("{},{:.6f}\n", e.name, e.t_s);
  });
}

}  // namespace ejectid::model
