#pragma once
// The run folder, one owner for its formats: the types of report.json and
// residuals.csv, their writers (what `identify` leaves) and their readers
// (what the report and the tools read back), and the readers of the
// trajectory, events, bands and digitiser QA files beside them. The types
// below define the format, field for field. Readers throw ejectid::InputError
// naming the file and field (or file:line); optional parts come back empty
// (std::nullopt, an empty vector) so the report can say "not available".

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/run.h"

namespace ejectid::run_folder {

// One value per channel, keyed x_m, z_m, theta_deg (NaN: not computed,
// written as null).
using ChannelValues = std::map<std::string, double>;

struct FlightSummary {
  double speed_mps = 0, alpha_deg = 0, pitch_deg = 0, bank_deg = 0;
  double altitude_m = 0;
  std::optional<double> wind_mps;  // headwind; nullopt: not measured
};

// Where a fitted value sits against its bounds: on one of them, the fit
// could not go where the film pointed.
enum class Bound { kNone, kLower, kUpper };

struct ParameterEstimate {
  std::string name;
  double value = 0;                 // NaN (null): a fit that failed
  std::optional<double> sigma;      // corrected for residual autocorrelation
  std::optional<double> sigma_raw;  // straight from the fit's Jacobian
  std::string unit;
  std::optional<double> ci95_lo, ci95_hi;  // written as ci95: [lo, hi] when both are set
  std::optional<double> nominal;
  std::optional<bool> determined;  // absent: determined
  // A film nuisance of a joint fit: which film (0 = the first) and its case.
  std::optional<int> film;
  std::string film_case;
  std::optional<Bound> at_bound;  // written as "lower", "upper" or null; absent: not said
};

struct FixedParameter {
  std::string name;
  double value = 0;
  std::string unit;
  std::optional<std::string> source;  // where the seat definition has it from
};

// A Gaussian prior the fit carried, against what the film says.
struct PriorCheck {
  std::string name;
  double mean = 0, sd = 0;
  std::string unit;
  double value = 0, sigma = 0;  // fitted with the prior
  double conflict_sigma = 0;    // the film alone from the prior's mean, in combined sigmas
};

// The records' slowly varying error counted in the sigmas (0: none).
struct SystematicError {
  double x_m = 0, z_m = 0, theta_deg = 0, tau_s = 0;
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
  std::string phase, reason;  // the phase by name ("I (rails)", ...)
};

struct EffectAdded {
  std::string id, explanation, meaning, prior_evidence;
  std::vector<ParameterEstimate> parameters;
  ChannelValues rms_after;
  std::optional<double> delta_bic, likelihood_ratio;
};

// What a film can show of a candidate's first parameter (report.json's
// diagnosis.candidates[].detectable).
struct Detectable {
  std::string parameter, unit;
  double sigma = 0;           // its sigma on this film beside the free parameters, to first order
  double smallest_named = 0;  // the |value - nominal| the diagnosis names 90 % of the time, to first order
};

struct Candidate {
  std::string id, physics;
  std::optional<double> score, p_value;
  std::optional<bool> distinguishable;
  std::optional<double> own_signature;  // |S~| / |S|
  std::string decision, reason;
  std::optional<double> likelihood_ratio;     // refitted candidates only
  std::optional<double> mismatch_left_share;  // measured candidates only
  std::optional<Detectable> detectable;       // none: no first-order size (the free parameters take it,
                                              // or it shows at second order only)
};

struct LoadComponent {
  std::string axis;
  double value = 0, sigma = 0;
  std::string unit;
};

struct Fallback {
  std::string description, axis, unit;
  std::optional<double> t_start_s, t_end_s, t_centre_s, size;
  std::vector<LoadComponent> components;
  std::optional<double> mismatch_left_share;
  ChannelValues rms_after;
};

struct Event {
  std::string event;
  double t_s = 0;
};

struct Loads {
  std::optional<double> peak_nz_g, peak_nx_g, dri;
  std::optional<double> fin_min_distance_m, fin_min_t_s;
};

// What a film's x, z, theta are: "C and pitch", or a rigid fit in the
// plane to seat targets seen from a camera.
struct Observation {
  std::string kind;
  std::optional<std::vector<double>> camera_m;  // x, y, z in world
  std::vector<std::string> targets;
};

// One film of the fit (report.json's films[]; one entry for a single film).
struct FilmSummary {
  int index = 0;
  std::string case_id;
  std::optional<FlightSummary> flight;
  std::optional<int> n_obs;
  ChannelValues rms, rms_final, noise_scale;
  std::vector<std::string> nuisances;
  std::optional<Observation> observation;
  std::string case_dir, digitised;  // where its case and record came from (empty: not said)
  std::optional<std::vector<MismatchWindow>> mismatch;  // under the joint nominal fit
  std::string files;  // its own files' folder, relative (films/<k>), empty for the first
};

// What the run was made from and by: a signed report traces to these.
struct TraceInput {
  std::string role;  // case.yaml, seat, film, digitised record, ... (of which case)
  std::string path;
  std::string sha256;  // hex; a folder: of its files' names and hashes, in name order
};
struct Trace {
  std::string tool, commit;  // version and git commit baked in at build time
  std::string command_line;
  std::string date_utc;  // when the run was made, ISO 8601
  std::vector<TraceInput> inputs;
};

// report.json. Only `format`, `case` and `fit.parameters` are required;
// everything else is optional and left empty when absent.
struct RunReport {
  std::string format = "ejectid-report/1", case_id, seat;
  std::optional<FlightSummary> flight;
  // fit
  std::optional<bool> converged;
  std::string fit_message;
  std::optional<int> n_obs, iterations;
  ChannelValues rms, noise_scale;
  // Per channel, the noise's correlation from sample to sample at lags 1, 2,
  // ... below the 10 ms its scale is measured at (the first film's; absent
  // when the fit kept the stated noise or that lag is one sample).
  std::map<std::string, std::vector<double>> noise_correlation;
  // Where the record's stated sigmas do not follow its noise along the film:
  // per channel, a factor on them (beside noise_scale) at each time, linear
  // between (the first film's; absent when the film-wide scale held).
  struct NoiseProfile {
    std::vector<double> t_s;
    std::map<std::string, std::vector<double>> factor;
  };
  std::optional<NoiseProfile> noise_profile;
  std::optional<SystematicError> systematic_error;
  std::optional<int> multistart_starts, multistart_agreed;
  std::vector<ParameterEstimate> parameters;
  std::vector<FixedParameter> fixed;
  std::optional<std::vector<PriorCheck>> priors;
  std::optional<Correlation> correlation;
  std::vector<Undetermined> undetermined;
  // diagnosis (present when has_diagnosis)
  bool has_diagnosis = false;
  std::vector<MismatchWindow> mismatch;
  std::string diagnosis_scope;  // a joint fit: what the diagnosis was run on
  std::vector<EffectAdded> effects_added;
  std::vector<Candidate> candidates;
  std::optional<Fallback> fallback;
  std::string verdict;
  std::optional<bool> diagnosis_run;
  // adequate, effects, fallback or unexplained; empty when not diagnosed.
  std::string outcome;
  std::vector<Event> events;
  std::optional<Loads> loads;
  std::vector<FilmSummary> films;
  std::optional<Trace> trace;
};

// The digitiser's QA summary (digitise_qa.txt), as far as it is recognised:
// every line is kept, and the figures of the lines known are picked out.
struct FilmQa {
  std::vector<std::string> lines;
  std::optional<int> survey_targets;
  std::optional<double> calib_rms_px, calib_max_px, calib_rms_mm, calib_max_mm;
  std::string ignition;  // the ignition line's text after "ignition frame: "
  std::optional<int> frames_read, frames_announced, frames_unreadable, measured, suspect;
  std::optional<double> target_noise_px;
  std::vector<int> duplicate_frames, dropped_after_frames;
  std::vector<std::pair<std::string, int>> not_measured;  // reason, frames
  std::vector<std::string> notes;
};
FilmQa ParseFilmQa(const std::string& text);

struct ResidualRow {
  std::string fit;  // nominal, after_<effect_id>, with_fallback_load, final
  double t_s = 0;
  std::string channel;  // x_m, z_m or theta_deg
  double measured = 0, simulated = 0;
  double residual = 0;      // simulated - measured
  double standardised = 0;  // whitened residual, in sigmas
  std::string phase;        // 1..4 (I rails ... IV descent)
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
  std::vector<Event> events;                  // events.csv, else report.json's events[]
  std::vector<std::filesystem::path> frames;  // frames/*.png, sorted
  std::optional<FilmQa> qa;                   // digitise_qa.txt, when the film was digitised
};

// One row of bands.csv: percentiles over a Monte Carlo sweep of one
// quantity (x_m, z_m, theta_deg, nz_g, fin_distance_m, ...) at one time.
struct BandRow {
  double t_s = 0;
  std::string quantity;
  double p05 = 0, p50 = 0, p95 = 0;
};

// report.json's text (two-space indent, keys in order, a final newline).
std::string FormatRunReport(const RunReport& report);
// Writes report.json atomically.
void WriteRunReport(const RunReport& report, const std::filesystem::path& file);
// report.json from text; `name` is used in error messages.
RunReport ParseRunReport(const std::string& text, const std::string& name);

// residuals.csv (fit,t_s,channel,measured,simulated,residual,standardised,phase),
// written atomically.
void WriteResidualsCsv(const std::vector<ResidualRow>& rows, const std::filesystem::path& file);
std::vector<ResidualRow> ReadResidualsCsv(const std::filesystem::path& file);

// Every file and folder `identify` writes into a run folder, report.json
// (whose presence marks a complete folder) first: what --force removes
// before a new run.
std::vector<std::filesystem::path> RunFolderOutputs();

// Required: report.json, residuals.csv, digitised.csv. Optional:
// trajectory_nominal.csv, trajectory_final.csv, events.csv, frames/.
// An optional file that is present but malformed still throws.
RunFolder ReadRunFolder(const std::filesystem::path& dir);

// A trajectory CSV (trajectory_nominal.csv, trajectory_final.csv, and
// `simulate`'s trajectory.csv): t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,
// psi_deg,vx_mps,vz_mps,nx_g,nz_g,fin_distance_m,dri, a row per sample of
// `run`. Positions of point C (phase IV: the pilot, whose attitude is not
// modelled: those columns are empty). Written atomically.
void WriteTrajectoryCsv(const model::DenseRun& run, const std::filesystem::path& file);
// events.csv (`event,t_s`), the run's events in order.
void WriteEventsCsv(const model::SimResult<double>& sim, const std::filesystem::path& file);

// A trajectory CSV (the columns of TrajectoryRow, times increasing), and
// bands.csv (`t_s,quantity,p05,p50,p95`, p05 <= p50 <= p95). Both throw
// InputError naming file:line and column.
std::vector<TrajectoryRow> ReadTrajectoryCsv(const std::filesystem::path& file);
std::vector<BandRow> ReadBandsCsv(const std::filesystem::path& file);
// events.csv (`event,t_s`), in the file's order.
std::vector<Event> ReadEventsCsv(const std::filesystem::path& file);

}  // namespace ejectid::run_folder
