#include "cli/case_setup.h"

namespace ejectid::cli {

model::Flight FlightFromCase(const cases::Case& c) {
  model::Flight f;
  f.speed_mps = c.flight.speed_mps;
  f.alpha_deg = c.flight.alpha_deg;
  f.pitch_deg = c.flight.pitch_deg;
  f.bank_deg = c.flight.bank_deg;
  f.altitude_m = c.flight.altitude_m;
  if (c.atmosphere) {
    f.temperature_K = c.atmosphere->temperature_K;
    f.pressure_Pa = c.atmosphere->pressure_Pa;
  }
  return f;
}

model::SeatDefinition SeatFromCase(const cases::Case& c) {
  return model::ResolveSeatDefinition(c.seat, c.dir);
}

double DeclaredWind(const cases::Case& c) { return c.flight.wind_mps.value_or(0.0); }

}  // namespace ejectid::cli
