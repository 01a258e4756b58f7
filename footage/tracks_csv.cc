#include "footage/tracks_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>

#include "common/input_error.h"
#include "common/text.h"

namespace ejectid::footage {
namespace {

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<std::string> Fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(Trim(f));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

int WholeNumber(const std::string& text, const std::string& column, const std::string& where) {
  int v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty())
    throw InputError(where, column + ": expected a whole number, got '" + text + "'");
  return v;
}

// The lines that hold data, with their 1-based line numbers.
std::vector<std::pair<int, std::string>> DataLines(const std::string& input, const std::string& name) {
  const std::string text = CheckedText(input, name);
  std::vector<std::pair<int, std::string>> out;
  std::istringstream in(text);
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    RejectControlBytes(line, name + ":" + std::to_string(line_no));
    const std::string t = Trim(line);
    if (t.empty() || t[0] == '#') continue;
    out.emplace_back(line_no, line);
  }
  if (out.empty()) throw InputError(name, "empty file");
  return out;
}

bool IsNan(const std::string& s) { return s == "NaN" || s == "nan" || s == "NAN"; }

}  // namespace

std::vector<TrackPoint> ParsePlainTracks(const std::string& input, const std::string& name) {
  const auto lines = DataLines(input, name);
  const std::vector<std::string> header = Fields(lines[0].second);
  const std::string where0 = name + ":" + std::to_string(lines[0].first);
  const bool with_sigma = header.size() == 5 && header[4] == "sigma_px";
  if (!(header.size() == 4 || with_sigma) || header[0] != "frame" || header[1] != "target" ||
      header[2] != "u_px" || header[3] != "v_px")
    throw InputError(
        where0, "header: expected 'frame,target,u_px,v_px[,sigma_px]', got '" + Trim(lines[0].second) + "'");
  std::vector<TrackPoint> out;
  std::set<std::pair<int, std::string>> seen;
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::string where = name + ":" + std::to_string(lines[k].first);
    const std::vector<std::string> f = Fields(lines[k].second);
    if (f.size() != header.size())
      throw InputError(
          where, "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
    TrackPoint p;
    p.line = lines[k].first;
    p.frame = WholeNumber(f[0], "frame", where);
    if (p.frame < 0) throw InputError(where, "frame: must be >= 0, got " + f[0]);
    if (f[1].empty()) throw InputError(where, "target: is empty");
    p.target = f[1];
    if (IsNan(f[2]) || IsNan(f[3]))
      throw InputError(where, "u_px/v_px: NaN; leave out the row of a target not seen in that frame");
    p.u_px = ParseFiniteNumber(f[2], "u_px", where);
    p.v_px = ParseFiniteNumber(f[3], "v_px", where);
    if (with_sigma && !f[4].empty()) {
      p.sigma_px = ParseFiniteNumber(f[4], "sigma_px", where);
      if (!(*p.sigma_px > 0)) throw InputError(where, "sigma_px: must be > 0, got " + f[4]);
    }
    if (!seen.insert({p.frame, p.target}).second)
      throw InputError(where, "target '" + p.target + "' is given twice in frame " + f[0]);
    out.push_back(p);
  }
  if (out.empty()) throw InputError(name, "no rows after the header");
  return out;
}

std::vector<TrackPoint> ParseDltdvTracks(const std::string& input, const std::string& name,
                                         const std::map<int, std::string>& points, double image_height_px,
                                         int camera) {
  const auto lines = DataLines(input, name);
  const std::vector<std::string> header = Fields(lines[0].second);
  const std::string where0 = name + ":" + std::to_string(lines[0].first);
  // Column index -> (point, is Y), for this camera's columns.
  static const std::regex kColumn("pt([0-9]+)_cam([0-9]+)_([XY])");
  std::map<int, std::pair<int, int>> columns;  // point -> (X column, Y column)
  for (size_t i = 0; i < header.size(); ++i) {
    std::smatch m;
    if (!std::regex_match(header[i], m, kColumn))
      throw InputError(where0, "header: column " + std::to_string(i + 1) + " is '" + header[i] +
                                   "', not DLTdv's ptN_camM_X or ptN_camM_Y");
    if (std::stoi(m[2]) != camera) continue;
    const int point = std::stoi(m[1]);
    auto& c = columns.try_emplace(point, -1, -1).first->second;
    (m[3] == "X" ? c.first : c.second) = static_cast<int>(i);
  }
  if (columns.empty()) throw InputError(where0, "header: no columns of camera " + std::to_string(camera));
  for (const auto& [point, c] : columns) {
    if (c.first < 0 || c.second < 0)
      throw InputError(where0, "header: point " + std::to_string(point) + " lacks its X or Y column");
    if (!points.count(point))
      throw InputError(where0, "header: point " + std::to_string(point) +
                                   " has no target name; give it with --points (e.g. 1=head,2=base)");
  }
  for (const auto& [point, target] : points)
    if (!columns.count(point))
      throw InputError(where0, "header: --points names point " + std::to_string(point) + " (" + target +
                                   "), which the file does not have");
  std::vector<TrackPoint> out;
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::string where = name + ":" + std::to_string(lines[k].first);
    const std::vector<std::string> f = Fields(lines[k].second);
    if (f.size() != header.size())
      throw InputError(
          where, "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
    for (const auto& [point, c] : columns) {
      const std::string &x = f[c.first], &y = f[c.second];
      if (IsNan(x) && IsNan(y)) continue;
      if (IsNan(x) || IsNan(y))
        throw InputError(where, header[IsNan(x) ? c.first : c.second] +
                                    ": NaN beside a number; a point is digitised "
                                    "in both coordinates or in neither");
      TrackPoint p;
      p.line = lines[k].first;
      p.frame = static_cast<int>(k - 1);
      p.target = points.at(point);
      p.u_px = ParseFiniteNumber(x, header[c.first], where) - 1;
      p.v_px = image_height_px - ParseFiniteNumber(y, header[c.second], where);
      out.push_back(p);
    }
  }
  if (out.empty()) throw InputError(name, "no point is digitised in any frame");
  return out;
}

std::map<int, std::string> ParsePointMap(const std::string& text, const std::string& where) {
  std::map<int, std::string> out;
  std::set<std::string> names;
  std::stringstream ss(text);
  for (std::string pair; std::getline(ss, pair, ',');) {
    const size_t eq = pair.find('=');
    if (eq == std::string::npos) throw InputError(where, "'" + pair + "': expected POINT=NAME, e.g. 1=head");
    const std::string num = Trim(pair.substr(0, eq)), target = Trim(pair.substr(eq + 1));
    const int point = WholeNumber(num, "point number", where);
    if (point < 1) throw InputError(where, "point number: must be >= 1, got " + num);
    if (target.empty()) throw InputError(where, "'" + pair + "': no target name");
    if (!out.emplace(point, target).second) throw InputError(where, "point " + num + " is given twice");
    if (!names.insert(target).second) throw InputError(where, "target '" + target + "' is given twice");
  }
  if (out.empty()) throw InputError(where, "no points given");
  return out;
}

std::vector<int> FramesOfPlainTracks(const std::vector<TrackPoint>& tracks) {
  std::set<int> frames;
  for (const TrackPoint& p : tracks) frames.insert(p.frame);
  return {frames.begin(), frames.end()};
}

std::vector<int> FramesOfDltdvTracks(const std::vector<TrackPoint>& tracks) {
  std::vector<int> out;
  if (tracks.empty()) return out;
  const auto [lo, hi] =
      std::minmax_element(tracks.begin(), tracks.end(),
                          [](const TrackPoint& a, const TrackPoint& b) { return a.frame < b.frame; });
  for (int f = lo->frame; f <= hi->frame; ++f) out.push_back(f);
  return out;
}

std::vector<int> DroppedAfterFrames(const std::vector<int>& frames, const std::map<int, double>& time_codes,
                                    double fps, bool frame_counter, const std::string& name) {
  std::vector<int> out;
  for (size_t k = 1; k < frames.size(); ++k) {
    const int a = frames[k - 1], b = frames[k];
    double missing = frame_counter ? static_cast<double>(b) - a - 1 : 0;
    const auto ta = time_codes.find(a), tb = time_codes.find(b);
    if (ta != time_codes.end() && tb != time_codes.end()) {
      // The time codes tell the film's frames: those between with a code are
      // in the film (not tracked), and whole intervals beyond them were dropped.
      const double in_film = static_cast<double>(std::distance(std::next(ta), tb));
      missing = std::max(0.0, std::round((tb->second - ta->second) * fps) - 1 - in_film);
    }
    if (!(missing <= kMaxFramesMissing))
      throw InputError(name, "frames " + std::to_string(a) + " and " + std::to_string(b) + ": more than " +
                                 std::to_string(kMaxFramesMissing) + " frames missing between them");
    out.insert(out.end(), static_cast<size_t>(missing), a);
  }
  return out;
}

std::string ReadTracksFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open the tracks file");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace ejectid::footage
