#pragma once
// The forward simulation as a page to look at (`ejectid simulate`'s
// simulation.html): the trajectory z(x), x, z and pitch against time, the
// loads on the occupant and the DRI, with the 5/50/95 % bands of the
// parameter draws where the run made them. Self-contained, A4-printable.

#include <filesystem>
#include <string>
#include <vector>

namespace ejectid::reports {

struct SimulationFacts {
  std::string seat;    // the seat definition's name
  std::string params;  // where the parameters came from ("nominal", a fitted.json)
  double speed_mps = 0, altitude_m = 0, bank_deg = 0, wind_mps = 0;
  std::string bands_note;  // what the bands leave out (model::BandsNote); empty: nothing
};

// Reads `dir/trajectory.csv`, `dir/events.csv` and, when present,
// `dir/bands.csv`, and writes `dir/simulation.html` atomically. Throws
// InputError naming the file and line of a malformed CSV.
void WriteSimulationReport(const std::filesystem::path& dir, const SimulationFacts& facts);

}  // namespace ejectid::reports
