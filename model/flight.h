#pragma once
// The flight condition at ignition and the frames it fixes. World W: origin
// C0 at ignition, x along the flight direction (horizontal), y to the
// pilot's left, z up. Seat axes S: x_es forward along the seat base, y_es to
// the pilot's left, z_es up the seat back (the spec's frames; the paper's
// body axes have y right and z down, so its coefficients are converted at
// the aerodynamics).

#include <cmath>
#include <optional>

#include "Eigen/Core"
#include "model/seat_definition.h"

namespace ejectid::model {

inline constexpr double kG0 = 9.80665;  // m/s^2
inline constexpr double kDegToRad = M_PI / 180.0;

struct Flight {
  double speed_mps = 0;
  double alpha_deg = 0;           // aircraft angle of attack
  double pitch_deg = 0;           // aircraft pitch
  double bank_deg = 0;            // positive right wing down
  double altitude_m = 0;          // height of C0 above the ground
  double temperature_K = 288.15;  // at the ground
  double pressure_Pa = 101325.0;  // at the ground
};

// Level flight: lift balances weight, alpha = W / (q S C_L_alpha) + alpha_0,
// held at the aircraft's alpha_max below the speed where level flight is
// possible (the aircraft then sinks; documented in the README), pitch =
// alpha (no climb). The bank does not change the trim: per the paper's
// scenario the aircraft keeps its straight line.
Flight LevelFlight(const AircraftModel& aircraft, double speed_mps, double altitude_m, double bank_deg);

// True when LevelFlight had to hold alpha at alpha_max.
bool LevelFlightIsStalled(const AircraftModel& aircraft, double speed_mps, double altitude_m);

// US Standard Atmosphere 1976 troposphere from the ground's T and p:
// T = T0 - 0.0065 h, p = p0 (T/T0)^5.2559, rho = p / (287.05 T). In double,
// with d rho/dh = -0.0065 (5.2559 - 1) rho / T chained to a Jet's height.
template <typename T>
T AirDensity(const Flight& f, const T& height_m) {
  const double temp = f.temperature_K - 0.0065 * ValuePart(height_m);
  const double p = f.pressure_Pa * std::pow(temp / f.temperature_K, 5.2559);
  const double rho = p / (287.05 * temp);
  return ChainRule(height_m, rho, -0.0065 * (5.2559 - 1.0) * rho / temp);
}

}  // namespace ejectid::model
