// report.json: RunReport to and from JSON. nlohmann::json keeps keys in
// sorted order, so the text depends on the values alone.
#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "run_folder/run_folder.h"

namespace ejectid::run_folder {
namespace {

using nlohmann::json;

json FlightJson(const FlightSummary& f) {
  return json{{"speed_mps", f.speed_mps},   {"alpha_deg", f.alpha_deg},
              {"pitch_deg", f.pitch_deg},   {"bank_deg", f.bank_deg},
              {"altitude_m", f.altitude_m}, {"wind_mps", f.wind_mps ? json(*f.wind_mps) : json()}};
}

json ParameterJson(const ParameterEstimate& p) {
  json j = {{"name", p.name}, {"value", p.value}, {"unit", p.unit}};
  if (p.sigma) j["sigma"] = *p.sigma;
  if (p.sigma_raw) j["sigma_raw"] = *p.sigma_raw;
  if (p.ci95_lo && p.ci95_hi) j["ci95"] = {*p.ci95_lo, *p.ci95_hi};
  if (p.nominal) j["nominal"] = *p.nominal;
  if (p.determined) j["determined"] = *p.determined;
  if (p.film) {
    j["film"] = *p.film;
    j["film_case"] = p.film_case;
  }
  if (p.at_bound)
    j["at_bound"] = *p.at_bound == Bound::kLower   ? json("lower")
                    : *p.at_bound == Bound::kUpper ? json("upper")
                                                   : json();
  return j;
}

json ParametersJson(const std::vector<ParameterEstimate>& params) {
  json out = json::array();
  for (const ParameterEstimate& p : params) out.push_back(ParameterJson(p));
  return out;
}

json MismatchJson(const std::vector<MismatchWindow>& windows) {
  json out = json::array();
  for (const MismatchWindow& m : windows)
    out.push_back({{"channel", m.channel},
                   {"t_start_s", m.t_start_s},
                   {"t_end_s", m.t_end_s},
                   {"phase", m.phase},
                   {"reason", m.reason}});
  return out;
}

json ChannelJson(const ChannelValues& v) {
  json out = json::object();
  for (const auto& [channel, value] : v) out[channel] = value;
  return out;
}

json FitJson(const RunReport& r) {
  json fit;
  if (r.converged) fit["converged"] = *r.converged;
  fit["message"] = r.fit_message;
  if (r.n_obs) fit["n_obs"] = *r.n_obs;
  if (!r.rms.empty()) fit["rms"] = ChannelJson(r.rms);
  if (!r.noise_scale.empty()) fit["noise_scale"] = ChannelJson(r.noise_scale);
  if (!r.noise_correlation.empty()) {
    json corr = json::object();
    for (const auto& [channel, lags] : r.noise_correlation) corr[channel] = lags;
    fit["noise_correlation"] = corr;
  }
  if (const auto& np = r.noise_profile) {
    json along = {{"t_s", np->t_s}};
    for (const auto& [channel, factor] : np->factor) along[channel] = factor;
    fit["noise_profile"] = along;
  }
  if (const auto& s = r.systematic_error)
    fit["systematic_error"] = {
        {"x_m", s->x_m}, {"z_m", s->z_m}, {"theta_deg", s->theta_deg}, {"tau_s", s->tau_s}};
  if (r.iterations) fit["iterations"] = *r.iterations;
  if (r.multistart_starts || r.multistart_agreed)
    fit["multistart"] = {{"starts", r.multistart_starts.value_or(0)},
                         {"agreed", r.multistart_agreed.value_or(0)}};
  fit["parameters"] = ParametersJson(r.parameters);
  json fixed = json::array();
  for (const FixedParameter& f : r.fixed) {
    fixed.push_back({{"name", f.name}, {"value", f.value}, {"unit", f.unit}});
    if (f.source) fixed.back()["source"] = *f.source;
  }
  fit["fixed"] = fixed;
  if (r.priors) {
    json priors = json::array();
    for (const PriorCheck& c : *r.priors)
      priors.push_back({{"name", c.name},
                        {"mean", c.mean},
                        {"sd", c.sd},
                        {"unit", c.unit},
                        {"value", c.value},
                        {"sigma", c.sigma},
                        {"conflict_sigma", c.conflict_sigma}});
    fit["priors"] = priors;
  }
  if (r.correlation)
    fit["correlation"] = {{"names", r.correlation->names}, {"matrix", r.correlation->matrix}};
  json und = json::array();
  for (const Undetermined& d : r.undetermined)
    und.push_back({{"parameters", d.parameters}, {"direction", d.direction}});
  fit["undetermined"] = und;
  return fit;
}

json FallbackJson(const Fallback& f) {
  json j = {{"description", f.description}, {"axis", f.axis}, {"unit", f.unit}};
  if (f.t_start_s) j["t_start_s"] = *f.t_start_s;
  if (f.t_end_s) j["t_end_s"] = *f.t_end_s;
  if (f.t_centre_s) j["t_centre_s"] = *f.t_centre_s;
  if (f.size) j["size"] = *f.size;
  json comps = json::array();
  for (const LoadComponent& c : f.components)
    comps.push_back({{"axis", c.axis}, {"value", c.value}, {"sigma", c.sigma}, {"unit", c.unit}});
  j["components"] = comps;
  if (f.mismatch_left_share) j["mismatch_left_share"] = *f.mismatch_left_share;
  if (!f.rms_after.empty()) j["rms_after"] = ChannelJson(f.rms_after);
  return j;
}

json DiagnosisJson(const RunReport& r) {
  json diag;
  diag["mismatch"] = MismatchJson(r.mismatch);
  if (!r.diagnosis_scope.empty()) diag["scope"] = r.diagnosis_scope;
  json added = json::array();
  for (const EffectAdded& a : r.effects_added) {
    json e = {{"id", a.id},
              {"explanation", a.explanation},
              {"meaning", a.meaning},
              {"parameters", ParametersJson(a.parameters)},
              {"rms_after", ChannelJson(a.rms_after)}};
    if (a.delta_bic) e["delta_bic"] = *a.delta_bic;
    if (a.likelihood_ratio) e["likelihood_ratio"] = *a.likelihood_ratio;
    if (!a.prior_evidence.empty()) e["prior_evidence"] = a.prior_evidence;
    added.push_back(e);
  }
  diag["effects_added"] = added;
  json cands = json::array();
  for (const Candidate& c : r.candidates) {
    json e = {{"id", c.id}, {"physics", c.physics}, {"decision", c.decision}, {"reason", c.reason}};
    if (c.score) e["score"] = *c.score;
    if (c.p_value) e["p_value"] = *c.p_value;
    if (c.distinguishable) e["distinguishable"] = *c.distinguishable;
    if (c.own_signature) e["own_signature"] = *c.own_signature;
    if (c.likelihood_ratio) e["likelihood_ratio"] = *c.likelihood_ratio;
    if (c.mismatch_left_share) e["mismatch_left_share"] = *c.mismatch_left_share;
    if (c.detectable)
      e["detectable"] = {{"parameter", c.detectable->parameter},
                         {"unit", c.detectable->unit},
                         {"sigma", c.detectable->sigma},
                         {"smallest_named", c.detectable->smallest_named}};
    cands.push_back(e);
  }
  diag["candidates"] = cands;
  if (r.fallback) diag["fallback"] = FallbackJson(*r.fallback);
  diag["verdict"] = r.verdict;
  if (r.diagnosis_run) diag["run"] = *r.diagnosis_run;
  if (!r.outcome.empty()) diag["outcome"] = r.outcome;
  return diag;
}

json FilmJson(const FilmSummary& f) {
  json e = {{"index", f.index},
            {"case", f.case_id},
            {"rms", ChannelJson(f.rms)},
            {"rms_final", ChannelJson(f.rms_final)},
            {"noise_scale", ChannelJson(f.noise_scale)},
            {"nuisances", f.nuisances}};
  if (f.flight) e["flight"] = FlightJson(*f.flight);
  if (f.n_obs) e["n_obs"] = *f.n_obs;
  if (const auto& o = f.observation) {
    e["observation"] = {{"kind", o->kind}};
    if (o->camera_m) {
      e["observation"]["camera_m"] = *o->camera_m;
      e["observation"]["targets"] = o->targets;
    }
  }
  if (!f.case_dir.empty()) e["case_dir"] = f.case_dir;
  if (!f.digitised.empty()) e["digitised"] = f.digitised;
  if (f.mismatch) e["mismatch"] = MismatchJson(*f.mismatch);
  if (!f.files.empty()) e["files"] = f.files;
  return e;
}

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
  // null is how nlohmann-json writes NaN: a value the run could not compute.
  double NumberOrNan(const json& v, const std::string& path) const {
    return v.is_null() ? std::nan("") : Number(v, path);
  }
  double Number(const json& j, const char* key, const std::string& path) const {
    return Number(Required(j, key, path), Join(path, key));
  }
  // An array of finite numbers.
  std::vector<double> Numbers(const json& a, const std::string& path) const {
    if (!a.is_array()) Fail(path, "expected an array of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < a.size(); ++i) out.push_back(Number(a[i], Index(path, i)));
    return out;
  }
  std::optional<double> OptNumber(const json& j, const char* key, const std::string& path) const {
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
  std::vector<std::string> OptStrings(const json& j, const char* key, const std::string& path) const {
    std::vector<std::string> out;
    const json& a = OptArray(j, key, path);
    for (size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_string()) Fail(Index(Join(path, key), i), "expected a string");
      out.push_back(a[i].get<std::string>());
    }
    return out;
  }
  // An optional array: empty when absent.
  const json& OptArray(const json& j, const char* key, const std::string& path) const {
    static const json kEmpty = json::array();
    const json* v = Optional(j, key);
    if (!v) return kEmpty;
    if (!v->is_array()) Fail(Join(path, key), "expected an array");
    return *v;
  }
  ChannelValues NumberMap(const json& j, const char* key, const std::string& path) const {
    ChannelValues out;
    const json* v = Optional(j, key);
    if (!v) return out;
    if (!v->is_object()) Fail(Join(path, key), "expected an object");
    for (auto it = v->begin(); it != v->end(); ++it)
      out[it.key()] = NumberOrNan(it.value(), Join(Join(path, key), it.key().c_str()));
    return out;
  }

  static std::string Join(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }
  static std::string Index(const std::string& path, size_t i) { return fmt::format("{}[{}]", path, i); }

 private:
  std::string file_;
};

FlightSummary ReadFlight(const JsonReader& r, const json& f, const std::string& path) {
  FlightSummary fl;
  fl.speed_mps = r.Number(f, "speed_mps", path);
  fl.alpha_deg = r.OptNumber(f, "alpha_deg", path).value_or(0.0);
  fl.pitch_deg = r.OptNumber(f, "pitch_deg", path).value_or(0.0);
  fl.bank_deg = r.OptNumber(f, "bank_deg", path).value_or(0.0);
  fl.altitude_m = r.OptNumber(f, "altitude_m", path).value_or(0.0);
  fl.wind_mps = r.OptNumber(f, "wind_mps", path);
  return fl;
}

ParameterEstimate ReadParameter(const JsonReader& r, const json& p, const std::string& path) {
  ParameterEstimate e;
  e.name = r.String(p, "name", path);
  e.value = r.NumberOrNan(r.Required(p, "value", path), JsonReader::Join(path, "value"));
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
  e.determined = r.OptBool(p, "determined", path);
  e.film = r.OptInt(p, "film", path);
  e.film_case = r.OptString(p, "film_case", path);
  if (const auto it = p.find("at_bound"); it != p.end()) {
    const std::string b = it->is_null() ? "" : r.OptString(p, "at_bound", path);
    if (b == "lower")
      e.at_bound = Bound::kLower;
    else if (b == "upper")
      e.at_bound = Bound::kUpper;
    else if (b.empty())
      e.at_bound = Bound::kNone;
    else
      r.Fail(JsonReader::Join(path, "at_bound"), "expected \"lower\", \"upper\" or null, got '" + b + "'");
  }
  return e;
}

std::vector<ParameterEstimate> ReadParameters(const JsonReader& r, const json& a, const std::string& path) {
  std::vector<ParameterEstimate> out;
  for (size_t i = 0; i < a.size(); ++i) out.push_back(ReadParameter(r, a[i], JsonReader::Index(path, i)));
  return out;
}

Correlation ReadCorrelation(const JsonReader& r, const json& c) {
  Correlation corr;
  corr.names = r.OptStrings(c, "names", "fit.correlation");
  r.Required(c, "names", "fit.correlation");
  const json& matrix = r.Required(c, "matrix", "fit.correlation");
  if (!matrix.is_array() || matrix.size() != corr.names.size())
    r.Fail("fit.correlation.matrix", fmt::format("expected {} rows, one per name", corr.names.size()));
  for (size_t i = 0; i < matrix.size(); ++i) {
    const std::string row_path = JsonReader::Index("fit.correlation.matrix", i);
    if (!matrix[i].is_array() || matrix[i].size() != corr.names.size())
      r.Fail(row_path, fmt::format("expected {} values", corr.names.size()));
    std::vector<double> row;
    for (size_t k = 0; k < matrix[i].size(); ++k) {
      // null (NaN): a correlation the fit could not compute.
      const double v = r.NumberOrNan(matrix[i][k], JsonReader::Index(row_path, k));
      if (std::abs(v) > 1.0 + 1e-9) r.Fail(JsonReader::Index(row_path, k), "not in [-1, 1]");
      row.push_back(v);
    }
    corr.matrix.push_back(std::move(row));
  }
  return corr;
}

void ReadFitSection(const JsonReader& r, const json& fit, RunReport& out) {
  const std::string path = "fit";
  if (!fit.is_object()) r.Fail(path, "expected an object");
  out.converged = r.OptBool(fit, "converged", path);
  out.fit_message = r.OptString(fit, "message", path);
  out.n_obs = r.OptInt(fit, "n_obs", path);
  out.iterations = r.OptInt(fit, "iterations", path);
  out.rms = r.NumberMap(fit, "rms", path);
  out.noise_scale = r.NumberMap(fit, "noise_scale", path);
  if (const json* c = r.Optional(fit, "noise_correlation")) {
    const std::string p = "fit.noise_correlation";
    if (!c->is_object()) r.Fail(p, "expected an object");
    for (auto it = c->begin(); it != c->end(); ++it) {
      const std::string q = p + "." + it.key();
      std::vector<double> lags = r.Numbers(it.value(), q);
      for (std::size_t i = 0; i < lags.size(); ++i)
        if (lags[i] < 0 || lags[i] > 1)
          r.Fail(JsonReader::Index(q, i), fmt::format("correlation {} outside [0, 1]", lags[i]));
      out.noise_correlation[it.key()] = std::move(lags);
    }
  }
  if (const json* np = r.Optional(fit, "noise_profile")) {
    const std::string p = "fit.noise_profile";
    if (!np->is_object()) r.Fail(p, "expected an object");
    RunReport::NoiseProfile along;
    if (!np->contains("t_s")) r.Fail(p + ".t_s", "missing");
    along.t_s = r.Numbers(np->at("t_s"), p + ".t_s");
    for (std::size_t i = 1; i < along.t_s.size(); ++i)
      if (!(along.t_s[i] > along.t_s[i - 1]))
        r.Fail(JsonReader::Index(p + ".t_s", i), "times must increase");
    for (auto it = np->begin(); it != np->end(); ++it) {
      if (it.key() == "t_s") continue;
      const std::string q = p + "." + it.key();
      std::vector<double> f = r.Numbers(it.value(), q);
      if (f.size() != along.t_s.size())
        r.Fail(q, fmt::format("{} factors for {} times", f.size(), along.t_s.size()));
      for (std::size_t i = 0; i < f.size(); ++i)
        if (!(f[i] > 0)) r.Fail(JsonReader::Index(q, i), fmt::format("factor {} is not positive", f[i]));
      along.factor[it.key()] = std::move(f);
    }
    out.noise_profile = std::move(along);
  }
  if (const json* s = r.Optional(fit, "systematic_error")) {
    const std::string p = "fit.systematic_error";
    out.systematic_error = SystematicError{r.Number(*s, "x_m", p), r.Number(*s, "z_m", p),
                                           r.Number(*s, "theta_deg", p), r.Number(*s, "tau_s", p)};
  }
  if (const json* m = r.Optional(fit, "multistart")) {
    out.multistart_starts = r.OptInt(*m, "starts", "fit.multistart");
    out.multistart_agreed = r.OptInt(*m, "agreed", "fit.multistart");
  }
  const json& params = r.Required(fit, "parameters", path);
  if (!params.is_array()) r.Fail("fit.parameters", "expected an array");
  out.parameters = ReadParameters(r, params, "fit.parameters");
  const json& fixed = r.OptArray(fit, "fixed", path);
  for (size_t i = 0; i < fixed.size(); ++i) {
    const std::string p = JsonReader::Index("fit.fixed", i);
    FixedParameter f{r.String(fixed[i], "name", p), r.Number(fixed[i], "value", p),
                     r.OptString(fixed[i], "unit", p), std::nullopt};
    if (r.Optional(fixed[i], "source")) f.source = r.OptString(fixed[i], "source", p);
    out.fixed.push_back(std::move(f));
  }
  if (r.Optional(fit, "priors")) {
    const json& priors = r.OptArray(fit, "priors", path);
    out.priors.emplace();
    for (size_t i = 0; i < priors.size(); ++i) {
      const std::string p = JsonReader::Index("fit.priors", i);
      const json& c = priors[i];
      out.priors->push_back({r.String(c, "name", p), r.Number(c, "mean", p), r.Number(c, "sd", p),
                             r.OptString(c, "unit", p), r.Number(c, "value", p), r.Number(c, "sigma", p),
                             r.Number(c, "conflict_sigma", p)});
    }
  }
  if (const json* c = r.Optional(fit, "correlation")) out.correlation = ReadCorrelation(r, *c);
  const json& und = r.OptArray(fit, "undetermined", path);
  for (size_t i = 0; i < und.size(); ++i) {
    const std::string p = JsonReader::Index("fit.undetermined", i);
    out.undetermined.push_back({r.OptStrings(und[i], "parameters", p), r.OptString(und[i], "direction", p)});
  }
}

std::vector<MismatchWindow> ReadMismatch(const JsonReader& r, const json& mm, const std::string& path) {
  std::vector<MismatchWindow> out;
  for (size_t i = 0; i < mm.size(); ++i) {
    const std::string p = JsonReader::Index(path, i);
    MismatchWindow w;
    w.channel = r.String(mm[i], "channel", p);
    w.t_start_s = r.Number(mm[i], "t_start_s", p);
    w.t_end_s = r.Number(mm[i], "t_end_s", p);
    if (w.t_end_s < w.t_start_s) r.Fail(p + ".t_end_s", "before t_start_s");
    w.phase = r.OptString(mm[i], "phase", p);
    w.reason = r.OptString(mm[i], "reason", p);
    out.push_back(std::move(w));
  }
  return out;
}

Fallback ReadFallback(const JsonReader& r, const json& f) {
  const std::string p = "diagnosis.fallback";
  Fallback fb;
  fb.description = r.OptString(f, "description", p);
  fb.axis = r.OptString(f, "axis", p);
  fb.unit = r.OptString(f, "unit", p);
  fb.t_start_s = r.OptNumber(f, "t_start_s", p);
  fb.t_end_s = r.OptNumber(f, "t_end_s", p);
  fb.t_centre_s = r.OptNumber(f, "t_centre_s", p);
  fb.size = r.OptNumber(f, "size", p);
  const json& comps = r.OptArray(f, "components", p);
  for (size_t i = 0; i < comps.size(); ++i) {
    const std::string cp = JsonReader::Index(p + ".components", i);
    fb.components.push_back({r.OptString(comps[i], "axis", cp), r.Number(comps[i], "value", cp),
                             r.Number(comps[i], "sigma", cp), r.OptString(comps[i], "unit", cp)});
  }
  fb.mismatch_left_share = r.OptNumber(f, "mismatch_left_share", p);
  fb.rms_after = r.NumberMap(f, "rms_after", p);
  return fb;
}

void ReadDiagnosisSection(const JsonReader& r, const json& d, RunReport& out) {
  const std::string path = "diagnosis";
  if (!d.is_object()) r.Fail(path, "expected an object");
  out.has_diagnosis = true;
  out.mismatch = ReadMismatch(r, r.OptArray(d, "mismatch", path), "diagnosis.mismatch");
  out.diagnosis_scope = r.OptString(d, "scope", path);
  const json& added = r.OptArray(d, "effects_added", path);
  for (size_t i = 0; i < added.size(); ++i) {
    const std::string p = JsonReader::Index("diagnosis.effects_added", i);
    EffectAdded e;
    e.id = r.String(added[i], "id", p);
    e.explanation = r.OptString(added[i], "explanation", p);
    e.meaning = r.OptString(added[i], "meaning", p);
    e.prior_evidence = r.OptString(added[i], "prior_evidence", p);
    e.parameters = ReadParameters(r, r.OptArray(added[i], "parameters", p), p + ".parameters");
    e.rms_after = r.NumberMap(added[i], "rms_after", p);
    e.delta_bic = r.OptNumber(added[i], "delta_bic", p);
    e.likelihood_ratio = r.OptNumber(added[i], "likelihood_ratio", p);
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
    c.own_signature = r.OptNumber(cands[i], "own_signature", p);
    c.decision = r.OptString(cands[i], "decision", p);
    c.reason = r.OptString(cands[i], "reason", p);
    c.likelihood_ratio = r.OptNumber(cands[i], "likelihood_ratio", p);
    c.mismatch_left_share = r.OptNumber(cands[i], "mismatch_left_share", p);
    if (const json* dt = r.Optional(cands[i], "detectable")) {
      const std::string pd = JsonReader::Join(p, "detectable");
      Detectable d;
      d.parameter = r.String(*dt, "parameter", pd);
      d.unit = r.String(*dt, "unit", pd);
      d.sigma = r.Number(*dt, "sigma", pd);
      d.smallest_named = r.Number(*dt, "smallest_named", pd);
      c.detectable = d;
    }
    out.candidates.push_back(std::move(c));
  }
  if (const json* f = r.Optional(d, "fallback")) out.fallback = ReadFallback(r, *f);
  out.verdict = r.OptString(d, "verdict", path);
  out.diagnosis_run = r.OptBool(d, "run", path);
  out.outcome = r.OptString(d, "outcome", path);
}

FilmSummary ReadFilm(const JsonReader& r, const json& f, const std::string& p) {
  FilmSummary film;
  const std::optional<int> index = r.OptInt(f, "index", p);
  if (!index) r.Fail(p + ".index", "missing");
  film.index = *index;
  film.case_id = r.OptString(f, "case", p);
  if (const json* fl = r.Optional(f, "flight")) film.flight = ReadFlight(r, *fl, p + ".flight");
  film.n_obs = r.OptInt(f, "n_obs", p);
  film.rms = r.NumberMap(f, "rms", p);
  film.rms_final = r.NumberMap(f, "rms_final", p);
  film.noise_scale = r.NumberMap(f, "noise_scale", p);
  film.nuisances = r.OptStrings(f, "nuisances", p);
  if (const json* o = r.Optional(f, "observation")) {
    const std::string op = p + ".observation";
    Observation obs;
    obs.kind = r.OptString(*o, "kind", op);
    if (const json* cam = r.Optional(*o, "camera_m")) {
      if (!cam->is_array() || cam->size() != 3) r.Fail(op + ".camera_m", "expected [x, y, z]");
      obs.camera_m = r.Numbers(*cam, op + ".camera_m");
    }
    obs.targets = r.OptStrings(*o, "targets", op);
    film.observation = std::move(obs);
  }
  film.case_dir = r.OptString(f, "case_dir", p);
  film.digitised = r.OptString(f, "digitised", p);
  if (r.Optional(f, "mismatch"))
    film.mismatch = ReadMismatch(r, r.OptArray(f, "mismatch", p), p + ".mismatch");
  film.files = r.OptString(f, "files", p);
  return film;
}

}  // namespace

std::string FormatRunReport(const RunReport& r) {
  json report;
  report["format"] = r.format;
  report["case"] = r.case_id;
  report["seat"] = r.seat;
  if (r.flight) report["flight"] = FlightJson(*r.flight);
  report["fit"] = FitJson(r);
  if (r.has_diagnosis) report["diagnosis"] = DiagnosisJson(r);
  json events = json::array();
  for (const Event& e : r.events) events.push_back({{"event", e.event}, {"t_s", e.t_s}});
  report["events"] = events;
  if (const auto& l = r.loads) {
    json loads = json::object();
    auto put = [&](const char* key, const std::optional<double>& v) {
      if (v) loads[key] = *v;
    };
    put("peak_nz_g", l->peak_nz_g);
    put("peak_nx_g", l->peak_nx_g);
    put("dri", l->dri);
    put("fin_min_distance_m", l->fin_min_distance_m);
    put("fin_min_t_s", l->fin_min_t_s);
    report["loads"] = loads;
  }
  if (const auto& t = r.trace) {
    json inputs = json::array();
    for (const TraceInput& i : t->inputs)
      inputs.push_back({{"role", i.role}, {"path", i.path}, {"sha256", i.sha256}});
    report["trace"] = {{"tool", t->tool},
                       {"commit", t->commit},
                       {"command_line", t->command_line},
                       {"date_utc", t->date_utc},
                       {"inputs", inputs}};
  }
  if (!r.films.empty()) {
    json films = json::array();
    for (const FilmSummary& f : r.films) films.push_back(FilmJson(f));
    report["films"] = films;
  }
  return report.dump(2) + "\n";
}

void WriteRunReport(const RunReport& report, const std::filesystem::path& file) {
  WriteFileAtomically(file, FormatRunReport(report));
}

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
  if (const json* f = r.Optional(j, "flight")) out.flight = ReadFlight(r, *f, "flight");
  ReadFitSection(r, r.Required(j, "fit", ""), out);
  if (const json* d = r.Optional(j, "diagnosis")) ReadDiagnosisSection(r, *d, out);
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
  if (const json* t = r.Optional(j, "trace")) {
    Trace trace;
    trace.tool = r.OptString(*t, "tool", "trace");
    trace.commit = r.OptString(*t, "commit", "trace");
    trace.command_line = r.OptString(*t, "command_line", "trace");
    trace.date_utc = r.OptString(*t, "date_utc", "trace");
    const json& inputs = r.OptArray(*t, "inputs", "trace");
    for (size_t i = 0; i < inputs.size(); ++i) {
      const std::string p = JsonReader::Index("trace.inputs", i);
      trace.inputs.push_back({r.OptString(inputs[i], "role", p), r.String(inputs[i], "path", p),
                              r.String(inputs[i], "sha256", p)});
    }
    out.trace = std::move(trace);
  }
  const json& films = r.OptArray(j, "films", "");
  for (size_t i = 0; i < films.size(); ++i)
    out.films.push_back(ReadFilm(r, films[i], JsonReader::Index("films", i)));
  return out;
}

}  // namespace ejectid::run_folder
