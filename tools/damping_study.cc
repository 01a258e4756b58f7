// What a record can say about the pitch damping C_D (eq. 37), by scenario:
// the off-nominal seat of the film recovery test (catapult -4 %, rocket
// +5 %, C_D 2.2) sampled at 500 fps with white noise and the digitiser's
// slowly varying error (exponentially correlated), fitted with the default
// free set from the nominal values, the slowly varying error declared to
// the covariance. Prints, per scenario, the largest pitch rate, the C_D
// estimates' spread against their stated sigma and how often they fall
// within 15 % of the truth.
//   build/tools/damping_study SEEDS SCENARIO...
// Scenarios: zero-zero, no-chutes (the stabilising parachutes do not
// open, declared), t2-offset-N (the rocket's line of action N mm forward
// of the centre of mass, declared), and any of them with "+white" (white
// noise only, no slowly varying error). DAMPING_STUDY_VERBOSE=1 prints the
// first seed's fit (values, sigmas, near-null directions) to stderr.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "identify/fit.h"
#include "model/simulator.h"
#include "synthetic/concealed.h"

namespace {

using namespace ejectid;

struct Scenario {
  model::SeatDefinition seat;  // what the case declares (and the truth's seat)
  synthetic::Truth truth;
  bool systematic = true;
};

Scenario MakeScenario(const std::string& spec) {
  Scenario s;
  std::string name = spec;
  if (const auto plus = name.find("+white"); plus != std::string::npos) {
    s.systematic = false;
    name.erase(plus);
  }
  s.seat = model::BuiltinSeatDefinition("k36dm");
  if (name == "no-chutes") {
    s.seat.values[model::kSp] = 0.0;
  } else if (name.rfind("t2-offset-", 0) == 0) {
    s.seat.values[model::kEffThrust2Offset] = std::atof(name.c_str() + 10) * 1e-3;
  } else if (name != "zero-zero") {
    std::fprintf(stderr, "damping_study: unknown scenario %s\n", spec.c_str());
    std::exit(2);
  }
  return s;
}

// The record of SyntheticRecord with an added exponentially correlated
// error of sd `sd` (x m, z m, theta deg) over tau_s, per channel.
void AddSlowError(const std::array<double, 3>& sd, double tau_s, unsigned seed, digitised::Record* rec) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::array<double, 3> e{};
  for (int c = 0; c < 3; ++c) e[c] = sd[c] * n01(rng);
  double t_prev = rec->samples.empty() ? 0.0 : rec->samples.front().t_s;
  for (auto& d : rec->samples) {
    const double a = std::exp(-(d.t_s - t_prev) / tau_s);
    t_prev = d.t_s;
    for (int c = 0; c < 3; ++c) e[c] = a * e[c] + std::sqrt(1.0 - a * a) * sd[c] * n01(rng);
    d.x_m += e[0];
    d.z_m += e[1];
    d.theta_deg += e[2];
  }
}

double PeakPitchRate(const synthetic::Truth& truth) {
  std::vector<double> t;
  for (int i = 0; i <= 1500; ++i) t.push_back(i * 1e-3);
  model::SimOptions opt;
  opt.t_end_s = 1.501;
  const auto sim = model::Simulate<double>(*truth.seat, truth.p, truth.flight, truth.extra, t, opt);
  double peak = 0.0;
  for (std::size_t k = 1; k < sim.samples.size(); ++k) {
    if (sim.samples[k].phase == model::Phase::kDescent) break;
    peak = std::max(peak, std::abs(sim.samples[k].theta_rad - sim.samples[k - 1].theta_rad) / 1e-3);
  }
  return peak;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: damping_study SEEDS SCENARIO...\n");
    return 2;
  }
  const int seeds = std::atoi(argv[1]);
  const std::array<double, 3> slow = identify::kEjectidDigitiserSystematicSd;
  const double tau = identify::kEjectidDigitiserSystematicTauS;
  std::printf(
      "| scenario | peak pitch rate, rad/s | C_D mean | rms error | mean sigma | rms z | within 15 %% | "
      "determined |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (int a = 2; a < argc; ++a) {
    Scenario sc = MakeScenario(argv[a]);
    model::Flight flight;
    flight.altitude_m = 2.6;
    sc.truth = synthetic::OffNominalTruth(sc.seat, flight);
    sc.truth.p[model::kDampCD] = 2.2;
    const double cd_true = sc.truth.p[model::kDampCD];
    double sum = 0, sum_e2 = 0, sum_sd = 0, sum_z2 = 0;
    int within = 0, determined = 0, n = 0;
    for (int s = 1; s <= seeds; ++s) {
      // White noise of x, z 1 mm (twice the digitiser's 0.50 / 0.45 mm RMS on its test film,
      // docs/accuracy/digitise.md) and pitch 0.03 deg (its 0.028).
      identify::IdentifyRequest req = synthetic::DeclaredRequest(
          "damping", sc.seat, flight, 0.0,
          synthetic::SyntheticRecord(sc.truth, 3000 + s, synthetic::Noise{1e-3, 1e-3, 0.03}));
      if (sc.systematic) {
        AddSlowError(slow, tau, 7000 + s, &req.record);
        req.systematic_sd = slow;
        req.systematic_tau_s = tau;
      } else {
        req.systematic_sd = std::array<double, 3>{0.0, 0.0, 0.0};
      }
      req.diagnose = false;
      const identify::IdentifyOutcome o = identify::Identify(req);
      if (s == 1 && std::getenv("DAMPING_STUDY_VERBOSE")) {
        for (const auto& d : o.uncertainty.undetermined)
          std::fprintf(stderr, "  %s: %s\n", argv[a], d.words.c_str());
        for (std::size_t k = 0; k < o.nominal.free.size(); ++k)
          std::fprintf(stderr, "  %s %g +- %g\n", identify::InfoOf(o.nominal.free[k], 0).name.c_str(),
                       o.nominal.values[o.nominal.free[k]], std::sqrt(o.uncertainty.cov(k, k)));
      }
      for (std::size_t k = 0; k < o.nominal.free.size(); ++k) {
        if (o.nominal.free[k] != model::kDampCD) continue;
        const double v = o.nominal.values[model::kDampCD];
        const double sd = std::sqrt(o.uncertainty.cov(k, k));
        sum += v;
        sum_e2 += (v - cd_true) * (v - cd_true);
        sum_sd += sd;
        sum_z2 += (v - cd_true) * (v - cd_true) / (sd * sd);
        within += std::abs(v - cd_true) <= 0.15 * cd_true;
        determined += o.uncertainty.determined[k];
        ++n;
      }
    }
    std::printf("| %s | %.2f | %.3f | %.1f %% | %.1f %% | %.2f | %d of %d | %d of %d |\n", argv[a],
                PeakPitchRate(sc.truth), sum / n, 100.0 * std::sqrt(sum_e2 / n) / cd_true,
                100.0 * sum_sd / n / cd_true, std::sqrt(sum_z2 / n), within, n, determined, n);
    std::fflush(stdout);
  }
  return 0;
}
