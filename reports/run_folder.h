#pragma once
// What `identify` leaves in a run folder, read back for the report: the
// contract is ../shared/spec/case-format.md ("report.json") plus the keys
// and CSVs listed in calibration_report.h. Required parts throw
// ejectid::InputError naming the file and field; optional parts come back
// empty (std::nullopt, an empty vector) so the report can say
// "not available" instead of failing.

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ejectid::reports {

struct FlightSummary {
  double speed_mps = 0, alpha_deg = 0, pitch_deg = 0, bank_deg = 0;
  double altitude_m = 0;
  std::optional<double> wind_mps;  // headwind; nullopt: not measured
};

struct ParameterEstimate {
  std::string name;
  double value = 0;
  std::optional<double> sigma;      // corrected for residual autocorrelation
  std::optional<double> sigma_raw;  // straight from the fit's Jacobian
  std::string unit;
  std::optional<double> ci95_lo, ci95_hi;
  std::optional<double> nominal;
  bool determined = true;
};

struct FixedParameter {
  std::string name;
  double value = 0;
  std::string unit;
};

struct Correlation {
  std::vector<std::string> names;
  std::vector<std::vector<double>> matrix;  // square, names.size() rows
};

struct Undetermined {
  std::vector<std::string> parameters;
  std::string direction;  // the near-null direction, in words
};

struct MismatchWindow {
  std::string channel;  // x_m, z_m or theta_deg
  double t_start_s = 0, t_end_s = 0;
  std::string phase, reason;
};

struct EffectAdded {
  std::string id, explanation;
  std::vector<ParameterEstimate> parameters;
  std::map<std::string, double> rms_after;
  std::optional<double> delta_bic;
};

struct Candidate {
  std::string id, physics;
  std::optional<double> score, p_value;
  std::optional<bool> distinguishable;
  std::string decision, reason;
};

struct Fallback {
  std::string description, axis, unit;
  std::optional<double> t_start_s, t_end_s, size;
};

struct Event {
  std::string event;
  double t_s = 0;
};

struct Loads {
  std::optional<double> peak_nz_g, peak_nx_g, dri;
  std::optional<double> fin_min_distance_m, fin_min_t_s;
};

// report.json. Only `format`, `case` and `fit` are required; everything
// else is optional and left empty when absent.
struct RunReport {
  std::string format, case_id, seat;
  std::optional<FlightSummary> flight;
  std::optional<bool> converged;
  std::optional<int> n_obs;
  std::map<std::string, double> rms;
  std::vector<ParameterEstimate> parameters;
  std::vector<FixedParameter> fixed;
  std::optional<Correlation> correlation;
  std::vector<Undetermined> undetermined;
  std::optional<int> multistart_starts, multistart_agreed;
  std::string fit_message;
  std::vector<MismatchWindow> mismatch;
  std::vector<EffectAdded> effects_added;
  std::vector<Candidate> candidates;
  std::optional<Fallback> fallback;
  // diagnosis.outcome: adequate, effects, fallback or unexplained; empty in a
  // report.json from before it or from elsewhere.
  std::string outcome;
  std::string verdict;
  std::vector<Event> events;
  std::optional<Loads> loads;
};

struct ResidualRow {
  std::string fit;  // nominal, after_<effect_id>, with_fallback_load, final
  double t_s = 0;
  std::string channel;  // x_m, z_m or theta_deg
  double measured = 0, simulated = 0, residual = 0, standardised = 0;
  std::string phase;
};

// One row of trajectory_<fit>.csv: point C in world W, z up. The angles
// are NaN where the file leaves them blank (under the parachute).
struct TrajectoryRow {
  double t_s = 0;
  std::string phase;
  double x_m = 0, y_m = 0, z_m = 0;
  double theta_deg = 0, phi_deg = 0, psi_deg = 0;
  double vx_mps = 0, vz_mps = 0;
  double nx_g = 0, nz_g = 0;
  double fin_distance_m = 0, dri = 0;
};

struct DigitisedRow {
  double t_s = 0, x_m = 0, z_m = 0, theta_deg = 0;
  double sigma_x_m = 0, sigma_z_m = 0, sigma_theta_deg = 0;
  bool suspect = false;
};

struct RunFolder {
  std::filesystem::path dir;
  RunReport report;
  std::vector<ResidualRow> residuals;
  std::vector<DigitisedRow> digitised;
  std::optional<std::vector<TrajectoryRow>> trajectory_nominal;
  std::optional<std::vector<TrajectoryRow>> trajectory_final;
  std::vector<Event> events;  // events.csv, else report.json's events[]
  std::vector<std::filesystem::path> frames;  // frames/*.png, sorted
};

// One row of bands.csv: percentiles over a Monte Carlo sweep of one
// quantity (x_m, z_m, theta_deg, nz_g, fin_distance_m, ...) at one time.
struct BandRow {
  double t_s = 0;
  std::string quantity;
  double p05 = 0, p50 = 0, p95 = 0;
};

// report.json from text; `name` is used in error messages.
RunReport ParseRunReport(const std::string& text, const std::string& name);

// Required: report.json, residuals.csv, digitised.csv. Optional:
// trajectory_nominal.csv, trajectory_final.csv, events.csv, frames/.
// An optional file that is present but malformed still throws.
RunFolder ReadRunFolder(const std::filesystem::path& dir);

// A trajectory CSV (the columns of TrajectoryRow, times increasing), and
// bands.csv (`t_s,quantity,p05,p50,p95`, p05 <= p50 <= p95). Both throw
// InputError naming file:line and column.
std::vector<TrajectoryRow> ReadTrajectoryCsv(const std::filesystem::path& file);
std::vector<BandRow> ReadBandsCsv(const std::filesystem::path& file);

}  // namespace ejectid::reports
