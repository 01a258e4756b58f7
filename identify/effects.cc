#include "identify/effects.h"

namespace ejectid::identify {

const std::vector<EffectSpec>& EffectLibrary() {
  static const std::vector<EffectSpec> kLibrary = {
      {"headrest_impulse",
       "the headrest charge's reaction: an angular impulse about the seat's lateral axis and a "
       "linear impulse along its back when the headrest is jettisoned (the paper's own finding: the real seat stopped rotating then)",
       {"eff_hr_pitch_impulse_Nms", "eff_hr_force_impulse_Ns"}},
      {"roll_impulse",
       "rotation about the seat's longitudinal axis started at rail exit, taking the seat out of "
       "the plane (seen in the paper's 0-0 film)",
       {"eff_roll_impulse_Nms"}},
      {"undeclared_wind", "a steady headwind other than the one declared", {"wind_mps"}},
      {"vertical_wind", "a steady vertical wind (updraft or downdraft)", {"eff_vertical_wind_mps"}},
      {"thrust2_offset",
       "the second-stage thrust's line of action missing the centre of mass, pitching the seat "
       "while it burns",
       {"eff_T2_offset_m"}},
      {"thrust2_scale", "the whole second-stage thrust profile stronger or weaker than declared",
       {"eff_T2_scale"}},
      {"rail_friction", "friction of the rollers on the rails taking part of the catapult force",
       {"eff_rail_friction"}},
      {"chute_delay", "the stabilising parachutes deploying later than the model assumes",
       {"eff_chute_delay_s"}},
      {"chute_drag", "the stabilising parachutes dragging more or less than declared",
       {"eff_chute_drag"}},
      {"mass", "a seat-pilot mass different from the declared one", {"eff_mass_kg"}},
      {"cm_offset", "the centre of mass forward or aft of the declared position", {"eff_cm_x_m"}},
      {"pitch_moment", "a steady pitching moment in free flight (aerodynamic C_m bias)",
       {"eff_pitch_moment_Nm"}},
      // The camera's time base, as two effects: a clock that runs true but
      // was started off (the declared ignition frame wrong) and one that
      // runs at another rate are different faults, and either alone leaves
      // the other's parameter at zero.
      {"time_offset",
       "the camera's time base: ignition at another time than the declared ignition frame says",
       {"film_time_offset_s"}},
      {"time_scale",
       "the camera's time base: a true frame rate other than the declared one",
       {"film_time_scale"}},
  };
  return kLibrary;
}

const EffectSpec* FindEffect(const std::string& id) {
  for (const auto& e : EffectLibrary())
    if (e.id == id) return &e;
  return nullptr;
}

}  // namespace ejectid::identify
