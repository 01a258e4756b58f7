#include "synthetic/concealed.h"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <set>

#include "model/simulator.h"

namespace ejectid::synthetic {

digitised::Record SyntheticRecord(const synthetic::Truth& truth, unsigned seed, const Noise& noise,
                                  double duration_s) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<double> t_true;
  const int pre = 10;
  for (int i = -pre; i / truth.true_fps <= duration_s; ++i) t_true.push_back(i / truth.true_fps);
  model::SimOptions opt;
  opt.t_end_s = t_true.back() + 1e-3;
  const model::SimResult<double> sim =
      model::Simulate<double>(*truth.seat, truth.p, truth.flight, truth.extra, t_true, opt);
  digitised::Record rec;
  rec.case_id = "concealed";
  double prev = -1e9;
  for (std::size_t k = 0; k < sim.samples.size(); ++k) {
    const auto& s = sim.samples[k];
    if (s.phase == model::Phase::kDescent) break;
    digitised::Sample d;
    d.t_s = synthetic::DeclaredTime(truth, t_true[k]);
    if (d.t_s <= prev) continue;
    prev = d.t_s;
    d.x_m = s.p_WC(0) + noise.x_m * n01(rng);
    d.z_m = s.p_WC(2) + noise.z_m * n01(rng);
    d.theta_deg = s.theta_rad * 180.0 / M_PI + noise.theta_deg * n01(rng);
    d.sigma_x_m = noise.x_m;
    d.sigma_z_m = noise.z_m;
    d.sigma_theta_deg = noise.theta_deg;
    rec.samples.push_back(d);
  }
  return rec;
}

synthetic::Truth OffNominalTruth(const model::SeatDefinition& seat, const model::Flight& flight,
                                 double wind_mps) {
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, wind_mps, 500.0);
  truth.p[model::kTI] *= 0.96;
  for (int k = model::kTII0; k <= model::kTII5; ++k) truth.p[k] *= 1.05;
  return truth;
}

identify::IdentifyRequest DeclaredRequest(const std::string& case_id, const model::SeatDefinition& seat,
                                          const model::Flight& flight, double declared_wind_mps,
                                          digitised::Record record) {
  identify::IdentifyRequest req;
  req.case_id = case_id;
  req.seat = seat;
  req.flight = flight;
  req.declared_wind_mps = declared_wind_mps;
  req.record = std::move(record);
  return req;
}

ConcealedOutcome RunConcealed(const std::string& truth_id, double value, unsigned seed, const Noise& noise,
                              const std::function<void(digitised::Record*)>& distort,
                              const std::vector<identify::PriorSpec>& priors) {
  const auto t0 = std::chrono::steady_clock::now();
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, 0.0, 500.0);
  const synthetic::TruthEffect* effect = synthetic::FindTruthEffect(truth_id);
  ConcealedOutcome out;
  out.truth_id = truth_id;
  out.expected = effect ? effect->expected_library_id : "?";
  if (effect && truth_id != "none") synthetic::ApplyTruthEffect(*effect, value, &truth);
  identify::IdentifyRequest req = DeclaredRequest(
      "concealed-" + truth_id, seat, flight, truth.declared_wind_mps, SyntheticRecord(truth, seed, noise));
  if (distort) distort(&req.record);
  req.priors = priors;
  const identify::IdentifyOutcome o = identify::Identify(req);
  if (const char* dir = std::getenv("EJECTID_CONCEALED_OUT")) {  // for a look at one case
    std::filesystem::create_directories(dir);
    identify::WriteRunFolder(req, o, dir);
  }
  out.verdict = o.diagnosis.verdict;
  // Every effect kept (and the fallback), so that a spurious second effect
  // beside the right one counts as wrong.
  std::set<std::string> named;
  for (const auto& a : o.diagnosis.added) named.insert(a.id);
  if (o.diagnosis.fallback.used)
    named.insert(synthetic::FallbackLabel({truth_id}, o.diagnosis.fallback.t_centre_s));
  if (o.diagnosis.outcome == identify::Outcome::kUnexplained) named.insert("unexplained");
  out.named = synthetic::JoinEffectIds(named);
  out.rms_nominal = identify::PhysicalRms(o.film, o.nominal.eval);
  // The fallback's localised load is not part of the final model; its own
  // fit says how much of the mismatch it takes.
  out.rms_final = o.diagnosis.fallback.used ? o.diagnosis.fallback.rms_after
                                            : identify::PhysicalRms(o.film, o.diagnosis.final_fit.eval);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace ejectid::synthetic
