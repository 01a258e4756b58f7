// Development probe (not a test): every library candidate's score, share of
// its own signature, refit and decision on one concealed case at the
// digitised level.
//   candidates_probe EFFECT[+EFFECT...] SEED [VALUE]
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <string>

#include "identify/diagnose.h"
#include "identify/identify.h"
#include "tests/diagnosis/concealed.h"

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
  cli::Truth truth = cli::NominalTruth(seat, flight, 0.0, 500.0);
  // EFFECT may be several joined by '+' (each at its default size then).
  for (std::size_t at = 0; id != "none" && at <= id.size();) {
    const std::size_t plus = std::min(id.find('+', at), id.size());
    const std::string one = id.substr(at, plus - at);
    const cli::TruthEffect* effect = cli::FindTruthEffect(one);
    if (!effect) {
      fprintf(stderr, "unknown truth effect %s\n", one.c_str());
      return 2;
    }
    const bool single = at == 0 && plus == id.size();
    cli::ApplyTruthEffect(*effect, single && argc > 3 ? atof(argv[3]) : effect->default_value,
                          &truth);
    at = plus + 1;
  }
  identify::IdentifyRequest req;
  req.case_id = "probe";
  req.seat = seat;
  req.flight = flight;
  req.declared_wind_mps = truth.declared_wind_mps;
  req.record = testing::SyntheticRecord(truth, seed, {});
  const identify::IdentifyOutcome o = identify::Identify(req);
  const identify::Diagnosis& d = o.diagnosis;
  printf("mismatch windows %zu severity %.3f\n", d.mismatch.size(),
         identify::MismatchSeverity(d.mismatch));
  for (const auto& c : d.candidates)
    printf("%-17s round-0 score %9.1f own %5.1f%% lr %8.1f round %d  %s: %s\n", c.id.c_str(), c.score,
           100 * c.distinguishable_ratio, c.lr, c.refit_round, c.decision.c_str(), c.reason.c_str());
  printf("%s\n", d.verdict.c_str());
}
