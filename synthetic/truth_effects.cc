#include "synthetic/truth_effects.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <limits>

#include "common/input_error.h"
#include "model/simulator.h"

namespace ejectid::synthetic {
namespace {

using Eigen::Vector3d;
using model::ExtraLoad;
using model::Vec3;

// Loads that start at ignition are switched on by a time event, which the
// integrator only sees strictly after t = 0.
constexpr double kJustAfterIgnition_s = 1e-5;

std::string Num(double v) { return fmt::format("{:.6g}", v); }

void SetParam(Truth* t, model::Param k, double v, std::vector<std::string>* d) {
  d->push_back(fmt::format("{}: {} -> {} {}", model::ParamInfos()[k].name, Num(t->p[k]), Num(v),
                           model::ParamInfos()[k].unit));
  t->p[k] = v;
}

void AddLoad(Truth* t, const ExtraLoad<double>& e, const std::string& what, std::vector<std::string>* d) {
  t->extra.push_back(e);
  d->push_back(fmt::format(
      "{}: {} at ({}, {}, {}) m from C (seat axes), force ({}, {}, {}) {}, moment ({}, {}, {}) {}, "
      "from {} s for {} s",
      what, e.impulse ? "raised-cosine pulse" : "constant load", Num(e.point_C.x()), Num(e.point_C.y()),
      Num(e.point_C.z()), Num(e.force.x()), Num(e.force.y()), Num(e.force.z()), e.impulse ? "N s" : "N",
      Num(e.moment.x()), Num(e.moment.y()), Num(e.moment.z()), e.impulse ? "N m s" : "N m", Num(e.t_start_s),
      Num(e.duration_s)));
}

double RailExit(const Truth& t) {
  const double te = TrueEventTime(t, model::kEventRailExit, 1.0);
  if (!std::isfinite(te))
    throw InputError("--effect", "the true run never leaves the rails; cannot place the effect");
  return te;
}

// --- the effects -----------------------------------------------------------

// Headrest charge: the charge that throws the headrest (with the main
// parachute) up the seat back pushes the seat down the back with the
// reaction, at the headrest's attachment on top of the seat back. The
// attachment is behind the centre of mass, so the reaction pitches the seat
// nose up: it stops the 0-0 forward rotation (the paper's film).
constexpr double kHeadrestAttachX = 0.0, kHeadrestAttachZ = 1.05;  // from C, seat axes
constexpr double kHeadrestChargeBurn_s = 0.016;
void ApplyHeadrestCharge(double impulse_Ns, Truth* t, std::vector<std::string>* d) {
  ExtraLoad<double> e;
  e.point_C = Vector3d(kHeadrestAttachX, 0, kHeadrestAttachZ);
  e.force = Vector3d(0, 0, -impulse_Ns);
  e.impulse = true;
  e.t_start_s = t->p[model::kHeadrestTime];
  e.duration_s = kHeadrestChargeBurn_s;
  AddLoad(t, e, "headrest charge reaction on the seat", d);
}

// Seat roll: the left lower roller hits the end of its rail as it leaves
// (rails not quite parallel): a short blow at the roller, pushing the seat
// to its right and back down the rails. Off the plane of symmetry and below
// the centre of mass, it rolls the seat left wing down (and yaws it a little).
constexpr double kRollerY = 0.22;  // m, half the roller track
void ApplySeatRoll(double impulse_Ns, Truth* t, std::vector<std::string>* d) {
  const double t_exit = RailExit(*t);
  ExtraLoad<double> e;
  e.point_C = Vector3d(0.0, kRollerY, 0.0);
  e.force = impulse_Ns * Vector3d(0, -1.0, -0.4);
  e.impulse = true;
  e.t_start_s = t_exit;
  e.duration_s = 0.012;
  AddLoad(t, e, "left roller strikes the rail end", d);
}

// Undeclared headwind: the air moves, the range did not measure it. (Wind
// is a property of the air: the truth's wind is the model's own wind, what
// is concealed is the declaration; case.yaml keeps the declared value.)
void ApplyHeadwind(double mps, Truth* t, std::vector<std::string>* d) {
  SetParam(t, model::kWind, t->p[model::kWind] + mps, d);
  d->push_back(fmt::format("declared headwind stays {} m/s", Num(t->declared_wind_mps)));
}

// Nozzle misalignment: the rocket's nozzle sits off the seat's plane of
// centre-of-mass, so T_II's line of action misses the centre of mass by
// `arm` (forward positive): a pitching moment equal to the true T_II level
// times the arm, here as a staircase of constant moments, one per 10 ms of
// the burn, each the mean of the true T_II profile over its step.
void ApplyNozzleMisalignment(double arm_m, Truth* t, std::vector<std::string>* d) {
  const double t0 = t->p[model::kTIDuration], dur = t->p[model::kTIIDuration];
  const int n = std::max(1, static_cast<int>(std::ceil(dur / 0.01)));
  const double phi = t->p[model::kNozzleAngle] * model::kDegToRad;
  double peak = 0;
  for (int i = 0; i < n; ++i) {
    const double a = t0 + dur * i / n, b = t0 + dur * (i + 1) / n;
    double mean = 0;
    constexpr int kSub = 8;
    for (int k = 0; k < kSub; ++k) mean += model::Thrust2<double>(t->p, a + (b - a) * (k + 0.5) / kSub);
    mean /= kSub;
    ExtraLoad<double> e;
    e.impulse = false;
    e.t_start_s = a;
    e.duration_s = b - a;
    // Force along (sin phi, 0, cos phi) through a point `arm` forward of G:
    // moment about y_es = -arm * T cos(phi) (nose up for a forward arm).
    e.moment = Vector3d(0, -arm_m * mean * std::cos(phi), 0);
    peak = std::max(peak, std::abs(e.moment.y()));
    t->extra.push_back(e);
  }
  d->push_back(fmt::format(
      "T_II line of action {} m {} of the centre of mass: {} constant pitching moments of "
      "(mean true T_II over each step) x arm x cos(phi_II), from {} s to {} s, peak {} N m",
      Num(std::abs(arm_m)), arm_m >= 0 ? "forward" : "aft", n, Num(t0), Num(t0 + dur), Num(peak)));
}

// Rail friction: the rollers and the catapult tube's seals rub: a constant
// force opposing the motion along the rails while C is on them, independent
// of the catapult force. Its end is the true rail exit, which the friction
// itself delays: found by fixed-point iteration.
void ApplyRailFriction(double force_N, Truth* t, std::vector<std::string>* d) {
  const std::size_t index = t->extra.size();
  ExtraLoad<double> e;
  e.point_C = Vector3d::Zero();
  e.force = Vector3d(0, 0, -force_N);
  e.impulse = false;
  e.t_start_s = kJustAfterIgnition_s;
  e.duration_s = RailExit(*t);
  t->extra.push_back(e);
  for (int it = 0; it < 8; ++it) {
    const double te = RailExit(*t);
    const double change = std::abs(te - kJustAfterIgnition_s - t->extra[index].duration_s);
    t->extra[index].duration_s = te - kJustAfterIgnition_s;
    if (change < 1e-7) break;
  }
  d->push_back(fmt::format("roller friction {} N along -z_es at C from ignition to the rail exit at {} s",
                           Num(force_N), Num(t->extra[index].t_start_s + t->extra[index].duration_s)));
}

// Late parachutes: the stabilising parachutes need a longer air path to
// inflate (a tighter reefing, a longer bridle): the true chute_fill_m.
void ApplyLateChutes(double fill_m, Truth* t, std::vector<std::string>* d) {
  SetParam(t, model::kChuteFill, fill_m, d);
}

// Heavy pilot: a heavier pilot (or heavier kit), whose extra mass sits at the
// pilot's own centre of mass, forward of and above the seat-pilot's: the
// combined centre of mass moves towards it, the inertia grows by the
// parallel-axis terms and the added body's own inertia. The parachute
// attachments are fixed on the seat, so their offsets from the (moved)
// launch centre of mass are corrected.
// Own inertia of a seated 78 kg pilot about his centre of mass, seat axes
// (assumption: Ix 7, Iy 8, Iz 3 kg m^2), scaled with the mass added.
void ApplyHeavyPilot(double dm_kg, Truth* t, std::vector<std::string>* d) {
  using model::PointInertia;
  auto& p = t->p;
  const double m0 = p[model::kPilotMass] + p[model::kSeatMass];
  const Vector3d c0(p[model::kCmX], 0, p[model::kCmZ]);
  // Where the pilot sits: the seat definition's (x_pilot_m, z_pilot_m).
  const Vector3d rp(p[model::kPilotX], 0, p[model::kPilotZ]);
  Eigen::Matrix3d j0;
  j0 << p[model::kIx], 0, p[model::kIxz], 0, p[model::kIy], 0, p[model::kIxz], 0, p[model::kIz];
  const double m1 = m0 + dm_kg;
  const Vector3d c1 = (m0 * c0 + dm_kg * rp) / m1;
  const Eigen::Matrix3d own = (dm_kg / 78.0) * Eigen::Vector3d(7.0, 8.0, 3.0).asDiagonal().toDenseMatrix();
  const Eigen::Matrix3d j1 = j0 + m0 * PointInertia<double>(Vec3<double>(c0 - c1)) +
                             dm_kg * PointInertia<double>(Vec3<double>(rp - c1)) + own;
  SetParam(t, model::kPilotMass, p[model::kPilotMass] + dm_kg, d);
  SetParam(t, model::kCmX, c1.x(), d);
  SetParam(t, model::kCmZ, c1.z(), d);
  SetParam(t, model::kIx, j1(0, 0), d);
  SetParam(t, model::kIy, j1(1, 1), d);
  SetParam(t, model::kIz, j1(2, 2), d);
  SetParam(t, model::kIxz, j1(0, 2), d);
  // h_p is from the launch centre of mass (paper's axes, z down).
  SetParam(t, model::kChuteX, p[model::kChuteX] - (c1.x() - c0.x()), d);
  SetParam(t, model::kChuteZ, p[model::kChuteZ] + (c1.z() - c0.z()), d);
}

void ApplyFrameRate(double fps, Truth* t, std::vector<std::string>* d) {
  d->push_back(
      fmt::format("camera frame rate {} fps, case.yaml declares {} fps", Num(fps), Num(t->declared_fps)));
  t->true_fps = fps;
}

void ApplyIgnitionOffset(double frames, Truth* t, std::vector<std::string>* d) {
  t->ignition_offset_frames += frames;
  d->push_back(fmt::format("declared ignition frame {} frames after the true one", Num(frames)));
}

// Canopy strike: the seat's headrest meets something on its way up (canopy
// debris, a canopy that did not clear) at ~0.31 s: a 25 ms blow on the top
// of the headrest, aft and a little down the back. No library term has a
// force pulse at this time, place and direction.
constexpr double kStrikeTime_s = 0.31, kStrikeDuration_s = 0.025;
void ApplyCanopyStrike(double impulse_Ns, Truth* t, std::vector<std::string>* d) {
  ExtraLoad<double> e;
  e.point_C = Vector3d(0.0, 0.0, 1.15);
  e.force = impulse_Ns * Vector3d(-0.94, 0.0, -0.34);
  e.impulse = true;
  e.t_start_s = kStrikeTime_s;
  e.duration_s = kStrikeDuration_s;
  AddLoad(t, e, "blow on the top of the headrest, aft and down", d);
}

std::vector<TruthEffect> MakeTable() {
  std::vector<TruthEffect> v;
  v.push_back({"none", 0, 0, 0, "-", "nothing concealed: the null case", "none",
               [](double, Truth*, std::vector<std::string>*) {}});
  v.push_back({"headrest_charge", 675, 0, 3000, "N s",
               "the headrest charge's reaction: a 16 ms push down the seat back at the headrest "
               "attachment (x 0.0, z 1.05 m from C) when the headrest leaves; behind the centre of "
               "mass, it pitches the seat nose up and stops its forward rotation",
               "headrest_impulse", ApplyHeadrestCharge});
  v.push_back({"seat_roll", 70, 0, 500, "N s",
               "the left lower roller strikes the end of its rail at rail exit: a 12 ms blow at the "
               "roller (y 0.22 m), to the seat's right and down the rails, that rolls the seat",
               "roll_impulse", ApplySeatRoll});
  v.push_back({"headwind", 3, -20, 20, "m/s",
               "a steady headwind the range did not measure (case.yaml keeps the declared wind)",
               "undeclared_wind", ApplyHeadwind});
  v.push_back({"nozzle_misalignment", 0.006, -0.05, 0.05, "m",
               "the rocket's line of action misses the centre of mass (forward +): a pitching moment "
               "of (true T_II) x arm over the burn, in 10 ms steps",
               "thrust2_offset", ApplyNozzleMisalignment});
  v.push_back({"rail_friction", 1200, 0, 8000, "N",
               "roller and seal friction on the rails: a constant force against the motion while "
               "on the rails, independent of the catapult force",
               "rail_friction", ApplyRailFriction});
  v.push_back({"late_chutes", 45, 0.5, 200, "m",
               "the stabilising parachutes need a longer air path to inflate (true chute_fill_m; "
               "nominal 20 m)",
               "chute_spread", ApplyLateChutes});
  v.push_back({"heavy_pilot", 15, -40, 60, "kg",
               "a heavier pilot: mass added at the pilot's own centre of mass (the seat "
               "definition's x_pilot_m, z_pilot_m), moving the centre of mass and growing the "
               "inertia by the pilot's own per-axis inertia",
               "mass", ApplyHeavyPilot});
  v.push_back({"frame_rate", 497, 100, 5000, "fps",
               "the camera ran at this frame rate while case.yaml declares the nominal one", "time_scale",
               ApplyFrameRate});
  v.push_back({"ignition_offset", 1.5, -20, 20, "frames",
               "case.yaml's ignition frame is this many frames after the true ignition", "time_offset",
               ApplyIgnitionOffset});
  v.push_back({"canopy_strike", 60, 0, 1000, "N s",
               "at 0.31 s the top of the headrest is struck (canopy debris): a 25 ms blow aft and "
               "down that slows the seat and pitches it nose up; no library effect has it",
               "fallback", ApplyCanopyStrike, kStrikeTime_s + kStrikeDuration_s / 2});
  return v;
}

}  // namespace

const std::vector<TruthEffect>& TruthEffects() {
  static const std::vector<TruthEffect> table = MakeTable();
  return table;
}

const TruthEffect* FindTruthEffect(const std::string& id) {
  for (const TruthEffect& e : TruthEffects())
    if (e.id == id) return &e;
  return nullptr;
}

std::string JoinEffectIds(const std::set<std::string>& ids) {
  std::string out;
  for (const auto& id : ids) out += (out.empty() ? "" : "+") + id;
  return out.empty() ? "none" : out;
}

std::string FallbackLabel(const std::vector<std::string>& truth_ids, double t_centre_s) {
  for (const auto& id : truth_ids)
    if (const TruthEffect* e = FindTruthEffect(id);
        e && std::isfinite(e->when_s) && std::abs(t_centre_s - e->when_s) > kFallbackTimeTolerance_s)
      return fmt::format("fallback at {:.2f} s", t_centre_s);
  return "fallback";
}

std::string KnownTruthEffectIds() {
  std::string s;
  for (const TruthEffect& e : TruthEffects()) s += (s.empty() ? "" : ", ") + e.id;
  return s;
}

Truth NominalTruth(const model::SeatDefinition& seat, const model::Flight& flight, double declared_wind_mps,
                   double fps) {
  Truth t;
  t.seat = &seat;
  t.p = model::NominalParams(seat, declared_wind_mps);
  t.flight = flight;
  t.declared_wind_mps = declared_wind_mps;
  t.true_fps = t.declared_fps = fps;
  return t;
}

void ApplyTruthEffect(const TruthEffect& effect, double value, Truth* truth) {
  if (!std::isfinite(value) || value < effect.min_value || value > effect.max_value)
    throw InputError("--effect", fmt::format("{}={}: out of range [{}, {}] {}", effect.id, Num(value),
                                             Num(effect.min_value), Num(effect.max_value), effect.unit));
  Truth::Applied a;
  a.id = effect.id;
  a.unit = effect.unit;
  a.description = effect.description;
  a.expected_library_id = effect.expected_library_id;
  a.value = value;
  effect.apply(value, truth, &a.details);
  truth->applied.push_back(std::move(a));
}

void ApplyTruthEffectSpec(const std::string& spec, Truth* truth) {
  const std::size_t eq = spec.find('=');
  const std::string id = spec.substr(0, eq);
  const TruthEffect* e = FindTruthEffect(id);
  if (e == nullptr)
    throw InputError("--effect", fmt::format("unknown effect '{}'; known: {}", id, KnownTruthEffectIds()));
  double value = e->default_value;
  if (eq != std::string::npos) {
    const std::string text = spec.substr(eq + 1);
    char* end = nullptr;
    value = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || *end != '\0' || !std::isfinite(value))
      throw InputError("--effect", fmt::format("{}: '{}' is not a number ({})", id, text, e->unit));
  }
  ApplyTruthEffect(*e, value, truth);
}

double TrueEventTime(const Truth& truth, const std::string& event, double t_end_s) {
  model::SimOptions o;
  o.step_s = 2.5e-4;
  o.t_end_s = t_end_s;
  const model::SimResult<double> r =
      model::Simulate<double>(*truth.seat, truth.p, truth.flight, truth.extra, {}, o);
  for (const auto& e : r.events)
    if (e.name == event) return e.t_s;
  return std::numeric_limits<double>::quiet_NaN();
}

model::DenseRun RunTruth(const Truth& truth, double t_end_s, double dt_s, double step_s) {
  return model::RunDense(*truth.seat, truth.p, truth.flight, truth.extra, t_end_s, dt_s, step_s);
}

double DeclaredTime(const Truth& truth, double t_true_s) {
  return (t_true_s * truth.true_fps - truth.ignition_offset_frames) / truth.declared_fps;
}

}  // namespace ejectid::synthetic
