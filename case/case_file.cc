#include "case/case_file.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <system_error>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/text.h"
#include "common/yaml_reader.h"

namespace ejectid::cases {
namespace fs = std::filesystem;
namespace {

constexpr char kCaseFormat[] = "ejectid-case/1";
constexpr char kCaseFileName[] = "case.yaml";
// Survey points closer than this to the line through the two farthest
// apart (relative to their distance) cannot fix a plane's homography.
constexpr double kCollinearTolerance = 1e-6;

std::string ReadWholeFile(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw InputError(file.string(), "no such file");
  if (fs::is_directory(file, ec)) throw InputError(file.string(), "is a folder, expected a file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open for reading");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(file.string(), "read failed");
  return text;
}

// True when every point lies on one line: the plane y = 0 is then not
// pinned down and the camera cannot be calibrated from the survey.
bool Collinear(const std::vector<SurveyTarget>& survey) {
  size_t a = 0, b = 0;
  double best = 0;
  for (size_t i = 0; i < survey.size(); ++i)
    for (size_t j = i + 1; j < survey.size(); ++j) {
      const double d = std::hypot(survey[i].x_m - survey[j].x_m, survey[i].z_m - survey[j].z_m);
      if (d > best) best = d, a = i, b = j;
    }
  if (best == 0) return true;
  const double ux = (survey[b].x_m - survey[a].x_m) / best;
  const double uz = (survey[b].z_m - survey[a].z_m) / best;
  double off = 0;
  for (const SurveyTarget& p : survey)
    off = std::max(off, std::abs((p.x_m - survey[a].x_m) * uz - (p.z_m - survey[a].z_m) * ux));
  return off <= kCollinearTolerance * best;
}

// camera: the intrinsics and OpenCV's distortion coefficients.
CameraIntrinsics CameraOf(const YamlReader& r, const YAML::Node& cam) {
  r.RejectUnknownKeys(cam, "camera", {"fx", "fy", "cx", "cy", "dist"});
  CameraIntrinsics k;
  k.fx = r.Positive(cam, "camera", "fx");
  k.fy = r.Positive(cam, "camera", "fy");
  k.cx = r.Number(cam, "camera", "cx");
  k.cy = r.Number(cam, "camera", "cy");
  const YAML::Node dist = YamlReader::Find(cam, "dist");
  if (!dist.IsDefined() || dist.IsNull()) return k;
  if (!dist.IsSequence()) r.Fail("camera.dist", dist, "expected a list of numbers");
  for (size_t i = 0; i < dist.size(); ++i)
    k.dist.push_back(r.Number(dist[i], "camera.dist[" + std::to_string(i) + "]"));
  // The lengths OpenCV's distortion models accept.
  static const std::set<size_t> kLengths = {4, 5, 8, 12, 14};
  if (!kLengths.count(k.dist.size()))
    r.Fail("camera.dist", dist,
           "expected 4, 5, 8, 12 or 14 coefficients (k1 k2 p1 p2 [k3...]), got " +
               std::to_string(k.dist.size()));
  return k;
}

// survey: at least 4 named targets, not on one line.
std::vector<SurveyTarget> SurveyOf(const YamlReader& r, const YAML::Node& survey) {
  std::vector<SurveyTarget> out;
  std::set<std::string> names;
  for (size_t i = 0; i < survey.size(); ++i) {
    const std::string path = "survey[" + std::to_string(i) + "]";
    if (!survey[i].IsMap()) r.Fail(path, survey[i], "expected a map of fields");
    r.RejectUnknownKeys(survey[i], path, {"name", "x_m", "z_m", "radius_m", "u_px", "v_px"});
    SurveyTarget t;
    t.name = r.String(survey[i], path, "name");
    if (!names.insert(t.name).second)
      r.Fail(path + ".name", survey[i], "duplicate survey target name '" + t.name + "'");
    t.x_m = r.Number(survey[i], path, "x_m");
    t.z_m = r.Number(survey[i], path, "z_m");
    t.radius_m = r.Positive(survey[i], path, "radius_m");
    t.u_px = r.OptionalNumber(survey[i], path, "u_px");
    t.v_px = r.OptionalNumber(survey[i], path, "v_px");
    out.push_back(t);
  }
  if (out.size() < 4)
    r.Fail("survey", survey,
           "needs at least 4 targets to calibrate the camera, got " + std::to_string(out.size()));
  if (Collinear(out)) r.Fail("survey", survey, "targets lie on one line; they must span the plane y = 0");
  return out;
}

// targets: at least one named seat target.
std::vector<SeatTarget> TargetsOf(const YamlReader& r, const YAML::Node& targets) {
  std::vector<SeatTarget> out;
  std::set<std::string> names;
  for (size_t i = 0; i < targets.size(); ++i) {
    const std::string path = "targets[" + std::to_string(i) + "]";
    if (!targets[i].IsMap()) r.Fail(path, targets[i], "expected a map of fields");
    r.RejectUnknownKeys(targets[i], path, {"name", "x_es_m", "y_es_m", "z_es_m", "radius_m"});
    SeatTarget t;
    t.name = r.String(targets[i], path, "name");
    if (!names.insert(t.name).second)
      r.Fail(path + ".name", targets[i], "duplicate seat target name '" + t.name + "'");
    t.x_es_m = r.Number(targets[i], path, "x_es_m");
    t.y_es_m = r.Number(targets[i], path, "y_es_m");
    t.z_es_m = r.Number(targets[i], path, "z_es_m");
    t.radius_m = r.Positive(targets[i], path, "radius_m");
    out.push_back(t);
  }
  if (out.empty()) r.Fail("targets", targets, "needs at least one seat target");
  return out;
}

// flight: the aircraft's condition at ejection.
FlightCondition FlightOf(const YamlReader& r, const YAML::Node& flight) {
  r.RejectUnknownKeys(flight, "flight",
                      {"speed_mps", "alpha_deg", "pitch_deg", "bank_deg", "altitude_m", "wind_mps"});
  FlightCondition f;
  // A seat leaves an aircraft below Mach 3 or so; angles are plain degrees.
  f.speed_mps = r.InRange(flight, "flight", "speed_mps", 0, 1000);
  f.alpha_deg = r.InRange(flight, "flight", "alpha_deg", -180, 180);
  f.pitch_deg = r.InRange(flight, "flight", "pitch_deg", -180, 180);
  f.bank_deg = r.InRange(flight, "flight", "bank_deg", -180, 180);
  f.altitude_m = r.InRange(flight, "flight", "altitude_m", 0, 30000);
  f.wind_mps = r.OptionalNumber(flight, "flight", "wind_mps");
  return f;
}

Case FromYaml(const YAML::Node& root, const std::string& name) {
  const YamlReader r(name);
  r.RejectUnknownKeys(
      root, "", {"format", "id", "seat", "film", "camera", "survey", "targets", "flight", "atmosphere"});
  Case c;
  c.format = r.String(root, "", "format");
  if (c.format != kCaseFormat)
    r.Fail("format", YamlReader::Find(root, "format"),
           "unsupported format '" + c.format + "' (this reader knows " + kCaseFormat + ")");
  c.id = r.String(root, "", "id");
  if (YamlReader::Find(root, "seat").IsDefined()) c.seat = r.String(root, "", "seat");

  const YAML::Node film = r.Map(root, "", "film", true);
  r.RejectUnknownKeys(film, "film", {"file", "fps", "ignition_frame"});
  c.film_file = r.String(film, "film", "file");
  c.fps = r.Positive(film, "film", "fps");
  c.ignition_frame = r.OptionalNumber(film, "film", "ignition_frame");

  if (const YAML::Node cam = r.Map(root, "", "camera", false); cam.IsDefined()) c.camera = CameraOf(r, cam);
  c.survey = SurveyOf(r, r.Sequence(root, "", "survey"));
  c.targets = TargetsOf(r, r.Sequence(root, "", "targets"));
  c.flight = FlightOf(r, r.Map(root, "", "flight", true));
  if (const YAML::Node atm = r.Map(root, "", "atmosphere", false); atm.IsDefined()) {
    r.RejectUnknownKeys(atm, "atmosphere", {"temperature_K", "pressure_Pa"});
    Atmosphere a;
    a.temperature_K = r.Positive(atm, "atmosphere", "temperature_K");
    a.pressure_Pa = r.Positive(atm, "atmosphere", "pressure_Pa");
    c.atmosphere = a;
  }
  return c;
}

// Shortest text that reads back as the same double.
std::string Num(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// A YAML double-quoted scalar (also a JSON string): safe for any text.
std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string OptNum(const std::optional<double>& v) { return v ? Num(*v) : "null"; }

}  // namespace

Case ParseCase(const std::string& input, const std::string& name) {
  const YAML::Node root = LoadYaml(input, name);
  if (!root.IsMap()) throw InputError(name, "expected a map of fields at the top level");
  try {
    return FromYaml(root, name);
  } catch (const YAML::Exception& e) {
    // yaml-cpp throws on malformed node access; still the user's input.
    throw InputError(name + ":" + std::to_string(e.mark.line + 1), e.msg);
  }
}

Case ReadCase(const fs::path& dir_or_file) {
  std::error_code ec;
  const fs::path file = fs::is_directory(dir_or_file, ec) ? dir_or_file / kCaseFileName : dir_or_file;
  Case c = ParseCase(ReadWholeFile(file), file.string());
  c.dir = file.parent_path();
  return c;
}

std::string FormatCase(const Case& c) {
  std::ostringstream o;
  o << "format: " << Quote(c.format) << "\n"
    << "id: " << Quote(c.id) << "\n"
    << "seat: " << Quote(c.seat) << "\n"
    << "film:\n"
    << "  file: " << Quote(c.film_file) << "\n"
    << "  fps: " << Num(c.fps) << "\n";
  if (c.ignition_frame) o << "  ignition_frame: " << Num(*c.ignition_frame) << "\n";
  if (c.camera) {
    o << "camera:\n"
      << "  fx: " << Num(c.camera->fx) << "\n  fy: " << Num(c.camera->fy) << "\n"
      << "  cx: " << Num(c.camera->cx) << "\n  cy: " << Num(c.camera->cy) << "\n";
    if (!c.camera->dist.empty()) {
      o << "  dist: [";
      for (size_t i = 0; i < c.camera->dist.size(); ++i) o << (i ? ", " : "") << Num(c.camera->dist[i]);
      o << "]\n";
    }
  }
  o << "survey:\n";
  for (const SurveyTarget& t : c.survey) {
    o << "  - {name: " << Quote(t.name) << ", x_m: " << Num(t.x_m) << ", z_m: " << Num(t.z_m)
      << ", radius_m: " << Num(t.radius_m);
    if (t.u_px) o << ", u_px: " << Num(*t.u_px);
    if (t.v_px) o << ", v_px: " << Num(*t.v_px);
    o << "}\n";
  }
  o << "targets:\n";
  for (const SeatTarget& t : c.targets)
    o << "  - {name: " << Quote(t.name) << ", x_es_m: " << Num(t.x_es_m) << ", y_es_m: " << Num(t.y_es_m)
      << ", z_es_m: " << Num(t.z_es_m) << ", radius_m: " << Num(t.radius_m) << "}\n";
  o << "flight:\n"
    << "  speed_mps: " << Num(c.flight.speed_mps) << "\n"
    << "  alpha_deg: " << Num(c.flight.alpha_deg) << "\n"
    << "  pitch_deg: " << Num(c.flight.pitch_deg) << "\n"
    << "  bank_deg: " << Num(c.flight.bank_deg) << "\n"
    << "  altitude_m: " << Num(c.flight.altitude_m) << "\n"
    << "  wind_mps: " << OptNum(c.flight.wind_mps) << "\n";
  if (c.atmosphere)
    o << "atmosphere:\n"
      << "  temperature_K: " << Num(c.atmosphere->temperature_K) << "\n"
      << "  pressure_Pa: " << Num(c.atmosphere->pressure_Pa) << "\n";
  return o.str();
}

void WriteCase(const Case& c, const fs::path& dir) {
  fs::create_directories(dir);
  WriteFileAtomically(dir / kCaseFileName, FormatCase(c));
}

std::vector<FrameTimestamp> ParseTimestamps(const std::string& input, const std::string& name) {
  const std::string text = CheckedText(input, name);
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(name, "empty file");
  std::vector<FrameTimestamp> out;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool header_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = name + ":" + std::to_string(line_no);
    RejectControlBytes(line, where);
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    for (std::string f; std::getline(ss, f, ',');) {
      const size_t b = f.find_first_not_of(" \t"), e = f.find_last_not_of(" \t");
      fields.push_back(b == std::string::npos ? "" : f.substr(b, e - b + 1));
    }
    if (line.back() == ',') fields.push_back("");
    if (!header_seen) {
      header_seen = true;
      if (fields.size() == 2 && fields[0] == "frame" && fields[1] == "t_s") continue;
      // The header may be left out, but a first row that starts with a word
      // is a header with the wrong names, not a bad frame number.
      if (std::isalpha(static_cast<unsigned char>(line[first])))
        throw InputError(where, "header: expected 'frame,t_s', got '" + line.substr(first) + "'");
    }
    if (fields.size() != 2)
      throw InputError(where, "expected 2 fields (frame,t_s), got " + std::to_string(fields.size()));
    FrameTimestamp ts{};
    const std::string& frame = fields[0];
    const auto [ptr, ec] = std::from_chars(frame.data(), frame.data() + frame.size(), ts.frame);
    const bool whole = ptr == frame.data() + frame.size() && !frame.empty();
    if (ec == std::errc::result_out_of_range && whole)
      throw InputError(where, "frame: " + frame + " is too large for a frame number");
    if (ec != std::errc() || !whole)
      throw InputError(where, "frame: expected a whole number, got '" + frame + "'");
    if (ts.frame < 0) throw InputError(where, "frame: must be >= 0, got " + frame);
    ts.t_s = ParseFiniteNumber(fields[1], "t_s", where);
    if (!out.empty() && ts.frame <= out.back().frame)
      throw InputError(where, "frame: " + frame + " does not follow frame " +
                                  std::to_string(out.back().frame) + "; frames must increase");
    if (!out.empty() && !(ts.t_s > out.back().t_s))
      throw InputError(where,
                       "t_s: " + fields[1] + " is not after the previous frame's; times must increase");
    out.push_back(ts);
  }
  if (out.empty()) throw InputError(name, "no timestamps");
  return out;
}

std::vector<FrameTimestamp> ReadTimestamps(const fs::path& file) {
  return ParseTimestamps(ReadWholeFile(file), file.string());
}

}  // namespace ejectid::cases
