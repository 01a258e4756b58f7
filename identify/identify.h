#pragma once
// `ejectid identify` without the film: a digitised record and a case's
// flight in, the nominal fit, its uncertainty, the diagnosis and the run
// folder's files out (report.json, fitted.json, residuals.csv,
// trajectory_nominal.csv, trajectory_final.csv, events.csv, digitised.csv).

#include <filesystem>
#include <string>
#include <vector>

#include "digitised/digitised_csv.h"
#include "identify/diagnose.h"
#include "model/flight.h"
#include "model/seat_definition.h"

namespace ejectid::identify {

struct IdentifyRequest {
  std::string case_id;
  model::SeatDefinition seat;
  model::Flight flight;
  std::optional<double> declared_wind_mps;  // nullopt: unknown, freed
  digitised::Record record;
  std::vector<std::string> free;            // empty: the default set
  std::vector<std::pair<std::string, double>> fix;  // NAME=VALUE, also removes from free
  bool diagnose = true;
  int multistart = 0;
};

// The default free set of a nominal fit (~12 parameters).
std::vector<std::string> DefaultFree(bool wind_unknown);

struct IdentifyOutcome {
  Film film;
  FitResult nominal;
  Uncertainty uncertainty;  // of the nominal fit
  Uncertainty final_uncertainty;
  Diagnosis diagnosis;
  bool diagnosed = false;
  std::vector<std::pair<std::string, double>> events;  // of the final fit
};

// Throws InputError naming the option for an unknown --free/--fix name, or
// the digitised file when no sample falls in the modelled span.
IdentifyOutcome Identify(const IdentifyRequest& request);

// Writes the run folder (atomically, file by file).
void WriteRunFolder(const IdentifyRequest& request, const IdentifyOutcome& outcome,
                    const std::filesystem::path& dir);

}  // namespace ejectid::identify
