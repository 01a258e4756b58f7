// A refit of the late-parachute case (true chute_fill_m 45 m, nominal 20 m)
// with the library's chute_delay freed: started at the nominal delay of 0 it
// stays there (docs/accuracy/diagnosis.md: a likelihood ratio of 0.1), from
// the diagnosis' starts (RefitWithEffect) it finds a delay of ~0.4 s that
// brings the misfit most of the way to the noise.

#include <gtest/gtest.h>

#include "identify/diagnose.h"
#include "synthetic/concealed.h"

namespace ejectid::testing {
namespace {

TEST(RefitStarts, ADelayStuckAtZeroIsFoundFromTheOtherStarts) {
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, 0.0, 500.0);
  synthetic::ApplyTruthEffect(*synthetic::FindTruthEffect("late_chutes"), 45, &truth);
  identify::IdentifyRequest req;
  req.case_id = "refit-starts";
  req.seat = seat;
  req.flight = flight;
  req.declared_wind_mps = 0.0;
  req.record = synthetic::SyntheticRecord(truth, 7, {});
  req.diagnose = false;
  const identify::IdentifyOutcome o = identify::Identify(req);
  identify::Film film = o.film;
  const int g = identify::GlobalFromName("eff_chute_delay_s", 0);
  std::vector<int> free = o.nominal.free;
  free.push_back(g);
  identify::FitOptions opt;
  opt.reestimate_noise = false;
  opt.max_iterations = 80;
  const identify::FitResult plain = identify::Fit(film, o.nominal.values, free, opt);
  const identify::FitResult multi =
      identify::RefitWithEffect(film, o.nominal.values, free, {g}, opt, o.nominal.weights);
  const double noise_cost = 0.5 * 3 * film.used.size();
  // What the effect explains beyond the noise, with and without the starts.
  EXPECT_LT(multi.cost - noise_cost, 0.5 * (plain.cost - noise_cost))
      << "plain: delay " << plain.values[g] << " cost " << plain.cost << "; from the starts: delay "
      << multi.values[g] << " cost " << multi.cost;
  EXPECT_GT(multi.values[g], 0.1);
}

}  // namespace
}  // namespace ejectid::testing
