// One concealed case at the digitised level, for a look at it:
//   one_case EFFECT [VALUE] [SEED] [NAME=MEAN+-SD]   (VALUE "" for the default)
// (the last a prior from elsewhere, as `ejectid identify --prior`); the run
// folder is written where EJECTID_CONCEALED_OUT says.
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "synthetic/concealed.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: one_case EFFECT [VALUE] [SEED] [NAME=MEAN+-SD]\n");
    return 2;
  }
  const auto* e = ejectid::synthetic::FindTruthEffect(argv[1]);
  if (!e) {
    std::fprintf(stderr, "one_case: unknown effect '%s'\n", argv[1]);
    return 2;
  }
  const double v =
      argc > 2 && argv[2][0] != '\0' ? std::atof(argv[2]) : e->default_value;  // "" for the default
  std::vector<ejectid::identify::PriorSpec> priors;
  try {
    if (argc > 4) priors.push_back(ejectid::identify::ParsePriorSpec(argv[4], "one_case: prior"));
  } catch (const std::exception& err) {
    std::fprintf(stderr, "%s\n", err.what());
    return 2;
  }
  const auto o =
      ejectid::synthetic::RunConcealed(argv[1], v, argc > 3 ? std::atoi(argv[3]) : 7, {}, {}, priors);
  std::printf("%s expected %s named %s in %.1f s\n%s\nrms nominal %.4f %.4f %.3f final %.4f %.4f %.3f\n",
              o.truth_id.c_str(), o.expected.c_str(), o.named.c_str(), o.seconds, o.verdict.c_str(),
              o.rms_nominal[0], o.rms_nominal[1], o.rms_nominal[2], o.rms_final[0], o.rms_final[1],
              o.rms_final[2]);
}
