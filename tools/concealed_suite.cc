// The concealed-effect suite: every truth effect at its default size over
// seeds, plus null cases; prints the confusion matrix and the false-alarm
// rate as Markdown (docs/accuracy/diagnosis.md is its output).
//   build/tests/diagnosis/concealed_suite [SEEDS_PER_EFFECT] [NULL_SEEDS] [FIRST_SEED]

#include <cstdio>
#include <cstdlib>
#include <map>

#include "synthetic/concealed.h"

int main(int argc, char** argv) {
  using namespace ejectid;
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 3;
  const int null_seeds = argc > 2 ? std::atoi(argv[2]) : 10;
  const int first = argc > 3 ? std::atoi(argv[3]) : 101;
  std::map<std::string, std::map<std::string, int>> confusion;
  int right = 0, concealed = 0, false_alarms = 0;
  std::printf("| truth | seed | expected | named | s | pitch RMS before -> after (deg) |\n|---|---|---|---|---|---|\n");
  for (const auto& e : synthetic::TruthEffects()) {
    const int n = e.id == "none" ? null_seeds : seeds;
    for (int s = 1; s <= n; ++s) {
      const synthetic::ConcealedOutcome o = synthetic::RunConcealed(e.id, e.default_value, first - 1 + s);
      confusion[o.expected][o.named]++;
      if (e.id == "none") {
        if (o.named != "none") ++false_alarms;
      } else {
        ++concealed;
        if (o.named == o.expected) ++right;
      }
      std::printf("| %s | %d | %s | %s | %.0f | %.3f -> %.3f |\n", e.id.c_str(), first - 1 + s,
                  o.expected.c_str(), o.named.c_str(), o.seconds, o.rms_nominal[2], o.rms_final[2]);
      std::fflush(stdout);
    }
  }
  std::printf("\nConfusion (rows: expected, columns: named)\n\n");
  for (const auto& [exp, row] : confusion) {
    std::printf("- %s:", exp.c_str());
    for (const auto& [named, count] : row) std::printf(" %s x%d", named.c_str(), count);
    std::printf("\n");
  }
  std::printf("\nright effect named: %d of %d concealed cases (%.0f %%); false alarms: %d of %d null cases\n",
              right, concealed, concealed ? 100.0 * right / concealed : 0.0, false_alarms, null_seeds);
  return 0;
}
