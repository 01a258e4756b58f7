// Several films in one fit (`identify --also`): two digitised records of the
// same off-nominal seat at two flight conditions, each with its own known
// time offset and Gaussian noise. The joint fit recovers the shared catapult
// and each film's own offset, and knows T_I better than either film alone.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/input_error.h"
#include "identify/fit.h"
#include "synthetic/concealed.h"

namespace ejectid::testing {
namespace {

const model::SeatDefinition& Seat() {
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  return seat;
}

// The same seat, off nominal (catapult 4 % weaker, rocket 5 % stronger), at a
// flight condition, with the film's declared ignition `offset_frames` frames
// after the true one (film_time_offset_s = offset_frames / fps).
synthetic::Truth TruthAt(const model::Flight& flight, double wind_mps, double offset_frames) {
  synthetic::Truth truth = synthetic::OffNominalTruth(Seat(), flight, wind_mps);
  truth.ignition_offset_frames = offset_frames;
  return truth;
}

model::Flight ZeroZero() {
  model::Flight f;
  f.altitude_m = 2.6;
  return f;
}
model::Flight Fast() { return model::LevelFlight(Seat().aircraft, 150.0, 500.0, 0.0); }

struct Film {
  std::string id;
  model::Flight flight;
  double wind_mps, offset_frames;
  digitised::Record record;
};

identify::IdentifyRequest RequestFor(const Film& first, const std::vector<const Film*>& also) {
  identify::IdentifyRequest req;
  req.case_id = first.id;
  req.seat = Seat();
  req.flight = first.flight;
  req.declared_wind_mps = first.wind_mps;
  req.record = first.record;
  req.diagnose = false;
  req.free = identify::DefaultFree(false);
  req.free.push_back("film_time_offset_s");  // every film's
  for (const Film* f : also) {
    identify::AlsoFilm a;
    a.case_id = f->id;
    a.flight = f->flight;
    a.declared_wind_mps = f->wind_mps;
    a.record = f->record;
    req.also.push_back(a);
  }
  return req;
}

struct Estimate {
  double value, sigma;
  bool determined;
};
Estimate EstimateOf(const identify::IdentifyOutcome& o, const std::string& name) {
  const int n_films = static_cast<int>(o.films.size());
  const int g = identify::GlobalFromName(name, 0, n_films);
  for (std::size_t k = 0; k < o.nominal.free.size(); ++k)
    if (o.nominal.free[k] == g)
      return {o.nominal.values[g], std::sqrt(o.uncertainty.cov(k, k)), o.uncertainty.determined[k] != 0};
  ADD_FAILURE() << name << " is not free";
  return {NAN, NAN, false};
}

class JointFit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // 0-0 in still air, declared ignition 3 frames late; 150 m/s at 500 m
    // with a declared 4 m/s headwind, declared ignition 2 frames early.
    slow_ = new Film{"zero-zero", ZeroZero(), 0.0, 3.0, {}};
    fast_ = new Film{"fast", Fast(), 4.0, -2.0, {}};
    slow_->record = synthetic::SyntheticRecord(TruthAt(slow_->flight, 0.0, 3.0), 21, synthetic::Noise{});
    fast_->record = synthetic::SyntheticRecord(TruthAt(fast_->flight, 4.0, -2.0), 22, synthetic::Noise{});
    joint_ = new identify::IdentifyOutcome(identify::Identify(RequestFor(*slow_, {fast_})));
  }
  static void TearDownTestSuite() {
    delete joint_;
    delete slow_;
    delete fast_;
  }
  static Film *slow_, *fast_;
  static identify::IdentifyOutcome* joint_;
};
Film* JointFit::slow_ = nullptr;
Film* JointFit::fast_ = nullptr;
identify::IdentifyOutcome* JointFit::joint_ = nullptr;

TEST_F(JointFit, RecoversTheSharedCatapultAndEachFilmsTimeOffset) {
  const identify::IdentifyOutcome& o = *joint_;
  ASSERT_TRUE(o.nominal.eval.sim_ok) << o.nominal.message;
  ASSERT_EQ(o.films.size(), 2u);
  EXPECT_EQ(o.nominal.eval.film_rows.size(), 3u);
  const double ti_true = TruthAt(ZeroZero(), 0, 0).p[model::kTI];
  const Estimate ti = EstimateOf(o, "T_I_N");
  EXPECT_TRUE(ti.determined);
  EXPECT_LE(std::abs(ti.value - ti_true), 2.5 * ti.sigma)
      << "T_I " << ti.value << " +- " << ti.sigma << ", truth " << ti_true;
  std::printf("[ joint ] T_I %.1f +- %.1f N (truth %.1f)\n", ti.value, ti.sigma, ti_true);
  const Film* films[2] = {slow_, fast_};
  for (int k = 0; k < 2; ++k) {
    const std::string name = "film_time_offset_s[" + std::to_string(k) + "]";
    const double truth = films[k]->offset_frames / 500.0;
    const Estimate e = EstimateOf(o, name);
    EXPECT_LE(std::abs(e.value - truth), 2.5 * e.sigma)
        << name << " = " << e.value << " +- " << e.sigma << ", truth " << truth;
    std::printf("[ joint ] %s %.6f +- %.6f s (truth %.6f)\n", name.c_str(), e.value, e.sigma, truth);
  }
  // Every determined free model parameter within 2.5 sigma of the truth.
  const model::ParamVector<double> p_true = TruthAt(ZeroZero(), 0, 0).p;
  for (std::size_t k = 0; k < o.nominal.free.size(); ++k) {
    const int g = o.nominal.free[k];
    if (g >= model::kNumParams || !o.uncertainty.determined[k]) continue;
    const double s = std::sqrt(o.uncertainty.cov(k, k));
    EXPECT_LE(std::abs(o.nominal.values[g] - p_true[g]), 2.5 * s)
        << identify::InfoOf(g, 0).name << " = " << o.nominal.values[g] << " +- " << s << ", truth "
        << p_true[g];
  }
}

TEST_F(JointFit, KnowsTheCatapultBetterThanEitherFilmAlone) {
  const Estimate joint = EstimateOf(*joint_, "T_I_N");
  const identify::IdentifyOutcome slow = identify::Identify(RequestFor(*slow_, {}));
  const identify::IdentifyOutcome fast = identify::Identify(RequestFor(*fast_, {}));
  const Estimate a = EstimateOf(slow, "T_I_N"), b = EstimateOf(fast, "T_I_N");
  std::printf("[ joint ] sigma T_I: joint %.1f N, 0-0 alone %.1f N, 150 m/s alone %.1f N\n", joint.sigma,
              a.sigma, b.sigma);
  EXPECT_LT(joint.sigma, a.sigma);
  EXPECT_LT(joint.sigma, b.sigma);
}

TEST_F(JointFit, RunFolderNamesEachFilmsNuisances) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ejectid_joint_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  identify::IdentifyRequest req = RequestFor(*slow_, {fast_});
  identify::WriteRunFolder(req, *joint_, dir);
  std::ifstream in(dir / "report.json");
  const nlohmann::json r = nlohmann::json::parse(in);
  EXPECT_EQ(r["case"], "zero-zero");
  ASSERT_EQ(r["films"].size(), 2u);
  EXPECT_EQ(r["films"][1]["case"], "fast");
  EXPECT_EQ(r["films"][1]["flight"]["wind_mps"], 4.0);
  EXPECT_EQ(r["fit"]["n_obs"], r["films"][0]["n_obs"].get<int>() + r["films"][1]["n_obs"].get<int>());
  bool found = false;
  for (const auto& p : r["fit"]["parameters"])
    if (p["name"] == "film_time_offset_s[1]") {
      found = true;
      EXPECT_EQ(p["film"], 1);
      EXPECT_EQ(p["film_case"], "fast");
    }
  EXPECT_TRUE(found);
  EXPECT_TRUE(fs::exists(dir / "films" / "1" / "residuals.csv"));
  EXPECT_TRUE(fs::exists(dir / "films" / "1" / "digitised.csv"));
  fs::remove_all(dir);
}

// The diagnosis with several films: it works on the first film, and the
// effect it keeps is refitted on both, which then fits the second film too.
TEST(JointDiagnosis, EffectNamedOnTheFirstFilmIsRefittedOnBoth) {
  const synthetic::TruthEffect* headrest = synthetic::FindTruthEffect("headrest_charge");
  ASSERT_NE(headrest, nullptr);
  Film films[2] = {{"zero-zero", ZeroZero(), 0.0, 0.0, {}}, {"fast", Fast(), 4.0, 0.0, {}}};
  for (int k = 0; k < 2; ++k) {
    synthetic::Truth truth = TruthAt(films[k].flight, films[k].wind_mps, 0.0);
    synthetic::ApplyTruthEffect(*headrest, headrest->default_value, &truth);
    films[k].record = synthetic::SyntheticRecord(truth, 31 + k, synthetic::Noise{});
  }
  identify::IdentifyRequest req = RequestFor(films[0], {&films[1]});
  req.free = {};  // the default set, every film's offsets
  req.diagnose = true;
  const identify::IdentifyOutcome o = identify::Identify(req);
  ASSERT_FALSE(o.diagnosis.added.empty()) << o.diagnosis.verdict;
  EXPECT_EQ(o.diagnosis.added.front().id, "headrest_impulse") << o.diagnosis.verdict;
  const identify::FitResult& fin = o.diagnosis.final_fit;
  ASSERT_EQ(fin.eval.film_rows.size(), 3u) << "the final fit is joint";
  const int g = identify::GlobalFromName("eff_hr_pitch_impulse_Nms", 0, 2);
  EXPECT_NE(std::find(fin.free.begin(), fin.free.end(), g), fin.free.end());
  // The second film, never diagnosed, is fitted better with the effect.
  const auto before = identify::PhysicalRms(o.films[1], identify::FilmSlice(o.nominal, 1).eval);
  const auto after = identify::PhysicalRms(o.films[1], identify::FilmSlice(fin, 1).eval);
  std::printf("[ joint ] second film's pitch RMS: nominal %.3f deg, with the effect %.3f deg\n", before[2],
              after[2]);
  EXPECT_LT(after[2], 0.8 * before[2]);
  EXPECT_LT(after[2], 1.5 * 0.3);
}

TEST(JointFitInput, AnAlsoFilmMustDeclareItsWind) {
  Film a{"a", ZeroZero(), 0.0, 0.0,
         synthetic::SyntheticRecord(TruthAt(ZeroZero(), 0.0, 0.0), 1, synthetic::Noise{}, 0.3)};
  identify::IdentifyRequest req = RequestFor(a, {&a});
  req.also[0].declared_wind_mps.reset();
  EXPECT_THROW(identify::Identify(req), InputError);
  req = RequestFor(a, {&a});
  req.free = {"T_I_N", "film_time_offset_s[2]"};  // there is no film 2
  EXPECT_THROW(identify::Identify(req), InputError);
}

}  // namespace
}  // namespace ejectid::testing
