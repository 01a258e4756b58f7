#pragma once
// How the synthetic K-36DM looks from its left side: the side plate (in
// the plane y_es = kSideY, where the targets sit) and the pilot (in the
// seat's mid plane y_es = 0), in seat axes (a = x_es, b = z_es), m. The
// kRange style (footage/render.h) has a seat of its own: a larger side
// panel with a headrest at y_es = kRangeSideY, the spec's two targets.

#include <cmath>
#include <vector>

#include "case/case_file.h"

namespace ejectid::footage {

inline constexpr double kSideY = 0.30;      // m, the side plate's y_es
inline constexpr double kSeatShade = 50.0;  // DN, the side plate

// Seat base and seat back of the side plate, with a margin of plate
// around every target so that what lies behind the seat never touches one.
inline bool InSeatSide(double a, double b) {
  const bool base = a > -0.19 && a < 0.55 && b > -0.08 && b < 0.22;
  const bool back = a > -0.19 && a < 0.12 && b > -0.08 && b < 1.31;
  return base || back;
}

// Pilot: torso, thighs, lower legs, helmet; NaN outside.
inline double PilotShade(double a, double b) {
  const double ha = a - 0.14, hb = b - 1.02;
  if (ha * ha + hb * hb < 0.14 * 0.14) return 165.0;
  const bool torso = a > 0.0 && a < 0.30 && b > 0.15 && b < 0.90;
  const bool thighs = a > 0.05 && a < 0.58 && b > 0.10 && b < 0.30;
  const bool shins = a > 0.45 && a < 0.62 && b > -0.40 && b < 0.20;
  if (torso || thighs || shins) return 82.0;
  return NAN;
}

// Four quadrant targets spread over the side plate's height and depth.
inline std::vector<cases::SeatTarget> SeatTargetsK36(double radius_m = 0.10) {
  return {{"base_front", 0.40, kSideY, 0.07, radius_m},
          {"base_rear", -0.04, kSideY, 0.07, radius_m},
          {"back", -0.03, kSideY, 0.62, radius_m},
          {"head", -0.03, kSideY, 1.15, radius_m}};
}

inline constexpr double kRangeSideY = 0.31;  // m, the range seat's side panel

// The range seat's side panel: seat base, back and headrest (~0.8 x 1.5 m),
// a margin of panel around both targets.
inline bool InRangeSeatSide(double a, double b) {
  const bool base = a > -0.20 && a < 0.60 && b > -0.12 && b < 0.31;
  const bool back = a > -0.20 && a < 0.30 && b > -0.12 && b < 1.20;
  const bool headrest = a > -0.14 && a < 0.26 && b >= 1.20 && b < 1.38;
  return base || back || headrest;
}

// The range seat's pilot in its mid plane: 0 helmet, 1 flight suit, 2 boots;
// -1 outside.
inline int RangePilotPart(double a, double b) {
  const double ha = a - 0.30, hb = b - 1.05;
  if (ha * ha + hb * hb < 0.13 * 0.13) return 0;
  const bool torso = a > 0.05 && a < 0.40 && b > 0.25 && b < 0.95;
  const bool thighs = a > 0.10 && a < 0.66 && b > 0.25 && b < 0.42;
  const bool shins = a > 0.52 && a < 0.70 && b > -0.30 && b < 0.35;
  if (torso || thighs || shins) return 1;
  if (a > 0.50 && a < 0.78 && b > -0.45 && b <= -0.30) return 2;
  return -1;
}

// The spec's two targets of a range seat (case-format.md's example, larger
// for a camera ~60 m off): head and base.
inline std::vector<cases::SeatTarget> SeatTargetsRange(double radius_m = 0.17) {
  return {{"head", 0.08, kRangeSideY, 0.95, radius_m}, {"base", 0.35, kRangeSideY, 0.10, radius_m}};
}

}  // namespace ejectid::footage
