#pragma once
// What the fuzz targets share: an invariant that must hold for every input
// the parser accepts; a violation aborts, which libFuzzer records as a crash.

#include <cstdio>
#include <cstdlib>

namespace ejectid::fuzz {

inline void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant violated: %s\n", what);
    std::abort();
  }
}

}  // namespace ejectid::fuzz
