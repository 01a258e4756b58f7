// A few concealed-effect cases in the test suite (the full matrix over seeds
// is `concealed_suite`, docs/accuracy/diagnosis.md).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "run_folder/run_folder.h"
#include "synthetic/concealed.h"

namespace ejectid::testing {
namespace {

std::filesystem::path FolderFor(const std::string& tag) {
  return std::filesystem::temp_directory_path() / ("ejectid_" + tag + "_" + std::to_string(getpid()));
}

// RunConcealed with its run folder written to `dir` (emptied first).
synthetic::ConcealedOutcome RunConcealedInto(const std::filesystem::path& dir, const std::string& truth_id,
                                             double value, unsigned seed) {
  std::filesystem::remove_all(dir);
  setenv("EJECTID_CONCEALED_OUT", dir.c_str(), 1);
  synthetic::ConcealedOutcome o = synthetic::RunConcealed(truth_id, value, seed);
  unsetenv("EJECTID_CONCEALED_OUT");
  return o;
}

TEST(ConcealedEffects, NullCaseEndsModelAdequate) {
  const synthetic::ConcealedOutcome o = synthetic::RunConcealed("none", 0.0, 7);
  EXPECT_EQ(o.named, "none") << o.verdict;
  EXPECT_NE(o.verdict.find("adequate"), std::string::npos) << o.verdict;
}

TEST(ConcealedEffects, HeadrestChargeIsNamedAndTheFitImproves) {
  const synthetic::TruthEffect* e = synthetic::FindTruthEffect("headrest_charge");
  ASSERT_NE(e, nullptr);
  const synthetic::ConcealedOutcome o = synthetic::RunConcealed("headrest_charge", e->default_value, 7);
  EXPECT_EQ(o.named, "headrest_impulse") << o.verdict;
  // The pitch residual comes down to within 1.5x of the 0.3 deg noise.
  EXPECT_LT(o.rms_final[2], 1.5 * 0.3) << o.verdict;
  EXPECT_GT(o.rms_nominal[2], 3 * 0.3) << o.verdict;
}

// An effect five times the suite's: a 30 mm nozzle offset tumbles the seat
// (pitch 4.3 deg RMS off the nominal fit), which bends the nominal fit so far
// that the refit from its values stays in a valley that leaves half the
// mismatch, and the fallback's localised load was named instead. The refit
// from the seat definition's values finds the offset.
TEST(ConcealedEffects, ALargeNozzleOffsetIsNamedNotALocalisedLoad) {
  const synthetic::ConcealedOutcome o = synthetic::RunConcealed("nozzle_misalignment", 0.03, 1);
  EXPECT_EQ(o.named, "thrust2_offset") << o.verdict;
  EXPECT_LT(o.rms_final[2], 1.5 * 0.3) << o.verdict;
}

// A blow no library effect has (the canopy strike: 60 N s aft and down on
// the top of the headrest at 0.31 s, i.e. 56 N s aft, 20 N s down and a
// nose-up 45 N m s about the launch centre of mass): the fallback puts a
// short load where it is (the label checks 0.1 s), says it pitches the seat
// nose up and pushes it aft, and takes the residuals to the noise.
// The run folder's residuals.csv carries the load's fit beside the nominal
// and final ones (which, no effect being kept, are the same).
TEST(ConcealedEffects, AnUnlistedBlowIsLocatedAndDescribedByTheFallback) {
  const std::filesystem::path dir = FolderFor("canopy");
  const synthetic::ConcealedOutcome o = RunConcealedInto(dir, "canopy_strike", 60, 7);
  EXPECT_EQ(o.named, "fallback") << o.verdict;
  // Read as `ejectid report` reads a run folder.
  std::map<std::string, int> rows;
  std::map<std::string, double> sum_sq;
  for (const run_folder::ResidualRow& r : run_folder::ReadRunFolder(dir).residuals) {
    if (r.channel != "theta_deg") continue;
    ++rows[r.fit];
    sum_sq[r.fit] += r.standardised * r.standardised;
  }
  ASSERT_GT(rows["nominal"], 0);
  EXPECT_EQ(rows["with_fallback_load"], rows["nominal"]);
  // Its standardised pitch residual is the noise's (the nominal fit's is not).
  EXPECT_LT(std::sqrt(sum_sq["with_fallback_load"] / rows["nominal"]), 1.5);
  EXPECT_GT(std::sqrt(sum_sq["nominal"] / rows["nominal"]), 3.0);
  std::filesystem::remove_all(dir);
  EXPECT_NE(o.verdict.find("nose-up"), std::string::npos) << o.verdict;
  EXPECT_NE(o.verdict.find("aft"), std::string::npos) << o.verdict;
  EXPECT_GT(o.rms_nominal[2], 3 * 0.3) << o.verdict;
  EXPECT_LT(o.rms_final[2], 1.5 * 0.3) << o.verdict;
  EXPECT_LT(o.rms_final[0], 1.5 * 0.005) << o.verdict;
  EXPECT_LT(o.rms_final[1], 1.5 * 0.005) << o.verdict;
}

// A mismatch over the whole record that nothing in the model can make: the
// camera rocking on its mount, its image turning by 1 deg at 3 Hz about the
// launch point, so that the measured pitch and the position of C both
// wobble. No library effect is physics of the camera's mount, and the
// fallback's load is short: the verdict must say the film disagrees with
// the model and nothing explains it, not "adequate".
TEST(ConcealedEffects, AMismatchNothingExplainsIsReportedAsUnexplained) {
  const synthetic::ConcealedOutcome o =
      synthetic::RunConcealed("none", 0.0, 7, synthetic::Noise{}, [](digitised::Record* rec) {
        for (digitised::Sample& s : rec->samples) {
          const double a = 1.0 * M_PI / 180 * std::sin(2 * M_PI * 3.0 * s.t_s);
          const double x = s.x_m, z = s.z_m;
          s.x_m = std::cos(a) * x - std::sin(a) * z;
          s.z_m = std::sin(a) * x + std::cos(a) * z;
          s.theta_deg += a * 180 / M_PI;
        }
      });
  EXPECT_EQ(o.named, "unexplained") << o.verdict;
  EXPECT_NE(o.verdict.find("disagrees with the model beyond its noise"), std::string::npos) << o.verdict;
  EXPECT_EQ(o.verdict.find("adequate"), std::string::npos) << o.verdict;
}

// Effects whose signature the free parameters mostly share (1-5 % their
// own): named when the refit with them takes away nearly all the mismatch
// (at most 10 % of it left). Seed 501 of the suite, where the rule before
// ("no mismatch window left at all") named chute_drag and "adequate".
TEST(ConcealedEffects, MostlyConfoundedEffectsAreNamedWhenTheyTakeTheMismatch) {
  for (const auto& [truth, expected] : std::vector<std::pair<std::string, std::string>>{
           {"late_chutes", "chute_spread"}, {"heavy_pilot", "mass"}}) {
    const synthetic::TruthEffect* e = synthetic::FindTruthEffect(truth);
    ASSERT_NE(e, nullptr) << truth;
    const synthetic::ConcealedOutcome o = synthetic::RunConcealed(truth, e->default_value, 501);
    EXPECT_EQ(o.named, expected) << truth << ": " << o.verdict;
  }
}

// The camera's time base, as two effects since one effect with both
// parameters failed "> 2 sigma from zero" on whichever a single cause left
// at zero. The frame rate leaves no mismatch window (the free thrusts absorb
// most of it) and is refitted because its score is beyond doubt. Seed 501,
// where both ended "adequate" before.
TEST(ConcealedEffects, TimeBaseErrorsAreNamedWithWhatTheyMean) {
  const synthetic::ConcealedOutcome rate = synthetic::RunConcealed("frame_rate", 497, 501);
  EXPECT_EQ(rate.named, "time_scale") << rate.verdict;
  EXPECT_NE(rate.verdict.find("the camera ran at 49"), std::string::npos) << rate.verdict;
  const synthetic::ConcealedOutcome offset = synthetic::RunConcealed("ignition_offset", 1.5, 501);
  EXPECT_EQ(offset.named, "time_offset") << offset.verdict;
  EXPECT_NE(offset.verdict.find("before the time the declared ignition frame gives"), std::string::npos)
      << offset.verdict;
}

// Roller friction on the rails looks, on one film, like a weaker catapult
// (0.1 % of its signature its own): without more it is "not testable". With
// a bench test of the catapult as a prior (27000 +- 270 N, the true force),
// the film puts T_I ~4 sd below it and the friction is named, the prior as
// its evidence; a null record with the same prior stays adequate.
TEST(ConcealedEffects, RailFrictionIsNamedAgainstABenchTestOfTheCatapult) {
  const std::vector<identify::PriorSpec> bench = {{"T_I_N", 27000, 270}};
  const synthetic::ConcealedOutcome with =
      synthetic::RunConcealed("rail_friction", 1200, 561, synthetic::Noise{}, {}, bench);
  EXPECT_EQ(with.named, "rail_friction") << with.verdict;
  EXPECT_NE(with.verdict.find("from its prior"), std::string::npos) << with.verdict;
  const synthetic::ConcealedOutcome without = synthetic::RunConcealed("rail_friction", 1200, 561);
  EXPECT_EQ(without.named, "none") << without.verdict;
  EXPECT_NE(without.verdict.find("Not testable"), std::string::npos) << without.verdict;
  const synthetic::ConcealedOutcome null =
      synthetic::RunConcealed("none", 0.0, 561, synthetic::Noise{}, {}, bench);
  EXPECT_EQ(null.named, "none") << null.verdict;
}

// What an adequate verdict says a film leaves room for is what the
// diagnosis names: a headwind of twice the smallest size a null film of
// the same seed gives for undeclared_wind is named, one of a third of it is
// not (the film is then adequate).
TEST(ConcealedEffects, TheSmallestWindANullFilmGivesIsWhereTheWindIsNamed) {
  const std::filesystem::path dir = FolderFor("smallest");
  const synthetic::ConcealedOutcome null = RunConcealedInto(dir, "none", 0.0, 7);
  ASSERT_EQ(null.named, "none") << null.verdict;
  double smallest = 0;
  for (const run_folder::Candidate& c : run_folder::ReadRunFolder(dir).report.candidates)
    if (c.id == "undeclared_wind" && c.detectable) smallest = c.detectable->smallest_named;
  std::filesystem::remove_all(dir);
  ASSERT_GT(smallest, 0) << null.verdict;
  EXPECT_NE(null.verdict.find("undeclared_wind"), std::string::npos) << null.verdict;
  const synthetic::ConcealedOutcome above = synthetic::RunConcealed("headwind", 2 * smallest, 7);
  EXPECT_EQ(above.named, "undeclared_wind") << smallest << " m/s: " << above.verdict;
  const synthetic::ConcealedOutcome below = synthetic::RunConcealed("headwind", smallest / 3, 7);
  EXPECT_EQ(below.named, "none") << smallest << " m/s: " << below.verdict;
}

}  // namespace
}  // namespace ejectid::testing
