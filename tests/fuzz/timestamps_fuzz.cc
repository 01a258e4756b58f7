// libFuzzer target for the timestamps.csv reader. Any input must either
// parse or throw InputError; what parses must obey the reader's promises
// (frames >= 0 and increasing, times finite, |t| <= 1e9 and increasing) and
// read back the same when written again with every digit.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "case/case_file.h"
#include "common/input_error.h"
#include "common/text.h"
#include "tests/fuzz/fuzz_check.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using ejectid::fuzz::Check;
  using namespace ejectid::cases;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<FrameTimestamp> ts;
  try {
    ts = ParseTimestamps(text, "fuzz.csv");
  } catch (const ejectid::InputError&) {
    return 0;
  }
  Check(!ts.empty(), "a parsed file has rows");
  std::string written = "frame,t_s\n";
  for (size_t i = 0; i < ts.size(); ++i) {
    Check(ts[i].frame >= 0, "frames >= 0");
    Check(std::isfinite(ts[i].t_s) && std::abs(ts[i].t_s) <= ejectid::kMaxInputMagnitude,
          "times finite and bounded");
    Check(i == 0 || (ts[i].frame > ts[i - 1].frame && ts[i].t_s > ts[i - 1].t_s),
          "frames and times strictly increase");
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, ts[i].t_s);
    written += std::to_string(ts[i].frame) + "," + std::string(buf, r.ptr) + "\n";
  }
  std::vector<FrameTimestamp> back;
  try {
    back = ParseTimestamps(written, "rewritten.csv");
  } catch (const ejectid::InputError&) {
    Check(false, "written form reads back");
  }
  Check(back.size() == ts.size(), "round trip keeps every row");
  for (size_t i = 0; i < ts.size(); ++i)
    Check(back[i].frame == ts[i].frame && back[i].t_s == ts[i].t_s, "round trip keeps each row");
  return 0;
}
