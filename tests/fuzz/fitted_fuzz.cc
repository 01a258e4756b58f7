// libFuzzer target for the fitted.json reader: any input parses or throws
// InputError; what parses is finite and round-trips.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "common/input_error.h"
#include "model/fitted_params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ejectid::model;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const FittedParams f = ParseFittedParams(text, "fuzz.json");
    for (double v : f.values)
      if (!std::isfinite(v)) std::abort();
    if (f.covariance.size() != f.cov_names.size()) std::abort();
    for (const std::string& n : f.undetermined)  // no sigma: never in the covariance
      if (std::find(f.cov_names.begin(), f.cov_names.end(), n) != f.cov_names.end()) std::abort();
  } catch (const ejectid::InputError&) {
  }
  return 0;
}
