// libFuzzer target for the seat definition reader: any input parses or
// throws InputError; what parses has finite values within their bounds.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/input_error.h"
#include "model/seat_definition.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ejectid::model;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const SeatDefinition d = ParseSeatDefinition(text, "fuzz.yaml");
    const auto& infos = ParamInfos();
    for (int i = 0; i < kNumParams; ++i)
      if (!std::isfinite(d.values[i]) || d.values[i] < infos[i].lower || d.values[i] > infos[i].upper)
        std::abort();
  } catch (const ejectid::InputError&) {
  }
  return 0;
}
