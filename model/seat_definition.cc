#include "model/seat_definition.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/input_error.h"
#include "common/units.h"
#include "common/yaml_reader.h"
#include "model/k36dm_yaml.h"  // generated: kK36dmYaml

namespace ejectid::model {
namespace {

using Reader = YamlReader;

UniformTable ReadTable(const Reader& r, const YAML::Node& aero, const std::string& grid_key,
                       const std::string& key, int expected, bool periodic) {
  const YAML::Node grid = r.Child(aero, grid_key, "aero");
  const double start = r.Number(r.Child(grid, "start", "aero." + grid_key), "aero." + grid_key + ".start");
  const double step = r.Number(r.Child(grid, "step", "aero." + grid_key), "aero." + grid_key + ".step");
  if (step <= 0) r.Fail("aero." + grid_key + ".step", "must be > 0");
  std::vector<double> v = r.Numbers(r.Child(aero, key, "aero"), "aero." + key);
  if (static_cast<int>(v.size()) != expected)
    r.Fail("aero." + key, "expected " + std::to_string(expected) + " values on the " + grid_key +
                              " grid, got " + std::to_string(v.size()));
  return UniformTable(start * kDegToRad, step * kDegToRad, std::move(v), periodic);
}

Eigen::Vector3d ReadVector3(const Reader& r, const YAML::Node& node, const std::string& field) {
  std::vector<double> v = r.Numbers(node, field);
  if (v.size() != 3) r.Fail(field, "expected 3 numbers");
  return {v[0], v[1], v[2]};
}

}  // namespace

SeatDefinition ParseSeatDefinitionUnchecked(const std::string& yaml_text, const std::string& name);

SeatDefinition ParseSeatDefinition(const std::string& yaml_text, const std::string& name) {
  // yaml-cpp throws for shapes the reader does not expect (a mapping used as
  // a key, found by fuzzing): every one is the file's fault.
  try {
    return ParseSeatDefinitionUnchecked(yaml_text, name);
  } catch (const YAML::Exception& e) {
    throw InputError(name + ":" + std::to_string(e.mark.line + 1), "malformed YAML: " + e.msg);
  }
}

SeatDefinition ParseSeatDefinitionUnchecked(const std::string& yaml_text, const std::string& name) {
  const Reader r(name);
  const YAML::Node root = LoadYaml(yaml_text, name);
  SeatDefinition def;
  const std::string format = r.Text(r.Child(root, "format", ""), "format");
  if (format != "ejectid-seat/1") r.Fail("format", "expected 'ejectid-seat/1', got '" + format + "'");
  def.name = r.Text(r.Child(root, "name", ""), "name");

  const YAML::Node params = r.Child(root, "parameters", "");
  if (!params.IsMap()) r.Fail("parameters", "expected a mapping");
  const auto& infos = ParamInfos();
  for (auto it = params.begin(); it != params.end(); ++it) {
    if (!it->first.IsScalar()) r.Fail("parameters", "a parameter name must be plain text");
    const std::string key = it->first.as<std::string>();
    if (ParamFromName(key) == kNumParams) r.Fail("parameters." + key, it->second, "unknown parameter");
  }
  for (int i = 0; i < kNumParams; ++i) {
    const std::string key(infos[i].name);
    const std::string field = "parameters." + key;
    const YAML::Node entry = params[key];
    const bool optional = key.rfind("eff_", 0) == 0 || i == kWind || IsOptionalForm(i);
    if (!entry) {
      if (!optional) r.Fail(field, "missing");
      def.values[i] = IsOptionalForm(i) ? OptionalFormDefault(i) : 0.0;
      def.sources[i] = i == kWind               ? "flight condition: set from the case"
                       : i == kChuteShape       ? "nominal model: the smoothstep fill curve"
                       : i == kCatapultRise     ? "nominal model: the catapult force a step"
                       : i == kCatapultExitPush ? "nominal model: the catapult pushes until t_I"
                       : i == kCatapultRiseShape ? "nominal model: the catapult force rises first-order"
                       : i >= kTIIKnot1Shift && i <= kTIIKnot4Shift ? "nominal model: T_II's knots as tabled"
                       : i == kTIISmooth ? "nominal model: T_II straight between its knots"
                                                : "nominal model: effect absent";
      continue;
    }
    if (!entry.IsMap()) r.Fail(field, entry, "expected {value: <number>, source: \"<text>\"}");
    r.RejectUnknownKeys(entry, field, {"value", "source", "sd"});
    const double v = r.Number(r.Child(entry, "value", field), field + ".value");
    if (v < infos[i].lower || v > infos[i].upper)
      r.Fail(field + ".value", "value " + std::to_string(v) + " " + std::string(infos[i].unit) +
                                   " is outside [" + std::to_string(infos[i].lower) + ", " +
                                   std::to_string(infos[i].upper) + "]");
    def.values[i] = v;
    if (const YAML::Node sd = Reader::Find(entry, "sd")) {
      const double t = r.Number(sd, field + ".sd");
      if (!(t > 0)) r.Fail(field + ".sd", sd, "a tolerance must be > 0, got " + std::to_string(t));
      if (t > infos[i].upper - infos[i].lower)
        r.Fail(field + ".sd", sd,
               "tolerance " + std::to_string(t) + " " + std::string(infos[i].unit) +
                   " is wider than the parameter's whole range [" + std::to_string(infos[i].lower) + ", " +
                   std::to_string(infos[i].upper) + "]");
      def.sd[i] = t;
    }
    def.sources[i] = r.Text(r.Child(entry, "source", field), field + ".source");
    if (def.sources[i].empty()) r.Fail(field + ".source", "must say where the value came from");
  }
  if (def.values[kL1] >= def.values[kRailLength])
    r.Fail("parameters.l1_m.value", "must be less than rail_length_m");
  if (def.values[kLp] > def.values[kRailLength])
    r.Fail("parameters.l_p_m.value", "must not exceed rail_length_m");
  const double removable = def.values[kStage1Mass] + def.values[kStage2Mass] + def.values[kHeadrestMass] +
                           def.values[kContainerMass];
  if (removable >= def.values[kSeatMass])
    r.Fail("parameters.m_seat_kg.value", "must exceed the charges, headrest and container together");

  const YAML::Node aero = r.Child(root, "aero", "");
  def.aero.source = r.Text(r.Child(aero, "source", "aero"), "aero.source");
  const YAML::Node agrid = r.Child(aero, "alpha_deg", "aero");
  const double astep = r.Number(r.Child(agrid, "step", "aero.alpha_deg"), "aero.alpha_deg.step");
  if (astep <= 0 || std::fmod(360.0, astep) > 1e-9)
    r.Fail("aero.alpha_deg.step", "must divide 360 deg (the alpha tables cover the whole circle)");
  const int na = static_cast<int>(std::lround(360.0 / astep));
  def.aero.ca = ReadTable(r, aero, "alpha_deg", "C_A", na, true);
  def.aero.cn = ReadTable(r, aero, "alpha_deg", "C_N", na, true);
  def.aero.cm = ReadTable(r, aero, "alpha_deg", "C_m", na, true);
  const YAML::Node bgrid = r.Child(aero, "beta_deg", "aero");
  const double bstep = r.Number(r.Child(bgrid, "step", "aero.beta_deg"), "aero.beta_deg.step");
  const double bstart = r.Number(r.Child(bgrid, "start", "aero.beta_deg"), "aero.beta_deg.start");
  if (bstep <= 0) r.Fail("aero.beta_deg.step", "must be > 0");
  const int nb = static_cast<int>(std::lround((90.0 - bstart) / bstep)) + 1;
  def.aero.cy = ReadTable(r, aero, "beta_deg", "C_y", nb, false);
  def.aero.cl = ReadTable(r, aero, "beta_deg", "C_l", nb, false);
  def.aero.cn_yaw = ReadTable(r, aero, "beta_deg", "C_n", nb, false);

  const YAML::Node ac = r.Child(root, "aircraft", "");
  AircraftModel& a = def.aircraft;
  a.source = r.Text(r.Child(ac, "source", "aircraft"), "aircraft.source");
  a.mass_kg = r.Number(r.Child(ac, "mass_kg", "aircraft"), "aircraft.mass_kg");
  a.wing_area_m2 = r.Number(r.Child(ac, "wing_area_m2", "aircraft"), "aircraft.wing_area_m2");
  a.cl_alpha_per_rad = r.Number(r.Child(ac, "cl_alpha_per_rad", "aircraft"), "aircraft.cl_alpha_per_rad");
  a.alpha_zero_lift_deg =
      r.Number(r.Child(ac, "alpha_zero_lift_deg", "aircraft"), "aircraft.alpha_zero_lift_deg");
  a.alpha_max_deg = r.Number(r.Child(ac, "alpha_max_deg", "aircraft"), "aircraft.alpha_max_deg");
  if (a.mass_kg <= 0) r.Fail("aircraft.mass_kg", "must be > 0");
  if (a.wing_area_m2 <= 0) r.Fail("aircraft.wing_area_m2", "must be > 0");
  if (a.cl_alpha_per_rad <= 0) r.Fail("aircraft.cl_alpha_per_rad", "must be > 0");
  a.fin_tip_left_m = ReadVector3(r, r.Child(ac, "fin_tip_left_m", "aircraft"), "aircraft.fin_tip_left_m");
  a.fin_tip_right_m = ReadVector3(r, r.Child(ac, "fin_tip_right_m", "aircraft"), "aircraft.fin_tip_right_m");
  return def;
}

SeatDefinition ReadSeatDefinition(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open seat definition");
  std::stringstream ss;
  ss << in.rdbuf();
  SeatDefinition def = ParseSeatDefinition(ss.str(), file.string());
  def.file = file;
  return def;
}

SeatDefinition BuiltinSeatDefinition(const std::string& name) {
  if (name == "k36dm") return ParseSeatDefinition(kK36dmYaml, "built-in k36dm");
  throw InputError("seat", "no built-in seat definition '" + name + "' (built in: k36dm)");
}

SeatDefinition ResolveSeatDefinition(const std::string& name, const std::filesystem::path& dir) {
  if (name == "k36dm") return BuiltinSeatDefinition(name);
  return ReadSeatDefinition(dir / name);
}

}  // namespace ejectid::model
