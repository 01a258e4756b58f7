#pragma once
// A digitised record scored against the truth `ejectid render` writes
// (DIR/truth beside DIR/case), frame by frame through the record's `frame`
// column, with the aims of issue 23 for another range's film: C within 1 cm
// RMS in each of x and z and pitch within 0.3 deg RMS (every row of the
// record), at least 95 % of the frames with every seat target in view
// measured (in view: at least half visible, truth/targets.csv's
// visible_fraction >= 0.5, behind no more smoke or glare than that; a
// duplicated frame, which repeats an exposure, does not count), each
// normalised error's sd (about its mean) within 1 +- 0.3, no frame more
// than 1 m off. The same aims as tests/oracle/film's score_digitised.py
// --aims range-b, on this renderer's truth layout.

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "case/case_file.h"
#include "digitised/digitised_csv.h"

namespace ejectid::testing {

struct FilmScore {
  int frames = 0;            // the film's, from truth/trajectory.csv
  int in_view = 0;           // not a duplicate, every seat target at least half visible
  int measured_in_view = 0;  // of those, with a row in the record
  int rows = 0, unmatched = 0;
  double rms[3] = {0, 0, 0}, bias[3] = {0, 0, 0};  // x (m), z (m), theta (deg)
  double norm_sd[3] = {0, 0, 0}, norm_mean[3] = {0, 0, 0};
  int far = 0;  // rows more than 1 m off
  double measured_frac() const { return in_view > 0 ? double(measured_in_view) / in_view : 0; }
  bool AimsMet() const {
    bool ok =
        rows > 0 && rms[0] <= 0.01 && rms[1] <= 0.01 && rms[2] <= 0.3 && measured_frac() >= 0.95 && far == 0;
    for (double s : norm_sd) ok = ok && std::abs(s - 1) <= 0.3;
    return ok;
  }
  std::string Report() const {
    return fmt::format(
        "frames {}, in view {}, measured {} ({:.1f} %); rows {} (unmatched {})\n"
        "  C x RMS {:.2f} mm (bias {:+.2f}), z RMS {:.2f} mm (bias {:+.2f}), pitch RMS {:.3f} deg (bias "
        "{:+.3f})\n"
        "  normalised sd x {:.2f} z {:.2f} theta {:.2f} (means {:+.2f} {:+.2f} {:+.2f}); rows > 1 m off: {}\n"
        "aims {}\n",
        frames, in_view, measured_in_view, 100 * measured_frac(), rows, unmatched, 1e3 * rms[0],
        1e3 * bias[0], 1e3 * rms[1], 1e3 * bias[1], rms[2], bias[2], norm_sd[0], norm_sd[1], norm_sd[2],
        norm_mean[0], norm_mean[1], norm_mean[2], far, AimsMet() ? "met" : "NOT met");
  }
};

inline std::vector<std::vector<std::string>> ReadCsvRows(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file.string());
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// `render_dir`: what `ejectid render --out` wrote (case/ and truth/).
inline FilmScore ScoreFilm(const std::filesystem::path& render_dir,
                           const std::filesystem::path& digitised_csv) {
  namespace fs = std::filesystem;
  const fs::path truth_dir = render_dir / "truth";
  const cases::Case c = cases::ReadCase(render_dir / "case");
  std::set<std::string> seat;
  for (const cases::SeatTarget& t : c.targets) seat.insert(t.name);
  std::set<int> duplicated;
  {
    std::ifstream in(truth_dir / "film.json");
    const nlohmann::json film = nlohmann::json::parse(in);
    for (int f : film.at("duplicated_frames")) duplicated.insert(f);
  }
  std::map<int, std::array<double, 3>> truth;  // frame -> x, z, theta
  for (const auto& r : ReadCsvRows(truth_dir / "trajectory.csv"))
    truth[std::stoi(r.at(0))] = {std::stod(r.at(2)), std::stod(r.at(3)), std::stod(r.at(4))};
  std::map<int, int> visible;  // frame -> seat targets visible
  for (const auto& r : ReadCsvRows(truth_dir / "targets.csv"))
    if (seat.count(r.at(1)) && std::stod(r.at(4)) >= 0.5) ++visible[std::stoi(r.at(0))];
  FilmScore s;
  s.frames = static_cast<int>(truth.size());
  std::set<int> in_view;
  for (const auto& [f, p] : truth)
    if (!duplicated.count(f) && visible[f] == static_cast<int>(seat.size())) in_view.insert(f);
  s.in_view = static_cast<int>(in_view.size());
  const digitised::Record rec = digitised::ReadDigitised(digitised_csv);
  std::vector<std::array<double, 3>> err, norm;
  for (const digitised::Sample& smp : rec.samples) {
    ++s.rows;
    const auto it = smp.extra.find("frame");
    const auto t = it == smp.extra.end() ? truth.end() : truth.find(std::stoi(it->second));
    if (t == truth.end()) {
      ++s.unmatched;
      continue;
    }
    s.measured_in_view += in_view.count(t->first) ? 1 : 0;
    const std::array<double, 3> e = {smp.x_m - t->second[0], smp.z_m - t->second[1],
                                     smp.theta_deg - t->second[2]};
    err.push_back(e);
    norm.push_back({e[0] / smp.sigma_x_m, e[1] / smp.sigma_z_m, e[2] / smp.sigma_theta_deg});
    s.far += std::hypot(e[0], e[1]) > 1.0;
  }
  const double n = static_cast<double>(err.size());
  for (int k = 0; k < 3 && n > 1; ++k) {
    double ss = 0, sum = 0, nsum = 0, nss = 0;
    for (size_t i = 0; i < err.size(); ++i) {
      ss += err[i][k] * err[i][k];
      sum += err[i][k];
      nsum += norm[i][k];
    }
    s.rms[k] = std::sqrt(ss / n);
    s.bias[k] = sum / n;
    s.norm_mean[k] = nsum / n;
    for (size_t i = 0; i < norm.size(); ++i) nss += std::pow(norm[i][k] - s.norm_mean[k], 2);
    s.norm_sd[k] = std::sqrt(nss / (n - 1));
  }
  return s;
}

}  // namespace ejectid::testing
