// Band coverage on a rendered case (docs/accuracy/bands.md):
//
//   ejectid render --out R
//   ejectid digitise R/case --out D
//   ejectid identify R/case --digitised D/digitised.csv --out I
//   ejectid simulate --case R/case --params I/fitted.json --samples 200 --t-end 1.5 --out S
//   band_check S/bands.csv R/truth/trajectory.csv I
//
// Prints how often the 5-95 % bands of x, z and pitch of C contain the true
// trajectory (the renderer's, at every frame's mid-exposure time from
// ignition on), and the film's digitised samples (those the fit used:
// before seat-man separation, suspect ones with 3x sigma) both in the
// parameter-only band and in the band widened by the noise the fit states
// for them (sigma x report.json's fit.noise_scale), shifted by the fitted
// film offsets.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/input_error.h"
#include "digitised/digitised_csv.h"
#include "run_folder/run_folder.h"
#include "tests/bands/coverage.h"

namespace {

using namespace ejectid;

// bands.csv back into model::Bands (one time grid shared by the quantities).
model::Bands BandsFromCsv(const std::string& file) {
  const std::vector<run_folder::BandRow> rows = run_folder::ReadBandsCsv(file);
  std::map<std::string, int> quantity;
  for (int q = 0; q < model::kNumBandQuantities; ++q) quantity[model::BandQuantityName(q)] = q;
  std::map<double, std::size_t> time_index;
  for (const auto& r : rows) time_index.emplace(r.t_s, 0);
  model::Bands b;
  for (auto& [t, i] : time_index) {
    i = b.t_s.size();
    b.t_s.push_back(t);
  }
  for (auto& q : b.points) q.resize(b.t_s.size());
  for (const auto& r : rows) {
    const auto it = quantity.find(r.quantity);
    if (it == quantity.end()) continue;
    b.points[it->second][time_index[r.t_s]] = {r.p05, r.p50, r.p95, 3};
  }
  return b;
}

struct Series {
  std::vector<double> t;
  std::array<std::vector<double>, 3> v;
};

// truth/trajectory.csv: frame,t_s,x_m,z_m,theta_deg (true mid-exposure time).
Series ReadTruth(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file, "cannot open");
  std::string line;
  std::getline(in, line);
  if (line != "frame,t_s,x_m,z_m,theta_deg") throw InputError(file, "unexpected header '" + line + "'");
  Series s;
  double prev = -1e9;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[5];
    for (auto& x : f) std::getline(ss, x, ',');
    const double t = std::stod(f[1]);
    if (t <= prev) continue;  // a duplicated frame repeats its row
    prev = t;
    s.t.push_back(t);
    for (int c = 0; c < 3; ++c) s.v[c].push_back(std::stod(f[2 + c]));
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: band_check BANDS.csv TRUTH_TRAJECTORY.csv IDENTIFY_RUN_DIR\n");
    return 2;
  }
  try {
    const model::Bands bands = BandsFromCsv(argv[1]);
    const Series truth = ReadTruth(argv[2]);
    const std::string run = argv[3];
    nlohmann::json report;
    std::ifstream(run + "/report.json") >> report;
    const auto& fit = report.at("fit");
    const double scale[3] = {fit.at("noise_scale").at("x_m").get<double>(),
                             fit.at("noise_scale").at("z_m").get<double>(),
                             fit.at("noise_scale").at("theta_deg").get<double>()};
    std::map<std::string, double> value;
    for (const auto& p : fit.at("parameters")) value[p.at("name")] = p.at("value").get<double>();
    const double offset[3] = {value["film_x_offset_m"], value["film_z_offset_m"],
                              value["film_theta_bias_deg"]};
    // The frame nuisances (0 when not fitted): measured x = x + offset +
    // tilt z, measured z = z (1 + z scale) + offset.
    const double tilt = value["film_frame_tilt_rad"], z_scale = value["film_z_scale"];
    double t_sep = 1e9;
    for (const auto& e : report.at("events"))
      if (e.at("event") == "seat_man_separation") t_sep = e.at("t_s").get<double>();
    const digitised::Record rec = digitised::ReadDigitised(run + "/digitised.csv");
    Series film;
    std::array<std::vector<double>, 3> sigma;
    for (const auto& m : rec.samples) {
      if (m.t_s < 0 || m.t_s >= t_sep - 0.01) continue;
      const double inflate = m.status == digitised::SampleStatus::kSuspect ? 3.0 : 1.0;
      film.t.push_back(m.t_s);
      // Into the model's frame: what the fitted nuisances say the seat did.
      const double z_model = (m.z_m - offset[1]) / (1 + z_scale);
      const double meas[3] = {m.x_m - offset[0] - tilt * z_model, z_model, m.theta_deg - offset[2]};
      const double sig[3] = {m.sigma_x_m, m.sigma_z_m, m.sigma_theta_deg};
      for (int c = 0; c < 3; ++c) {
        film.v[c].push_back(meas[c]);
        sigma[c].push_back(sig[c] * inflate * scale[c]);
      }
    }
    const double t_film_end = film.t.empty() ? 0 : film.t.back();
    Series in_span, beyond;
    for (std::size_t i = 0; i < truth.t.size(); ++i) {
      if (truth.t[i] < 0) continue;
      Series& s = truth.t[i] <= t_film_end ? in_span : beyond;
      s.t.push_back(truth.t[i]);
      for (int c = 0; c < 3; ++c) s.v[c].push_back(truth.v[c][i]);
    }
    const int quantity[3] = {model::kBandX, model::kBandZ, model::kBandTheta};
    const char* name[3] = {"x", "z", "pitch"};
    std::printf(
        "digitised samples used: %zu (0 to %.3f s); noise scale x %.3f z %.3f pitch %.3f; "
        "film offsets x %.4f m z %.4f m pitch %.4f deg, frame tilt %.2e rad, z scale %.2e\n\n",
        film.t.size(), t_film_end, scale[0], scale[1], scale[2], offset[0], offset[1], offset[2], tilt,
        z_scale);
    std::printf(
        "| channel | truth in band, film span | truth in band, after the film | median "
        "\\|standardised truth error\\| (0.67 if honest) | samples in parameter band | samples in "
        "predictive band |\n"
        "|---|---|---|---|---|---|\n");
    for (int c = 0; c < 3; ++c) {
      const testing::Count a = testing::CountInside(bands, quantity[c], in_span.t, in_span.v[c]);
      const testing::Count b = testing::CountInside(bands, quantity[c], beyond.t, beyond.v[c]);
      const std::vector<double> u = testing::Standardised(bands, quantity[c], in_span.t, in_span.v[c]);
      std::vector<double> au;
      for (double x : u) au.push_back(std::abs(x));
      std::sort(au.begin(), au.end());
      const double median_u = au.empty() ? NAN : au[au.size() / 2];
      const testing::Count p = testing::CountInside(bands, quantity[c], film.t, film.v[c]);
      const testing::Count q =
          testing::CountInsidePredictive(bands, quantity[c], film.t, film.v[c], sigma[c], 0.0);
      std::printf("| %s | %d/%d (%.1f %%) | %d/%d (%.1f %%) | %.2f | %d/%d (%.1f %%) | %d/%d (%.1f %%) |\n",
                  name[c], a.inside, a.total, 100 * a.Fraction(), b.inside, b.total, 100 * b.Fraction(),
                  median_u, p.inside, p.total, 100 * p.Fraction(), q.inside, q.total, 100 * q.Fraction());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "band_check: %s\n", e.what());
    return 1;
  }
  return 0;
}
