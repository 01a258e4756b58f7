#include "reports/run_folder.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "digitised/digitised_csv.h"

namespace ejectid::reports {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Every accessor takes the JSON path of the value so that an InputError
// names the exact field ("report.json: fit.parameters[2].sigma").
class JsonReader {
 public:
  explicit JsonReader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    throw InputError(file_ + ": " + path, what);
  }

  const json& Required(const json& j, const char* key, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object");
    auto it = j.find(key);
    if (it == j.end()) Fail(Join(path, key), "missing");
    return *it;
  }
  // nullptr when the key is absent or null: an optional part left out.
  const json* Optional(const json& j, const char* key) const {
    if (!j.is_object()) return nullptr;
    auto it = j.find(key);
    if (it == j.end() || it->is_null()) return nullptr;
    return &*it;
  }

  double Number(const json& v, const std::string& path) const {
    if (!v.is_number()) Fail(path, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(path, "not a finite number");
    return d;
  }
  double Number(const json& j, const char* key, const std::string& path) const {
    return Number(Required(j, key, path), Join(path, key));
  }
  std::optional<double> OptNumber(const json& j, const char* key,
                                  const std::string& path) const {
    const json* v = Optional(j, key);
    if (!v) return std::nullopt;
    return Number(*v, Join(path, key));
  }
  std::optional<int> OptInt(const json& j, const char* key, const std::string& path) const {
    const json* v = Optional(j, key);
    if (!v) return std::nullopt;
    if (!v->is_number_integer()) Fail(Join(path, key), "expected an integer");
    return v->get<int>();
  }
  std::optional<bool> OptBool(const json& j, const char* key, const std::string& path) const {
    const json* v = Optional(j, key);
    if (!v) return std::nullopt;
    if (!v->is_boolean()) Fail(Join(path, key), "expected true or false");
    return v->get<bool>();
  }
  std::string String(const json& j, const char* key, const std::string& path) const {
    const json& v = Required(j, key, path);
    if (!v.is_string()) Fail(Join(path, key), "expected a string");
    return v.get<std::string>();
  }
  std::string OptString(const json& j, const char* key, const std::string& path) const {
    const json* v = Optional(j, key);
    if (!v) return "";
    if (!v->is_string()) Fail(Join(path, key), "expected a string");
    return v->get<std::string>();
  }
  // An optional array: empty when absent.
  const json& OptArray(const json& j, const char* key, const std::string& path) const {
    static const json kEmpty = json::array();
    const json* v = Optional(j, key);
    if (!v) return kEmpty;
    if (!v->is_array()) Fail(Join(path, key), "expected an array");
    return *v;
  }
  std::map<std::string, double> NumberMap(const json& j, const char* key,
                                          const std::string& path) const {
    std::map<std::string, double> out;
    const json* v = Optional(j, key);
    if (!v) return out;
    if (!v->is_object()) Fail(Join(path, key), "expected an object");
    for (auto it = v->begin(); it != v->end(); ++it)
      out[it.key()] = Number(it.value(), Join(Join(path, key), it.key().c_str()));
    return out;
  }

  static std::string Join(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }
  static std::string Index(const std::string& path, size_t i) {
    return fmt::format("{}[{}]", path, i);
  }

 private:
  std::string file_;
};

ParameterEstimate ReadParameter(const JsonReader& r, const json& p, const std::string& path) {
  ParameterEstimate e;
  e.name = r.String(p, "name", path);
  // null is how nlohmann-json writes NaN: a fit that failed still gets a report.
  const json& value = r.Required(p, "value", path);
  e.value = value.is_null() ? std::nan("") : r.Number(value, JsonReader::Join(path, "value"));
  e.sigma = r.OptNumber(p, "sigma", path);
  e.sigma_raw = r.OptNumber(p, "sigma_raw", path);
  e.unit = r.OptString(p, "unit", path);
  e.nominal = r.OptNumber(p, "nominal", path);
  if (const json* ci = r.Optional(p, "ci95")) {
    const std::string ci_path = JsonReader::Join(path, "ci95");
    if (!ci->is_array() || ci->size() != 2) r.Fail(ci_path, "expected [lo, hi]");
    if (!(*ci)[0].is_null() && !(*ci)[1].is_null()) {
      e.ci95_lo = r.Number((*ci)[0], JsonReader::Index(ci_path, 0));
      e.ci95_hi = r.Number((*ci)[1], JsonReader::Index(ci_path, 1));
    }
  }
  e.determined = r.OptBool(p, "determined", path).value_or(true);
  return e;
}

void ReadFit(const JsonReader& r, const json& fit, RunReport& out) {
  const std::string path = "fit";
  if (!fit.is_object()) r.Fail(path, "expected an object");
  out.converged = r.OptBool(fit, "converged", path);
  out.n_obs = r.OptInt(fit, "n_obs", path);
  out.rms = r.NumberMap(fit, "rms", path);
  const json& params = r.Required(fit, "parameters", path);
  if (!params.is_array()) r.Fail("fit.parameters", "expected an array");
  for (size_t i = 0; i < params.size(); ++i)
    out.parameters.push_back(ReadParameter(r, params[i], JsonReader::Index("fit.parameters", i)));
  const json& fixed = r.OptArray(fit, "fixed", path);
  for (size_t i = 0; i < fixed.size(); ++i) {
    const std::string p = JsonReader::Index("fit.fixed", i);
    out.fixed.push_back({r.String(fixed[i], "name", p), r.Number(fixed[i], "value", p),
                         r.OptString(fixed[i], "unit", p)});
  }
  if (const json* c = r.Optional(fit, "correlation")) {
    Correlation corr;
    const json& names = r.Required(*c, "names", "fit.correlation");
    const json& matrix = r.Required(*c, "matrix", "fit.correlation");
    if (!names.is_array()) r.Fail("fit.correlation.names", "expected an array");
    for (size_t i = 0; i < names.size(); ++i) {
      if (!names[i].is_string())
        r.Fail(JsonReader::Index("fit.correlation.names", i), "expected a string");
      corr.names.push_back(names[i].get<std::string>());
    }
    if (!matrix.is_array() || matrix.size() != corr.names.size())
      r.Fail("fit.correlation.matrix",
             fmt::format("expected {} rows, one per name", corr.names.size()));
    for (size_t i = 0; i < matrix.size(); ++i) {
      const std::string row_path = JsonReader::Index("fit.correlation.matrix", i);
      if (!matrix[i].is_array() || matrix[i].size() != corr.names.size())
        r.Fail(row_path, fmt::format("expected {} values", corr.names.size()));
      std::vector<double> row;
      for (size_t k = 0; k < matrix[i].size(); ++k) {
        // null (NaN): a correlation the fit could not compute.
        const double v = matrix[i][k].is_null()
                             ? std::nan("")
                             : r.Number(matrix[i][k], JsonReader::Index(row_path, k));
        if (std::abs(v) > 1.0 + 1e-9) r.Fail(JsonReader::Index(row_path, k), "not in [-1, 1]");
        row.push_back(v);
      }
      corr.matrix.push_back(std::move(row));
    }
    out.correlation = std::move(corr);
  }
  const json& und = r.OptArray(fit, "undetermined", path);
  for (size_t i = 0; i < und.size(); ++i) {
    const std::string p = JsonReader::Index("fit.undetermined", i);
    Undetermined u;
    const json& names = r.OptArray(und[i], "parameters", p);
    for (size_t k = 0; k < names.size(); ++k) {
      if (!names[k].is_string())
        r.Fail(JsonReader::Index(p + ".parameters", k), "expected a string");
      u.parameters.push_back(names[k].get<std::string>());
    }
    u.direction = r.OptString(und[i], "direction", p);
    out.undetermined.push_back(std::move(u));
  }
  if (const json* m = r.Optional(fit, "multistart")) {
    out.multistart_starts = r.OptInt(*m, "starts", "fit.multistart");
    out.multistart_agreed = r.OptInt(*m, "agreed", "fit.multistart");
  }
  out.fit_message = r.OptString(fit, "message", path);
}

void ReadDiagnosis(const JsonReader& r, const json& d, RunReport& out) {
  const std::string path = "diagnosis";
  if (!d.is_object()) r.Fail(path, "expected an object");
  const json& mm = r.OptArray(d, "mismatch", path);
  for (size_t i = 0; i < mm.size(); ++i) {
    const std::string p = JsonReader::Index("diagnosis.mismatch", i);
    MismatchWindow w;
    w.channel = r.String(mm[i], "channel", p);
    w.t_start_s = r.Number(mm[i], "t_start_s", p);
    w.t_end_s = r.Number(mm[i], "t_end_s", p);
    if (w.t_end_s < w.t_start_s) r.Fail(p + ".t_end_s", "before t_start_s");
    w.phase = r.OptString(mm[i], "phase", p);
    w.reason = r.OptString(mm[i], "reason", p);
    out.mismatch.push_back(std::move(w));
  }
  const json& added = r.OptArray(d, "effects_added", path);
  for (size_t i = 0; i < added.size(); ++i) {
    const std::string p = JsonReader::Index("diagnosis.effects_added", i);
    EffectAdded e;
    e.id = r.String(added[i], "id", p);
    e.explanation = r.OptString(added[i], "explanation", p);
    const json& params = r.OptArray(added[i], "parameters", p);
    for (size_t k = 0; k < params.size(); ++k)
      e.parameters.push_back(ReadParameter(r, params[k], JsonReader::Index(p + ".parameters", k)));
    e.rms_after = r.NumberMap(added[i], "rms_after", p);
    e.delta_bic = r.OptNumber(added[i], "delta_bic", p);
    out.effects_added.push_back(std::move(e));
  }
  const json& cands = r.OptArray(d, "candidates", path);
  for (size_t i = 0; i < cands.size(); ++i) {
    const std::string p = JsonReader::Index("diagnosis.candidates", i);
    Candidate c;
    c.id = r.String(cands[i], "id", p);
    c.physics = r.OptString(cands[i], "physics", p);
    c.score = r.OptNumber(cands[i], "score", p);
    c.p_value = r.OptNumber(cands[i], "p_value", p);
    c.distinguishable = r.OptBool(cands[i], "distinguishable", p);
    c.decision = r.OptString(cands[i], "decision", p);
    c.reason = r.OptString(cands[i], "reason", p);
    out.candidates.push_back(std::move(c));
  }
  if (const json* f = r.Optional(d, "fallback")) {
    const std::string p = "diagnosis.fallback";
    Fallback fb;
    fb.description = r.OptString(*f, "description", p);
    fb.axis = r.OptString(*f, "axis", p);
    fb.unit = r.OptString(*f, "unit", p);
    fb.t_start_s = r.OptNumber(*f, "t_start_s", p);
    fb.t_end_s = r.OptNumber(*f, "t_end_s", p);
    fb.size = r.OptNumber(*f, "size", p);
    out.fallback = std::move(fb);
  }
  out.outcome = r.OptString(d, "outcome", path);
  out.verdict = r.OptString(d, "verdict", path);
}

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
  CsvTable(const fs::path& file, const std::vector<std::string>& required)
      : name_(file.string()) {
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
            throw InputError(fmt::format("{}:{}", name_, line_no),
                             fmt::format("missing column '{}'", c));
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
  const std::string& Text(size_t row, const std::string& col) const {
    return rows_[row][column_.at(col)];
  }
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

std::vector<ResidualRow> ReadResiduals(const fs::path& file) {
  CsvTable t(file, {"fit", "t_s", "channel", "measured", "simulated", "residual",
                    "standardised", "phase"});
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

}  // namespace

std::vector<TrajectoryRow> ReadTrajectoryCsv(const fs::path& file) {
  CsvTable t(file, {"t_s", "phase", "x_m", "y_m", "z_m", "theta_deg", "phi_deg", "psi_deg",
                    "vx_mps", "vz_mps", "nx_g", "nz_g", "fin_distance_m", "dri"});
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
    rows.push_back({s.t_s, s.x_m, s.z_m, s.theta_deg, s.sigma_x_m, s.sigma_z_m,
                    s.sigma_theta_deg, s.status == digitised::SampleStatus::kSuspect});
  if (rows.empty()) throw InputError(file.string(), "no samples");
  return rows;
}

std::vector<Event> ReadEvents(const fs::path& file) {
  CsvTable t(file, {"event", "t_s"});
  std::vector<Event> events;
  for (size_t i = 0; i < t.size(); ++i) events.push_back({t.Text(i, "event"), t.Number(i, "t_s")});
  return events;
}

}  // namespace

RunReport ParseRunReport(const std::string& text, const std::string& name) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(name, fmt::format("not valid JSON: {}", e.what()));
  }
  const JsonReader r(name);
  if (!j.is_object()) r.Fail("(top level)", "expected an object");
  RunReport out;
  out.format = r.String(j, "format", "");
  if (out.format.rfind("ejectid-report/", 0) != 0)
    r.Fail("format", fmt::format("'{}' is not an ejectid-report format", out.format));
  out.case_id = r.String(j, "case", "");
  out.seat = r.OptString(j, "seat", "");
  if (const json* f = r.Optional(j, "flight")) {
    FlightSummary fl;
    fl.speed_mps = r.Number(*f, "speed_mps", "flight");
    fl.alpha_deg = r.OptNumber(*f, "alpha_deg", "flight").value_or(0.0);
    fl.pitch_deg = r.OptNumber(*f, "pitch_deg", "flight").value_or(0.0);
    fl.bank_deg = r.OptNumber(*f, "bank_deg", "flight").value_or(0.0);
    fl.altitude_m = r.OptNumber(*f, "altitude_m", "flight").value_or(0.0);
    fl.wind_mps = r.OptNumber(*f, "wind_mps", "flight");
    out.flight = fl;
  }
  ReadFit(r, r.Required(j, "fit", ""), out);
  if (const json* d = r.Optional(j, "diagnosis")) ReadDiagnosis(r, *d, out);
  const json& events = r.OptArray(j, "events", "");
  for (size_t i = 0; i < events.size(); ++i) {
    const std::string p = JsonReader::Index("events", i);
    out.events.push_back({r.String(events[i], "event", p), r.Number(events[i], "t_s", p)});
  }
  if (const json* l = r.Optional(j, "loads")) {
    Loads loads;
    loads.peak_nz_g = r.OptNumber(*l, "peak_nz_g", "loads");
    loads.peak_nx_g = r.OptNumber(*l, "peak_nx_g", "loads");
    loads.dri = r.OptNumber(*l, "dri", "loads");
    loads.fin_min_distance_m = r.OptNumber(*l, "fin_min_distance_m", "loads");
    loads.fin_min_t_s = r.OptNumber(*l, "fin_min_t_s", "loads");
    out.loads = loads;
  }
  return out;
}

RunFolder ReadRunFolder(const fs::path& dir) {
  RunFolder run;
  run.dir = dir;
  const fs::path json_file = dir / "report.json";
  run.report = ParseRunReport(ReadWholeFile(json_file), json_file.string());
  run.residuals = ReadResiduals(dir / "residuals.csv");
  run.digitised = ReadDigitisedRows(dir / "digitised.csv");
  if (fs::exists(dir / "trajectory_nominal.csv"))
    run.trajectory_nominal = ReadTrajectoryCsv(dir / "trajectory_nominal.csv");
  if (fs::exists(dir / "trajectory_final.csv"))
    run.trajectory_final = ReadTrajectoryCsv(dir / "trajectory_final.csv");
  run.events = fs::exists(dir / "events.csv") ? ReadEvents(dir / "events.csv") : run.report.events;
  std::sort(run.events.begin(), run.events.end(),
            [](const Event& a, const Event& b) { return a.t_s < b.t_s; });
  std::error_code ec;
  if (fs::is_directory(dir / "frames", ec)) {
    for (const auto& entry : fs::directory_iterator(dir / "frames", ec))
      if (entry.is_regular_file() && entry.path().extension() == ".png")
        run.frames.push_back(entry.path());
    std::sort(run.frames.begin(), run.frames.end());
  }
  return run;
}

}  // namespace ejectid::reports
