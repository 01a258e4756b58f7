// Development probe (not a test): every library candidate's score, share of
// its own signature, refit and decision on one concealed case at the
// digitised level.
//   candidates_probe EFFECT SEED [VALUE]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "identify/diagnose.h"
#include "identify/identify.h"
#include "synthetic/concealed.h"

using namespace ejectid;

int main(int argc, char** argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: candidates_probe EFFECT SEED [VALUE]\n");
    return 2;
  }
  const std::string id = argv[1];
  const unsigned seed = atoi(argv[2]);
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  model::Flight flight;
  flight.altitude_m = 2.6;
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, 0.0, 500.0);
  if (id != "none") {
    const synthetic::TruthEffect* effect = synthetic::FindTruthEffect(id);
    if (!effect) {
      fprintf(stderr, "unknown truth effect %s\n", id.c_str());
      return 2;
    }
    synthetic::ApplyTruthEffect(*effect, argc > 3 ? atof(argv[3]) : effect->default_value, &truth);
  }
  identify::IdentifyRequest req = synthetic::DeclaredRequest("probe", seat, flight, truth.declared_wind_mps,
                                                             synthetic::SyntheticRecord(truth, seed, {}));
  const identify::IdentifyOutcome o = identify::Identify(req);
  const identify::Diagnosis& d = o.diagnosis;
  printf("mismatch windows %zu severity %.3f\n", d.mismatch.size(), identify::MismatchSeverity(d.mismatch));
  for (const auto& c : d.candidates)
    printf("%-17s score %9.1f own %5.1f%% lr %8.1f round %d  %s: %s\n", c.id.c_str(), c.score,
           100 * c.distinguishable_ratio, c.lr, c.refit_round, identify::DecisionName(c.decision),
           c.reason.c_str());
  printf("%s\n", d.verdict.c_str());
}
