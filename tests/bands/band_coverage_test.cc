// Do the percentile bands of `ejectid simulate --params fitted.json
// --samples N` contain what they claim, as often as they claim?
//
// Each seed: a 0-0 truth off the seat's nominal values (catapult 4 %
// weaker, rocket 5 % stronger), sampled at 500 fps over 1.5 s with
// independent Gaussian digitiser noise (x, z 5 mm, pitch 0.3 deg: the error
// model the fit assumes), identified with the default free set, written as
// a run folder, its fitted.json read back and bands drawn from it as the
// command does (model::DrawBands). Then:
//  - the bands are of parameter uncertainty only: at a fixed instant the
//    TRUE trajectory should be inside the 5-95 % band in 90 % of the seeds;
//  - they are not predictive: they hold far fewer than 90 % of the noisy
//    samples;
//  - widened by the noise the fit states for the samples they should hold
//    90 % of them.
// One fit gives one parameter error, which moves the whole trajectory
// together, so the check instants (and channels) of one seed are not
// independent trials: the truth's count is held to the binomial range of
// one trial per seed (conservative). The samples' noise is independent from
// sample to sample and large against the parameter band, but the noise the
// bands are widened by is the fit's estimate, one per seed and channel (its
// sd ~4 % a record), which moves all of a seed's samples together: their
// count is held to the wider of the binomial range over every sample and the
// range the seeds' own spread gives their mean (Student's t, 19 dof). Ranges
// at 99.9 %.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "identify/fit.h"
#include "model/bands.h"
#include "model/fitted_params.h"
#include "synthetic/concealed.h"
#include "tests/bands/coverage.h"

namespace ejectid::testing {
namespace {

namespace fs = std::filesystem;

constexpr int kSeeds = 20;
constexpr int kDraws = 200;
constexpr double kNominal = 0.90;
constexpr double kAlpha = 1e-3;
constexpr double kDt = 2e-3;                   // output step of the bands and the truth
const double kCheckTimes[] = {0.3, 0.8, 1.3};  // s: thrust, coast, descent under the chutes
const char* const kChannel[3] = {"x", "z", "pitch"};
const int kQuantity[3] = {model::kBandX, model::kBandZ, model::kBandTheta};

// P(X = i) for X ~ Binomial(n, p), i = 0..n.
std::vector<double> BinomialPmf(int n, double p) {
  std::vector<double> pmf(n + 1);
  for (int i = 0; i <= n; ++i)
    pmf[i] = std::exp(std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0) +
                      i * std::log(p) + (n - i) * std::log1p(-p));
  return pmf;
}

double BinomialCdf(int k, int n, double p) {
  const std::vector<double> pmf = BinomialPmf(n, p);
  double sum = 0;
  for (int i = 0; i <= k; ++i) sum += pmf[i];
  return sum;
}

// [lo, hi] with P(X < lo) <= alpha / 2 and P(X > hi) <= alpha / 2.
std::pair<int, int> BinomialRange(int n, double p, double alpha) {
  const std::vector<double> pmf = BinomialPmf(n, p);
  int lo = 0, hi = n;
  for (double below = pmf[0]; lo < n && below <= alpha / 2; below += pmf[++lo]) {
  }
  for (double above = pmf[n]; hi > 0 && above <= alpha / 2; above += pmf[--hi]) {
  }
  return {lo, hi};
}

TEST(BinomialRange, MatchesKnownQuantiles) {
  // Binomial(20, 0.9): P(X <= 12) = 0.00042, P(X <= 13) = 0.00239, P(X = 20) = 0.12.
  EXPECT_EQ(BinomialRange(20, 0.9, 1e-3), std::make_pair(13, 20));
  EXPECT_NEAR(BinomialCdf(12, 20, 0.9), 0.000416, 1e-6);
  EXPECT_NEAR(BinomialCdf(13, 20, 0.9), 0.002386, 1e-6);
  // Large n: close to the normal range 0.9 n +- 3.29 sqrt(0.09 n).
  const auto [lo, hi] = BinomialRange(10000, 0.9, 1e-3);
  EXPECT_NEAR(lo, 9000 - 3.29 * 30, 3);
  EXPECT_NEAR(hi, 9000 + 3.29 * 30, 3);
}

struct SeedOutcome {
  std::array<Count, 3> truth_at_checks;  // per channel, at kCheckTimes
  std::array<Count, 3> truth_all;        // per channel, every output time
  std::array<Count, 3> samples_param;    // noisy samples in the parameter band
  std::array<Count, 3> samples_pred;     // noisy samples in the predictive band
};

SeedOutcome RunSeed(unsigned seed) {
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  const synthetic::Truth truth = synthetic::OffNominalTruth(seat, flight);

  identify::IdentifyRequest req = synthetic::DeclaredRequest(
      "bands", seat, flight, 0.0, synthetic::SyntheticRecord(truth, 3000 + seed, synthetic::Noise{}));
  req.diagnose = false;
  const identify::IdentifyOutcome o = identify::Identify(req);
  const fs::path dir =
      fs::temp_directory_path() / ("ejectid_bands_" + std::to_string(getpid()) + "_" + std::to_string(seed));
  fs::create_directories(dir);
  identify::WriteRunFolder(req, o, dir);
  const model::FittedParams fitted = model::ReadFittedParams(dir / "fitted.json");
  fs::remove_all(dir);

  model::BandOptions opt;
  opt.samples = kDraws;
  opt.seed = seed;
  opt.t_end_s = 1.5;
  opt.dt_s = kDt;
  const model::Bands bands = model::DrawBands(seat, fitted, fitted.values, flight, opt);
  EXPECT_EQ(bands.failed, 0);

  // The truth on the bands' time grid.
  const model::DenseRun run = synthetic::RunTruth(truth, 1.5, kDt);
  std::vector<double> tv;
  std::array<std::vector<double>, 3> vv;
  for (const auto& s : run.sim.samples) {
    tv.push_back(s.t_s);
    vv[0].push_back(s.p_WC(0));
    vv[1].push_back(s.p_WC(2));
    vv[2].push_back(s.theta_rad * 180 / M_PI);
  }
  // The samples from ignition on (the bands start there), with the noise the
  // fit states for them (sigma x the re-estimated scale) and the fitted film
  // offsets, which belong to the film and are not in the bands.
  std::vector<double> ts;
  std::array<std::vector<double>, 3> ms, ss;
  for (const auto& m : req.record.samples) {
    if (m.t_s < 0) continue;
    ts.push_back(m.t_s);
    // Into the model's frame with the fitted film nuisances (offsets,
    // frame tilt and z scale: measured x = x + dx + tilt z, z = z (1 + s) + dz).
    const identify::FilmNuisances& f = o.nominal.values.film;
    const double z_model = (m.z_m - f[identify::kFilmZOffset]) / (1 + f[identify::kFilmZScale]);
    const double meas[3] = {m.x_m - f[identify::kFilmXOffset] - f[identify::kFilmFrameTilt] * z_model,
                            z_model, m.theta_deg - f[identify::kFilmThetaBias]};
    const double sig[3] = {m.sigma_x_m, m.sigma_z_m, m.sigma_theta_deg};
    for (int c = 0; c < 3; ++c) {
      ms[c].push_back(meas[c]);
      ss[c].push_back(sig[c] * o.nominal.noise_scale[c]);
    }
  }
  SeedOutcome out;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> tc, vc;
    for (double t : kCheckTimes) {
      tc.push_back(t);
      vc.push_back(vv[c][static_cast<std::size_t>(std::lround(t / kDt))]);
    }
    out.truth_at_checks[c] = CountInside(bands, kQuantity[c], tc, vc);
    out.truth_all[c] = CountInside(bands, kQuantity[c], tv, vv[c]);
    out.samples_param[c] = CountInside(bands, kQuantity[c], ts, ms[c]);
    out.samples_pred[c] = CountInsidePredictive(bands, kQuantity[c], ts, ms[c], ss[c], 0.0);
  }
  return out;
}

TEST(BandCoverage, ParameterBandsHoldTheTruthAndPredictiveBandsTheSamples) {
  std::array<Count, 3> all, param, pred;
  std::array<std::vector<double>, 3> pred_by_seed;
  Count checks;
  for (int s = 1; s <= kSeeds; ++s) {
    const SeedOutcome o = RunSeed(s);
    std::printf("[ seed %2d ] truth in band at the check times:", s);
    for (int c = 0; c < 3; ++c)
      std::printf(" %s %d/%d", kChannel[c], o.truth_at_checks[c].inside, o.truth_at_checks[c].total);
    std::printf("; at every time:");
    for (int c = 0; c < 3; ++c) std::printf(" %s %.2f", kChannel[c], o.truth_all[c].Fraction());
    std::printf("; samples in parameter / predictive band:");
    for (int c = 0; c < 3; ++c)
      std::printf(" %s %.2f/%.3f", kChannel[c], o.samples_param[c].Fraction(), o.samples_pred[c].Fraction());
    std::printf("\n");
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(o.truth_at_checks[c].total, 3) << "no band at a check time";
      checks += o.truth_at_checks[c];
      all[c] += o.truth_all[c];
      param[c] += o.samples_param[c];
      pred[c] += o.samples_pred[c];
      pred_by_seed[c].push_back(o.samples_pred[c].Fraction());
    }
  }
  // The truth: one trial per seed for the range (the conservative count).
  const auto [lo, hi] = BinomialRange(kSeeds, kNominal, kAlpha);
  std::printf(
      "[ truth ] in the 5-95 %% band at %.1f, %.1f, %.1f s: %d of %d (%.1f %%; range for "
      "one trial a seed: %.0f-%.0f %%); at every time: x %.1f %%, z %.1f %%, pitch %.1f %%\n",
      kCheckTimes[0], kCheckTimes[1], kCheckTimes[2], checks.inside, checks.total, 100 * checks.Fraction(),
      100.0 * lo / kSeeds, 100.0 * hi / kSeeds, 100 * all[0].Fraction(), 100 * all[1].Fraction(),
      100 * all[2].Fraction());
  EXPECT_GE(checks.Fraction(), double(lo) / kSeeds);
  EXPECT_LE(checks.Fraction(), double(hi) / kSeeds);
  for (int c = 0; c < 3; ++c) {
    EXPECT_GE(all[c].Fraction(), double(lo) / kSeeds) << kChannel[c];
    EXPECT_LE(all[c].Fraction(), double(hi) / kSeeds) << kChannel[c];
  }
  constexpr double kT19 = 3.883;  // Student's t, 19 dof, two-sided 99.9 %
  for (int c = 0; c < 3; ++c) {
    const auto [plo, phi] = BinomialRange(pred[c].total, kNominal, kAlpha);
    double mean = 0, ss = 0;
    for (double f : pred_by_seed[c]) mean += f / kSeeds;
    for (double f : pred_by_seed[c]) ss += (f - mean) * (f - mean);
    const double half_seeds = kT19 * std::sqrt(ss / (kSeeds - 1) / kSeeds);
    const double lo_frac = std::min(double(plo) / pred[c].total, kNominal - half_seeds);
    const double hi_frac = std::max(double(phi) / pred[c].total, kNominal + half_seeds);
    std::printf(
        "[ samples ] %s: in the parameter band %.1f %%, in the predictive band %d of %d "
        "(%.2f %%; binomial range %.2f-%.2f %%, from the seeds' spread %.2f-%.2f %%)\n",
        kChannel[c], 100 * param[c].Fraction(), pred[c].inside, pred[c].total, 100 * pred[c].Fraction(),
        100.0 * plo / pred[c].total, 100.0 * phi / pred[c].total, 100 * (kNominal - half_seeds),
        100 * (kNominal + half_seeds));
    // Parameter-only: the noise (5 mm, 0.3 deg) is far wider than the band.
    EXPECT_LT(param[c].Fraction(), 0.5) << kChannel[c];
    EXPECT_GE(pred[c].Fraction(), lo_frac) << kChannel[c];
    EXPECT_LE(pred[c].Fraction(), hi_frac) << kChannel[c];
  }
}

}  // namespace
}  // namespace ejectid::testing
