// The concealed effects change the true run visibly at their defaults, in the
// direction their physics says, and `none` changes nothing. The numbers
// printed here are the ones in docs/concealed-effects.md.

#include "synthetic/truth_effects.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/input_error.h"
#include "model/simulator.h"

namespace ejectid::synthetic {
namespace {

constexpr double kDuration = 1.5, kDt = 1e-3;
// The digitiser's noise: 1 cm in x and z, 0.3 deg in theta; "visible" is 5x.
constexpr double kNoisePos = 0.01, kNoiseTheta = 0.3;

struct Track {
  std::vector<double> t, x, z, theta;  // theta in deg
};

Track ToTrack(const model::DenseRun& run) {
  Track k;
  for (const auto& s : run.sim.samples) {
    k.t.push_back(s.t_s);
    k.x.push_back(s.p_WC.x());
    k.z.push_back(s.p_WC.z());
    k.theta.push_back(s.theta_rad * 180.0 / M_PI);
  }
  return k;
}

double Interp(const Track& k, const std::vector<double>& v, double t) {
  if (t <= k.t.front()) return v.front();
  if (t >= k.t.back()) return v.back();
  const double u = (t - k.t.front()) / kDt;
  const std::size_t i = std::min(static_cast<std::size_t>(u), k.t.size() - 2);
  const double w = u - i;
  return v[i] * (1 - w) + v[i + 1] * w;
}

struct Change {
  double dx = 0, dz = 0, dtheta = 0;  // largest |difference|
  double t_dx = 0, t_dz = 0, t_dtheta = 0;
  double Visibility() const { return std::max({dx / kNoisePos, dz / kNoisePos, dtheta / kNoiseTheta}); }
};

void Update(double d, double t, double* best, double* t_best) {
  if (std::abs(d) > *best) {
    *best = std::abs(d);
    *t_best = t;
  }
}

class TruthEffectsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    seat_ = model::BuiltinSeatDefinition("k36dm");
    flight_ = model::LevelFlight(seat_.aircraft, 0, 2.6, 0);
    nominal_truth_ = NominalTruth(seat_, flight_, 0.0, 500.0);
    nominal_ = ToTrack(RunTruth(nominal_truth_, kDuration, kDt));
  }
  // The film's view of the difference: a frame at true time t is read at the
  // declared time; the fitted nominal model is evaluated there.
  Change Compare(const Truth& truth) const {
    const Track k = ToTrack(RunTruth(truth, kDuration, kDt));
    EXPECT_EQ(k.t.size(), nominal_.t.size());
    Change c;
    for (std::size_t i = 0; i < k.t.size(); ++i) {
      const double t = k.t[i], td = DeclaredTime(truth, t);
      if (td < 0 || td > kDuration) continue;
      Update(k.x[i] - Interp(nominal_, nominal_.x, td), t, &c.dx, &c.t_dx);
      Update(k.z[i] - Interp(nominal_, nominal_.z, td), t, &c.dz, &c.t_dz);
      Update(k.theta[i] - Interp(nominal_, nominal_.theta, td), t, &c.dtheta, &c.t_dtheta);
    }
    return c;
  }
  // Pitch rate (deg/s, nose up +) of the true run at t, central difference.
  static double PitchRate(const Track& k, double t) {
    return (Interp(k, k.theta, t + 0.002) - Interp(k, k.theta, t - 0.002)) / 0.004;
  }

  model::SeatDefinition seat_;
  model::Flight flight_;
  Truth nominal_truth_;
  Track nominal_;
};

TEST_F(TruthEffectsTest, EveryEffectAtItsDefaultIsVisibleOnFilm) {
  fmt::print("{:<20} {:>10} {:<7} {:>9} {:>6} {:>9} {:>6} {:>11} {:>6} {:>6}  {}\n", "effect", "default",
             "unit", "max|dx| m", "at s", "max|dz| m", "at s", "max|dth| deg", "at s", "x noise",
             "library id");
  for (const TruthEffect& e : TruthEffects()) {
    Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
    ApplyTruthEffect(e, e.default_value, &t);
    const Change c = Compare(t);
    fmt::print("{:<20} {:>10.4g} {:<7} {:>9.3f} {:>6.3f} {:>9.3f} {:>6.3f} {:>11.2f} {:>6.3f} {:>6.0f}  {}\n",
               e.id, e.default_value, e.unit, c.dx, c.t_dx, c.dz, c.t_dz, c.dtheta, c.t_dtheta,
               c.Visibility(), e.expected_library_id);
    if (e.id == "none") {
      EXPECT_TRUE(t.extra.empty());
      EXPECT_EQ(t.p, nominal_truth_.p);
      const Track k = ToTrack(RunTruth(t, kDuration, kDt));
      EXPECT_EQ(k.x, nominal_.x);
      EXPECT_EQ(k.z, nominal_.z);
      EXPECT_EQ(k.theta, nominal_.theta);
    } else {
      EXPECT_GT(c.Visibility(), 5.0) << e.id;
    }
  }
}

TEST_F(TruthEffectsTest, HeadrestChargeAtItsDefaultStopsTheRotation) {
  const double t_hr = nominal_truth_.p[model::kHeadrestTime];
  const double rate_before = PitchRate(nominal_, t_hr - 0.005);
  // The size that stops it: J = I_y' * omega / (x_G' - x_A), with I_y' and
  // x_G' of the body after the headrest has left.
  model::Mode mode;
  mode.stage1 = false;
  mode.stage2_done = true;
  mode.headrest_gone = true;
  const auto mp = model::MassAt<double>(nominal_truth_.p, mode, t_hr);
  const double omega = -rate_before * M_PI / 180.0;  // nose down +
  const double arm = mp.c_S.x() - 0.0;
  const double j_stop = mp.J_S(1, 1) * omega / arm;
  fmt::print(
      "0-0: pitch rate at t_hr {:.1f} deg/s; after the headrest leaves I_y' {:.2f} kg m^2, "
      "x_G' {:.4f} m, z_G' {:.4f} m: J to stop = {:.0f} N s\n",
      rate_before, mp.J_S(1, 1), mp.c_S.x(), mp.c_S.z(), j_stop);
  Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
  ApplyTruthEffectSpec("headrest_charge", &t);
  const Track k = ToTrack(RunTruth(t, kDuration, kDt));
  const double rate_after = PitchRate(k, t_hr + 0.03);
  const double rate_after_nominal = PitchRate(nominal_, t_hr + 0.03);
  fmt::print(
      "pitch rate 30 ms after t_hr: {:.1f} deg/s with the charge, {:.1f} without; "
      "z at 1.5 s {:.3f} vs {:.3f} m\n",
      rate_after, rate_after_nominal, k.z.back(), nominal_.z.back());
  EXPECT_LT(rate_before, -150.0);  // nose-down rotation at 0-0
  EXPECT_LT(std::abs(rate_after), 0.15 * std::abs(rate_before));
  EXPECT_NEAR(FindTruthEffect("headrest_charge")->default_value, j_stop, 0.1 * j_stop);
}

TEST_F(TruthEffectsTest, SeatRollRollsTheSeat) {
  Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
  ApplyTruthEffectSpec("seat_roll", &t);
  const model::DenseRun run = RunTruth(t, kDuration, kDt);
  const model::DenseRun nominal = RunTruth(nominal_truth_, kDuration, kDt);
  const double t_exit = TrueEventTime(t, model::kEventRailExit, 1.0);
  // Roll rate about x_es (right wing down +) from successive attitudes.
  auto roll_rate = [&](const model::DenseRun& r, double at) {
    const std::size_t i = static_cast<std::size_t>(std::round(at / kDt));
    const Eigen::Matrix3d d = r.sim.samples[i].R_WS.transpose() * r.sim.samples[i + 1].R_WS;
    return (d(2, 1) - d(1, 2)) / 2 / kDt * 180 / M_PI;
  };
  const double p_after = roll_rate(run, t_exit + 0.03);
  fmt::print("seat_roll: rail exit {:.4f} s; roll rate 30 ms later {:.1f} deg/s (nominal {:.1f})\n", t_exit,
             p_after, roll_rate(nominal, t_exit + 0.03));
  EXPECT_LT(p_after, -30.0);  // left wing down
  EXPECT_NEAR(roll_rate(nominal, t_exit + 0.03), 0.0, 1e-6);
}

TEST_F(TruthEffectsTest, RailFrictionEndsAtTheTrueRailExit) {
  Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
  ApplyTruthEffectSpec("rail_friction=1500", &t);
  ASSERT_EQ(t.extra.size(), 1u);
  const double exit = TrueEventTime(t, model::kEventRailExit, 1.0);
  EXPECT_NEAR(t.extra[0].t_start_s + t.extra[0].duration_s, exit, 1e-6);
  EXPECT_GT(exit, TrueEventTime(nominal_truth_, model::kEventRailExit, 1.0));
  EXPECT_EQ(t.p, nominal_truth_.p);  // not the library's fraction of thrust
}

TEST_F(TruthEffectsTest, HeavyPilotMovesTheCentreOfMassAndKeepsTheChutesOnTheSeat) {
  Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
  ApplyTruthEffectSpec("heavy_pilot=20", &t);
  const auto& p0 = nominal_truth_.p;
  EXPECT_EQ(t.p[model::kPilotMass], p0[model::kPilotMass] + 20);
  EXPECT_GT(t.p[model::kCmX], p0[model::kCmX]);
  EXPECT_GT(t.p[model::kCmZ], p0[model::kCmZ]);
  EXPECT_GT(t.p[model::kIy], p0[model::kIy]);
  EXPECT_EQ(t.p[model::kEffMass], 0.0);
  // Attachment in seat axes from C unchanged.
  EXPECT_NEAR(t.p[model::kCmX] + t.p[model::kChuteX], p0[model::kCmX] + p0[model::kChuteX], 1e-12);
  EXPECT_NEAR(t.p[model::kCmZ] - t.p[model::kChuteZ], p0[model::kCmZ] - p0[model::kChuteZ], 1e-12);
  Truth zero = NominalTruth(seat_, flight_, 0.0, 500.0);
  ApplyTruthEffectSpec("heavy_pilot=0", &zero);
  for (int i = 0; i < model::kNumParams; ++i) EXPECT_NEAR(zero.p[i], p0[i], 1e-12);
}

TEST_F(TruthEffectsTest, NoEffectUsesTheLibrarysOwnTerm) {
  for (const TruthEffect& e : TruthEffects()) {
    Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
    ApplyTruthEffect(e, e.default_value, &t);
    for (int i = model::kEffHeadrestImpulse; i < model::kNumParams; ++i)
      EXPECT_EQ(t.p[i], 0.0) << e.id << " sets " << model::ParamInfos()[i].name;
  }
}

// The suites count a fallback right for the canopy strike only where it
// puts the load: within 0.1 s of the blow's middle (0.3225 s).
TEST_F(TruthEffectsTest, AFallbackIsLabelledByWhereItPutsTheLoad) {
  EXPECT_EQ(FallbackLabel({"canopy_strike"}, 0.32), "fallback");
  EXPECT_EQ(FallbackLabel({"canopy_strike"}, 0.41), "fallback");
  EXPECT_EQ(FallbackLabel({"canopy_strike"}, 0.96), "fallback at 0.96 s");
  EXPECT_EQ(FallbackLabel({"canopy_strike"}, 0.2), "fallback at 0.20 s");
  // An effect with no time of its own: any fallback is just a fallback.
  EXPECT_EQ(FallbackLabel({"late_chutes"}, 1.10), "fallback");
  EXPECT_EQ(FallbackLabel({"headrest_charge", "canopy_strike"}, 0.96), "fallback at 0.96 s");
}

TEST_F(TruthEffectsTest, BadSpecsAreInputErrorsNamingTheOption) {
  Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
  try {
    ApplyTruthEffectSpec("gremlins=3", &t);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), "--effect");
    EXPECT_NE(std::string(e.what()).find("headrest_charge"), std::string::npos);
  }
  EXPECT_THROW(ApplyTruthEffectSpec("headwind=fast", &t), InputError);
  EXPECT_THROW(ApplyTruthEffectSpec("headwind=", &t), InputError);
  EXPECT_THROW(ApplyTruthEffectSpec("headwind=3x", &t), InputError);
  EXPECT_THROW(ApplyTruthEffectSpec("headwind=300", &t), InputError);
  EXPECT_THROW(ApplyTruthEffectSpec("frame_rate=nan", &t), InputError);
  EXPECT_TRUE(t.applied.empty());
  ApplyTruthEffectSpec("headwind=-2.5", &t);
  EXPECT_EQ(t.p[model::kWind], -2.5);
  EXPECT_EQ(t.declared_wind_mps, 0.0);
}

TEST_F(TruthEffectsTest, TimeBase) {
  Truth t = NominalTruth(seat_, flight_, 0.0, 500.0);
  ApplyTruthEffectSpec("frame_rate=497", &t);
  ApplyTruthEffectSpec("ignition_offset=1.5", &t);
  EXPECT_DOUBLE_EQ(DeclaredTime(t, 1.0), (497.0 - 1.5) / 500.0);
  EXPECT_DOUBLE_EQ(DeclaredTime(nominal_truth_, 0.7), 0.7);
}

}  // namespace
}  // namespace ejectid::synthetic
