#include "identify/effects.h"

#include <algorithm>
#include <cmath>

#include "fmt/format.h"

namespace ejectid::identify {

const std::vector<EffectSpec>& EffectLibrary() {
  static const std::vector<EffectSpec> kLibrary = {
      {"headrest_impulse",
       "the headrest charge's reaction: an angular impulse about the seat's lateral axis and a "
       "linear impulse along its back when the headrest is jettisoned (the paper's own finding: the real "
       "seat stopped rotating then)",
       {"eff_hr_pitch_impulse_Nms", "eff_hr_force_impulse_Ns"}},
      {"roll_impulse",
       "rotation out of the plane started at rail exit (seen in the paper's 0-0 film): an angular "
       "impulse about the seat's longitudinal axis (roll) and about its back (yaw), as a blow "
       "off the plane of symmetry gives",
       {"eff_roll_impulse_Nms", "eff_roll_yaw_Nms"}},
      // A form of the side tables the paper leaves open (their values at
      // zero sideslip): the lateral motion those tables give grows some
      // thirtyfold over the first second (docs/model.md), so a small
      // asymmetry turns the seat out of the plane within the record.
      {"side_asymmetry",
       "the seat and pilot not symmetric about their plane (an arm or a leg out, equipment on one "
       "side): rolling and yawing moments at zero sideslip, which the lateral motion the side "
       "tables give lets grow into a turn out of the plane",
       {"eff_side_Cl", "eff_side_Cn"},
       /*peers=*/true,
       /*open_form=*/true},
      {"undeclared_wind", "a steady headwind other than the one declared", {"wind_mps"}},
      {"vertical_wind", "a steady vertical wind (updraft or downdraft)", {"eff_vertical_wind_mps"}},
      {"thrust2_offset",
       "the second-stage thrust's line of action missing the centre of mass, pitching the seat "
       "while it burns",
       {"eff_T2_offset_m"}},
      {"thrust2_scale",
       "the whole second-stage thrust profile stronger or weaker than declared",
       {"eff_T2_scale"}},
      {"rail_friction",
       "friction of the rollers on the rails taking part of the catapult force",
       {"eff_rail_friction"}},
      {"chute_delay",
       "the stabilising parachutes deploying later than the model assumes",
       {"eff_chute_delay_s"}},
      {"chute_drag", "the stabilising parachutes dragging more or less than declared", {"eff_chute_drag"}},
      {"chute_spread",
       "the stabilising parachutes inflating more gradually than declared (a longer bridle or "
       "tighter reefing, one canopy filling after the other): their fill curve spread over a "
       "further air path",
       {"eff_chute_spread_m"}},
      {"mass",
       "a pilot heavier or lighter than declared: the difference at the pilot's own centre of "
       "mass, so the centre of mass and the inertia move with the mass",
       {"eff_mass_kg"}},
      {"cm_offset", "the centre of mass forward or aft of the declared position", {"eff_cm_x_m"}},
      {"pitch_moment",
       "a steady pitching moment in free flight (aerodynamic C_m bias)",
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

namespace {

// "v +- s" with at least `decimals` decimals, more when the sigma needs them
// to show its first digit ("3.00 +- 0.03 m/s", not "3.0 +- 0.0").
std::string PlusMinus(double v, double s, int decimals) {
  if (s > 0 && std::isfinite(s))
    decimals = std::clamp(static_cast<int>(-std::floor(std::log10(s))), decimals, 6);
  return fmt::format("{:.{}f} +- {:.{}f}", v, decimals, s, decimals);
}

}  // namespace

std::string EffectMeaning(const std::string& id, const std::vector<double>& v, const std::vector<double>& s,
                          double record_fps) {
  if (v.empty() || v.size() != s.size()) return "";
  const double a = std::abs(v[0]);
  // A further parameter held at zero (0 +- 0: the film could not tell it from zero) is left out.
  const bool held1 = v.size() < 2 || (v[1] == 0 && s[1] == 0);
  if (id == "headrest_impulse" && held1)
    return fmt::format("when the headrest left, its charge gave the seat a {} angular impulse of {} N m s",
                       v[0] >= 0 ? "nose-up" : "nose-down", PlusMinus(a, s[0], 0));
  if (id == "headrest_impulse" && v.size() == 2)
    return fmt::format(
        "when the headrest left, its charge gave the seat a {} angular impulse of {} N m s and "
        "a push of {} N s {} its back",
        v[0] >= 0 ? "nose-up" : "nose-down", PlusMinus(a, s[0], 0), PlusMinus(std::abs(v[1]), s[1], 0),
        v[1] >= 0 ? "up" : "down");
  if (id == "roll_impulse" && held1)
    return fmt::format(
        "at rail exit the seat was given {} N m s about its longitudinal axis ({}), "
        "so it rolled out of the film's plane",
        PlusMinus(a, s[0], 1), v[0] >= 0 ? "right side down" : "left side down");
  if (id == "roll_impulse")
    return fmt::format(
        "at rail exit the seat was given {} N m s about its longitudinal axis ({}) "
        "and {} N m s about its back (nose to the pilot's {}), so it turned out of "
        "the film's plane",
        PlusMinus(a, s[0], 1), v[0] >= 0 ? "right side down" : "left side down",
        PlusMinus(std::abs(v[1]), s[1], 1), v[1] >= 0 ? "left" : "right");
  if (id == "side_asymmetry" && v[0] == 0 && s[0] == 0 && v.size() > 1)
    return fmt::format(
        "the seat was not symmetric about its plane: a yawing-moment coefficient of {} (nose {}) at zero "
        "sideslip, added to the side tables, turned it out of the film's plane",
        PlusMinus(std::abs(v[1]), s[1], 4), v[1] >= 0 ? "right" : "left");
  if (id == "side_asymmetry" && held1)
    return fmt::format(
        "the seat was not symmetric about its plane: a rolling-moment coefficient of {} ({}) at zero "
        "sideslip, added to the side tables, turned it out of the film's plane",
        PlusMinus(a, s[0], 4), v[0] >= 0 ? "right side down" : "left side down");
  if (id == "side_asymmetry")
    return fmt::format(
        "the seat was not symmetric about its plane: rolling- and yawing-moment coefficients of {} ({}) "
        "and {} (nose {}) at zero sideslip, added to the side tables, turned it out of the film's plane",
        PlusMinus(a, s[0], 4), v[0] >= 0 ? "right side down" : "left side down",
        PlusMinus(std::abs(v[1]), s[1], 4), v[1] >= 0 ? "right" : "left");
  if (id == "undeclared_wind")
    return fmt::format("a steady {} of {} m/s acted, where the case declared none or another",
                       v[0] >= 0 ? "headwind" : "tailwind", PlusMinus(a, s[0], 1));
  if (id == "vertical_wind")
    return fmt::format("a steady {} of {} m/s acted", v[0] >= 0 ? "updraft" : "downdraft",
                       PlusMinus(a, s[0], 1));
  if (id == "thrust2_offset")
    return fmt::format(
        "the rocket's line of thrust passes {} mm {} of the centre of mass, so it "
        "pitches the seat while it burns",
        PlusMinus(1e3 * a, 1e3 * s[0], 1), v[0] >= 0 ? "forward" : "aft");
  if (id == "rail_friction")
    return fmt::format("roller friction on the rails took {} % of the catapult force",
                       PlusMinus(100 * v[0], 100 * s[0], 1));
  if (id == "chute_delay")
    return fmt::format("the stabilising parachutes took hold {} ms {} than the model assumes",
                       PlusMinus(1e3 * a, 1e3 * s[0], 0), v[0] >= 0 ? "later" : "earlier");
  if (id == "chute_drag")
    return fmt::format("the stabilising parachutes dragged {} % {} than declared",
                       PlusMinus(100 * a, 100 * s[0], 0), v[0] >= 0 ? "more" : "less");
  // The fill curve averaged over [u - d, u]: either sign spreads it over |d|
  // more; d > 0 keeps its start, d < 0 keeps its end (an earlier start).
  if (id == "chute_spread")
    return fmt::format(
        "the stabilising parachutes' inflation was spread over {} m more of air path "
        "than the model assumes{}, so their drag built up more gradually",
        PlusMinus(a, s[0], 0), v[0] >= 0 ? "" : ", beginning that much earlier");
  if (id == "mass")
    return fmt::format("the pilot was {} kg {} than declared", PlusMinus(a, s[0], 1),
                       v[0] >= 0 ? "heavier" : "lighter");
  if (id == "cm_offset")
    return fmt::format("the centre of mass lies {} mm {} of the declared position",
                       PlusMinus(1e3 * a, 1e3 * s[0], 0), v[0] >= 0 ? "forward" : "aft");
  if (id == "thrust2_scale")
    return fmt::format("the second stage delivered {} % {} than its declared profile",
                       PlusMinus(100 * a, 100 * s[0], 1), v[0] >= 0 ? "more" : "less");
  if (id == "pitch_moment")
    return fmt::format("a steady {} moment of {} N m acted in free flight",
                       v[0] >= 0 ? "nose-up" : "nose-down", PlusMinus(a, s[0], 0));
  // t_model = time_scale * t_film + time_offset (identify/fit.h).
  if (id == "time_offset") {
    std::string frames;
    if (record_fps > 0) frames = fmt::format(" ({:.2f} frames at {:.4g} fps)", a * record_fps, record_fps);
    return fmt::format(
        "the seat was fired {} ms{} {} the time the declared ignition frame gives: "
        "the film's time base is off by that much",
        PlusMinus(1e3 * a, 1e3 * s[0], 2), frames, v[0] >= 0 ? "before" : "after");
  }
  if (id == "time_scale" && v[0] > 0) {
    if (record_fps <= 0)
      return fmt::format("the camera's clock ran at {} times the rate its time stamps assume",
                         PlusMinus(1 / v[0], s[0] / (v[0] * v[0]), 5));
    return fmt::format("the camera ran at {} fps, not the {:.4g} fps its time stamps assume",
                       PlusMinus(record_fps / v[0], record_fps * s[0] / (v[0] * v[0]), 2), record_fps);
  }
  return "";
}

}  // namespace ejectid::identify
