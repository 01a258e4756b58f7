// Physics checks of the equations of motion (double): phase II with the
// pivot locked is phase I; energy (and angular momentum) are conserved
// without thrust and air; the level-flight trim; the DRI's static gain.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "model/loads.h"
#include "model/simulator_impl.h"  // internal::MakeFrame

namespace ejectid::model {
namespace {

const SeatDefinition& Def() {
  static const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  return def;
}

// (a) Phase II with I_y = 1e9 cannot rotate: its s'' is phase I's and
// eps'' vanishes. At speed, with the catapult burning, off the stops.
TEST(Dynamics, LockedRotationIsPhaseOne) {
  ParamVector<double> p = NominalParams(Def(), 3.0);
  p[kIy] = 1e9;
  for (double speed : {0.0, 150.0}) {
    const Flight flight = LevelFlight(Def().aircraft, speed, 0, 0);
    const RunFrame<double> frame = internal::MakeFrame(p, flight);
    State<double> x = State<double>::Zero();
    x(0) = 0.8;
    x(1) = 10.0;
    for (bool stage1 : {true, false}) {
      Mode rails;
      rails.stage1 = stage1;
      rails.stage2 = !stage1;
      Mode rot = rails;
      rot.phase = Phase::kRotation;
      const double t = stage1 ? 0.08 : 0.2;
      const State<double> d1 = SeatDerivative<double>(Def(), p, frame, flight, {}, rails, t, x);
      const State<double> d2 = SeatDerivative<double>(Def(), p, frame, flight, {}, rot, t, x);
      std::printf("[ locked   ] v %3.0f stage %d: s'' %.9g (rails) %.9g (rotation), eps'' %.3g\n", speed,
                  stage1 ? 1 : 2, d1(1), d2(1), d2(3));
      EXPECT_NEAR(d2(1), d1(1), 1e-6 * std::abs(d1(1)));
      EXPECT_NEAR(d2(0), d1(0), 1e-12);
      EXPECT_NEAR(d2(3), 0.0, 1e-5);
    }
  }
}

// RK4 with a small fixed step on a derivative function, no events.
template <typename F>
State<double> Rk4(const F& f, State<double> x, double t0, double t1, int n) {
  const double h = (t1 - t0) / n;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    const State<double> k1 = f(t, x), k2 = f(t + h / 2, State<double>(x + h / 2 * k1));
    const State<double> k3 = f(t + h / 2, State<double>(x + h / 2 * k2));
    const State<double> k4 = f(t + h, State<double>(x + h * k3));
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

// No thrust, (almost) no air: Flight with p = 1e-9 Pa, no parachutes.
Flight Vacuum() {
  Flight f;
  f.pressure_Pa = 1e-9;
  return f;
}
Mode Coasting(Phase phase) {
  Mode m;
  m.phase = phase;
  m.stage1 = false;
  m.stage2 = false;
  return m;
}

struct EnergyMomentum {
  double energy, kinetic;
  Vec3<double> h_W;  // angular momentum about G, world axes
};

EnergyMomentum Invariants(const ParamVector<double>& p, const RunFrame<double>& frame, const Mode& mode,
                          const State<double>& x) {
  DerivativeOutputs<double> out;
  SeatDerivative<double>(Def(), p, frame, Vacuum(), {}, mode, 0.5, x, &out);
  Vec3<double> w_S;
  if (mode.phase == Phase::kFree)
    w_S = x.segment<3>(10);
  else
    w_S = Vec3<double>(0, x(3), 0);
  const Vec3<double> v_G = out.v_WC + (out.R_WS * w_S).cross(out.R_WS * out.mass.c_S);
  EnergyMomentum e;
  e.kinetic = 0.5 * out.mass.mass * v_G.squaredNorm() + 0.5 * w_S.dot(out.mass.J_S * w_S);
  e.energy = e.kinetic + out.mass.mass * kG0 * out.p_WG(2);
  e.h_W = out.R_WS * (out.mass.J_S * w_S);
  return e;
}

// (b) Phase II: s' = 3 m/s, eps' = 1 rad/s; the rails are frictionless and
// the aircraft still, so E = 1/2 m |v_G|^2 + 1/2 I_y eps'^2 + m g z_G holds.
TEST(Dynamics, PhaseTwoConservesEnergy) {
  const ParamVector<double> p = NominalParams(Def(), 0.0);
  const RunFrame<double> frame = internal::MakeFrame(p, Vacuum());
  const Mode mode = Coasting(Phase::kRotation);
  auto f = [&](double t, const State<double>& x) {
    return SeatDerivative<double>(Def(), p, frame, Vacuum(), {}, mode, t, x);
  };
  State<double> x = State<double>::Zero();
  x(0) = 0.7;
  x(1) = 3.0;
  x(3) = 1.0;
  const double e0 = Invariants(p, frame, mode, x).energy;
  const double kinetic0 = Invariants(p, frame, mode, x).kinetic;
  double drift = 0;
  for (int k = 0; k < 10; ++k) {
    x = Rk4(f, x, 0.05 * k, 0.05 * (k + 1), 500);  // h = 0.1 ms
    drift = std::max(drift, std::abs(Invariants(p, frame, mode, x).energy - e0));
  }
  std::printf(
      "[ energy   ] phase II over 0.5 s (eps reaches %.3f rad, s %.3f m): initial kinetic "
      "energy %.3f J, max |E - E0| %.3g J (%.2g of it)\n",
      x(2), x(0), kinetic0, drift, drift / kinetic0);
  EXPECT_GT(std::abs(x(2)), 0.1);  // it really rotated
  EXPECT_LT(drift, 1e-7 * std::abs(kinetic0));
}

// Free flight, tumbling about all three axes (the inertia couples x and z
// through I_xz): energy and angular momentum about G are conserved.
TEST(Dynamics, FreeFlightConservesEnergyAndAngularMomentum) {
  const ParamVector<double> p = NominalParams(Def(), 0.0);
  const RunFrame<double> frame = internal::MakeFrame(p, Vacuum());
  const Mode mode = Coasting(Phase::kFree);
  auto f = [&](double t, const State<double>& x) {
    return SeatDerivative<double>(Def(), p, frame, Vacuum(), {}, mode, t, x);
  };
  State<double> x = State<double>::Zero();
  x.segment<3>(0) << 1, 0, 2;
  x.segment<3>(3) << 5, -2, 20;
  Eigen::Vector4d q(0.9, 0.1, -0.3, 0.2);
  x.segment<4>(6) = q.normalized();
  x.segment<3>(10) << 2.0, -3.0, 4.0;
  const EnergyMomentum i0 = Invariants(p, frame, mode, x);
  const double scale =
      0.5 *
      Vec3<double>(x.segment<3>(10)).dot(MassAt<double>(p, mode, 0.5).J_S * Vec3<double>(x.segment<3>(10)));
  double de = 0, dh = 0;
  for (int k = 0; k < 20; ++k) {
    x = Rk4(f, x, 0.1 * k, 0.1 * (k + 1), 1000);  // h = 0.1 ms, 2 s
    const EnergyMomentum i = Invariants(p, frame, mode, x);
    de = std::max(de, std::abs(i.energy - i0.energy));
    dh = std::max(dh, (i.h_W - i0.h_W).norm());
  }
  std::printf(
      "[ energy   ] free flight over 2 s: rotational energy %.3f J, max |E - E0| %.3g J, "
      "|H0| %.3f N m s, max |H - H0| %.3g N m s\n",
      scale, de, i0.h_W.norm(), dh);
  EXPECT_LT(de, 1e-8 * scale);
  EXPECT_LT(dh, 1e-8 * i0.h_W.norm());
}

// The spread fill curve (chute_spread) is the nominal SmoothStep averaged
// over the window [u - d, u]: checked against a midpoint-rule average, on
// both sides of the switch from the series (|d| < 1e-4) to the quotient,
// and equal to SmoothStep at d = 0.
TEST(Dynamics, SpreadFillIsTheAverageOfTheNominalCurve) {
  auto average = [](double u, double d) {
    const int n = 20000;
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += SmoothStep(u - d * (i + 0.5) / n);
    return sum / n;
  };
  for (double u : {-0.2, 0.0, 0.05, 0.3, 0.5, 0.97, 1.0, 1.4, 2.5}) {
    EXPECT_DOUBLE_EQ(SpreadSmoothStep(u, 0.0), SmoothStep(u)) << u;
    for (double d : {-0.4, -2e-4, -0.99e-4, 0.5e-4, 0.99e-4, 1.01e-4, 0.01, 0.6, 1.25})
      EXPECT_NEAR(SpreadSmoothStep(u, d), average(u, d), 1e-8) << "u " << u << " d " << d;
  }
  // Spread over a further path the drag builds later: below the nominal
  // curve while it rises, and still rising where the nominal is full.
  EXPECT_LT(SpreadSmoothStep(0.5, 1.25), SmoothStep(0.5));
  EXPECT_LT(SpreadSmoothStep(1.5, 1.25), 1.0);
  EXPECT_NEAR(SpreadSmoothStep(2.3, 1.25), 1.0, 1e-12);
}

// The fill curve's shape (chute_shape): the smoothstep to the bit at 0, the
// linear law at -1 and the square law at +1, rising monotonically from 0 to
// 1 across the parameter's bounds, and spread (chute_spread) as the average
// of the shaped curve.
TEST(Dynamics, ShapedFillSpansLinearSmoothstepAndSquare) {
  auto fill = [](double u, double s) { return SpreadShapedFill(u, 0.0, s); };
  for (double u : {-0.2, 0.0, 0.05, 0.3, 0.5, 0.97, 1.0, 1.4}) {
    const double c = std::clamp(u, 0.0, 1.0);
    EXPECT_EQ(fill(u, 0.0), SmoothStep(u)) << u;
    for (double d : {-0.4, 0.5e-4, 0.6}) EXPECT_EQ(SpreadShapedFill(u, d, 0.0), SpreadSmoothStep(u, d)) << u;
    EXPECT_NEAR(fill(u, -1.0), c, 1e-15) << u;
    EXPECT_NEAR(fill(u, 1.0), c * c, 1e-15) << u;
  }
  const ParamInfo& info = ParamInfos()[kChuteShape];
  for (int k = 0; k <= 50; ++k) {
    const double s = info.lower + (info.upper - info.lower) * k / 50.0;
    double prev = 0;
    for (int i = 0; i <= 2000; ++i) {
      const double f = fill(i / 2000.0, s);
      EXPECT_GE(f, prev - 1e-15) << "s " << s << " u " << i / 2000.0;
      EXPECT_LE(f, 1.0 + 1e-15) << "s " << s;
      prev = f;
    }
    EXPECT_NEAR(prev, 1.0, 1e-15) << s;
  }
  // Beyond the upper bound the curve would dip below 0 after the onset: the
  // bound is where the family stops being a fill curve.
  EXPECT_LT(fill(0.05, info.upper + 0.3), 0.0);
  // Later fills for larger s, at the middle of the path.
  EXPECT_GT(fill(0.3, -1.0), fill(0.3, 0.0));
  EXPECT_GT(fill(0.3, 0.0), fill(0.3, 1.0));
  auto average = [](double u, double d, double s) {
    const int n = 20000;
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += SpreadShapedFill(u - d * (i + 0.5) / n, 0.0, s);
    return sum / n;
  };
  for (double s : {-1.3, -0.5, 0.7})
    for (double u : {-0.2, 0.05, 0.5, 0.97, 1.4})
      for (double d : {-0.4, -0.99e-4, 0.5e-4, 1.01e-4, 0.6})
        EXPECT_NEAR(SpreadShapedFill(u, d, s), average(u, d, s), 1e-8)
            << "s " << s << " u " << u << " d " << d;
}

// The mass effect: a heavier pilot puts the difference at his own centre of
// mass, with his radius of gyration. At launch (catapult not yet burning:
// nothing of the charges gone), 15 kg at (0.30, 0.55) moves the centre of
// mass by 15/(m+15) of the way there and grows I_y by the parallel-axis terms
// and 15 k^2; a lighter pilot does the opposite.
TEST(Dynamics, HeavierPilotMovesTheCentreOfMassAndGrowsTheInertia) {
  ParamVector<double> p = NominalParams(Def(), 0.0);
  Mode mode;
  const MassProperties<double> before = MassAt<double>(p, mode, 0.0);
  for (double dm : {15.0, -10.0}) {
    p[kEffMass] = dm;
    const MassProperties<double> after = MassAt<double>(p, mode, 0.0);
    const double m0 = before.mass;
    const Vec3<double> r_pilot(p[kPilotX], 0, p[kPilotZ]);
    EXPECT_NEAR(after.mass, m0 + dm, 1e-9);
    const Vec3<double> c1 = (m0 * before.c_S + dm * r_pilot) / (m0 + dm);
    EXPECT_NEAR((after.c_S - c1).norm(), 0.0, 1e-12) << dm;
    EXPECT_GT(dm * (after.c_S.x() - before.c_S.x()), 0.0) << dm;  // towards the pilot when heavier
    const double arm2 = std::pow(before.c_S.x() - r_pilot.x(), 2) + std::pow(before.c_S.z() - r_pilot.z(), 2);
    const double d_iy = m0 * dm / (m0 + dm) * arm2 + dm * p[kPilotGyration] * p[kPilotGyration];
    EXPECT_NEAR(after.J_S(1, 1) - before.J_S(1, 1), d_iy, 1e-9) << dm;
  }
}

// (c) Level flight: lift = weight gives alpha falling with speed, held at
// alpha_max below the speed where that is not enough.
TEST(Dynamics, LevelFlightTrim) {
  const AircraftModel& a = Def().aircraft;
  double previous = 1e9;
  double stall_speed = 0;
  for (double v = 40; v <= 320; v += 10) {
    const Flight f = LevelFlight(a, v, 0, 0);
    EXPECT_LE(f.alpha_deg, a.alpha_max_deg);
    EXPECT_DOUBLE_EQ(f.pitch_deg, f.alpha_deg);
    if (LevelFlightIsStalled(a, v, 0)) {
      EXPECT_DOUBLE_EQ(f.alpha_deg, a.alpha_max_deg);
      stall_speed = v;
    } else {
      EXPECT_LT(f.alpha_deg, previous) << v;
      const double lift = 0.5 * AirDensity(Flight{}, 0.0) * v * v * a.wing_area_m2 * a.cl_alpha_per_rad *
                          (f.alpha_deg - a.alpha_zero_lift_deg) * kDegToRad;
      EXPECT_NEAR(lift, a.mass_kg * kG0, 1e-6 * a.mass_kg * kG0) << v;
    }
    previous = f.alpha_deg;
  }
  const double v_min = std::sqrt(2 * a.mass_kg * kG0 /
                                 (AirDensity(Flight{}, 0.0) * a.wing_area_m2 * a.cl_alpha_per_rad *
                                  (a.alpha_max_deg - a.alpha_zero_lift_deg) * kDegToRad));
  std::printf("[ trim     ] alpha %.2f deg at 100 m/s, %.2f at 200 m/s; held at %.0f deg below %.1f m/s\n",
              LevelFlight(a, 100, 0, 0).alpha_deg, LevelFlight(a, 200, 0, 0).alpha_deg, a.alpha_max_deg,
              v_min);
  EXPECT_GT(v_min, stall_speed);
  EXPECT_LT(v_min, stall_speed + 10);
  EXPECT_NEAR(v_min, 75, 5);  // the README's figure
  EXPECT_DOUBLE_EQ(LevelFlight(a, 0, 0, 0).alpha_deg, 0.0);
}

// (d) DRI: a 10 g step settles at 10 (static gain 1); 1 g held for 1 s gives 1.
TEST(Dynamics, DriStaticGain) {
  std::vector<double> t, step, one;
  for (int i = 0; i <= 2000; ++i) {
    t.push_back(i * 1e-3);
    step.push_back(10.0);
    one.push_back(i <= 1000 ? 1.0 : 0.0);
  }
  const std::vector<double> d10 = DynamicResponseIndex(t, step);
  const std::vector<double> d1 = DynamicResponseIndex(t, one);
  double peak = 0;
  for (double d : d10) peak = std::max(peak, d);
  std::printf(
      "[ dri      ] 10 g step: DRI %.4f at 2 s (peak %.2f, overshoot of zeta 0.224); 1 g for 1 s: %.4f\n",
      d10.back(), peak, d1[1000]);
  EXPECT_NEAR(d10.back(), 10.0, 1e-3);
  EXPECT_NEAR(d1[1000], 1.0, 1e-3);
  // Underdamped: the step overshoots by exp(-pi zeta / sqrt(1 - zeta^2)) = 48 %.
  EXPECT_NEAR(peak, 10.0 * (1 + std::exp(-M_PI * 0.224 / std::sqrt(1 - 0.224 * 0.224))), 0.1);
}

}  // namespace
}  // namespace ejectid::model
