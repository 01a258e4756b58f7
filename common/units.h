// Angle units. SI everywhere else; a name carries its unit where it is not
// SI (`theta_deg`), and these convert at the boundary.
#pragma once

namespace ejectid {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

}  // namespace ejectid
