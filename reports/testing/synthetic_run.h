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

#include "reports/envelope_report.h"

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

// Forward simulations over speeds {0, 100, 200} m/s and banks {0, 90, 180}
// degrees at 30 m altitude, one trajectory CSV each in `dir`, plus
// `dir/bands.csv` for x_m, z_m and theta_deg. An inverted (bank 180) seat
// goes down: its minimum safe height is positive.
std::vector<EnvelopeCondition> WriteSyntheticEnvelope(const std::filesystem::path& dir);

// A minimal PNG (RGB, 8 bit, uncompressed deflate) for test frames.
std::string EncodePng(int width, int height, const std::vector<std::uint8_t>& rgb);

}  // namespace ejectid::reports::testing
