#include "model/fitted_params.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/text.h"

namespace ejectid::model {
namespace {

double Finite(const nlohmann::json& v, const std::string& name, const std::string& key) {
  if (!v.is_number()) throw InputError(name + ": " + key, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d) || std::abs(d) > 1e12) throw InputError(name + ": " + key, "must be finite");
  return d;
}

std::vector<std::string> Names(const nlohmann::json& j, const std::string& name, const std::string& key) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  if (!j[key].is_array()) throw InputError(name + ": " + key, "expected a list of names");
  for (const auto& v : j[key]) {
    if (!v.is_string()) throw InputError(name + ": " + key, "expected a list of names");
    out.push_back(v.get<std::string>());
  }
  return out;
}

}  // namespace

FittedParams ParseFittedParamsUnchecked(const std::string& text, const std::string& name);

FittedParams ParseFittedParams(const std::string& text, const std::string& name) {
  try {
    return ParseFittedParamsUnchecked(text, name);
  } catch (const nlohmann::json::exception& e) {  // a value of the wrong JSON type
    throw InputError(name, std::string("malformed: ") + e.what());
  }
}

FittedParams ParseFittedParamsUnchecked(const std::string& text, const std::string& name) {
  nlohmann::json j;
  try {
    // Bytes first, so a bad byte is named by line and column.
    j = nlohmann::json::parse(CheckedText(text, name));
  } catch (const nlohmann::json::exception& e) {  // parse errors and number overflow alike
    throw InputError(name, std::string("not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(name, "expected a JSON object");
  if (!j.contains("format") || !j["format"].is_string() ||
      j["format"].get<std::string>() != "ejectid-fitted/1")
    throw InputError(name + ": format", "expected 'ejectid-fitted/1'");
  FittedParams f;
  if (j.contains("seat")) {
    if (!j["seat"].is_string()) throw InputError(name + ": seat", "expected text");
    f.seat = j["seat"].get<std::string>();
  }
  if (!j.contains("parameters") || !j["parameters"].is_object())
    throw InputError(name + ": parameters", "missing or not an object");
  const auto& params = j["parameters"];
  for (auto it = params.begin(); it != params.end(); ++it)
    if (ParamFromName(it.key()) == kNumParams)
      throw InputError(name + ": parameters." + it.key(), "unknown parameter");
  const auto& infos = ParamInfos();
  for (int i = 0; i < kNumParams; ++i) {
    const std::string key(infos[i].name);
    // An open form's parameter may be absent (a file of a model without it):
    // its default is the form that model had.
    if (IsOptionalForm(i) && !params.contains(key)) {
      f.values[i] = OptionalFormDefault(i);
      continue;
    }
    if (!params.contains(key)) throw InputError(name + ": parameters." + key, "missing");
    f.values[i] = Finite(params[key], name, "parameters." + key);
  }
  f.free = Names(j, name, "free");
  f.effects = Names(j, name, "effects");
  if (j.contains("covariance")) {
    const auto& c = j["covariance"];
    f.cov_names = Names(c, name, "names");
    if (!c.contains("matrix") || !c["matrix"].is_array() || c["matrix"].size() != f.cov_names.size())
      throw InputError(name + ": covariance.matrix", "must be square, one row per name");
    for (std::size_t r = 0; r < f.cov_names.size(); ++r) {
      const auto& row = c["matrix"][r];
      if (!row.is_array() || row.size() != f.cov_names.size())
        throw InputError(name + ": covariance.matrix[" + std::to_string(r) + "]", "wrong length");
      std::vector<double> v;
      for (std::size_t k = 0; k < row.size(); ++k)
        v.push_back(Finite(row[k], name, "covariance.matrix[" + std::to_string(r) + "]"));
      f.covariance.push_back(v);
    }
    for (std::size_t r = 0; r < f.covariance.size(); ++r)
      for (std::size_t k = 0; k < r; ++k)
        if (std::abs(f.covariance[r][k] - f.covariance[k][r]) >
            1e-9 * std::sqrt(std::abs(f.covariance[r][r] * f.covariance[k][k])) + 1e-300)
          throw InputError(name + ": covariance.matrix", "not symmetric");
    for (const auto& n : f.cov_names)
      if (ParamFromName(n) == kNumParams)
        throw InputError(name + ": covariance.names", "unknown parameter '" + n + "'");
  }
  f.undetermined = Names(j, name, "undetermined");
  for (const auto& n : f.undetermined) {
    if (ParamFromName(n) == kNumParams)
      throw InputError(name + ": undetermined", "unknown parameter '" + n + "'");
    if (std::find(f.free.begin(), f.free.end(), n) == f.free.end())
      throw InputError(name + ": undetermined", "'" + n + "' is not in free");
    if (std::find(f.cov_names.begin(), f.cov_names.end(), n) != f.cov_names.end())
      throw InputError(name + ": undetermined",
                       "'" + n + "' has a covariance row; an undetermined parameter has no sigma");
  }
  return f;
}

FittedParams ReadFittedParams(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open fitted parameters");
  std::stringstream ss;
  ss << in.rdbuf();
  return ParseFittedParams(ss.str(), file.string());
}

void WriteFittedParams(const FittedParams& f, const std::filesystem::path& file) {
  nlohmann::json j;
  j["format"] = "ejectid-fitted/1";
  j["seat"] = f.seat;
  nlohmann::json params = nlohmann::json::object();
  const auto& infos = ParamInfos();
  for (int i = 0; i < kNumParams; ++i) params[std::string(infos[i].name)] = f.values[i];
  j["parameters"] = params;
  j["free"] = f.free;
  j["effects"] = f.effects;
  j["covariance"] = {{"names", f.cov_names}, {"matrix", f.covariance}};
  j["undetermined"] = f.undetermined;
  const std::string text = j.dump(2) + "\n";
  ParseFittedParams(text, file.string());  // what simulate --params would refuse is not written
  WriteFileAtomically(file, text);
}

}  // namespace ejectid::model
