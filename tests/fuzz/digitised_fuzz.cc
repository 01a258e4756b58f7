// libFuzzer target for the digitised CSV reader. Any input must either
// parse or throw InputError; what parses must obey the format's invariants
// and its written form must be stable (write, read, write: same text).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/input_error.h"
#include "digitised/digitised_csv.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using ejectid::fuzz::Check;
  using namespace ejectid::digitised;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Record r;
  try {
    r = ParseDigitised(text, "fuzz.csv");
  } catch (const ejectid::InputError&) {
    return 0;
  }
  Check(!r.samples.empty(), "a parsed record has samples");
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const Sample& s = r.samples[i];
    Check(std::isfinite(s.t_s) && std::isfinite(s.x_m) && std::isfinite(s.z_m) && std::isfinite(s.theta_deg),
          "values are finite");
    Check(s.sigma_x_m > 0 && s.sigma_z_m > 0 && s.sigma_theta_deg > 0, "sigmas are > 0");
    Check(i == 0 || s.t_s > r.samples[i - 1].t_s, "times strictly increase");
  }
  if (r.pose) {
    Check(r.pose->targets.size() >= 2 && r.pose->targets.size() <= 32, "a pose has 2 to 32 targets");
    for (const Sample& s : r.samples) {
      Check((static_cast<std::uint64_t>(s.pose_targets) >> r.pose->targets.size()) == 0,
            "pose targets are the pose's own");
      Check(s.pose_targets == 0 || __builtin_popcount(s.pose_targets) >= 2, "a pose is fitted to 2 or more");
    }
  } else {
    for (const Sample& s : r.samples) Check(s.pose_targets == 0, "no pose targets without a pose");
  }
  const std::string written = FormatDigitised(r);
  Record back;
  try {
    back = ParseDigitised(written, "rewritten.csv");
  } catch (const ejectid::InputError& e) {
    std::fprintf(stderr, "written form does not read back: %s\n%s\n", e.what(), written.c_str());
    std::abort();
  }
  Check(back.samples.size() == r.samples.size(), "round trip keeps every sample");
  Check(back.case_id == r.case_id, "round trip keeps the case id");
  Check(FormatDigitised(back) == written, "written form is stable");
  return 0;
}
