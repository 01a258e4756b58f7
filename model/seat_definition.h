#pragma once
// A seat definition: every quantity the model needs, each with where it came
// from (the paper, another source, or "assumption: <reason>"). Read from YAML
// (schema in model/seats/README.md); `k36dm` is built in.

#include <array>
#include <filesystem>
#include <string>

#include "Eigen/Core"
#include "model/params.h"
#include "model/table.h"

namespace ejectid::model {

// Aerodynamic coefficients in the paper's axes (body x forward, y right,
// z down): C_A, C_N, C_m against the angle of attack over the whole circle,
// C_y, C_l, C_n against sideslip over [-90, 90] deg (held beyond).
struct AeroTables {
  UniformTable ca, cn, cm;      // of alpha, rad, periodic
  UniformTable cy, cl, cn_yaw;  // of beta, rad, clamped
  std::string source;
};

// The aircraft, for the trim of level flight and for the fin clearance.
struct AircraftModel {
  double mass_kg = 15000;
  double wing_area_m2 = 38;
  double cl_alpha_per_rad = 3.5;
  double alpha_zero_lift_deg = 0;
  double alpha_max_deg = 20;  // trim is held here below the level-flight speed
  // Fin tips in aircraft axes (x forward, y left, z up) from C0, the two of
  // a twin fin; the distance is taken to the nearer.
  Eigen::Vector3d fin_tip_left_m{-12.0, 2.1, 3.1};
  Eigen::Vector3d fin_tip_right_m{-12.0, -2.1, 3.1};
  std::string source;
};

struct SeatDefinition {
  std::string name;
  ParamVector<double> values{};
  std::array<std::string, kNumParams> sources;
  // A value's tolerance (`sd` in the file), 0 where none is given: the fit
  // carries it as a Gaussian prior (value, sd) on the parameter when it
  // frees it.
  ParamVector<double> sd{};
  AeroTables aero;
  AircraftModel aircraft;
  std::filesystem::path file;  // empty for a built-in definition
};

// Throws ejectid::InputError naming the file and the field (e.g.
// "seat.yaml: parameters.m_pilot_kg.value") on a missing or malformed
// field, a non-finite or out-of-bounds value, a table of the wrong length.
SeatDefinition ReadSeatDefinition(const std::filesystem::path& file);
SeatDefinition ParseSeatDefinition(const std::string& yaml_text, const std::string& name);

// The built-in definitions by name ("k36dm"); throws InputError otherwise.
SeatDefinition BuiltinSeatDefinition(const std::string& name);

// Returns `name` as a built-in, or reads it as a file relative to `dir`.
SeatDefinition ResolveSeatDefinition(const std::string& name, const std::filesystem::path& dir);

}  // namespace ejectid::model
