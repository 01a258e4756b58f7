#pragma once
// The model's parameters: one flat vector of T, indexed by Param, so that
// double and ceres::Jet pass through the same simulator and any subset can
// be freed by the fit. Values come from a SeatDefinition (seat_definition.h);
// effect parameters (eff_*) are zero in the paper's nominal model.

#include <array>
#include <string>
#include <string_view>

namespace ejectid::model {

// X(Id, name, unit, lower, upper, what)
#define EJECTID_MODEL_PARAMS(X)                                                                              \
  X(kPilotMass, "m_pilot_kg", "kg", 30, 200, "pilot mass")                                                   \
  X(kSeatMass, "m_seat_kg", "kg", 50, 300, "seat mass at launch, charges, headrest and container included")  \
  X(kStage1Mass, "m_stage1_kg", "kg", 0, 30, "first-stage (catapult) charge mass, burnt during T_I")         \
  X(kStage2Mass, "m_stage2_kg", "kg", 0, 30, "second-stage (rocket) charge mass, burnt during T_II")         \
  X(kHeadrestMass, "m_headrest_kg", "kg", 0, 50, "headrest with main parachute, jettisoned at t_hr")         \
  X(kContainerMass, "m_container_kg", "kg", 0, 30, "rescue container, leaves with the pilot")                \
  X(kIx, "I_x_kgm2", "kg m^2", 1, 200, "roll inertia about the centre of mass at launch")                    \
  X(kIy, "I_y_kgm2", "kg m^2", 1, 200, "pitch inertia about the centre of mass at launch")                   \
  X(kIz, "I_z_kgm2", "kg m^2", 1, 200, "yaw inertia about the centre of mass at launch")                     \
  X(kIxz, "I_xz_kgm2", "kg m^2", -100, 100, "product of inertia, paper's sign (body z down)")                \
  X(kCmX, "x_mc_m", "m", -0.5, 1.0, "centre of mass at launch forward of C, along x_es")                     \
  X(kCmZ, "z_mc_m", "m", -0.5, 1.5, "centre of mass at launch above C, along z_es")                          \
  X(kPilotX, "x_pilot_m", "m", -0.5, 1.0, "pilot's own centre of mass forward of C, along x_es")             \
  X(kPilotZ, "z_pilot_m", "m", -0.5, 1.5, "pilot's own centre of mass above C, along z_es")                  \
  X(kPilotGyration, "k_pilot_m", "m", 0, 1, "pilot's radius of gyration about his own centre of mass")       \
  X(kStage1X, "x_stage1_m", "m", -1, 1, "first-stage charge position, x_es from C")                          \
  X(kStage1Z, "z_stage1_m", "m", -1, 2, "first-stage charge position, z_es from C")                          \
  X(kStage2X, "x_stage2_m", "m", -1, 1, "second-stage charge position, x_es from C")                         \
  X(kStage2Z, "z_stage2_m", "m", -1, 2, "second-stage charge position, z_es from C")                         \
  X(kHeadrestX, "x_headrest_m", "m", -1, 1, "headrest centre of mass, x_es from C")                          \
  X(kHeadrestZ, "z_headrest_m", "m", -1, 2, "headrest centre of mass, z_es from C")                          \
  X(kRailLength, "rail_length_m", "m", 0.2, 3,                                                               \
    "travel of C along the rails until the lower rollers leave (l)")                                         \
  X(kL1, "l1_m", "m", 0.05, 3, "travel at which the upper rollers leave the rails (l1)")                     \
  X(kLp, "l_p_m", "m", 0.0, 3, "travel at which the stabilising parachutes deploy (l_p)")                    \
  X(kSeatAngle, "phi_es_deg", "deg", -30, 45,                                                                \
    "seat installation angle: rails tilted aft of the aircraft's z axis")                                    \
  X(kNozzleAngle, "phi_II_deg", "deg", -45, 60,                                                              \
    "second-stage nozzle angle to the seat back (thrust forward of z_es)")                                   \
  X(kSes, "S_es_m2", "m^2", 0.1, 3, "seat reference area (backrest)")                                        \
  X(kDes, "d_es_m", "m", 0.3, 3, "seat characteristic length (height)")                                      \
  X(kWes, "w_es_m", "m", 0.2, 2, "seat width (eq. 37)")                                                      \
  X(kSp, "S_p_m2", "m^2", 0, 1, "reference area of one stabilising parachute")                               \
  X(kCxp, "C_xp", "-", 0, 3, "stabilising parachute drag coefficient")                                       \
  X(kChuteX, "h_p_x_m", "m", -5, 1, "parachute attachment, x from the launch centre of mass (paper's axes)") \
  X(kChuteY, "h_p_y_m", "m", 0, 1, "parachute attachment, |y| of each of the pair")                          \
  X(kChuteZ, "h_p_z_m", "m", -3, 3, "parachute attachment, z (paper's axes, down)")                          \
  X(kChuteFill, "chute_fill_m", "m", 0.5, 200, "air path a stabilising parachute needs to inflate")          \
  X(kChuteDelay, "chute_delay_s", "s", 0, 1, "delay from l_p to the start of inflation")                     \
  X(kChuteShape, "chute_shape", "-", -1.5, 1,                                                                \
    "shape of the parachutes' fill curve in air path: -1 linear, 0 smoothstep, +1 square (docs/model.md)")   \
  X(kDampCD, "C_D", "-", 0, 10, "flat-plate drag coefficient of the pitch damping moment (eq. 37)")          \
  X(kTI, "T_I_N", "N", 0, 80000, "first-stage (catapult) force")                                             \
  X(kTIDuration, "t_I_s", "s", 0.02, 0.6, "first-stage burn time; the second stage starts then")             \
  X(kCatapultRise, "catapult_rise_s", "s", 0, 0.05,                                                          \
    "time constant of the catapult force's first-order rise from ignition (0: a step; "                      \
    "docs/accuracy/identify.md)")                                                                            \
  X(kCatapultExitPush, "catapult_exit_push", "-", 0, 1.5,                                                    \
    "share of T_I still pushing after rail exit, until t_I (1: to t_I, 0: the tube vents at rail exit)")     \
  X(kTII0, "T_II_0_N", "N", 0, 80000, "second-stage force, knot 0 of its profile")                           \
  X(kTII1, "T_II_1_N", "N", 0, 80000, "second-stage force, knot 1")                                          \
  X(kTII2, "T_II_2_N", "N", 0, 80000, "second-stage force, knot 2")                                          \
  X(kTII3, "T_II_3_N", "N", 0, 80000, "second-stage force, knot 3")                                          \
  X(kTII4, "T_II_4_N", "N", 0, 80000, "second-stage force, knot 4")                                          \
  X(kTII5, "T_II_5_N", "N", 0, 80000, "second-stage force, knot 5 (end of burn)")                            \
  X(kTIIDuration, "t_II_s", "s", 0.05, 2, "second-stage burn time")                                          \
  X(kHeadrestTime, "t_hr_s", "s", 0.2, 10, "headrest jettison time")                                         \
  X(kSeparationTime, "t_sep_s", "s", 0.2, 20, "seat-man separation time")                                    \
  X(kMainCdS, "CdS_main_m2", "m^2", 0, 200, "main canopy drag area when open (phase IV)")                    \
  X(kPilotCdS, "CdS_pilot_m2", "m^2", 0, 5, "pilot's own drag area (phase IV)")                              \
  X(kMainFill, "main_fill_m", "m", 1, 500, "air path the main canopy needs to open")                         \
  X(kCAScale, "CA_scale", "-", 0.2, 5, "scale of the axial-force table C_A")                                 \
  X(kCAOffset, "CA_offset", "-", -1, 1, "offset added to C_A")                                               \
  X(kCNScale, "CN_scale", "-", 0.2, 5, "scale of the normal-force table C_N")                                \
  X(kCNOffset, "CN_offset", "-", -1, 1, "offset added to C_N")                                               \
  X(kCmScale, "Cm_scale", "-", -5, 5, "scale of the pitching-moment table C_m")                              \
  X(kCmOffset, "Cm_offset", "-", -0.5, 0.5, "offset added to C_m")                                           \
  X(kWind, "wind_mps", "m/s", -40, 40, "steady headwind (air moving towards -x)")                            \
  X(kEffHeadrestImpulse, "eff_hr_pitch_impulse_Nms", "N m s", -500, 500,                                     \
    "angular impulse about y_es (nose up +) when the headrest leaves")                                       \
  X(kEffHeadrestForce, "eff_hr_force_impulse_Ns", "N s", -3000, 3000,                                        \
    "linear impulse along z_es (up +) on the seat when the headrest leaves")                                 \
  X(kEffRollImpulse, "eff_roll_impulse_Nms", "N m s", -500, 500,                                             \
    "angular impulse about x_es (right wing down +) at rail exit")                                           \
  X(kEffRollYaw, "eff_roll_yaw_Nms", "N m s", -500, 500,                                                     \
    "angular impulse about z_es (nose to the pilot's left +) at rail exit, with the roll")                   \
  X(kEffThrust2Offset, "eff_T2_offset_m", "m", -0.3, 0.3,                                                    \
    "T_II line of action forward of the centre of mass, along x_es")                                         \
  X(kEffRailFriction, "eff_rail_friction", "-", -0.5, 0.9,                                                   \
    "fraction of the catapult force lost to roller friction on the rails")                                   \
  X(kEffChuteDelay, "eff_chute_delay_s", "s", -0.3, 2, "extra delay of the stabilising parachutes")          \
  X(kEffChuteDrag, "eff_chute_drag", "-", -0.95, 5, "relative change of the parachutes' drag (C_xp S_p)")    \
  X(kEffChuteSpread, "eff_chute_spread_m", "m", -10, 200,                                                    \
    "extra air path over which the parachutes' inflation is spread (their fill curve averaged over it)")     \
  X(kEffMass, "eff_mass_kg", "kg", -60, 100,                                                                 \
    "mass added to the pilot, at his own centre of mass (x_pilot_m, z_pilot_m)")                             \
  X(kEffCmX, "eff_cm_x_m", "m", -0.3, 0.3, "centre of mass shift forward along x_es")                        \
  X(kEffThrust2Scale, "eff_T2_scale", "-", -0.9, 2, "relative change of the whole T_II profile")             \
  X(kEffPitchMoment, "eff_pitch_moment_Nm", "N m", -500, 500,                                                \
    "steady pitching moment (nose up +) in free flight")                                                     \
  X(kEffVerticalWind, "eff_vertical_wind_mps", "m/s", -20, 20, "steady vertical wind (updraft +)")           \
  X(kEffSideCl, "eff_side_Cl", "-", -0.05, 0.05,                                                             \
    "rolling-moment coefficient at zero sideslip (right side down +), added to the C_l table")               \
  X(kEffSideCn, "eff_side_Cn", "-", -0.05, 0.05,                                                             \
    "yawing-moment coefficient at zero sideslip (nose right +), added to the C_n table")                    \
  X(kCatapultRiseShape, "catapult_rise_shape", "-", 0, 1,                                                    \
    "shape of the catapult force's rise: 0 first-order, 1 S-shaped (third-order, the same impulse lost, "    \
    "centred as a ramp over 2 catapult_rise_s has it; docs/model.md)")                                     \
  X(kTIIKnot1Shift, "T_II_knot_1_shift", "-", -0.045, 0.045,                                                 \
    "T_II's knot 1 moved in time, as a fraction of the burn (its profile measured at other times)")          \
  X(kTIIKnot2Shift, "T_II_knot_2_shift", "-", -0.045, 0.045, "T_II's knot 2 moved in time, as knot 1")        \
  X(kTIIKnot3Shift, "T_II_knot_3_shift", "-", -0.045, 0.045, "T_II's knot 3 moved in time, as knot 1")        \
  X(kTIIKnot4Shift, "T_II_knot_4_shift", "-", -0.045, 0.045, "T_II's knot 4 moved in time, as knot 1")        \
  X(kTIISmooth, "T_II_smooth", "-", 0, 1,                                                                      \
    "T_II between its knots: 0 straight lines, 1 the natural cubic spline through them")

enum Param : int {
#define EJECTID_ENUM(id, name, unit, lo, hi, what) id,
  EJECTID_MODEL_PARAMS(EJECTID_ENUM)
#undef EJECTID_ENUM
      kNumParams
};

struct ParamInfo {
  std::string_view name;
  std::string_view unit;
  double lower, upper;  // physical bounds the fit respects
  std::string_view what;
};

const std::array<ParamInfo, kNumParams>& ParamInfos();
// Returns kNumParams when the name is unknown.
Param ParamFromName(std::string_view name);

template <typename T>
using ParamVector = std::array<T, kNumParams>;

// The open forms' parameters a seat file or fitted.json may leave out, and
// the value that stands for each then: the form the paper's model has (the
// side tables as given: no asymmetry at zero sideslip).
inline constexpr bool IsOptionalForm(int i) {
  return i == kChuteShape || i == kCatapultRise || i == kCatapultExitPush || i == kEffSideCl ||
         i == kEffSideCn || i == kCatapultRiseShape || (i >= kTIIKnot1Shift && i <= kTIISmooth);
}
inline constexpr double OptionalFormDefault(int i) { return i == kCatapultExitPush ? 1.0 : 0.0; }

// Knot positions of the T_II profile as fractions of its burn time; the
// interior four each moved by its T_II_knot_k_shift (at most 0.045, under
// half the closest spacing, so they keep their order).
inline constexpr std::array<double, 6> kThrust2Knots = {0.0, 0.05, 0.15, 0.35, 0.65, 1.0};
template <typename T>
T Thrust2Knot(const ParamVector<T>& p, int k) {
  if (k == 0 || k + 1 == static_cast<int>(kThrust2Knots.size())) return T(kThrust2Knots[k]);
  return kThrust2Knots[k] + p[kTIIKnot1Shift + k - 1];
}

template <typename U, typename T>
ParamVector<U> CastParams(const ParamVector<T>& p) {
  ParamVector<U> out;
  for (int i = 0; i < kNumParams; ++i) out[i] = U(p[i]);
  return out;
}

}  // namespace ejectid::model
