// Coverage of the stated 95 % intervals on digitised data with known
// Gaussian noise: over SEEDS records of one off-nominal 0-0 truth, how often
// each determined free model parameter's interval contains the truth.
//   build/tools/coverage_study [SEEDS]

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

#include "identify/fit.h"
#include "synthetic/concealed.h"

int main(int argc, char** argv) {
  using namespace ejectid;
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 30;
  const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  const synthetic::Truth truth = synthetic::OffNominalTruth(seat, flight);
  std::map<std::string, std::pair<int, int>> hits;  // name -> (covered, counted)
  std::map<std::string, double> sum_z2;
  int total = 0, covered = 0;
  for (int s = 1; s <= seeds; ++s) {
    identify::IdentifyRequest req = synthetic::DeclaredRequest(
        "coverage", seat, flight, 0.0, synthetic::SyntheticRecord(truth, 1000 + s, synthetic::Noise{}));
    req.diagnose = false;
    const identify::IdentifyOutcome o = identify::Identify(req);
    for (std::size_t k = 0; k < o.nominal.free.size(); ++k) {
      const int g = o.nominal.free[k];
      if (g >= model::kNumParams || !o.uncertainty.determined[k]) continue;
      const std::string name = identify::InfoOf(g, 0).name;
      const double sd = std::sqrt(o.uncertainty.cov(k, k));
      const double z = (o.nominal.values[g] - truth.p[g]) / sd;
      const bool in = std::abs(z) <= 1.96;
      hits[name].first += in;
      hits[name].second += 1;
      sum_z2[name] += z * z;
      covered += in;
      ++total;
    }
  }
  std::printf("| parameter | covered | of | rms z |\n|---|---|---|---|\n");
  for (const auto& [name, h] : hits)
    std::printf("| %s | %d | %d | %.2f |\n", name.c_str(), h.first, h.second,
                std::sqrt(sum_z2[name] / h.second));
  std::printf("\nall determined model parameters: %d of %d intervals cover the truth (%.1f %%)\n", covered,
              total, 100.0 * covered / std::max(total, 1));
  return 0;
}
