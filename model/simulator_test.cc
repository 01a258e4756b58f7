#include "model/simulator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "model/run.h"

namespace ejectid::model {
namespace {

double EventTime(const SimResult<double>& sim, const std::string& name) {
  for (const auto& e : sim.events)
    if (e.name == name) return e.t_s;
  return -1;
}

// The paper's 0-0 case (section 4.3a): v_z about 18 m/s when stage 1 ends
// and 30 m/s when stage 2 ends; n_z ~13 g (stage 1), ~17 g (stage 2); n_x
// 5-6 g; apex 50-60 m. Within 10 %.
TEST(Simulator, ReproducesThePapersZeroZeroCase) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  const DenseRun run = RunDense(def, NominalParams(def, 0.0), Flight{}, {}, 8.0, 1e-3);
  ASSERT_EQ(run.sim.status, SimStatus::kOk) << run.sim.message;
  const double t1 = EventTime(run.sim, kEventStage1Out), t2 = EventTime(run.sim, kEventStage2Out);
  ASSERT_GT(t1, 0);
  ASSERT_GT(t2, t1);
  double vz1 = 0, vz2 = 0, nz1 = 0, nz2 = 0, nx = 0, apex = 0;
  for (const auto& s : run.sim.samples) {
    if (std::abs(s.t_s - t1) < 5e-4) vz1 = s.v_WG(2);
    if (std::abs(s.t_s - t2) < 5e-4) vz2 = s.v_WG(2);
    if (s.phase == Phase::kDescent) continue;
    (s.t_s < t1 ? nz1 : nz2) = std::max(s.t_s < t1 ? nz1 : nz2, s.nz_g);
    nx = std::max(nx, s.nx_g);
  }
  for (const auto& s : run.sim.samples) apex = std::max(apex, s.p_WC(2));
  EXPECT_NEAR(vz1, 18.0, 1.8);
  EXPECT_NEAR(vz2, 30.0, 3.0);
  EXPECT_NEAR(nz1, 13.0, 1.3);
  EXPECT_NEAR(nz2, 17.0, 1.7);
  EXPECT_GE(nx, 5.0 * 0.9);
  EXPECT_LE(nx, 6.0 * 1.1);
  EXPECT_GE(apex, 50.0 * 0.9);
  EXPECT_LE(apex, 60.0 * 1.1);
}

// ---------------------------------------------------------------------------
// Level flight from 0 m with a 3 m/s headwind, and banked flight at 100 m,
// 200 m/s (paper, section 4.3): measured with RunDense to the ground.

struct FlightFigures {
  double apex_m = -1e9;        // highest point of C (pilot in phase IV)
  double range_m = 0;          // x at landing
  double min_pitch_deg = 1e9;  // most face-down theta, phases I-III
  double max_pitch_deg = -1e9;
  double fin_m = 1e9, fin_t_s = 0;  // nearest approach of G to a fin tip
  double lateral_m = 0;             // largest |y|
  bool landed = false;
};

FlightFigures Measure(const DenseRun& run) {
  FlightFigures f;
  for (const auto& s : run.sim.samples) {
    f.apex_m = std::max(f.apex_m, s.p_WC(2));
    f.lateral_m = std::max(f.lateral_m, std::abs(s.p_WC(1)));
    f.range_m = s.p_WC(0);
    if (s.phase == Phase::kDescent) continue;
    f.min_pitch_deg = std::min(f.min_pitch_deg, s.theta_rad * 180 / M_PI);
    f.max_pitch_deg = std::max(f.max_pitch_deg, s.theta_rad * 180 / M_PI);
    if (s.fin_distance_m < f.fin_m) {
      f.fin_m = s.fin_distance_m;
      f.fin_t_s = s.t_s;
    }
  }
  f.landed = EventTime(run.sim, kEventGround) > 0;
  return f;
}

FlightFigures FlyLevel(double speed, double altitude, double bank, double wind) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  const Flight flight = LevelFlight(def.aircraft, speed, altitude, bank);
  // To the ground: 25 s from 0 m, 60 s from 100 m (the canopy sinks at ~6 m/s).
  const DenseRun run = RunDense(def, NominalParams(def, wind), flight, {}, altitude > 0 ? 60.0 : 25.0, 1e-3);
  EXPECT_EQ(run.sim.status, SimStatus::kOk) << run.sim.message;
  const FlightFigures f = Measure(run);
  EXPECT_TRUE(f.landed) << "speed " << speed << " bank " << bank;
  std::printf(
      "[ paper    ] v %5.0f m/s  h %4.0f m  bank %3.0f deg  wind %.0f: apex %6.1f m  range %7.1f m"
      "  pitch [%6.1f, %6.1f] deg  fin %5.2f m at %.3f s  lateral %6.1f m\n",
      speed, altitude, bank, wind, f.apex_m, f.range_m, f.min_pitch_deg, f.max_pitch_deg, f.fin_m, f.fin_t_s,
      f.lateral_m);
  return f;
}

// Figures the model meets are asserted within 10 %; those it misses are
// recorded (RecordProperty and the output) and explained in the README's
// Model section, not asserted and not tuned for.
TEST(Simulator, PapersLevelFlightCases) {
  std::map<int, FlightFigures> f;
  for (int v : {0, 50, 100, 200}) {
    f[v] = FlyLevel(v, 0.0, 0.0, 3.0);
    RecordProperty("apex_m_at_" + std::to_string(v), std::to_string(f[v].apex_m));
    RecordProperty("min_pitch_deg_at_" + std::to_string(v), std::to_string(f[v].min_pitch_deg));
    RecordProperty("range_m_at_" + std::to_string(v), std::to_string(f[v].range_m));
  }
  // Met: the apex at 0 m/s with the headwind. Missed (README, Model):
  // the apex at speed (37-44 m, paper 50-60 m), the range at 200 m/s
  // (273 m, paper > 350 m), the face-down pitch (-41 deg at 50 m/s, paper
  // -72; never face-down at 200 m/s, paper -28).
  EXPECT_GE(f[0].apex_m, 50.0 * 0.9);
  EXPECT_LE(f[0].apex_m, 60.0 * 1.1);
  // Every case climbs and lands, faster ones further away.
  EXPECT_LT(f[0].range_m, f[50].range_m);
  EXPECT_LT(f[50].range_m, f[100].range_m);
  EXPECT_LT(f[100].range_m, f[200].range_m);
}

TEST(Simulator, PapersBankedFlightCases) {
  const FlightFigures level = FlyLevel(200, 100, 0, 0.0);
  const FlightFigures banked = FlyLevel(200, 100, 90, 0.0);
  RecordProperty("fin_distance_m", std::to_string(level.fin_m));
  RecordProperty("fin_time_s", std::to_string(level.fin_t_s));
  RecordProperty("lateral_m_at_90_deg", std::to_string(banked.lateral_m));
  // Geometry that holds whatever the aero tables: the seat clears the fin
  // (it starts 12 m ahead of it), and a 90 deg bank throws it sideways
  // while an unbanked one hardly does.
  EXPECT_GT(level.fin_m, 2.0);
  EXPECT_LT(level.lateral_m, 1.0);
  EXPECT_GT(banked.lateral_m, 20.0);
}

// ---------------------------------------------------------------------------
// Failure modes.

TEST(Simulator, SeatThatNeverLeavesTheRailsIsReported) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  ParamVector<double> p = NominalParams(def, 0.0);
  p[kTI] = 1000;  // less than the seat's weight along the rails
  SimOptions opt;
  const SimResult<double> r = Simulate<double>(def, p, Flight{}, {}, {0.1, 0.5, 1.0}, opt);
  EXPECT_EQ(r.status, SimStatus::kStuckOnRails);
  EXPECT_NE(r.message.find("t = 0.15"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("phase 1"), std::string::npos) << r.message;
  std::printf("[ failure  ] T_I = 1000 N: %s\n", r.message.c_str());
}

// A NaN in any parameter must end the run as kDiverged (never a crash, a
// hang or a silent kOk with NaN samples), whatever phase reads it.
TEST(Simulator, NanParameterDiverges) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  SimOptions opt;
  opt.t_end_s = 25;
  std::vector<double> times;
  for (int i = 0; i < 250; ++i) times.push_back(0.1 * i);
  std::vector<std::string> not_diverged;
  for (int i = 0; i < kNumParams; ++i) {
    ParamVector<double> p = NominalParams(def, 3.0);
    p[i] = std::numeric_limits<double>::quiet_NaN();
    const SimResult<double> r =
        Simulate<double>(def, p, LevelFlight(def.aircraft, 100, 0, 0), {}, times, opt);
    if (r.status != SimStatus::kDiverged)
      not_diverged.push_back(std::string(ParamInfos()[i].name) + " (status " +
                             std::to_string(static_cast<int>(r.status)) + ", " +
                             std::to_string(r.samples.size()) + " samples, " + r.message + ")");
  }
  std::string list;
  for (const auto& n : not_diverged) list += "\n  " + n;
  EXPECT_TRUE(not_diverged.empty()) << "NaN accepted without kDiverged: " << list;
  // The one the issue names.
  ParamVector<double> p = NominalParams(def, 0.0);
  p[kCAScale] = std::numeric_limits<double>::quiet_NaN();
  const SimResult<double> r = Simulate<double>(def, p, Flight{}, {}, {0.5, 1.0}, SimOptions{});
  EXPECT_EQ(r.status, SimStatus::kDiverged) << r.message;
}

// ---------------------------------------------------------------------------
// Integration accuracy: RK4 steps against a step-halved reference.

struct Xzt {
  double x, z, theta;
};

// `dense`: sampled by the RK4 continuous extension inside a step (at
// 1.4 s + 0.13 ms, off every step grid); else the run ends at t_end and the
// sample is the last step's end.
Xzt EndState(const Flight& flight, double wind, double h, double t_end, bool dense) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  SimOptions opt;
  opt.step_s = h;
  opt.t_end_s = dense ? t_end + 0.05 : t_end;
  const double ts = dense ? t_end + 1.3e-4 : t_end;
  const SimResult<double> r = Simulate<double>(def, NominalParams(def, wind), flight, {}, {ts}, opt);
  EXPECT_EQ(r.samples.size(), 1u);
  const auto& s = r.samples.at(0);
  return {s.p_WC(0), s.p_WC(2), s.theta_rad};
}

double ObservedOrder(const Flight& flight, double wind, bool dense, std::vector<double>* errors) {
  const double t = 1.4;
  const std::vector<double> steps = {2e-3, 1e-3, 5e-4, 2.5e-4};
  const Xzt ref = EndState(flight, wind, steps.back() / 2, t, dense);
  for (double h : steps) {
    const Xzt y = EndState(flight, wind, h, t, dense);
    errors->push_back(
        std::max({std::abs(y.x - ref.x), std::abs(y.z - ref.z), std::abs(y.theta - ref.theta)}));
  }
  // Against a reference at h/2 of the finest, e(h) = C h^p (1 - 2^-p ...):
  // the order from the two coarsest-but-one pairs is least polluted.
  double order = 1e9;
  for (std::size_t i = 0; i + 2 < errors->size(); ++i)
    order = std::min(order, std::log2((*errors)[i] / (*errors)[i + 1]));
  return order;
}

TEST(Simulator, Rk4ConvergesAtThirdOrderOrBetter) {
  for (bool dense : {false, true}) {
    for (double speed : {0.0, 200.0}) {
      std::vector<double> e;
      const double order = ObservedOrder(LevelFlight(BuiltinSeatDefinition("k36dm").aircraft, speed, 0, 0),
                                         3.0 * (speed > 0), dense, &e);
      std::printf(
          "[ order    ] v %3.0f m/s, %s: errors at t = 1.4 s for h = 2, 1, 0.5, 0.25 ms:"
          " %.3g %.3g %.3g %.3g; observed order %.2f\n",
          speed, dense ? "dense output" : "step end  ", e[0], e[1], e[2], e[3], order);
      EXPECT_GE(order, 2.8) << (dense ? "dense" : "step end") << " at " << speed << " m/s";
    }
  }
}

// ---------------------------------------------------------------------------
// The accuracy budget, 1 mm in position and 0.01 deg in pitch at every
// sample, against a 0.05 ms reference, for each step in use on runs like its
// callers': the fit (2 ms, identify/fit.cc: films to 1.5 s, effects and
// localised loads switched on, 3-D), the renderer's truth (0.25 ms, films with
// concealed loads), `ejectid simulate` (its --step default, 0.5 ms, to 3 s)
// and the envelope and reports (kDefaultStep_s, to the ground or 20 s).

struct BudgetCase {
  std::string name;
  ParamVector<double> p;
  Flight flight;
  std::vector<ExtraLoad<double>> extra;
  double t_end_s, dt_s;
  std::vector<double> steps_s;  // the steps its callers use
};

std::vector<BudgetCase> BudgetCases() {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  const ParamVector<double> p0 = NominalParams(def, 0.0), p3 = NominalParams(def, 3.0);
  ParamVector<double> fx = p3;  // every library effect switched on
  fx[kEffHeadrestImpulse] = 40;
  fx[kEffHeadrestForce] = 200;
  fx[kEffRollImpulse] = 30;
  fx[kEffRailFriction] = 0.1;
  fx[kEffChuteDelay] = 0.1;
  fx[kEffMass] = 10;
  fx[kEffThrust2Offset] = 0.02;
  fx[kEffPitchMoment] = 20;
  ExtraLoad<double> blow;  // a localised load as the diagnosis fits one
  blow.force = Vec3<double>(100, 0, 200);
  blow.moment = Vec3<double>(0, -30, 0);
  blow.t_start_s = 0.3;
  ExtraLoad<double> roll;
  roll.moment = Vec3<double>(10, 0, 0);
  roll.t_start_s = 0.71;
  roll.duration_s = 0.05;
  const std::vector<double> film = {2e-3, 2.5e-4};  // the fit's, the renderer's
  std::vector<BudgetCase> cases = {
      {"film 0-0", p0, Flight{}, {}, 1.5, 2e-3, film},
      {"film 200 m/s", p3, LevelFlight(def.aircraft, 200, 0, 0), {}, 1.5, 2e-3, film},
      {"film effects 3-D", fx, LevelFlight(def.aircraft, 100, 0, 30), {blow, roll}, 1.5, 2e-3, film},
      {"simulate 0-0", p0, Flight{}, {}, 3.0, 1e-3, {5e-4, kDefaultStep_s}},
      {"simulate 200 m/s", p3, LevelFlight(def.aircraft, 200, 0, 0), {}, 3.0, 1e-3, {5e-4, kDefaultStep_s}},
  };
  for (double bank : {0.0, 90.0})
    for (double speed : {0.0, 200.0})
      cases.push_back({"envelope " + std::to_string(int(speed)) + " m/s, bank " + std::to_string(int(bank)),
                       p0,
                       LevelFlight(def.aircraft, speed, 100.0, bank),
                       {},
                       20.0,
                       1e-2,
                       {kDefaultStep_s}});
  return cases;
}

TEST(Simulator, EveryCallersStepHoldsTheAccuracyBudget) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  for (const BudgetCase& c : BudgetCases()) {
    std::vector<double> times;
    for (int i = 0; i * c.dt_s <= c.t_end_s + 1e-9; ++i) times.push_back(i * c.dt_s);
    SimOptions o;
    o.t_end_s = c.t_end_s;
    o.step_s = 5e-5;
    const SimResult<double> ref = Simulate<double>(def, c.p, c.flight, c.extra, times, o);
    ASSERT_EQ(ref.status, SimStatus::kOk) << c.name << ": " << ref.message;
    for (double h : c.steps_s) {
      o.step_s = h;
      const SimResult<double> r = Simulate<double>(def, c.p, c.flight, c.extra, times, o);
      ASSERT_EQ(r.samples.size(), ref.samples.size()) << c.name << ", h = " << h;
      ASSERT_EQ(r.events.size(), ref.events.size()) << c.name << ", h = " << h;
      double dp = 0, dtheta_deg = 0, dt_event = 0;
      for (std::size_t i = 0; i < r.samples.size(); ++i) {
        const Sample<double>& a = r.samples[i];
        const Sample<double>& b = ref.samples[i];
        dp = std::max(dp, (a.p_WC - b.p_WC).norm());
        dtheta_deg = std::max(dtheta_deg, std::abs(a.theta_rad - b.theta_rad) * 180.0 / M_PI);
      }
      for (std::size_t i = 0; i < r.events.size(); ++i)
        dt_event = std::max(dt_event, std::abs(r.events[i].t_s - ref.events[i].t_s));
      std::printf("[ budget   ] %-24s h = %.2f ms: max |dp_C| %.2e m, |dtheta| %.2e deg, events %.1e s\n",
                  c.name.c_str(), h * 1e3, dp, dtheta_deg, dt_event);
      EXPECT_LT(dp, 1e-3) << c.name << ", h = " << h;
      EXPECT_LT(dtheta_deg, 0.01) << c.name << ", h = " << h;
      // Located, not snapped to the step: far below any step.
      EXPECT_LT(dt_event, 1e-6) << c.name << ", h = " << h;
    }
  }
}

// l_p == l is allowed by the seat definition ("must not exceed"): the
// parachutes are then released at rail exit and must inflate as they do
// when released a micrometre earlier, although their inflation is then due
// at the very time of the step that schedules it.
TEST(Simulator, ParachutesReleasedAtRailExitStillInflate) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  const Flight flight = LevelFlight(def.aircraft, 200, 0, 0);
  SimOptions opt;
  opt.t_end_s = 1.5;
  Vec3<double> at[2];
  for (int k = 0; k < 2; ++k) {
    ParamVector<double> p = NominalParams(def, 3.0);
    p[kLp] = p[kRailLength] - (k == 0 ? 1e-6 : 0.0);
    const SimResult<double> r = Simulate<double>(def, p, flight, {}, {1.4}, opt);
    ASSERT_EQ(r.samples.size(), 1u);
    at[k] = r.samples[0].p_WC;
  }
  std::printf("[ l_p = l  ] C at 1.4 s: (%.3f, %.3f) m with l_p = l - 1 um, (%.3f, %.3f) m with l_p = l\n",
              at[0](0), at[0](2), at[1](0), at[1](2));
  EXPECT_LT((at[0] - at[1]).norm(), 0.01);
}

// Loads switched exactly at the rail exit (a friction that ends there, a
// blow that starts there): the step that ends on the rail exit, found by
// Newton, may pass the switching time by a hair; the switch must still
// happen, whatever the step, or the blow is lost and the friction stays on
// for the whole flight.
TEST(Simulator, LoadsSwitchedAtTheRailExitAreAppliedAtEveryStep) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  const ParamVector<double> p = NominalParams(def, 0.0);
  const Flight flight{};
  auto rail_exit = [&](const std::vector<ExtraLoad<double>>& loads, double step) {
    SimOptions o;
    o.t_end_s = 0.3;
    o.step_s = step;
    return EventTime(Simulate<double>(def, p, flight, loads, {}, o), kEventRailExit);
  };
  for (const double step : {2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4}) {
    // Friction on the rails until the exit it delays (fixed point), and a
    // pitching blow from the exit on.
    ExtraLoad<double> friction;
    friction.impulse = false;
    friction.force = Vec3<double>(0, 0, -1200);
    friction.t_start_s = 1e-5;
    friction.duration_s = rail_exit({}, step);
    for (int it = 0; it < 8; ++it) friction.duration_s = rail_exit({friction}, step) - friction.t_start_s;
    ExtraLoad<double> blow;
    blow.moment = Vec3<double>(0, -60, 0);  // N m s, nose down
    blow.t_start_s = rail_exit({friction}, step);
    SimOptions o;
    o.t_end_s = 1.3;
    o.step_s = step;
    std::vector<double> times;  // enough samples to unwrap the pitch
    for (int k = 1; k <= 24; ++k) times.push_back(0.05 * k);
    const SimResult<double> with = Simulate<double>(def, p, flight, {friction, blow}, times, o);
    const SimResult<double> off = Simulate<double>(def, p, flight, {friction}, times, o);
    ASSERT_EQ(with.samples.size(), times.size());
    ASSERT_EQ(off.samples.size(), times.size());
    // The friction is off after the exit: the run without the blow matches
    // one whose friction ends a millisecond earlier (no friction in flight).
    ExtraLoad<double> shorter = friction;
    shorter.duration_s -= 1e-3;
    const SimResult<double> ref = Simulate<double>(def, p, flight, {shorter}, times, o);
    const double deg = 180.0 / M_PI;
    std::printf(
        "[ step %.3g ms ] pitch at 1.2 s: %.2f deg with the blow, %.2f without, %.2f with the friction 1 ms "
        "shorter\n",
        1e3 * step, with.samples.back().theta_rad * deg, off.samples.back().theta_rad * deg,
        ref.samples.back().theta_rad * deg);
    EXPECT_GT(std::abs(with.samples.back().theta_rad - off.samples.back().theta_rad) * deg, 5.0)
        << "step " << step;
    EXPECT_LT(std::abs(off.samples.back().theta_rad - ref.samples.back().theta_rad) * deg, 2.0)
        << "step " << step;
  }
}

}  // namespace
}  // namespace ejectid::model

namespace ejectid::model {
namespace {

// T_II's knot 2 moved to 0.18 of the burn: the profile reaches T_II_2 there
// and runs straight from knot 1 to it, so at the table's 0.15 it is 10/13 of
// the way; the other knots stay where they were.
TEST(Simulator, AMovedRocketKnotMovesTheProfilesKink) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  ParamVector<double> p = NominalParams(def, 0.0);
  p[kTIIKnot2Shift] = 0.03;
  const double t0 = p[kTIDuration], burn = p[kTIIDuration];
  EXPECT_NEAR(Thrust2(p, t0 + 0.18 * burn), p[kTII2], 1e-9 * p[kTII2]);
  EXPECT_NEAR(Thrust2(p, t0 + 0.15 * burn), p[kTII1] + (p[kTII2] - p[kTII1]) * (0.10 / 0.13), 1e-6 * p[kTII2]);
  EXPECT_NEAR(Thrust2(p, t0 + 0.05 * burn), p[kTII1], 1e-9 * p[kTII1]);
  EXPECT_NEAR(Thrust2(p, t0 + 0.35 * burn), p[kTII3], 1e-9 * p[kTII3]);
}

// T_II_smooth 1 (knot 2 moved too): the profile is the natural cubic
// spline through the knots, so it passes through every value, its slope and
// its curvature are continuous across the interior knots and its curvature
// is 0 at both ends of the burn; at 0.5 it runs halfway between the spline
// and the straight lines.
TEST(Simulator, ASmoothRocketProfileIsTheNaturalSplineThroughItsKnots) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  ParamVector<double> p = NominalParams(def, 0.0);
  p[kTIIKnot2Shift] = 0.02;
  p[kTIISmooth] = 1.0;
  const double t0 = p[kTIDuration], burn = p[kTIIDuration];
  auto f = [&](double u) { return Thrust2(p, t0 + u * burn); };
  // Differences over h = 1e-4 of the burn: slopes off by the curvature
  // times h, curvatures by its change over 2h (h over the spacing, < 1 %).
  const double h = 1e-4, scale = p[kTII1];
  double curvature = 0;
  for (double m : MakeThrust2Profile(p).curvature) curvature = std::max(curvature, std::abs(m));
  ASSERT_GT(curvature, 0.0);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(f(Thrust2Knot(p, k)), p[kTII0 + k], 1e-9 * scale) << k;
  for (int k = 1; k < 5; ++k) {
    const double x = Thrust2Knot(p, k);
    const double slope_l = (f(x) - f(x - h)) / h, slope_r = (f(x + h) - f(x)) / h;
    const double curv_l = (f(x) - 2 * f(x - h) + f(x - 2 * h)) / (h * h);
    const double curv_r = (f(x + 2 * h) - 2 * f(x + h) + f(x)) / (h * h);
    EXPECT_NEAR(slope_l, slope_r, 2 * h * curvature) << k;
    EXPECT_NEAR(curv_l, curv_r, 1e-2 * curvature) << k;
  }
  EXPECT_NEAR((f(2 * h) - 2 * f(h) + f(0)) / (h * h), 0.0, 1e-2 * curvature);
  EXPECT_NEAR((f(1) - 2 * f(1 - h) + f(1 - 2 * h)) / (h * h), 0.0, 1e-2 * curvature);
  const double u = 0.25;  // between knots 2 (0.17) and 3 (0.35)
  const double spline = f(u);
  p[kTIISmooth] = 0.0;
  const double straight = f(u);
  p[kTIISmooth] = 0.5;
  EXPECT_NEAR(f(u), 0.5 * (spline + straight), 1e-9 * scale);
  EXPECT_GT(std::abs(spline - straight), 1e-3 * scale);  // the spline bows away from the line there
}

// A catapult whose force rises S-shaped (catapult_rise_shape 1, 12 ms)
// leaves the seat on the rails' stops until T_I g(t) = m g0 cos(phi_es),
// the seat's weight along the rails at 0-0, with g = 1 - exp(-x) (1 + x +
// x^2 / 2), x = 3 t / tau: it has not moved 0.2 ms before that and has
// 0.5 ms after (a step ends there: SimulatorGradient.EveryParameterWithTheCatapultsForms).
TEST(Simulator, ARisingCatapultMovesTheSeatWhenItsPushOvercomesTheWeightAlongTheRails) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  ParamVector<double> p = NominalParams(def, 0.0);
  p[kCatapultRise] = 0.012;
  p[kCatapultRiseShape] = 1.0;
  const double along = (p[kPilotMass] + p[kSeatMass]) * 9.80665 * std::cos(p[kSeatAngle] * M_PI / 180) / p[kTI];
  auto g = [&](double t) {
    const double x = 3 * t / p[kCatapultRise];
    return 1 - std::exp(-x) * (1 + x + 0.5 * x * x);
  };
  double lo = 0, hi = 0.012;
  for (int i = 0; i < 60; ++i) (g(0.5 * (lo + hi)) < along ? lo : hi) = 0.5 * (lo + hi);
  const double t_r = 0.5 * (lo + hi);
  SimOptions opt;
  opt.t_end_s = 0.05;
  const SimResult<double> r = Simulate<double>(def, p, Flight{}, {}, {0.0, t_r - 2e-4, t_r + 5e-4}, opt);
  ASSERT_EQ(r.samples.size(), 3u);
  const double before = (r.samples[1].p_WC - r.samples[0].p_WC).norm();
  const double after = (r.samples[2].p_WC - r.samples[0].p_WC).norm();
  std::printf("[ stops    ] S-shaped rise over 12 ms: released at %.2f ms; travel %.1e m before, %.1e m after\n",
              1e3 * t_r, before, after);
  EXPECT_GT(t_r, 1e-3);  // held for more than two of the default steps
  EXPECT_EQ(before, 0.0);
  EXPECT_GT(after, 0.0);
}

// A rise far shorter than the step tends to the step's run as the rise does
// to 0 (the impulse T_I tau it loses): it is resolved by steps of tau / 2,
// not integrated over by one step that would drop its first stage's push
// (without them C is 49 mm from the step's at 0.9 s whatever the rise).
// What is left at 0.001 ms, 0.5 mm, is that loss and RK4's error on the
// grid of steps the release shifts.
TEST(Simulator, AShortCatapultRiseTendsToTheStep) {
  const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  SimOptions opt;
  opt.t_end_s = 1.0;
  auto c_at = [&](double rise) {
    ParamVector<double> p = NominalParams(def, 0.0);
    p[kCatapultRise] = rise;
    const SimResult<double> r = Simulate<double>(def, p, Flight{}, {}, {0.9}, opt);
    EXPECT_EQ(r.samples.size(), 1u);
    return r.samples.empty() ? Vec3<double>::Zero().eval() : r.samples[0].p_WC;
  };
  const Vec3<double> step = c_at(0.0);
  const double d10 = (c_at(1e-5) - step).norm(), d1 = (c_at(1e-6) - step).norm();
  std::printf("[ rise     ] C at 0.9 s from the step's: %.3f mm with a 0.01 ms rise, %.3f mm with 0.001 ms\n",
              1e3 * d10, 1e3 * d1);
  EXPECT_LT(d10, 3e-3);
  EXPECT_LT(d1, 1e-3);
  EXPECT_LT(d1, 0.5 * d10);
}

}  // namespace
}  // namespace ejectid::model
