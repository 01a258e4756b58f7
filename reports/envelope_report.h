#pragma once
// The envelope report: forward simulations over a sweep of flight
// conditions (speeds and banks), side by side, for the question "where is
// this seat safe?": trajectories z(x), pitch, fin clearance, lateral drift,
// apex and minimum safe height against speed; and, where a Monte Carlo run
// left a bands.csv, the 5/50/95 % bands of each quantity.

#include <filesystem>
#include <string>
#include <vector>

namespace ejectid::reports {

struct EnvelopeCondition {
  std::string label;  // shown in legends and tables, e.g. "150 m/s, bank 60°"
  double speed_mps = 0;
  double bank_deg = 0;
  double altitude_m = 0;  // height of C0 above the ground at ignition
  // A trajectory CSV with the columns of trajectory_final.csv
  // (t_s,phase,x_m,y_m,z_m,theta_deg,...,fin_distance_m,dri).
  std::filesystem::path trajectory_csv;
  // Its bands.csv (`t_s,quantity,p05,p50,p95`) over drawn parameter sets;
  // empty: none drawn.
  std::filesystem::path bands_csv;
};

// What the report derives from one condition's trajectory.
struct EnvelopeSummary {
  double apex_z_m = 0;  // highest z of C
  double apex_t_s = 0;
  double lowest_z_m = 0;         // lowest z of C over the run
  double min_safe_height_m = 0;  // height above ground C0 needs so C never goes below it
  double fin_min_distance_m = 0;
  double fin_min_t_s = 0;
  double max_abs_y_m = 0;  // lateral deviation
  double peak_nz_g = 0, peak_dri = 0;
};
EnvelopeSummary SummariseTrajectory(const std::filesystem::path& trajectory_csv);

// Writes `dir/envelope.html` atomically. Draws each condition's bands when
// it has a bands_csv, and a sweep-wide dispersion section when
// `dir/bands.csv` exists (`t_s,quantity,p05,p50,p95`). Throws InputError
// naming the file and line of a malformed CSV, or when `conditions` is
// empty.
void WriteEnvelopeReport(const std::filesystem::path& dir, const std::vector<EnvelopeCondition>& conditions);

}  // namespace ejectid::reports
