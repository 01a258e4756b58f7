#pragma once
// A synthetic run folder shaped like what `identify` writes (report.json,
// residuals.csv, digitised.csv, trajectories, events, frames), so that the
// report can be built and checked before and apart from a real fit. The
// motion is a plausible ground ejection: rails, rocket, ballistic flight,
// with a late pitch-down the nominal model misses.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ejectid::reports::testing {

struct SyntheticRunOptions {
  // false: only what the spec requires (report.json with format, case and
  // fit.parameters; residuals.csv; digitised.csv). No trajectories, events,
  // frames, correlations, diagnosis or loads.
  bool with_optional_parts = true;
  std::uint32_t seed = 7;  // measurement noise
};

// Creates `dir` if needed and writes the run folder into it.
void WriteSyntheticRun(const std::filesystem::path& dir, const SyntheticRunOptions& options = {});

// A minimal PNG (RGB, 8 bit, uncompressed deflate) for test frames.
std::string EncodePng(int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace ejectid::reports::testing
