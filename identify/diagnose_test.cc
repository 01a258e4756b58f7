// The diagnosis' refit starts for an effect (EffectStarts): the current value
// first, then each effect parameter alone moved by +-30 of its scales,
// clipped to its bounds, duplicates dropped. (That a refit from them escapes
// a start where the effect is stuck is tests/diagnosis/refit_starts_test.cc.)

#include "identify/diagnose.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "identify/effects.h"
#include "model/params.h"
#include "model/seat_definition.h"
#include "model/simulator.h"
#include "nlohmann/json.hpp"

namespace ejectid::identify {
namespace {

Values NominalValues() {
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  Values v;
  v.model = model::NominalParams(seat, 0.0);
  return v;
}

TEST(EffectStarts, CurrentValueFirstThenPlusMinusThirtyScalesClippedToTheBounds) {
  const Values v = NominalValues();
  const int g = GlobalFromName("eff_chute_delay_s", 0);
  ASSERT_GE(g, 0);
  const GlobalInfo info = InfoOf(g, 0);
  const auto starts = EffectStarts(v, {g}, 0);
  ASSERT_EQ(starts.size(), 3u);
  EXPECT_DOUBLE_EQ(starts[0][0], v[g]);
  // -30 scales is below the lower bound (-0.3 s): clipped to it.
  EXPECT_LT(v[g] - 30 * info.scale, info.lower);
  EXPECT_DOUBLE_EQ(starts[1][0], info.lower);
  EXPECT_NEAR(starts[2][0], v[g] + 30 * info.scale, 1e-12);
}

TEST(EffectStarts, EachParameterOfATwoParameterEffectMovesAlone) {
  const Values v = NominalValues();
  const int a = GlobalFromName("eff_hr_pitch_impulse_Nms", 0);
  const int b = GlobalFromName("eff_hr_force_impulse_Ns", 0);
  const auto starts = EffectStarts(v, {a, b}, 0);
  ASSERT_EQ(starts.size(), 5u);
  for (std::size_t i = 1; i < starts.size(); ++i) {
    const int moved = (starts[i][0] != v[a]) + (starts[i][1] != v[b]);
    EXPECT_EQ(moved, 1) << "start " << i;
  }
}

TEST(EffectStarts, AStartOnABoundIsNotRepeated) {
  Values v = NominalValues();
  const int g = GlobalFromName("eff_chute_delay_s", 0);
  const GlobalInfo info = InfoOf(g, 0);
  v[g] = info.upper;  // +30 scales clips back onto the current value
  const auto starts = EffectStarts(v, {g}, 0);
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_DOUBLE_EQ(starts[0][0], info.upper);
  EXPECT_NEAR(starts[1][0], info.upper - 30 * info.scale, 1e-12);
}

}  // namespace
}  // namespace ejectid::identify

namespace ejectid::identify {
namespace {

CandidateScore Refitted(const std::string& id, Decision decision, double lr, int round) {
  CandidateScore c;
  c.id = id;
  c.decision = decision;
  c.lr = lr;
  c.refit_round = round;
  return c;
}

// The verdict names a rejected candidate whose refit came within 80 % of the
// kept effect's likelihood ratio in the same round (a near tie) or beyond it
// (with why it was not kept), and only such a one.
TEST(Verdict, NamesANearTieOfTheKeptEffectsRound) {
  Diagnosis d;
  AddedEffect a;
  a.id = "chute_drag";
  a.lr = 100;
  a.round = 0;
  d.added.push_back(a);
  d.candidates = {Refitted("chute_drag", Decision::kAdded, 100, 0),
                  Refitted("chute_delay", Decision::kRejected, 108, 0),  // more, rejected on another test
                  Refitted("mass", Decision::kRejected, 79, 0),          // below 80 %
                  Refitted("time_offset", Decision::kRejected, 95, 1),   // another round
                  Refitted("cm_offset", Decision::kNotSignificant, 99, 0)};
  d.candidates[1].reason = "with it a mismatch remains";
  std::string s = VerdictNearTies(d);
  EXPECT_NE(s.find("chute_delay fits the film better than chute_drag (likelihood ratio 108 against "
                   "100) but is not kept: with it a mismatch remains."),
            std::string::npos)
      << s;
  EXPECT_EQ(s.find("barely"), std::string::npos) << s;
  d.candidates[1].lr = 85;
  s = VerdictNearTies(d);
  EXPECT_NE(s.find("The film barely tells chute_drag from chute_delay (likelihood ratio 85 against 100)."),
            std::string::npos)
      << s;
  EXPECT_EQ(s.find("mass"), std::string::npos) << s;
  EXPECT_EQ(s.find("time_offset"), std::string::npos) << s;
  EXPECT_EQ(s.find("cm_offset"), std::string::npos) << s;
  d.candidates[1].lr = 70;
  EXPECT_EQ(VerdictNearTies(d), "");
}

TEST(Verdict, AnAdequateVerdictNamesWhatTheFilmCouldNotTest) {
  Diagnosis d;
  EXPECT_EQ(VerdictNotTestable(d), "");
  CandidateScore c;
  c.id = "rail_friction";
  c.decision = Decision::kIndistinguishable;
  d.candidates.push_back(c);
  c.id = "undeclared_wind";
  c.decision = Decision::kNotSignificant;
  d.candidates.push_back(c);
  c.id = "thrust2_scale";
  c.decision = Decision::kIndistinguishable;
  d.candidates.push_back(c);
  const std::string s = VerdictNotTestable(d);
  EXPECT_NE(s.find("Not testable on this film"), std::string::npos) << s;
  EXPECT_NE(s.find("rail_friction, thrust2_scale."), std::string::npos) << s;
  EXPECT_EQ(s.find("undeclared_wind"), std::string::npos) << s;
}

TEST(Verdict, SizesAreInTheUnitsATestEngineerReads) {
  EXPECT_EQ(SizeWords("eff_T2_offset_m", "m", 0.0052), "5.2 mm");
  EXPECT_EQ(SizeWords("eff_chute_spread_m", "m", 32), "32 m");
  EXPECT_EQ(SizeWords("film_time_offset_s", "s", 0.027), "27 ms");
  EXPECT_EQ(SizeWords("eff_chute_delay_s", "s", 0.65), "0.65 s");
  EXPECT_EQ(SizeWords("film_time_scale", "-", 0.011), "1.1 %");
  EXPECT_EQ(SizeWords("eff_chute_drag", "-", 0.47), "47 %");
  EXPECT_EQ(SizeWords("eff_rail_friction", "-", 0.023), "0.023");
  EXPECT_EQ(SizeWords("eff_mass_kg", "kg", 23.2), "23 kg");
}

TEST(Verdict, TwoSidedQuantilesAreTheNormals) {
  EXPECT_NEAR(TwoSidedZ(1e-3), 3.2905, 1e-4);
  EXPECT_NEAR(TwoSidedZ(1e-6), 4.8916, 1e-4);
  EXPECT_NEAR(TwoSidedZ(0.2), 1.2816, 1e-4);  // one-sided 0.1: the 90 % power term
  EXPECT_EQ(TwoSidedZ(1.0), 0.0);
}

// An adequate verdict says what the film leaves room for: each candidate
// with a first-order size within its range, those without one, and none of
// those the free parameters take (said by VerdictNotTestable) or already free.
TEST(Verdict, AnAdequateVerdictGivesTheSmallestSizeEachEffectIsNamedAt) {
  Diagnosis d;
  EXPECT_EQ(VerdictSmallestNamed(d, 0, 0.9), "");
  CandidateScore c;
  c.decision = Decision::kNotSignificant;
  c.id = "mass";
  c.smallest_named = 23.2;
  d.candidates.push_back(c);
  c.id = "headrest_impulse";
  c.smallest_named = 3.6;
  d.candidates.push_back(c);
  c.id = "rail_friction";
  c.smallest_named = 3.7;  // beyond its range of -0.5 to 0.9
  d.candidates.push_back(c);
  c.id = "roll_impulse";
  c.smallest_named = 0;  // no first-order signature
  d.candidates.push_back(c);
  c.id = "thrust2_scale";
  c.decision = Decision::kIndistinguishable;
  d.candidates.push_back(c);
  const std::string s = VerdictSmallestNamed(d, 0, 0.9);
  EXPECT_NE(s.find("names 90 % of the time (smaller ones it leaves room for): headrest_impulse 3.6 N m s, "
                   "mass 23 kg."),
            std::string::npos)
      << s;
  EXPECT_NE(s.find("no size within their range of roll_impulse, rail_friction"), std::string::npos) << s;
  EXPECT_EQ(s.find("thrust2_scale"), std::string::npos) << s;
}

// The measure the confounded-candidate rule compares: length times the
// standardised mean square beyond 1; windows at the noise count nothing.
// The refits of a round go to the best score, then each time to the best
// score beside the candidates already planned: a near copy of a planned
// signature adds almost nothing, one of another shape keeps its own.
TEST(ScoreGiven, ACandidateScoresWhatItAddsToThoseBeforeIt) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  const int n = 400;
  Eigen::VectorXd a(n), b(n), e(n), wobble(n);
  for (int i = 0; i < n; ++i) a(i) = n01(rng), b(i) = n01(rng), e(i) = n01(rng), wobble(i) = n01(rng);
  const Eigen::VectorXd near_a = a + 0.05 * wobble;
  const Eigen::VectorXd res = 0.6 * a + 0.4 * b + e;
  const Eigen::MatrixXd none(n, 0);
  const double alone_a = ScoreGiven(a, res, none);
  EXPECT_NEAR(alone_a, std::pow(a.dot(res), 2) / a.squaredNorm(), 1e-9 * alone_a);
  // Beside a, its near copy scores a small part of its own score; b, of
  // another shape, keeps most of its own.
  const double near_alone = ScoreGiven(near_a, res, none), near_given = ScoreGiven(near_a, res, a);
  const double b_alone = ScoreGiven(b, res, none), b_given = ScoreGiven(b, res, a);
  EXPECT_GT(near_alone, 20);
  EXPECT_LT(near_given, 0.05 * near_alone);
  EXPECT_GT(b_given, 0.8 * b_alone);
  EXPECT_GT(b_given, near_given);
  // The score of two together is the first's plus the second's beside it.
  Eigen::MatrixXd ab(n, 2);
  ab << a, b;
  EXPECT_NEAR(ScoreGiven(ab, res, none), alone_a + b_given, 1e-9 * (alone_a + b_given));
  // A candidate whose signature the given ones span adds nothing.
  EXPECT_EQ(ScoreGiven(a, res, ab), 0.0);
}

TEST(MismatchSeverity, LengthTimesTheExcessMeanSquare) {
  EXPECT_EQ(MismatchSeverity({}), 0.0);
  std::vector<MismatchWindow> w(2);
  w[0] = {"x_m", 0.0, 0.5, 1, 3.0};  // 0.5 s x (9 - 1)
  w[1] = {"z_m", 1.0, 1.1, 3, 0.9};  // below the noise: nothing
  EXPECT_NEAR(MismatchSeverity(w), 4.0, 1e-12);
}

}  // namespace

TEST(EffectMeaning, SaysWhatTheFittedValuesMeanForTheSeat) {
  // t_model = time_scale * t_film + time_offset: a positive offset is an
  // ignition before the declared frame; a scale of 500/497 a camera at 497 fps.
  std::string s = EffectMeaning("time_offset", {0.003}, {1e-4}, 500);
  EXPECT_NE(s.find("3.00 +- 0.10 ms (1.50 frames at 500 fps) before"), std::string::npos) << s;
  s = EffectMeaning("time_offset", {-0.002}, {1e-4}, 500);
  EXPECT_NE(s.find("after"), std::string::npos) << s;
  s = EffectMeaning("time_scale", {500.0 / 497.0}, {1e-4}, 500);
  EXPECT_NE(s.find("497.00 +- 0.05 fps, not the 500 fps"), std::string::npos) << s;
  s = EffectMeaning("headrest_impulse", {-678, 120}, {8, 20}, 500);
  EXPECT_NE(s.find("nose-down angular impulse of 678 +- 8 N m s"), std::string::npos) << s;
  EXPECT_NE(s.find("120 +- 20 N s up"), std::string::npos) << s;
  // A roll with its yaw, and one whose yaw the film could not tell from zero (held: 0 +- 0).
  s = EffectMeaning("roll_impulse", {-35, 11}, {2, 0.5}, 500);
  EXPECT_NE(s.find("35.0 +- 2.0 N m s about its longitudinal axis (left side down) and 11.0 +- 0.5 N m s "
                   "about its back (nose to the pilot's left)"),
            std::string::npos)
      << s;
  s = EffectMeaning("roll_impulse", {-35, 0}, {2, 0}, 500);
  EXPECT_NE(s.find("35.0 +- 2.0 N m s about its longitudinal axis (left side down), so it rolled"),
            std::string::npos)
      << s;
  EXPECT_EQ(s.find("its back"), std::string::npos) << s;
  // The side asymmetry's coefficients, the yaw's sign in words.
  s = EffectMeaning("side_asymmetry", {-0.0223, -0.0256}, {0.0046, 0.0034}, 500);
  EXPECT_NE(s.find("coefficients of 0.0223 +- 0.0046 (left side down) and 0.0256 +- 0.0034 (nose left)"),
            std::string::npos)
      << s;
  s = EffectMeaning("side_asymmetry", {0.004, 0}, {0.001, 0}, 500);  // the yaw held at zero
  EXPECT_NE(s.find("a rolling-moment coefficient of 0.0040 +- 0.0010 (right side down) at zero"),
            std::string::npos)
      << s;
  EXPECT_EQ(s.find("yawing"), std::string::npos) << s;
  s = EffectMeaning("side_asymmetry", {0, 0.0031}, {0, 0.0009}, 500);  // the roll held at zero (peers)
  EXPECT_NE(s.find("a yawing-moment coefficient of 0.0031 +- 0.0009 (nose right) at zero"), std::string::npos)
      << s;
  EXPECT_EQ(s.find("rolling"), std::string::npos) << s;
  EXPECT_TRUE(FindEffect("side_asymmetry")->peers);
  EXPECT_FALSE(FindEffect("roll_impulse")->peers);  // its roll is the primary part
  // A spread of either sign is a more gradual inflation; a negative one starts earlier.
  s = EffectMeaning("chute_spread", {21.4}, {0.8}, 500);
  EXPECT_NE(s.find("spread over 21.4 +- 0.8 m more of air path than the model assumes, so"),
            std::string::npos)
      << s;
  s = EffectMeaning("chute_spread", {-5.0}, {0.8}, 500);
  EXPECT_NE(s.find("5.0 +- 0.8 m more of air path than the model assumes, beginning that much earlier"),
            std::string::npos)
      << s;
  s = EffectMeaning("undeclared_wind", {-4.2}, {0.3}, 500);
  EXPECT_NE(s.find("tailwind of 4.2 +- 0.3 m/s"), std::string::npos) << s;
  // Every library effect has words; an unknown id or mismatched sizes none.
  for (const EffectSpec& e : EffectLibrary()) {
    const std::vector<double> v(e.params.size(), 0.01), sd(e.params.size(), 0.001);
    EXPECT_FALSE(EffectMeaning(e.id, v, sd, 500).empty()) << e.id;
  }
  // A sigma finer than the default precision still shows its first digit.
  s = EffectMeaning("undeclared_wind", {3.0}, {0.03}, 500);
  EXPECT_NE(s.find("headwind of 3.00 +- 0.03 m/s"), std::string::npos) << s;
  EXPECT_EQ(EffectMeaning("warp_drive", {1}, {1}, 500), "");
  EXPECT_EQ(EffectMeaning("mass", {1, 2}, {1}, 500), "");
}

// The thresholds' defaults are in range; one out of range (a share above 1,
// no refits, a beyond-doubt p above the significance) is refused.
TEST(DiagnosisOptions, CheckAcceptsTheDefaultsAndRefusesAThresholdOutOfRange) {
  EXPECT_TRUE(DiagnosisOptions().Check());
  DiagnosisOptions o;
  o.named_left_share = 1.5;
  EXPECT_FALSE(o.Check());
  o = DiagnosisOptions();
  o.max_refits_per_round = 0;
  EXPECT_FALSE(o.Check());
  o = DiagnosisOptions();
  o.beyond_doubt_p = 0.01;
  EXPECT_FALSE(o.Check());
}

// report.json spells a candidate's decision as words.
TEST(Decision, SerialisesAsItsName) {
  EXPECT_EQ(nlohmann::json(Decision::kNotSignificant).dump(), "\"not significant\"");
  EXPECT_STREQ(DecisionName(Decision::kNotTried), "not tried");
}

}  // namespace ejectid::identify

namespace ejectid::identify {
namespace {

// A film of n samples at 500 fps whose fit leaves whitened residuals `r`
// (3 a sample), weights 1, with the noise correlation `rho` in every channel.
struct Residuals {
  Film film;
  FitResult fit;
};
Residuals ResidualsOf(const Eigen::VectorXd& r, const std::vector<double>& rho) {
  Residuals out;
  const int n = static_cast<int>(r.size() / 3);
  for (int k = 0; k < n; ++k) {
    digitised::Sample s;
    s.t_s = k / 500.0;
    out.film.record.samples.push_back(s);
    out.film.used.push_back(k);
  }
  out.fit.eval.r = r;
  out.fit.weights = Eigen::VectorXd::Ones(r.size());
  for (auto& c : out.fit.noise_correlation) c = rho;
  return out;
}

// Unit noise correlated 0.7 from sample to sample (AR(1)) over 4 s: taken
// as white, the locate step flags windows of it; with its correlation at
// lags 1-4 (what the fit's noise estimate gives at 500 fps), none. A real
// mismatch, a mean of 3 over 0.2 s in x (6 sd of a window's mean of this
// noise), is flagged with it.
TEST(LocateMismatch, CorrelatedNoiseIsNotAMismatchAndAMismatchInItStillIs) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  const int n = 2000;
  Eigen::VectorXd r(3 * n);
  std::array<double, 3> u{n01(rng), n01(rng), n01(rng)};
  for (int k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c) {
      if (k > 0) u[c] = 0.7 * u[c] + std::sqrt(1 - 0.49) * n01(rng);
      r(3 * k + c) = u[c];
    }
  const std::vector<double> rho{0.7, 0.49, 0.343, 0.2401};
  EXPECT_GT(LocateMismatch(ResidualsOf(r, {}).film, ResidualsOf(r, {}).fit, {}).size(), 0u);
  const Residuals noise = ResidualsOf(r, rho);
  EXPECT_EQ(LocateMismatch(noise.film, noise.fit, {}).size(), 0u);

  Eigen::VectorXd with = r;
  for (int k = 1000; k < 1100; ++k) with(3 * k) += 3.0;
  const Residuals mismatch = ResidualsOf(with, rho);
  const std::vector<MismatchWindow> w = LocateMismatch(mismatch.film, mismatch.fit, {});
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].channel, "x_m");
  EXPECT_NEAR(w[0].t_start_s, 2.0, 0.05);  // within a window (25 samples)
  EXPECT_NEAR(w[0].t_end_s, 2.2, 0.05);
}

}  // namespace
}  // namespace ejectid::identify
