#include <cstdio>
#include <cstdlib>
#include "tests/diagnosis/concealed.h"
int main(int argc, char** argv) {
  auto* e = ejectid::cli::FindTruthEffect(argv[1]);
  double v = argc > 2 ? atof(argv[2]) : e->default_value;
  auto o = ejectid::testing::RunConcealed(argv[1], v, argc > 3 ? atoi(argv[3]) : 7);
  printf("%s expected %s named %s in %.1f s\n%s\nrms nominal %.4f %.4f %.3f final %.4f %.4f %.3f\n", o.truth_id.c_str(), o.expected.c_str(), o.named.c_str(), o.seconds, o.verdict.c_str(), o.rms_nominal[0], o.rms_nominal[1], o.rms_nominal[2], o.rms_final[0], o.rms_final[1], o.rms_final[2]);
}
