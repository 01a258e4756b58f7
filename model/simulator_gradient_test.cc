// Gradient checks: ceres::Jet derivatives of the simulator (and of its
// pieces: UniformTable, MassAt, SeatDerivative) against central differences
// of the double code, for every model parameter. One Jet size in this
// binary (Jet<double, 8>: parameters in chunks of 8) to keep the build short.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "ceres/jet.h"
#include "model/simulator_impl.h"

namespace ejectid::model {

using J = ceres::Jet<double, 8>;
template SimResult<J> Simulate<J>(const SeatDefinition&, const ParamVector<J>&, const Flight&,
                                  const std::vector<ExtraLoad<J>>&, const std::vector<J>&, const SimOptions&);

namespace {

constexpr int kChunk = 8;
constexpr double kRelTol = 1e-5;  // of the column's largest |derivative|
// The runs' RK4 step. A perturbation that moves an event across a step
// boundary re-cuts the step grid (a step of a few microseconds appears or
// goes), a jump of the order of the local truncation error that a central
// difference sees and the Jet, exact for the grid it took, does not: at the
// default 2 ms step it reaches 1e-4 of an extra load's duration derivative.
// At 0.5 ms it is far smaller, below kRelTol.
constexpr double kStep_s = 5e-4;

const SeatDefinition& Def() {
  static const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  return def;
}

// Difference step from the parameter's magnitude, or from its range when it
// sits at 0 (the eff_* and offsets).
double StepFor(int i, double value) {
  const ParamInfo& info = ParamInfos()[i];
  return 1e-4 * std::max(std::abs(value), 0.01 * (info.upper - info.lower));
}

// ~n times over [t0, t1] that stay >= 4 ms away from every event of the
// nominal run (an output is not differentiable in a parameter that moves an
// event across a sample).
std::vector<double> SampleTimes(const SimResult<double>& nominal, double t0, double t1, int n) {
  std::vector<double> times;
  for (int k = 0; k < n; ++k) {
    double t = t0 + (t1 - t0) * k / (n - 1);
    for (int tries = 0; tries < 10; ++tries) {
      bool clear = true;
      for (const auto& e : nominal.events)
        if (std::abs(e.t_s - t) < 4e-3) clear = false;
      if (clear) break;
      t += 5e-3;
    }
    times.push_back(t);
  }
  return times;
}

// One gradient comparison: rows are outputs grouped in channels (a column
// of a channel is scaled by its own largest |derivative|); `noise` is each
// row's round-off bound of the central difference, k eps |y| / (2 h), which
// a zero derivative (x, z, theta against I_x in planar flight) shows.
struct Column {
  std::string name;
  std::vector<double> jet, fd, noise;
  std::vector<int> channel;  // per row
  void Add(double j, double yp, double ym, double h, double k, int ch) {
    jet.push_back(j);
    fd.push_back((yp - ym) / (2 * h));
    noise.push_back(k * 2.2e-16 * std::max({std::abs(yp), std::abs(ym), 1e-3}) / (2 * h));
    channel.push_back(ch);
  }
  // Richardson's (4 D(h/2) - D(h)) / 3 of the central differences D at h
  // (yp, ym) and h/2 (yp2, ym2): their h^2 truncation cancels; round-off
  // (4 * 2 + 1) / 3 times D(h)'s.
  void AddExtrapolated(double j, double yp, double ym, double yp2, double ym2, double h, double k, int ch) {
    jet.push_back(j);
    fd.push_back((4 * (yp2 - ym2) / h - (yp - ym) / (2 * h)) / 3);
    noise.push_back(3 * k * 2.2e-16 * std::max({std::abs(yp), std::abs(ym), 1e-3}) / (2 * h));
    channel.push_back(ch);
  }
};

// Worst (|jet - fd| - noise) / max |derivative| of the channel, over the
// channels; 0 when every difference is within round-off.
double WorstRelativeError(const Column& c, double floor) {
  int nch = 0;
  for (int ch : c.channel) nch = std::max(nch, ch + 1);
  double worst = 0;
  for (int ch = 0; ch < nch; ++ch) {
    double scale = 0, err = 0;
    for (std::size_t k = 0; k < c.jet.size(); ++k) {
      if (c.channel[k] != ch) continue;
      scale = std::max(scale, std::max(std::abs(c.fd[k]), std::abs(c.jet[k])));
      err = std::max(err, std::abs(c.jet[k] - c.fd[k]) - c.noise[k]);
    }
    worst = std::max(worst, err / (scale + floor));
  }
  return worst;
}

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// Sampled outputs x_C, z_C, theta and y_C, in channel order per sample (y
// is what sees the out-of-plane parameters: in planar flight x, z, theta
// do not depend on I_x, I_z, I_xz, h_p_y or a roll impulse to first order).
constexpr int kChannels = 4;
template <typename T>
std::vector<T> Outputs(const SimResult<T>& r) {
  std::vector<T> y;
  for (const auto& s : r.samples) {
    y.push_back(s.p_WC(0));
    y.push_back(s.p_WC(2));
    y.push_back(s.theta_rad);
    y.push_back(s.p_WC(1));
  }
  return y;
}

struct Case {
  std::string name;
  Flight flight;
  double wind;
  double t0, t1;
  double t_end;
  double roll_impulse = 0;                       // eff_roll_impulse_Nms of the case
  std::vector<std::pair<int, double>> set = {};  // other parameters away from nominal
  double step_s = kStep_s;
  bool extrapolate = false;  // compare with Richardson's extrapolation of the differences
};

// Known model defects the checks below show (README, Model): printed with
// the failure so that a red test says what is wrong.
std::string KnownIssue(int i) {
  switch (i) {
    case kChuteDelay:
    case kEffChuteDelay:
      return " (known: with a total delay <= 0 the inflation starts at release and the "
             "delay's derivative is dropped, simulator_impl.h 'if (ValuePart(start) <= "
             "ValuePart(t)) mode.chutes = true'; fix: start the air path at (t - start) |v_G|)";
    case kTIIDuration:
      return " (known: the T_II knots are not time events; at the nominal values they fall "
             "exactly on step boundaries, where the discrete map has an O(h) kink in t_II)";
    default:
      return "";
  }
}

// Checks d(outputs)/d(p_i) for every i in `params`; returns the worst error.
double CheckSimulatorGradient(const Case& c, const std::vector<int>& params, bool expect) {
  ParamVector<double> p0 = NominalParams(Def(), c.wind);
  p0[kEffRollImpulse] = c.roll_impulse;
  for (const auto& [i, v] : c.set) p0[i] = v;
  SimOptions opt;
  opt.step_s = c.step_s;
  opt.t_end_s = c.t_end;
  const SimResult<double> nominal = Simulate<double>(Def(), p0, c.flight, {}, {}, opt);
  EXPECT_EQ(nominal.status, SimStatus::kOk) << nominal.message;
  const std::vector<double> times = SampleTimes(nominal, c.t0, c.t1, 20);
  std::vector<J> jtimes;
  for (double t : times) jtimes.push_back(J(t));
  auto run = [&](const ParamVector<double>& p) {
    return Outputs(Simulate<double>(Def(), p, c.flight, {}, times, opt));
  };
  const std::size_t rows = kChannels * times.size();
  EXPECT_EQ(run(p0).size(), rows);
  double worst_all = 0;
  for (std::size_t start = 0; start < params.size(); start += kChunk) {
    ParamVector<J> pj = CastParams<J>(p0);
    const std::size_t end = std::min(params.size(), start + kChunk);
    for (std::size_t j = start; j < end; ++j) pj[params[j]].v[j - start] = 1.0;
    const SimResult<J> rj = Simulate<J>(Def(), pj, c.flight, {}, jtimes, opt);
    EXPECT_EQ(rj.status, SimStatus::kOk) << rj.message;
    const std::vector<J> yj = Outputs(rj);
    EXPECT_EQ(yj.size(), rows);
    if (yj.size() != rows) continue;
    for (std::size_t j = start; j < end; ++j) {
      const int i = params[j];
      const double h = StepFor(i, p0[i]);
      ParamVector<double> pp = p0, pm = p0;
      pp[i] += h;
      pm[i] -= h;
      const std::vector<double> yp = run(pp), ym = run(pm);
      Column col, plain;
      col.name = std::string(ParamInfos()[i].name);
      bool complete = yp.size() == rows && ym.size() == rows;
      std::vector<double> yp2, ym2;
      if (c.extrapolate) {
        ParamVector<double> pp2 = p0, pm2 = p0;
        pp2[i] += h / 2;
        pm2[i] -= h / 2;
        yp2 = run(pp2);
        ym2 = run(pm2);
        complete = complete && yp2.size() == rows && ym2.size() == rows;
      }
      EXPECT_TRUE(complete) << col.name << ": a perturbed run ended early";
      if (!complete) continue;
      // Round-off of an integrated output: ~100 eps |y| (measured: 1e-15 m
      // on 10 m after 3000 steps).
      for (std::size_t k = 0; k < rows; ++k) {
        const int ch = static_cast<int>(k % kChannels);
        plain.Add(yj[k].v[j - start], yp[k], ym[k], h, 100, ch);
        if (c.extrapolate) col.AddExtrapolated(yj[k].v[j - start], yp[k], ym[k], yp2[k], ym2[k], h, 100, ch);
      }
      const Column& used = c.extrapolate ? col : plain;
      const double err = WorstRelativeError(used, 1e-12);
      worst_all = std::max(worst_all, err);
      const double size = MaxAbs(used.fd);
      char alone[48] = "";
      if (c.extrapolate)
        std::snprintf(alone, sizeof alone, " (central alone %.2e)", WorstRelativeError(plain, 1e-12));
      std::printf("[ gradient ] %-8s %-26s step %-9.3g max|d| %-10.3g worst rel. error %.2e%s%s\n",
                  c.name.c_str(), col.name.c_str(), h, size, err, alone,
                  size == 0 ? "  (no effect in this window: checked as 0 = 0)" : "");
      if (expect) {
        EXPECT_LE(err, kRelTol) << c.name << ": d/d " << col.name << KnownIssue(i);
      }
    }
  }
  return worst_all;
}

// Every parameter but the catapult's rise time, whose nominal 0 (a step) is
// its bound, where a rise of any length drops the first RK stage's push: it
// has no derivative there; EveryParameterWithTheCatapultsForms checks it.
std::vector<int> AllParams() {
  std::vector<int> v;
  for (int i = 0; i < kNumParams; ++i)
    if (i != kCatapultRise) v.push_back(i);
  return v;
}

// Every parameter, over 0-1.5 s, in the 0-0 case (3 m/s headwind) and in
// level flight at 100 m/s, where the air loads dominate.
TEST(SimulatorGradient, EveryParameterZeroZero) {
  const double worst =
      CheckSimulatorGradient({"0-0", Flight{}, 3.0, 0.02, 1.48, 1.5, 0.0}, AllParams(), true);
  std::printf("[ gradient ] 0-0: worst relative error over all parameters %.2e\n", worst);
}

TEST(SimulatorGradient, EveryParameterLevelFlight100) {
  const Flight f = LevelFlight(Def().aircraft, 100, 0, 0);
  const double worst = CheckSimulatorGradient({"100mps", f, 3.0, 0.02, 1.48, 1.5, 0.0}, AllParams(), true);
  std::printf("[ gradient ] 100 m/s: worst relative error over all parameters %.2e\n", worst);
}

// Out of the plane: banked 30 deg with a roll impulse at rail exit, so that
// the lateral parameters (I_x, I_z, I_xz, h_p_y, C_y/C_l/C_n via beta) act.
TEST(SimulatorGradient, EveryParameterThreeD) {
  const Flight f = LevelFlight(Def().aircraft, 100, 0, 30);
  const double worst = CheckSimulatorGradient({"3-D", f, 3.0, 0.02, 1.48, 1.5, 30.0}, AllParams(), true);
  std::printf("[ gradient ] 3-D: worst relative error over all parameters %.2e\n", worst);
}

// The effect parameters the diagnosis refits, at sizes it finds, switched
// on at 0-0 with a 10 N m s roll.
Case EffectsOn(const char* name) {
  return {name,
          Flight{},
          3.0,
          0.02,
          1.48,
          1.5,
          10.0,
          {{kEffChuteDelay, 0.05},
           {kEffChuteDrag, -0.3},
           {kEffChuteSpread, 8.0},
           {kEffThrust2Offset, 0.02},
           {kEffMass, 15.0},
           {kEffCmX, 0.02},
           {kEffHeadrestImpulse, 60.0},
           {kEffRailFriction, 0.1},
           {kEffRollYaw, 8.0},
           {kEffSideCl, 0.003},
           {kEffSideCn, -0.003}}};
}

// Away from today's model: the effect parameters the diagnosis refits, at
// sizes it finds (a later parachute inflation is then a time event of its
// own, a T_II line of action off the centre of mass, a heavier pilot...).
TEST(SimulatorGradient, EveryParameterWithEffectsSwitchedOn) {
  const double worst = CheckSimulatorGradient(EffectsOn("effects"), AllParams(), true);
  std::printf("[ gradient ] effects on: worst relative error over all parameters %.2e\n", worst);
}

// At the fit's own step (kDefaultStep_s, 2 ms), over windows that cross the
// rail exit, the parachutes' release, both burn ends and the headrest
// jettison: the Jet against differences of the same discrete map. The grid
// restarts at every event, so an event moved by a parameter moves the grid
// after it and the map stays smooth; the central differences' own h^2
// truncation is then what remains (t_hr_s with the headrest impulse on:
// 4.8e-5, 1.2e-5, 3.0e-6, 7.5e-7 of its largest derivative at steps 2, 1,
// 0.5, 0.25 x 1e-4 s), so they are extrapolated (Richardson) to h -> 0.
TEST(SimulatorGradient, EveryParameterAtTheFitsStepZeroZero) {
  Case c{"0-0 2ms", Flight{}, 3.0, 0.02, 1.48, 1.5, 0.0};
  c.step_s = kDefaultStep_s;
  c.extrapolate = true;
  const double worst = CheckSimulatorGradient(c, AllParams(), true);
  std::printf("[ gradient ] 0-0 at 2 ms: worst relative error over all parameters %.2e\n", worst);
}

TEST(SimulatorGradient, EveryParameterAtTheFitsStepLevelFlight100) {
  Case c{"100 2ms", LevelFlight(Def().aircraft, 100, 0, 0), 3.0, 0.02, 1.48, 1.5, 0.0};
  c.step_s = kDefaultStep_s;
  c.extrapolate = true;
  const double worst = CheckSimulatorGradient(c, AllParams(), true);
  std::printf("[ gradient ] 100 m/s at 2 ms: worst relative error over all parameters %.2e\n", worst);
}

TEST(SimulatorGradient, EveryParameterAtTheFitsStepWithEffectsSwitchedOn) {
  Case c = EffectsOn("eff 2ms");
  c.step_s = kDefaultStep_s;
  c.extrapolate = true;
  const double worst = CheckSimulatorGradient(c, AllParams(), true);
  std::printf("[ gradient ] effects on at 2 ms: worst relative error over all parameters %.2e\n", worst);
}

// The parachutes' fill curve away from the smoothstep, in both directions
// (towards linear with a spread onset at 0-0, towards square at 100 m/s,
// where the inflation is done within ~0.2 s and crosses u = 1).
TEST(SimulatorGradient, EveryParameterWithChuteShape) {
  const double worst = CheckSimulatorGradient(
      {"shape -0.8", Flight{}, 3.0, 0.02, 1.48, 1.5, 0.0, {{kChuteShape, -0.8}, {kEffChuteSpread, 8.0}}},
      AllParams(), true);
  const Flight f = LevelFlight(Def().aircraft, 100, 0, 0);
  const double worst100 = CheckSimulatorGradient(
      {"shape 0.6", f, 3.0, 0.02, 1.48, 1.5, 0.0, {{kChuteShape, 0.6}, {kChuteFill, 12.0}}}, AllParams(),
      true);
  std::printf("[ gradient ] chute shape: worst relative error over all parameters %.2e, %.2e\n", worst,
              worst100);
}

// The catapult's open forms: a rise between first-order and S-shaped and a
// share of T_I after rail exit (pushing from rail exit at ~0.13 s to t_I),
// at 0-0 (rolled
// 10 N m s at rail exit, so that the out-of-plane parameters act to first
// order) and at 100 m/s, with the rise's own derivative included.
TEST(SimulatorGradient, EveryParameterWithTheCatapultsForms) {
  std::vector<int> params = AllParams();
  params.push_back(kCatapultRise);
  const double worst = CheckSimulatorGradient(
      {"catapult", Flight{}, 3.0, 0.02, 1.48, 1.5, 10.0,
       {{kCatapultRise, 0.006}, {kCatapultExitPush, 0.6}, {kCatapultRiseShape, 0.4}}},
      params, true);
  const Flight f = LevelFlight(Def().aircraft, 100, 0, 0);
  const double worst100 = CheckSimulatorGradient(
      {"cat 100", f, 3.0, 0.02, 1.48, 1.5, 0.0,
       {{kCatapultRise, 0.012}, {kCatapultExitPush, 0.2}, {kCatapultRiseShape, 0.7}}},
      params, true);
  // A rise shorter than the step, resolved by steps of tau / 2 from the
  // stops' release.
  const double worst_short = CheckSimulatorGradient(
      {"short", Flight{}, 3.0, 0.02, 1.48, 1.5, 10.0, {{kCatapultRise, 0.0003}, {kCatapultRiseShape, 0.5}}},
      params, true);
  std::printf("[ gradient ] catapult forms: worst relative error over all parameters %.2e, %.2e, %.2e\n", worst,
              worst100, worst_short);
}

// T_II's knots moved in time (each its own way, knot 1 to 0.015 of the
// burn) and its profile bowed 0.6 of the way to their spline, at 0-0 and at
// 100 m/s: the knots' events move with them.
TEST(SimulatorGradient, EveryParameterWithTheRocketsKnotsMoved) {
  const std::vector<std::pair<int, double>> moved = {{kTIIKnot1Shift, -0.035}, {kTIIKnot2Shift, 0.03},
                                                     {kTIIKnot3Shift, -0.02},  {kTIIKnot4Shift, 0.04},
                                                     {kTIISmooth, 0.6}};
  const double worst =
      CheckSimulatorGradient({"knots", Flight{}, 3.0, 0.02, 1.48, 1.5, 10.0, moved}, AllParams(), true);
  const double worst100 = CheckSimulatorGradient(
      {"knots 100", LevelFlight(Def().aircraft, 100, 0, 0), 3.0, 0.02, 1.48, 1.5, 0.0, moved}, AllParams(), true);
  std::printf("[ gradient ] rocket knots moved, profile bowed: worst relative error over all parameters %.2e, %.2e\n", worst,
              worst100);
}

// The phase IV parameters and t_sep do nothing before 1.5 s (separation at
// 1.6 s), so the 0-1.5 s checks above only see 0 = 0 for them: check them
// again over 1.7-4 s, in the descent.
TEST(SimulatorGradient, DescentParameters) {
  const Flight f = LevelFlight(Def().aircraft, 100, 0, 0);
  CheckSimulatorGradient(
      {"descent", f, 3.0, 1.7, 4.0, 4.0, 0.0},
      {kSeparationTime, kMainCdS, kPilotCdS, kMainFill, kPilotMass, kContainerMass, kEffMass, kWind}, true);
}

// ExtraLoad: force and moment amplitudes (and the pulse's timing) of a
// pulse on the seat in free flight.
TEST(SimulatorGradient, ExtraLoadAmplitudes) {
  const ParamVector<double> p = NominalParams(Def(), 3.0);
  const Flight flight = LevelFlight(Def().aircraft, 100, 0, 0);
  const double v0[8] = {50, 20, -30, 5, -10, 3, 0.45, 0.05};
  const char* names[8] = {"force_x",  "force_y",  "force_z",   "moment_x",
                          "moment_y", "moment_z", "t_start_s", "duration_s"};
  auto make = [&](const double* v) {
    ExtraLoad<double> e;
    e.point_C = Vec3<double>(0.1, 0.0, 0.6);
    e.force = Vec3<double>(v[0], v[1], v[2]);
    e.moment = Vec3<double>(v[3], v[4], v[5]);
    e.t_start_s = v[6];
    e.duration_s = v[7];
    return e;
  };
  SimOptions opt;
  opt.step_s = kStep_s;
  opt.t_end_s = 1.5;
  const SimResult<double> nominal = Simulate<double>(Def(), p, flight, {make(v0)}, {}, opt);
  const std::vector<double> times = SampleTimes(nominal, 0.02, 1.48, 20);
  std::vector<J> jt(times.begin(), times.end());
  ExtraLoad<J> ej;
  ej.point_C = Vec3<J>(J(0.1), J(0), J(0.6));
  ej.force = Vec3<J>(J(v0[0], 0), J(v0[1], 1), J(v0[2], 2));
  ej.moment = Vec3<J>(J(v0[3], 3), J(v0[4], 4), J(v0[5], 5));
  ej.t_start_s = J(v0[6], 6);
  ej.duration_s = J(v0[7], 7);
  const std::vector<J> yj = Outputs(Simulate<J>(Def(), CastParams<J>(p), flight, {ej}, jt, opt));
  for (int j = 0; j < 8; ++j) {
    const double h = j < 6 ? 1e-3 : 1e-6;
    double vp[8], vm[8];
    std::copy(v0, v0 + 8, vp);
    std::copy(v0, v0 + 8, vm);
    vp[j] += h;
    vm[j] -= h;
    const std::vector<double> yp = Outputs(Simulate<double>(Def(), p, flight, {make(vp)}, times, opt));
    const std::vector<double> ym = Outputs(Simulate<double>(Def(), p, flight, {make(vm)}, times, opt));
    ASSERT_EQ(yp.size(), yj.size());
    ASSERT_EQ(ym.size(), yj.size());
    Column col;
    for (std::size_t k = 0; k < yj.size(); ++k)
      col.Add(yj[k].v[j], yp[k], ym[k], h, 100, static_cast<int>(k % kChannels));
    const double err = WorstRelativeError(col, 1e-12);
    std::printf("[ gradient ] extra load %-10s max|d| %-10.3g worst rel. error %.2e\n", names[j],
                MaxAbs(col.fd), err);
    EXPECT_LE(err, kRelTol) << names[j];
  }
}

// UniformTable: d/dx of a periodic (C_A(alpha)) and a clamped (C_y(beta))
// table, off and on the knots.
TEST(SimulatorGradient, UniformTable) {
  struct T {
    const char* name;
    const UniformTable* table;
    double lo, hi;
  } tables[] = {{"C_A", &Def().aero.ca, -4.0, 4.0},
                {"C_m", &Def().aero.cm, -4.0, 4.0},
                {"C_y", &Def().aero.cy, -1.55, 1.55}};
  for (const auto& t : tables) {
    double worst = 0, scale = 0;
    std::vector<double> jet, fd;
    for (int k = 0; k <= 400; ++k) {
      const double x = t.lo + (t.hi - t.lo) * k / 400.0;
      const double h = 1e-6;
      jet.push_back((*t.table)(J(x, 0)).v[0]);
      fd.push_back(((*t.table)(x + h) - (*t.table)(x - h)) / (2 * h));
      scale = std::max(scale, std::abs(fd.back()));
    }
    for (std::size_t k = 0; k < jet.size(); ++k) worst = std::max(worst, std::abs(jet[k] - fd[k]));
    std::printf("[ gradient ] table %-4s max|d| %.3g worst rel. error %.2e\n", t.name, scale, worst / scale);
    EXPECT_LE(worst, 1e-6 * scale) << t.name;
  }
  // A Jet's value is the double table's value.
  EXPECT_DOUBLE_EQ(Def().aero.ca(J(0.3)).a, Def().aero.ca(0.3));
}

// MassAt and SeatDerivative in each phase's mode, against central
// differences, for every parameter.
struct PointCase {
  std::string name;
  Mode mode;
  double t;
  State<double> x;
};

std::vector<PointCase> PointCases() {
  std::vector<PointCase> cases;
  const ParamVector<double> p = NominalParams(Def(), 3.0);
  {
    PointCase c{"rails", Mode{}, 0.05, State<double>::Zero()};
    c.x(0) = 0.3;
    c.x(1) = 5.0;
    cases.push_back(c);
  }
  {
    PointCase c{"rotation", Mode{}, 0.3, State<double>::Zero()};
    c.mode.phase = Phase::kRotation;
    c.mode.stage1 = false;
    c.mode.stage2 = true;
    c.mode.chutes = true;
    c.x(0) = 0.97;
    c.x(1) = 12;
    c.x(2) = 0.1;
    c.x(3) = 1.5;
    c.x(13) = 5;
    cases.push_back(c);
  }
  {
    PointCase c{"free", Mode{}, 0.4, State<double>::Zero()};
    c.mode.phase = Phase::kFree;
    c.mode.stage1 = false;
    c.mode.stage2 = true;
    c.mode.chutes = true;
    c.mode.roll_pulse = true;
    c.x.segment<3>(0) << 40, 0.3, 8;
    c.x.segment<3>(3) << 80, 1.0, 20;
    Eigen::Vector4d q(0.95, 0.05, -0.2, 0.03);
    q.normalize();
    c.x.segment<4>(6) = q;
    c.x.segment<3>(10) << 0.3, 1.2, -0.4;
    c.x(13) = 10;
    cases.push_back(c);
  }
  {
    PointCase c = cases.back();
    c.name = "free, headrest pulse";
    c.mode.stage2 = false;
    c.mode.stage2_done = true;
    c.mode.roll_pulse = false;
    c.mode.headrest_gone = true;
    c.mode.hr_pulse = true;
    c.t = p[kHeadrestTime] + 0.007;
    c.x(13) = 40;
    cases.push_back(c);
  }
  return cases;
}

// Outputs: the 14 derivatives, then mass, c_S (3) and J_S (9).
template <typename T>
std::vector<T> PointOutputs(const ParamVector<T>& p, const Flight& flight, const PointCase& c) {
  const RunFrame<T> frame = internal::MakeFrame(p, flight);
  State<T> x;
  for (int k = 0; k < kStateSize; ++k) x(k) = T(c.x(k));
  const State<T> dx = SeatDerivative<T>(Def(), p, frame, flight, {}, c.mode, T(c.t), x);
  const MassProperties<T> mp = MassAt<T>(p, c.mode, T(c.t));
  std::vector<T> y(dx.data(), dx.data() + kStateSize);
  y.push_back(mp.mass);
  for (int k = 0; k < 3; ++k) y.push_back(mp.c_S(k));
  for (int k = 0; k < 9; ++k) y.push_back(mp.J_S(k));
  return y;
}

TEST(SimulatorGradient, MassAtAndSeatDerivative) {
  const ParamVector<double> p0 = NominalParams(Def(), 3.0);
  const Flight flight = LevelFlight(Def().aircraft, 100, 0, 0);
  for (const PointCase& c : PointCases()) {
    double worst = 0;
    std::string worst_name;
    for (int start = 0; start < kNumParams; start += kChunk) {
      ParamVector<J> pj = CastParams<J>(p0);
      const int end = std::min<int>(kNumParams, start + kChunk);
      for (int i = start; i < end; ++i) pj[i].v[i - start] = 1.0;
      const std::vector<J> yj = PointOutputs(pj, flight, c);
      for (int i = start; i < end; ++i) {
        const double h = StepFor(i, p0[i]);
        ParamVector<double> pp = p0, pm = p0;
        pp[i] += h;
        pm[i] -= h;
        const std::vector<double> yp = PointOutputs(pp, flight, c), ym = PointOutputs(pm, flight, c);
        Column col;  // each output its own scale; round-off of one evaluation
        for (std::size_t k = 0; k < yj.size(); ++k)
          col.Add(yj[k].v[i - start], yp[k], ym[k], h, 8, static_cast<int>(k));
        const double err = WorstRelativeError(col, 1e-12);
        if (err > worst) {
          worst = err;
          worst_name = std::string(ParamInfos()[i].name);
        }
        EXPECT_LE(err, 1e-6) << c.name << ": d/d " << ParamInfos()[i].name;
      }
    }
    std::printf("[ gradient ] SeatDerivative/MassAt, %-20s worst rel. error %.2e (%s)\n", c.name.c_str(),
                worst, worst_name.c_str());
  }
}

}  // namespace
}  // namespace ejectid::model
