// `ejectid report DIR`: rebuilds DIR/report.html from a run's outputs, e.g.
// after editing report.json by hand or with a newer version of the report.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "reports/calibration_report.h"

namespace ejectid::cli {

void RegisterReport(CLI::App& app) {
  auto* cmd = app.add_subcommand("report", "Write the human-readable report (report.html) of a run folder");
  auto dir = std::make_shared<std::string>();
  cmd->add_option("DIR", *dir,
                  "run folder written by `ejectid identify` (report.json, residuals.csv, "
                  "digitised.csv, trajectories, events.csv, frames/)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->callback([dir] {
    reports::WriteCalibrationReport(*dir);
    std::cout << (std::filesystem::path(*dir) / "report.html").string() << "\n";
  });
}

}  // namespace ejectid::cli
