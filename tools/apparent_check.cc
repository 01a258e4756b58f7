// How well the observation model (identify/apparent_pose.h) says what the
// digitiser saw on a rendered film: the truth's run (one truth effect, at
// the record's times) seen as C and its pitch, and as the record's rigid
// fit in the plane would see it, each against the digitised record; RMS
// per 0.2 s window and channel. For effects that leave the time base alone.
//   apparent_check EFFECT VALUE DIGITISED.csv
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "digitised/digitised_csv.h"
#include "identify/apparent_pose.h"
#include "model/seat_definition.h"
#include "model/simulator.h"
#include "synthetic/truth_effects.h"

int main(int argc, char** argv) {
  using namespace ejectid;
  if (argc != 4) {
    std::fprintf(stderr, "usage: apparent_check EFFECT VALUE DIGITISED.csv\n");
    return 2;
  }
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, 0.0, 500.0);
  if (std::string(argv[1]) != "none")
    synthetic::ApplyTruthEffect(*synthetic::FindTruthEffect(argv[1]), std::atof(argv[2]), &truth);
  const digitised::Record rec = digitised::ReadDigitised(argv[3]);
  if (!rec.pose) {
    std::fprintf(stderr, "%s: no '# pose:' comment\n", argv[3]);
    return 2;
  }
  std::vector<double> t;
  for (const auto& s : rec.samples) t.push_back(s.t_s);
  model::SimOptions opt;
  opt.t_end_s = t.back() + 1e-3;
  const auto sim = model::Simulate<double>(seat, truth.p, truth.flight, truth.extra, t, opt);
  std::printf("window_s    n   | C, pitch: x_mm  z_mm  th_deg | seen: x_mm  z_mm  th_deg | roll_deg y_mm\n");
  for (double w0 = -0.2; w0 < t.back(); w0 += 0.2) {
    double a[3] = {0, 0, 0}, b[3] = {0, 0, 0}, roll = 0, y = 0;
    int n = 0;
    for (std::size_t k = 0; k < sim.samples.size(); ++k) {
      if (t[k] < w0 || t[k] >= w0 + 0.2) continue;
      const auto& s = sim.samples[k];
      const auto& m = rec.samples[k];
      const auto seen =
          identify::ApparentPose<double>(*rec.pose, m.pose_targets, s.p_WC, s.R_WS, s.theta_rad);
      const double own[3] = {s.p_WC(0), s.p_WC(2), s.theta_rad * 180 / M_PI};
      const double app[3] = {seen.x_m, seen.z_m, seen.theta_rad * 180 / M_PI};
      const double meas[3] = {m.x_m, m.z_m, m.theta_deg};
      for (int c = 0; c < 3; ++c) {
        a[c] += std::pow(meas[c] - own[c], 2);
        b[c] += std::pow(meas[c] - app[c], 2);
      }
      roll = std::atan2(s.R_WS(2, 1), s.R_WS(1, 1)) * 180 / M_PI;
      y = s.p_WC(1);
      ++n;
    }
    if (!n) continue;
    auto r = [&](double v, double scale) { return std::sqrt(v / n) * scale; };
    std::printf("%5.1f-%4.1f %4d   | %12.2f %5.2f %7.3f | %10.2f %5.2f %7.3f | %7.1f %6.0f\n", w0, w0 + 0.2,
                n, r(a[0], 1e3), r(a[1], 1e3), r(a[2], 1), r(b[0], 1e3), r(b[1], 1e3), r(b[2], 1), roll,
                y * 1e3);
  }
  return 0;
}
