// The run folder's CSVs and the folder as a whole (report.json's text is
// report_json.cc's).
#include "run_folder/run_folder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "digitised/digitised_csv.h"

namespace ejectid::run_folder {
namespace fs = std::filesystem;

namespace {

std::string ReadWholeFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "missing or unreadable");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A small CSV table: a header naming columns, comma-separated rows, lines
// beginning with '#' skipped. No quoting: none of the run's CSVs need it.
class CsvTable {
 public:
  CsvTable(const fs::path& file, const std::vector<std::string>& required) : name_(file.string()) {
    std::istringstream in(ReadWholeFile(file));
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      if (header_.empty()) {
        header_ = Split(line);
        for (size_t i = 0; i < header_.size(); ++i) column_[header_[i]] = i;
        for (const auto& c : required)
          if (!column_.count(c))
            throw InputError(fmt::format("{}:{}", name_, line_no), fmt::format("missing column '{}'", c));
        continue;
      }
      auto fields = Split(line);
      if (fields.size() != header_.size())
        throw InputError(fmt::format("{}:{}", name_, line_no),
                         fmt::format("{} fields, header has {}", fields.size(), header_.size()));
      rows_.push_back(std::move(fields));
      line_numbers_.push_back(line_no);
    }
    if (header_.empty()) throw InputError(name_, "empty: no header");
  }

  size_t size() const { return rows_.size(); }
  const std::string& Text(size_t row, const std::string& col) const { return rows_[row][column_.at(col)]; }
  double Number(size_t row, const std::string& col) const {
    const std::string& s = Text(row, col);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
      throw InputError(fmt::format("{}:{}", name_, line_numbers_[row]),
                       fmt::format("column '{}': '{}' is not a finite number", col, s));
    return v;
  }
  // An empty field is NaN: the model leaves attitude blank under the
  // parachute, where it does not track it.
  double OptNumber(size_t row, const std::string& col) const {
    return Text(row, col).empty() ? std::nan("") : Number(row, col);
  }
  [[noreturn]] void Fail(size_t row, const std::string& what) const {
    throw InputError(fmt::format("{}:{}", name_, line_numbers_[row]), what);
  }

 private:
  static std::vector<std::string> Split(const std::string& line) {
    std::vector<std::string> out;
    std::string field;
    std::istringstream s(line);
    while (std::getline(s, field, ',')) out.push_back(field);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
  }

  std::string name_;
  std::vector<std::string> header_;
  std::map<std::string, size_t> column_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<int> line_numbers_;
};

}  // namespace

void WriteResidualsCsv(const std::vector<ResidualRow>& rows, const fs::path& file) {
  WriteFileAtomically(file, [&](std::ostream& os) {
    os << "fit,t_s,channel,measured,simulated,residual,standardised,phase\n";
    for (const ResidualRow& r : rows)
      os << fmt::format("{},{:.6f},{},{:.6f},{:.6f},{:.6f},{:.4f},{}\n", r.fit, r.t_s, r.channel, r.measured,
                        r.simulated, r.residual, r.standardised, r.phase);
  });
}

std::vector<ResidualRow> ReadResidualsCsv(const fs::path& file) {
  CsvTable t(file, {"fit", "t_s", "channel", "measured", "simulated", "residual", "standardised", "phase"});
  std::vector<ResidualRow> rows;
  for (size_t i = 0; i < t.size(); ++i) {
    ResidualRow r;
    r.fit = t.Text(i, "fit");
    r.t_s = t.Number(i, "t_s");
    r.channel = t.Text(i, "channel");
    if (r.channel != "x_m" && r.channel != "z_m" && r.channel != "theta_deg")
      t.Fail(i, fmt::format("column 'channel': unknown channel '{}'", r.channel));
    r.measured = t.Number(i, "measured");
    r.simulated = t.Number(i, "simulated");
    r.residual = t.Number(i, "residual");
    r.standardised = t.Number(i, "standardised");
    r.phase = t.Text(i, "phase");
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<TrajectoryRow> ReadTrajectoryCsv(const fs::path& file) {
  CsvTable t(file, {"t_s", "phase", "x_m", "y_m", "z_m", "theta_deg", "phi_deg", "psi_deg", "vx_mps",
                    "vz_mps", "nx_g", "nz_g", "fin_distance_m", "dri"});
  std::vector<TrajectoryRow> rows;
  for (size_t i = 0; i < t.size(); ++i) {
    TrajectoryRow r;
    r.t_s = t.Number(i, "t_s");
    if (!rows.empty() && r.t_s <= rows.back().t_s) t.Fail(i, "column 't_s': not increasing");
    r.phase = t.Text(i, "phase");
    r.x_m = t.Number(i, "x_m");
    r.y_m = t.Number(i, "y_m");
    r.z_m = t.Number(i, "z_m");
    r.theta_deg = t.OptNumber(i, "theta_deg");
    r.phi_deg = t.OptNumber(i, "phi_deg");
    r.psi_deg = t.OptNumber(i, "psi_deg");
    r.vx_mps = t.Number(i, "vx_mps");
    r.vz_mps = t.Number(i, "vz_mps");
    r.nx_g = t.Number(i, "nx_g");
    r.nz_g = t.Number(i, "nz_g");
    r.fin_distance_m = t.Number(i, "fin_distance_m");
    r.dri = t.Number(i, "dri");
    rows.push_back(r);
  }
  return rows;
}

std::vector<BandRow> ReadBandsCsv(const fs::path& file) {
  CsvTable t(file, {"t_s", "quantity", "p05", "p50", "p95"});
  std::vector<BandRow> rows;
  for (size_t i = 0; i < t.size(); ++i) {
    BandRow r{t.Number(i, "t_s"), t.Text(i, "quantity"), t.Number(i, "p05"), t.Number(i, "p50"),
              t.Number(i, "p95")};
    if (!(r.p05 <= r.p50 && r.p50 <= r.p95)) t.Fail(i, "percentiles not ordered p05 <= p50 <= p95");
    rows.push_back(std::move(r));
  }
  return rows;
}

namespace {

// The spec's digitised CSV through its own reader, which owns validation.
std::vector<DigitisedRow> ReadDigitisedRows(const fs::path& file) {
  if (!fs::exists(file)) throw InputError(file.string(), "missing");
  std::vector<DigitisedRow> rows;
  for (const auto& s : digitised::ReadDigitised(file).samples)
    rows.push_back({s.t_s, s.x_m, s.z_m, s.theta_deg, s.sigma_x_m, s.sigma_z_m, s.sigma_theta_deg,
                    s.status == digitised::SampleStatus::kSuspect});
  if (rows.empty()) throw InputError(file.string(), "no samples");
  return rows;
}

}  // namespace

void WriteTrajectoryCsv(const model::DenseRun& run, const fs::path& file) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,vz_mps,nx_g,nz_g,"
           "fin_distance_m,dri\n";
    for (std::size_t i = 0; i < run.sim.samples.size(); ++i) {
      const model::Sample<double>& s = run.sim.samples[i];
      out << fmt::format("{:.4f},{},{:.5f},{:.5f},{:.5f},", s.t_s, static_cast<int>(s.phase), s.p_WC(0),
                         s.p_WC(1), s.p_WC(2));
      if (s.phase == model::Phase::kDescent) {
        out << ",,,";
      } else {
        const model::EulerDeg e = model::EulerFromRotation(s.R_WS);
        out << fmt::format("{:.4f},{:.4f},{:.4f},", s.theta_rad * 180.0 / M_PI, e.phi, e.psi);
      }
      out << fmt::format("{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n", s.v_WG(0), s.v_WG(2), s.nx_g, s.nz_g,
                         s.fin_distance_m, run.dri[i]);
    }
  });
}

void WriteEventsCsv(const model::SimResult<double>& sim, const fs::path& file) {
  WriteFileAtomically(file, [&](std::ostream& out) {
    out << "event,t_s\n";
    for (const auto& e : sim.events) out << fmt::format("{},{:.6f}\n", e.name, e.t_s);
  });
}

std::vector<Event> ReadEventsCsv(const fs::path& file) {
  CsvTable t(file, {"event", "t_s"});
  std::vector<Event> events;
  for (size_t i = 0; i < t.size(); ++i) events.push_back({t.Text(i, "event"), t.Number(i, "t_s")});
  return events;
}

namespace {

// The numbers after `prefix` in `line` ("dropped frames after: 2 23 61"):
// the count first, then the frames.
std::vector<int> FrameList(const std::string& line, const std::string& prefix) {
  std::istringstream in(line.substr(prefix.size()));
  std::vector<int> out;
  int count = 0;
  in >> count;
  for (int f; in >> f;) out.push_back(f);
  return out;
}

}  // namespace

FilmQa ParseFilmQa(const std::string& text) {
  FilmQa qa;
  std::istringstream in(text);
  bool in_missing = false;
  for (std::string line; std::getline(in, line);) {
    qa.lines.push_back(line);
    int a = 0, b = 0, c = 0, d = 0, e = 0;
    double x = 0, y = 0, u = 0, v = 0;
    if (std::sscanf(line.c_str(),
                    "calibration: %d survey targets, residual RMS %lf px (max %lf), %lf mm (max %lf)", &a, &x,
                    &y, &u, &v) == 5) {
      qa.survey_targets = a;
      qa.calib_rms_px = x, qa.calib_max_px = y, qa.calib_rms_mm = u, qa.calib_max_mm = v;
    } else if (line.rfind("ignition frame: ", 0) == 0) {
      qa.ignition = line.substr(16);
    } else if (std::sscanf(line.c_str(),
                           "frames: %d read of %d announced, %d unreadable; %d measured, %d of them suspect",
                           &a, &b, &c, &d, &e) == 5) {
      qa.frames_read = a, qa.frames_announced = b, qa.frames_unreadable = c, qa.measured = d, qa.suspect = e;
    } else if (std::sscanf(line.c_str(), "target noise (pooled): %lf px", &x) == 1) {
      qa.target_noise_px = x;
    } else if (line.rfind("duplicate frames: ", 0) == 0) {
      qa.duplicate_frames = FrameList(line, "duplicate frames: ");
    } else if (line.rfind("dropped frames after: ", 0) == 0) {
      qa.dropped_after_frames = FrameList(line, "dropped frames after: ");
    } else if (line == "not measured:") {
      in_missing = true;
      continue;
    } else if (line.rfind("note: ", 0) == 0) {
      qa.notes.push_back(line.substr(6));
    } else if (in_missing && line.rfind("  ", 0) == 0) {
      const auto colon = line.rfind(": ");
      if (colon != std::string::npos && std::sscanf(line.c_str() + colon + 2, "%d frames", &a) == 1)
        qa.not_measured.push_back({line.substr(2, colon - 2), a});
      continue;
    }
    in_missing = false;
  }
  return qa;
}

std::vector<fs::path> RunFolderOutputs() {
  return {"report.json",
          "report.html",
          "fitted.json",
          "residuals.csv",
          "digitised.csv",
          "trajectory_nominal.csv",
          "trajectory_final.csv",
          "events.csv",
          "digitise_qa.txt",
          "frames",
          "films"};
}

RunFolder ReadRunFolder(const fs::path& dir) {
  RunFolder run;
  run.dir = dir;
  const fs::path json_file = dir / "report.json";
  run.report = ParseRunReport(ReadWholeFile(json_file), json_file.string());
  run.residuals = ReadResidualsCsv(dir / "residuals.csv");
  run.digitised = ReadDigitisedRows(dir / "digitised.csv");
  if (fs::exists(dir / "trajectory_nominal.csv"))
    run.trajectory_nominal = ReadTrajectoryCsv(dir / "trajectory_nominal.csv");
  if (fs::exists(dir / "trajectory_final.csv"))
    run.trajectory_final = ReadTrajectoryCsv(dir / "trajectory_final.csv");
  run.events = fs::exists(dir / "events.csv") ? ReadEventsCsv(dir / "events.csv") : run.report.events;
  std::sort(run.events.begin(), run.events.end(),
            [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
  if (fs::exists(dir / "digitise_qa.txt")) run.qa = ParseFilmQa(ReadWholeFile(dir / "digitise_qa.txt"));
  std::error_code ec;
  if (fs::is_directory(dir / "frames", ec)) {
    for (const auto& entry : fs::directory_iterator(dir / "frames", ec))
      if (entry.is_regular_file() && entry.path().extension() == ".png") run.frames.push_back(entry.path());
    std::sort(run.frames.begin(), run.frames.end());
  }
  return run;
}

}  // namespace ejectid::run_folder
