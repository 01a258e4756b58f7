// Identify on digitised data with known Gaussian noise: recovery of known,
// non-nominal parameters, robustness to wild samples, and bad requests.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "common/input_error.h"
#include "identify/fit.h"
#include "synthetic/concealed.h"

namespace ejectid::testing {
namespace {

struct Recovered {
  identify::IdentifyOutcome outcome;
  synthetic::Truth truth;
};

// A 0-0 truth off the nominal: catapult 4 % weaker, rocket 5 % stronger.
synthetic::Truth ZeroZeroOffNominal(const model::SeatDefinition& seat) {
  model::Flight flight;
  flight.altitude_m = 2.6;
  return synthetic::OffNominalTruth(seat, flight);
}

identify::IdentifyRequest RequestFor(const model::SeatDefinition& seat, const digitised::Record& rec) {
  identify::IdentifyRequest req;
  req.case_id = "recovery";
  req.seat = seat;
  req.flight.altitude_m = 2.6;
  req.declared_wind_mps = 0.0;
  req.record = rec;
  req.diagnose = false;
  return req;
}

double ValueOf(const identify::IdentifyOutcome& o, const std::string& name) {
  return o.nominal.values[identify::GlobalFromName(name, 0)];
}
double SigmaOf(const identify::IdentifyOutcome& o, const std::string& name) {
  const int g = identify::GlobalFromName(name, 0);
  for (std::size_t k = 0; k < o.nominal.free.size(); ++k)
    if (o.nominal.free[k] == g) return std::sqrt(o.uncertainty.cov(k, k));
  return NAN;
}
// The T_II impulse: the profile's integral over its burn (trapezoids on the knots).
double Thrust2Impulse(const model::ParamVector<double>& p) {
  double j = 0;
  for (std::size_t k = 0; k + 1 < model::kThrust2Knots.size(); ++k)
    j += 0.5 * (p[model::kTII0 + k] + p[model::kTII0 + k + 1]) *
         (model::kThrust2Knots[k + 1] - model::kThrust2Knots[k]) * p[model::kTIIDuration];
  return j;
}

TEST(IdentifyRecovery, RecoversThrustsFromANoisyRecord) {
  const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  const synthetic::Truth truth = ZeroZeroOffNominal(seat);
  const identify::IdentifyOutcome o =
      identify::Identify(RequestFor(seat, synthetic::SyntheticRecord(truth, 11, synthetic::Noise{})));
  ASSERT_TRUE(o.nominal.eval.sim_ok);
  const double ti = ValueOf(o, "T_I_N");
  EXPECT_NEAR(ti / truth.p[model::kTI], 1.0, 0.02) << "T_I " << ti;
  const double j = Thrust2Impulse(o.nominal.values.model), j_true = Thrust2Impulse(truth.p);
  std::printf(
      "[ recovery ] T_I %.1f N (truth %.1f, %+.2f %%), T_II impulse %.1f N s (truth %.1f, "
      "%+.2f %%)\n",
      ti, truth.p[model::kTI], 100 * (ti / truth.p[model::kTI] - 1), j, j_true, 100 * (j / j_true - 1));
  EXPECT_NEAR(j / j_true, 1.0, 0.03) << "T_II impulse " << j << " N s, truth " << j_true;
  // Every determined free model parameter within 2.5 sigma of the truth.
  for (std::size_t k = 0; k < o.nominal.free.size(); ++k) {
    const int g = o.nominal.free[k];
    if (g >= model::kNumParams || !o.uncertainty.determined[k]) continue;
    const double s = std::sqrt(o.uncertainty.cov(k, k));
    EXPECT_LE(std::abs(o.nominal.values[g] - truth.p[g]), 2.5 * s)
        << identify::InfoOf(g, 0).name << " = " << o.nominal.values[g] << " +- " << s << ", truth "
        << truth.p[g];
  }
}

TEST(IdentifyRecovery, WildSamplesLeaveTheEstimatesWithinTheirSigma) {
  const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  const synthetic::Truth truth = ZeroZeroOffNominal(seat);
  const digitised::Record clean = synthetic::SyntheticRecord(truth, 12, synthetic::Noise{});
  digitised::Record wild = clean;
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(wild.samples.size()) - 1);
  for (std::size_t i = 0; i < wild.samples.size() * 3 / 100; ++i) {
    auto& s = wild.samples[pick(rng)];
    s.x_m += 3.0;  // metres off: a mismatched target, a reflection
    s.z_m -= 2.0;
  }
  const identify::IdentifyOutcome a = identify::Identify(RequestFor(seat, clean));
  const identify::IdentifyOutcome b = identify::Identify(RequestFor(seat, wild));
  for (const char* name : {"T_I_N", "T_II_1_N", "CA_scale"}) {
    EXPECT_LE(std::abs(ValueOf(a, name) - ValueOf(b, name)), SigmaOf(a, name))
        << name << ": clean " << ValueOf(a, name) << ", with wild samples " << ValueOf(b, name);
  }
}

TEST(IdentifyRecovery, UnknownFreeOrFixNamesAreInputErrors) {
  const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  const synthetic::Truth truth = ZeroZeroOffNominal(seat);
  identify::IdentifyRequest req =
      RequestFor(seat, synthetic::SyntheticRecord(truth, 13, synthetic::Noise{}, 0.3));
  req.free = {"T_I_N", "warp_factor"};
  EXPECT_THROW(identify::Identify(req), InputError);
  req.free = {};
  req.fix = {{"T_I_N", -5.0}};
  EXPECT_THROW(identify::Identify(req), InputError);
}

}  // namespace
}  // namespace ejectid::testing
