#include "digitised/digitised_csv.h"

#include <charconv>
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
// The spec's columns, in the order the writer puts them.
enum Column { kT, kX, kZ, kTheta, kSigmaX, kSigmaZ, kSigmaTheta, kStatus, kNumColumns };
constexpr const char* kColumnNames[kNumColumns] = {
    "t_s",       "x_m",       "z_m",             "theta_deg",
    "sigma_x_m", "sigma_z_m", "sigma_theta_deg", "status"};

std::string Where(const std::string& name, int line) {
  return name + ":" + std::to_string(line);
}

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
      throw InputError(where, "text after a closing quote in field " +
                                  std::to_string(fields.size() + 1));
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

}  // namespace

Record ParseDigitised(const std::string& input, const std::string& name) {
  const std::string text = CheckedText(input, name);
  if (Trim(text).find_first_not_of("\r\n") == std::string::npos)
    throw InputError(name, "empty file");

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
      std::string body = trimmed.substr(1);
      if (!body.empty() && body[0] == ' ') body.erase(0, 1);
      const std::string content = Trim(body);
      if (content.rfind(kFormatTag, 0) == 0) {
        const std::string version = content.substr(sizeof(kFormatTag) - 1);
        if (version != kFormatVersion)
          throw InputError(where, "unsupported format version '" + content +
                                      "' (this reader knows ejectid-digitised/1)");
      } else if (content.rfind(kCasePrefix, 0) == 0) {
        record.case_id = Trim(content.substr(sizeof(kCasePrefix) - 1));
      } else {
        record.comments.push_back(body);
      }
      continue;
    }
    std::vector<std::string> fields = SplitFields(line, where);
    if (header.empty()) {
      header = fields;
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
          throw InputError(where, std::string("header: missing required column '") +
                                      kColumnNames[c] + "'");
      continue;
    }
    if (fields.size() != header.size())
      throw InputError(where, "expected " + std::to_string(header.size()) +
                                  " fields (as in the header), got " +
                                  std::to_string(fields.size()));
    Sample s;
    double* const numbers[kStatus] = {&s.t_s,       &s.x_m,       &s.z_m,
                                      &s.theta_deg, &s.sigma_x_m, &s.sigma_z_m,
                                      &s.sigma_theta_deg};
    for (int c = 0; c < kStatus; ++c)
      *numbers[c] = ParseFiniteNumber(fields[index[c]], kColumnNames[c], where);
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
        throw InputError(where, "status: unknown value '" + status +
                                    "' (expected ok or suspect)");
      }
    }
    if (!record.samples.empty() && !(s.t_s > record.samples.back().t_s))
      throw InputError(where, "t_s: " + fields[index[kT]] +
                                  " is not after the previous sample's t_s (line " +
                                  std::to_string(previous_t_line) +
                                  "); times must strictly increase");
    previous_t_line = line_no;
    for (size_t i = 0; i < header.size(); ++i) {
      bool known = false;
      for (int c = 0; c < kNumColumns; ++c) known = known || index[c] == static_cast<int>(i);
      // An empty extra field is the writer's "no value": keep it out.
      if (!known && !fields[i].empty()) s.extra[header[i]] = fields[i];
    }
    record.samples.push_back(std::move(s));
  }
  if (header.empty()) throw InputError(name, "no header row (only comments)");
  if (record.samples.empty()) throw InputError(name, "no samples (a header but no rows)");
  return record;
}

Record ReadDigitised(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw InputError(file.string(), "no such file");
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
  std::ostringstream out;
  out << "# " << kFormatTag << kFormatVersion << "\n";
  const auto one_line = [](std::string s) {
    for (char& c : s)
      if (c == '\n' || c == '\r') c = ' ';
    return s;
  };
  if (!record.case_id.empty()) out << "# " << kCasePrefix << " " << one_line(record.case_id) << "\n";
  for (const std::string& comment : record.comments) out << "# " << one_line(comment) << "\n";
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
    out << (t_collides ? Shortest(s.t_s) : Fixed(s.t_s, 6)) << ',' << Fixed(s.x_m, 6) << ',' << Fixed(s.z_m, 6) << ','
        << Fixed(s.theta_deg, 5) << ',' << Shortest(s.sigma_x_m) << ','
        << Shortest(s.sigma_z_m) << ',' << Shortest(s.sigma_theta_deg) << ','
        << (s.status == SampleStatus::kOk ? "ok" : "suspect");
    for (const std::string& key : extras) {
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
