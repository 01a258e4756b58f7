#pragma once
// The one reader of the project's YAML files (case.yaml, seat files): typed
// fields whose errors name the file, the field's path ("survey[2].x_m") and
// its line; numbers finite and below kMaxInputMagnitude (YAML's .nan and
// .inf refused by name); keys a map should not hold refused by name.

#include <yaml-cpp/yaml.h>

#include <initializer_list>
#include <optional>
#include <string>
#include <vector>

namespace ejectid {

// `text` as a YAML document: UTF-8 checked first (yaml-cpp would pass bad
// bytes into names), then parsed. Throws InputError("<name>:<line>", ...) on
// invalid YAML and InputError(name, "empty file") on an empty document.
YAML::Node LoadYaml(const std::string& text, const std::string& name);

class YamlReader {
 public:
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  // InputError("<file>: <path> (line N)", what); the line is `node`'s.
  [[noreturn]] void Fail(const std::string& path, const YAML::Node& node, const std::string& what) const;
  // The same where no node holds the fault (a rule between two fields).
  [[noreturn]] void Fail(const std::string& path, const std::string& what) const;

  static std::string Join(const std::string& parent, const std::string& key);
  // The child `key` of map `map`; an undefined node when absent.
  static YAML::Node Find(const YAML::Node& map, const std::string& key);
  // The child `key` of the map at `parent_path`; "missing field" when absent.
  YAML::Node Child(const YAML::Node& parent, const std::string& key, const std::string& parent_path) const;

  // A map-valued field; when absent or null, "missing field" if required,
  // else an undefined node.
  YAML::Node Map(const YAML::Node& parent, const std::string& parent_path, const std::string& key,
                 bool required) const;
  YAML::Node Sequence(const YAML::Node& parent, const std::string& parent_path, const std::string& key) const;

  // Non-empty text.
  std::string String(const YAML::Node& parent, const std::string& parent_path, const std::string& key) const;
  // Any scalar's text, empty allowed.
  std::string Text(const YAML::Node& node, const std::string& path) const;

  double Number(const YAML::Node& node, const std::string& path) const;
  double Number(const YAML::Node& parent, const std::string& parent_path, const std::string& key) const;
  std::optional<double> OptionalNumber(const YAML::Node& parent, const std::string& parent_path,
                                       const std::string& key) const;
  double Positive(const YAML::Node& parent, const std::string& parent_path, const std::string& key) const;
  double InRange(const YAML::Node& parent, const std::string& parent_path, const std::string& key, double lo,
                 double hi) const;
  std::vector<double> Numbers(const YAML::Node& node, const std::string& path) const;

  // Refuses the first key of `map` not in `known`, naming it and its line:
  // a misspelt optional field would otherwise be read as absent.
  void RejectUnknownKeys(const YAML::Node& map, const std::string& path,
                         std::initializer_list<const char*> known) const;

 private:
  std::string file_;
};

}  // namespace ejectid
