#pragma once
// The calibration report: the human-readable, self-contained HTML page that
// test engineers and reviewers read and sign. Plots first (film against
// model, residuals, correlations, loads), then the numbers behind them.
//
// It is built from a run folder that `identify` wrote (see run_folder/run_folder.h for
// what is required and what is optional): report.json, residuals.csv,
// digitised.csv, and where present trajectory_nominal.csv,
// trajectory_final.csv, events.csv and frames/*.png. Every optional part
// that is missing is reported as "not available".

#include <filesystem>
#include <string>

#include "run_folder/run_folder.h"

namespace ejectid::reports {

// The whole page for an already-read run folder. Plots are drawn by
// gnuplot (reports/gnuplot.h); a plot gnuplot cannot draw is replaced by a
// visible note, so the rest of the report still stands.
std::string RenderCalibrationReport(const run_folder::RunFolder& run);

// Reads `run_dir` and writes `run_dir/report.html` atomically (temporary
// name, then rename). Throws ejectid::InputError naming the file and field
// when report.json or a required CSV is missing or malformed.
void WriteCalibrationReport(const std::filesystem::path& run_dir);

}  // namespace ejectid::reports
