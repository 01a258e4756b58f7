#pragma once
// What a case folder says about the run, in the model's terms.

#include "case/case_file.h"
#include "model/flight.h"
#include "model/seat_definition.h"

namespace ejectid::cli {

model::Flight FlightFromCase(const cases::Case& c);
// The case's seat: a built-in name, or a seat file inside the case folder.
model::SeatDefinition SeatFromCase(const cases::Case& c);
// The declared headwind; an unknown wind (null) counts as 0 here and is
// freed by the fit.
double DeclaredWind(const cases::Case& c);

// Height of C0 above the ground when no case says it: the paper's 0-0 test
// stand, as `render` and `simulate` both assume.
inline constexpr double kDefaultAltitudeM = 2.6;

}  // namespace ejectid::cli
