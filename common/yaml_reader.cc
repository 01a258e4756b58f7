#include "common/yaml_reader.h"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <system_error>

#include "common/input_error.h"
#include "common/text.h"

namespace ejectid {

YAML::Node LoadYaml(const std::string& input, const std::string& name) {
  const std::string text = CheckedText(input, name);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1),
                     "column " + std::to_string(e.mark.column + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw InputError(name, "empty file");
  return root;
}

void YamlReader::Fail(const std::string& path, const YAML::Node& node, const std::string& what) const {
  std::string where = file_ + ": " + path;
  const YAML::Mark mark = node.Mark();
  if (!mark.is_null()) where += " (line " + std::to_string(mark.line + 1) + ")";
  throw InputError(where, what);
}

void YamlReader::Fail(const std::string& path, const std::string& what) const {
  throw InputError(file_ + ": " + path, what);
}

std::string YamlReader::Join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

YAML::Node YamlReader::Find(const YAML::Node& map, const std::string& key) {
  for (const auto& kv : map)
    if (kv.first.IsScalar() && kv.first.Scalar() == key) return kv.second;
  return YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node YamlReader::Child(const YAML::Node& parent, const std::string& key,
                             const std::string& parent_path) const {
  if (!parent.IsMap()) Fail(parent_path.empty() ? key : parent_path, parent, "expected a map of fields");
  const YAML::Node node = Find(parent, key);
  if (!node.IsDefined()) Fail(Join(parent_path, key), parent, "missing field");
  return node;
}

YAML::Node YamlReader::Map(const YAML::Node& parent, const std::string& parent_path, const std::string& key,
                           bool required) const {
  const YAML::Node node = Find(parent, key);
  const std::string path = Join(parent_path, key);
  if (!node.IsDefined() || node.IsNull()) {
    if (required) Fail(path, parent, "missing field");
    return YAML::Node(YAML::NodeType::Undefined);
  }
  if (!node.IsMap()) Fail(path, node, "expected a map of fields");
  return node;
}

YAML::Node YamlReader::Sequence(const YAML::Node& parent, const std::string& parent_path,
                                const std::string& key) const {
  const YAML::Node node = Find(parent, key);
  const std::string path = Join(parent_path, key);
  if (!node.IsDefined() || node.IsNull()) Fail(path, parent, "missing field");
  if (!node.IsSequence()) Fail(path, node, "expected a list");
  return node;
}

std::string YamlReader::String(const YAML::Node& parent, const std::string& parent_path,
                               const std::string& key) const {
  const YAML::Node node = Find(parent, key);
  const std::string path = Join(parent_path, key);
  if (!node.IsDefined() || node.IsNull()) Fail(path, parent, "missing field");
  if (node.IsScalar() && node.Scalar().empty()) Fail(path, node, "is empty");
  return Text(node, path);
}

// The file is UTF-8 (LoadYaml), but yaml-cpp reads the escapes \N and \_
// of a double-quoted scalar as the single bytes 0x85 and 0xA0, which are
// not, and \0 as a NUL, which no text holds: such text is refused here
// rather than carried into what is written.
std::string YamlReader::Text(const YAML::Node& node, const std::string& path) const {
  if (!node.IsScalar()) Fail(path, node, "expected text");
  if (FindBadByte(node.Scalar()))
    Fail(path, node,
         "its escapes give bytes that are not text (\\0; \\N and \\_, read as single bytes: write \\u0085, "
         "\\u00a0)");
  return node.Scalar();
}

double YamlReader::Number(const YAML::Node& node, const std::string& path) const {
  if (!node.IsScalar()) Fail(path, node, "expected a number");
  const std::string& text = node.Scalar();
  // YAML 1.2 core schema spellings of the special values: rejected by name
  // rather than let through as NaN or inf.
  static const std::set<std::string> kSpecial = {
      ".nan",  ".NaN",  ".NAN", ".inf", ".Inf", ".INF", "+.inf", "+.Inf",    "+.INF",    "-.inf",
      "-.Inf", "-.INF", "nan",  "NaN",  "inf",  "-inf", "+inf",  "Infinity", "-Infinity"};
  if (kSpecial.count(text)) Fail(path, node, "'" + text + "' is not a finite number");
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  double value = 0;
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec == std::errc::result_out_of_range) Fail(path, node, "'" + text + "' is out of range");
  if (ec != std::errc() || ptr != end || begin == end)
    Fail(path, node, "expected a number, got '" + text + "'");
  if (!std::isfinite(value)) Fail(path, node, "'" + text + "' is not a finite number");
  if (std::abs(value) > kMaxInputMagnitude) Fail(path, node, text + " is implausibly large (|value| > 1e9)");
  return value;
}

double YamlReader::Number(const YAML::Node& parent, const std::string& parent_path,
                          const std::string& key) const {
  const YAML::Node node = Find(parent, key);
  if (!node.IsDefined() || node.IsNull()) Fail(Join(parent_path, key), parent, "missing field");
  return Number(node, Join(parent_path, key));
}

std::optional<double> YamlReader::OptionalNumber(const YAML::Node& parent, const std::string& parent_path,
                                                 const std::string& key) const {
  const YAML::Node node = Find(parent, key);
  if (!node.IsDefined() || node.IsNull()) return std::nullopt;
  return Number(node, Join(parent_path, key));
}

double YamlReader::Positive(const YAML::Node& parent, const std::string& parent_path,
                            const std::string& key) const {
  const double v = Number(parent, parent_path, key);
  if (!(v > 0))
    Fail(Join(parent_path, key), Find(parent, key), "must be > 0, got " + Find(parent, key).Scalar());
  return v;
}

double YamlReader::InRange(const YAML::Node& parent, const std::string& parent_path, const std::string& key,
                           double lo, double hi) const {
  const double v = Number(parent, parent_path, key);
  if (v < lo || v > hi) {
    std::ostringstream what;
    what << "must be in [" << lo << ", " << hi << "], got " << Find(parent, key).Scalar();
    Fail(Join(parent_path, key), Find(parent, key), what.str());
  }
  return v;
}

std::vector<double> YamlReader::Numbers(const YAML::Node& node, const std::string& path) const {
  if (!node.IsSequence()) Fail(path, node, "expected a list of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < node.size(); ++i)
    out.push_back(Number(node[i], path + "[" + std::to_string(i) + "]"));
  return out;
}

void YamlReader::RejectUnknownKeys(const YAML::Node& map, const std::string& path,
                                   std::initializer_list<const char*> known) const {
  for (const auto& kv : map) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    if (ok) continue;
    std::string names;
    for (const char* k : known) names += std::string(names.empty() ? "" : ", ") + k;
    if (key.empty()) Fail(path.empty() ? "(top level)" : path, kv.first, "a key must be plain text");
    Fail(Join(path, key), kv.first, "unknown field '" + key + "' (known here: " + names + ")");
  }
}

}  // namespace ejectid
