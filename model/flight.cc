#include "model/flight.h"

#include <algorithm>
#include <cmath>

namespace ejectid::model {
namespace {

double TrimAlphaDeg(const AircraftModel& a, double speed_mps, double altitude_m) {
  Flight f;
  const double rho = AirDensity(f, altitude_m);
  const double q = 0.5 * rho * speed_mps * speed_mps;
  if (q <= 0) return a.alpha_max_deg + 1.0;
  const double cl = a.mass_kg * kG0 / (q * a.wing_area_m2);
  return a.alpha_zero_lift_deg + cl / a.cl_alpha_per_rad / kDegToRad;
}

}  // namespace

bool LevelFlightIsStalled(const AircraftModel& a, double speed_mps, double altitude_m) {
  return speed_mps > 0 && TrimAlphaDeg(a, speed_mps, altitude_m) > a.alpha_max_deg;
}

Flight LevelFlight(const AircraftModel& a, double speed_mps, double altitude_m, double bank_deg) {
  Flight f;
  f.speed_mps = speed_mps;
  f.altitude_m = altitude_m;
  f.bank_deg = bank_deg;
  if (speed_mps > 0) {
    f.alpha_deg = std::min(TrimAlphaDeg(a, speed_mps, altitude_m), a.alpha_max_deg);
    f.pitch_deg = f.alpha_deg;
  }
  return f;
}

}  // namespace ejectid::model
