#include "digitised/digitised_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/text.h"

namespace ejectid::digitised {
namespace {

constexpr char kFormatTag[] = "ejectid-digitised/";
constexpr char kFormatVersion[] = "1";
constexpr char kCasePrefix[] = "case:";
constexpr char kPosePrefix[] = "pose:";
// The spec's columns, in the order the writer puts them.
enum Column { kT, kX, kZ, kTheta, kSigmaX, kSigmaZ, kSigmaTheta, kStatus, kNumColumns };
constexpr const char* kColumnNames[kNumColumns] = {
    "t_s", "x_m", "z_m", "theta_deg", "sigma_x_m", "sigma_z_m", "sigma_theta_deg", "status"};

std::string Where(const std::string& name, int line) { return name + ":" + std::to_string(line); }

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

// Splits one CSV line into fields: commas separate, a field may be
// double-quoted (other tools quote text columns) with "" for a quote.
std::vector<std::string> SplitFields(const std::string& line, const std::string& where) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        field += c;
      }
    } else if (c == '"' && Trim(field).empty()) {
      quoted = was_quoted = true;
      field.clear();
    } else if (c == ',') {
      fields.push_back(was_quoted ? field : Trim(field));
      field.clear();
      was_quoted = false;
    } else if (!was_quoted) {
      field += c;
    } else if (c != ' ' && c != '\t') {
      throw InputError(where, "text after a closing quote in field " + std::to_string(fields.size() + 1));
    }
  }
  if (quoted) throw InputError(where, "unterminated quote");
  fields.push_back(was_quoted ? field : Trim(field));
  return fields;
}

// Shortest text that reads back as the same double.
std::string Shortest(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  return std::string(buf, res.ptr);
}

std::string QuoteIfNeeded(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos && s == Trim(s)) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c == '\n' || c == '\r' ? ' ' : c;
  }
  return out + "\"";
}

std::vector<std::string> Words(const std::string& s) {
  std::vector<std::string> words;
  std::istringstream in(s);
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// "camera X Y Z; axes R00 .. R22; focal FX FY; target NAME X Y Z; ..."
// (after "pose:").
PoseSource ParsePose(const std::string& text, const std::string& where) {
  PoseSource pose;
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, ';')) parts.push_back(Trim(part));
  auto numbers = [&](size_t i, const std::string& key, size_t count, const std::string& form) {
    const std::vector<std::string> w = i < parts.size() ? Words(parts[i]) : std::vector<std::string>{};
    if (w.size() != count + 1 || w[0] != key)
      throw InputError(where, "pose: expected '" + form + "' as part " + std::to_string(i + 1) + ", got '" +
                                  (i < parts.size() ? parts[i] : std::string()) + "'");
    std::vector<double> v;
    for (size_t k = 1; k <= count; ++k) v.push_back(ParseFiniteNumber(w[k], "pose: " + key, where));
    return v;
  };
  const std::vector<double> c = numbers(0, "camera", 3, "camera X Y Z");
  std::copy(c.begin(), c.end(), pose.camera_W.begin());
  const std::vector<double> r = numbers(1, "axes", 9, "axes R00 R01 .. R22");
  std::copy(r.begin(), r.end(), pose.R_KW.begin());
  const std::vector<double> f = numbers(2, "focal", 2, "focal FX FY");
  pose.fx_px = f[0];
  pose.fy_px = f[1];
  for (size_t i = 3; i < parts.size(); ++i) {
    const std::vector<std::string> w = Words(parts[i]);
    if (w.size() != 5 || w[0] != "target")
      throw InputError(where, "pose: expected 'target NAME X Y Z' (m, seat axes), got '" + parts[i] + "'");
    PoseTarget t{w[1], {}};
    for (int k = 0; k < 3; ++k) t.p_S[k] = ParseFiniteNumber(w[2 + k], "pose: target " + w[1], where);
    pose.targets.push_back(t);
  }
  if (const std::string problem = PoseProblem(pose); !problem.empty())
    throw InputError(where, "pose: " + problem);
  return pose;
}

std::string FormatPose(const PoseSource& pose) {
  std::string s = std::string(kPosePrefix) + " camera";
  for (double v : pose.camera_W) s += " " + Shortest(v);
  s += "; axes";
  for (double v : pose.R_KW) s += " " + Shortest(v);
  s += "; focal " + Shortest(pose.fx_px) + " " + Shortest(pose.fy_px);
  for (const PoseTarget& t : pose.targets)
    s +=
        "; target " + t.name + " " + Shortest(t.p_S[0]) + " " + Shortest(t.p_S[1]) + " " + Shortest(t.p_S[2]);
  return s;
}

// "head+base" -> bits of the pose's targets.
std::uint32_t ParsePoseTargets(const std::string& field, const PoseSource& pose, const std::string& where) {
  std::uint32_t mask = 0;
  int n = 0;
  std::string name;
  std::istringstream in(field);
  while (std::getline(in, name, '+')) {
    size_t k = 0;
    while (k < pose.targets.size() && pose.targets[k].name != name) ++k;
    if (k == pose.targets.size())
      throw InputError(where, std::string(kPoseTargetsColumn) + ": '" + name +
                                  "' is not a target of the '# pose:' comment");
    if (mask & (1u << k)) throw InputError(where, std::string(kPoseTargetsColumn) + ": '" + name + "' twice");
    mask |= 1u << k;
    ++n;
  }
  if (n < 2)
    throw InputError(where, std::string(kPoseTargetsColumn) + ": '" + field +
                                "' names fewer than 2 targets (a rigid fit needs 2)");
  return mask;
}

}  // namespace

std::string PoseProblem(const PoseSource& pose) {
  const std::array<double, 9>& r = pose.R_KW;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += r[3 * i + k] * r[3 * j + k];
      if (std::abs(dot - (i == j)) > 1e-6) return "axes: the rows are not orthonormal (not a rotation)";
    }
  const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                     r[2] * (r[3] * r[7] - r[4] * r[6]);
  if (det < 0) return "axes: a reflection, not a rotation";
  if (!(pose.fx_px > 0 && pose.fy_px > 0)) return "focal: must be > 0 px";
  for (std::size_t i = 0; i < pose.targets.size(); ++i) {
    const PoseTarget& t = pose.targets[i];
    if (t.name.find('+') != std::string::npos) return "target name '" + t.name + "' may not contain '+'";
    for (std::size_t j = 0; j < i; ++j)
      if (pose.targets[j].name == t.name) return "target '" + t.name + "' appears twice";
    if (std::abs(t.p_S[1] - pose.camera_W[1]) < 0.1)
      return "target '" + t.name + "' lies within 0.1 m of the camera's plane y (its ray cannot be followed)";
  }
  if (pose.targets.size() < 2 || pose.targets.size() > 32)
    return std::to_string(pose.targets.size()) + " targets; a rigid fit in the plane needs 2 to 32";
  return "";
}

namespace {

// A '#' line: the format tag (checked), the case id, the pose, or a comment kept.
void ParseCommentLine(const std::string& trimmed, bool after_header, const std::string& where,
                      Record& record) {
  std::string body = trimmed.substr(1);
  if (!body.empty() && body[0] == ' ') body.erase(0, 1);
  const std::string content = Trim(body);
  if (content.rfind(kFormatTag, 0) == 0) {
    const std::string version = content.substr(sizeof(kFormatTag) - 1);
    if (version != kFormatVersion)
      throw InputError(
          where, "unsupported format version '" + content + "' (this reader knows ejectid-digitised/1)");
  } else if (content.rfind(kCasePrefix, 0) == 0) {
    record.case_id = Trim(content.substr(sizeof(kCasePrefix) - 1));
  } else if (content.rfind(kPosePrefix, 0) == 0) {
    if (after_header) throw InputError(where, "pose: the '# pose:' comment must come before the header row");
    if (record.pose) throw InputError(where, "pose: a second '# pose:' comment");
    record.pose = ParsePose(content.substr(sizeof(kPosePrefix) - 1), where);
  } else {
    record.comments.push_back(body);
  }
}

// The header row: names unique and not empty, the required columns present;
// `index` gets each known column's position (-1: absent).
void ParseHeader(const std::vector<std::string>& header, const std::string& where,
                 int (&index)[kNumColumns]) {
  std::set<std::string> seen;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i].empty())
      throw InputError(where, "header: column " + std::to_string(i + 1) + " has no name");
    if (!seen.insert(header[i]).second)
      throw InputError(where, "header: column '" + header[i] + "' appears twice");
    for (int c = 0; c < kNumColumns; ++c)
      if (header[i] == kColumnNames[c]) index[c] = static_cast<int>(i);
  }
  // status may be left out by other tools: every sample is then "ok".
  for (int c = 0; c < kStatus; ++c)
    if (index[c] < 0)
      throw InputError(where, std::string("header: missing required column '") + kColumnNames[c] + "'");
}

// One data row's sample: finite numbers, positive sigmas, a known status,
// a time after the previous sample's (read from `previous_t_line`), and its
// extra columns (the pose's targets parsed, empty fields left out).
Sample ParseRow(const std::vector<std::string>& fields, const std::vector<std::string>& header,
                const int (&index)[kNumColumns], const Record& record, int previous_t_line,
                const std::string& where) {
  if (fields.size() != header.size())
    throw InputError(where, "expected " + std::to_string(header.size()) + " fields (as in the header), got " +
                                std::to_string(fields.size()));
  Sample s;
  double* const numbers[kStatus] = {
      &s.t_s, &s.x_m, &s.z_m, &s.theta_deg, &s.sigma_x_m, &s.sigma_z_m, &s.sigma_theta_deg};
  for (int c = 0; c < kStatus; ++c) *numbers[c] = ParseFiniteNumber(fields[index[c]], kColumnNames[c], where);
  for (int c = kSigmaX; c <= kSigmaTheta; ++c)
    if (*numbers[c] <= 0)
      throw InputError(where, std::string(kColumnNames[c]) + ": " + fields[index[c]] +
                                  " must be > 0 (a standard deviation)");
  if (index[kStatus] >= 0) {
    const std::string& status = fields[index[kStatus]];
    if (status == "ok") {
      s.status = SampleStatus::kOk;
    } else if (status == "suspect") {
      s.status = SampleStatus::kSuspect;
    } else {
      throw InputError(where, "status: unknown value '" + status + "' (expected ok or suspect)");
    }
  }
  if (!record.samples.empty() && !(s.t_s > record.samples.back().t_s))
    throw InputError(where, "t_s: " + fields[index[kT]] + " is not after the previous sample's t_s (line " +
                                std::to_string(previous_t_line) + "); times must strictly increase");
  for (size_t i = 0; i < header.size(); ++i) {
    bool known = false;
    for (int c = 0; c < kNumColumns; ++c) known = known || index[c] == static_cast<int>(i);
    // An empty extra field is the writer's "no value": keep it out.
    if (known || fields[i].empty()) continue;
    if (record.pose && header[i] == kPoseTargetsColumn)
      s.pose_targets = ParsePoseTargets(fields[i], *record.pose, where);
    else
      s.extra[header[i]] = fields[i];
  }
  return s;
}

}  // namespace

Record ParseDigitised(const std::string& input, const std::string& name) {
  const std::string text = CheckedText(input, name);
  if (Trim(text).find_first_not_of("\r\n") == std::string::npos) throw InputError(name, "empty file");

  Record record;
  std::vector<std::string> header;
  int index[kNumColumns];
  std::fill(std::begin(index), std::end(index), -1);
  std::istringstream in(text);
  std::string line;
  int line_no = 0, previous_t_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = Where(name, line_no);
    // A lone CR or other control byte cannot be written back faithfully
    // and is never part of a measurement: reject rather than guess.
    RejectControlBytes(line, where);
    const std::string trimmed = Trim(line);
    if (trimmed.empty()) continue;
    if (trimmed[0] == '#') {
      ParseCommentLine(trimmed, !header.empty(), where, record);
      continue;
    }
    std::vector<std::string> fields = SplitFields(line, where);
    if (header.empty()) {
      header = fields;
      ParseHeader(header, where, index);
      continue;
    }
    record.samples.push_back(ParseRow(fields, header, index, record, previous_t_line, where));
    previous_t_line = line_no;
  }
  if (header.empty()) throw InputError(name, "no header row (only comments)");
  if (record.samples.empty()) throw InputError(name, "no samples (a header but no rows)");
  return record;
}

Record ReadDigitised(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError(file.string(), "no such file");
  if (std::filesystem::is_directory(file, ec))
    throw InputError(file.string(), "is a folder, expected a digitised CSV file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open for reading");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(file.string(), "read failed");
  return ParseDigitised(text, file.string());
}

std::string FormatDigitised(const Record& record) {
  std::set<std::string> extras;
  for (const Sample& s : record.samples)
    for (const auto& [key, value] : s.extra) extras.insert(key);
  // A sample's pose targets as the column (the reader's pose_targets); an
  // extra of that name would be read as such, so it gives way.
  const bool pose_column = record.pose && std::any_of(record.samples.begin(), record.samples.end(),
                                                      [](const Sample& s) { return s.pose_targets != 0; });
  if (pose_column) extras.insert(kPoseTargetsColumn);
  auto pose_targets_text = [&](const Sample& s) {
    std::string text;
    for (size_t k = 0; k < record.pose->targets.size(); ++k)
      if (s.pose_targets == 0 || (s.pose_targets & (1u << k)))
        text += (text.empty() ? "" : "+") + record.pose->targets[k].name;
    return text;
  };
  std::ostringstream out;
  out << "# " << kFormatTag << kFormatVersion << "\n";
  const auto one_line = [](std::string s) {
    for (char& c : s)
      if (c == '\n' || c == '\r') c = ' ';
    return s;
  };
  if (!record.case_id.empty()) out << "# " << kCasePrefix << " " << one_line(record.case_id) << "\n";
  for (const std::string& comment : record.comments) out << "# " << one_line(comment) << "\n";
  if (record.pose) out << "# " << FormatPose(*record.pose) << "\n";
  for (int c = 0; c < kNumColumns; ++c) out << (c ? "," : "") << kColumnNames[c];
  for (const std::string& key : extras) out << "," << QuoteIfNeeded(key);
  out << "\n";
  // Times to a microsecond, unless two samples are closer than that: then
  // every digit, so the times read back strictly increasing.
  // Compared as numbers: "-0.000000" and "0.000000" collide too.
  const auto t_written = [&](size_t i) {
    const std::string text = Fixed(record.samples[i].t_s, 6);
    double t = 0;
    std::from_chars(text.data(), text.data() + text.size(), t);
    return t;
  };
  bool t_collides = false;
  for (size_t i = 1; i < record.samples.size(); ++i)
    t_collides = t_collides || !(t_written(i) > t_written(i - 1));
  for (const Sample& s : record.samples) {
    // Positions to a micrometre and angles to 1e-5 deg are far below any
    // film's resolution; sigmas keep every digit so that none rounds to 0.
    out << (t_collides ? Shortest(s.t_s) : Fixed(s.t_s, 6)) << ',' << Fixed(s.x_m, 6) << ','
        << Fixed(s.z_m, 6) << ',' << Fixed(s.theta_deg, 5) << ',' << Shortest(s.sigma_x_m) << ','
        << Shortest(s.sigma_z_m) << ',' << Shortest(s.sigma_theta_deg) << ','
        << (s.status == SampleStatus::kOk ? "ok" : "suspect");
    for (const std::string& key : extras) {
      if (pose_column && key == kPoseTargetsColumn) {
        out << ',' << pose_targets_text(s);
        continue;
      }
      const auto it = s.extra.find(key);
      out << ',' << (it == s.extra.end() ? "" : QuoteIfNeeded(it->second));
    }
    out << '\n';
  }
  return out.str();
}

void WriteDigitised(const Record& record, const std::filesystem::path& file) {
  WriteFileAtomically(file, FormatDigitised(record));
}

}  // namespace ejectid::digitised
