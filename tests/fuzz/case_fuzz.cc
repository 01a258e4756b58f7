// libFuzzer target for the case.yaml reader. Any input must either parse
// or throw InputError (no yaml-cpp exception, no crash); what parses must
// obey the spec's checks and write back to text that reads as the same case.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "case/case_file.h"
#include "common/input_error.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using ejectid::fuzz::Check;
  using namespace ejectid::cases;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Case c;
  try {
    c = ParseCase(text, "fuzz.yaml");
  } catch (const ejectid::InputError&) {
    return 0;
  }
  Check(c.survey.size() >= 4, "at least 4 survey targets");
  Check(!c.targets.empty(), "at least one seat target");
  Check(c.fps > 0 && std::isfinite(c.fps), "fps > 0");
  for (const SurveyTarget& t : c.survey) Check(t.radius_m > 0, "survey radius > 0");
  const std::string written = FormatCase(c);
  Case back;
  try {
    back = ParseCase(written, "rewritten.yaml");
  } catch (const ejectid::InputError& e) {
    std::fprintf(stderr, "written form does not read back: %s\n%s\n", e.what(), written.c_str());
    std::abort();
  }
  Check(back.id == c.id && back.seat == c.seat && back.film_file == c.film_file,
        "round trip keeps the strings");
  Check(back.fps == c.fps && back.ignition_frame == c.ignition_frame, "round trip keeps film");
  Check(back.survey.size() == c.survey.size(), "round trip keeps the survey");
  for (size_t i = 0; i < c.survey.size(); ++i)
    Check(back.survey[i].name == c.survey[i].name && back.survey[i].x_m == c.survey[i].x_m &&
              back.survey[i].z_m == c.survey[i].z_m && back.survey[i].u_px == c.survey[i].u_px,
          "round trip keeps each survey target");
  Check(back.flight.wind_mps == c.flight.wind_mps, "round trip keeps the wind");
  Check(FormatCase(back) == written, "written form is stable");
  return 0;
}
