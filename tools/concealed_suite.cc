// The concealed-effect suite: every truth effect at its default size over
// seeds, plus null cases; prints the confusion matrix and the false-alarm
// rate as Markdown (docs/accuracy/diagnosis.md is its output).
//   build/tools/concealed_suite [SEEDS_PER_EFFECT] [NULL_SEEDS] [FIRST_SEED]

#include <cstdio>
#include <cstdlib>

#include "synthetic/concealed.h"
#include "tools/suite_tally.h"

int main(int argc, char** argv) {
  using namespace ejectid;
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 3;
  const int null_seeds = argc > 2 ? std::atoi(argv[2]) : 10;
  const int first = argc > 3 ? std::atoi(argv[3]) : 101;
  tools::SuiteTally tally;
  std::printf(
      "| truth | seed | expected | named | s | pitch RMS before -> after (deg) "
      "|\n|---|---|---|---|---|---|\n");
  for (const auto& e : synthetic::TruthEffects()) {
    const int n = e.id == "none" ? null_seeds : seeds;
    for (int s = 1; s <= n; ++s) {
      const synthetic::ConcealedOutcome o = synthetic::RunConcealed(e.id, e.default_value, first - 1 + s);
      tally.Add(o.expected, o.named, e.id == "none");
      std::printf("| %s | %d | %s | %s | %.0f | %.3f -> %.3f |\n", e.id.c_str(), first - 1 + s,
                  o.expected.c_str(), o.named.c_str(), o.seconds, o.rms_nominal[2], o.rms_final[2]);
      std::fflush(stdout);
    }
  }
  tally.Print();
  return 0;
}
