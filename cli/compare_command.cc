// ejectid compare RUN_A RUN_B: two run folders side by side on one page.

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "common/input_error.h"
#include "reports/compare_report.h"

namespace ejectid::cli {

void RegisterCompare(CLI::App& app) {
  struct Args {
    std::string a, b, out = "compare.html";
    bool force = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub =
      app.add_subcommand("compare",
                         "Compare two run folders: parameter differences in sigmas, trajectories and "
                         "residuals overlaid (HTML)");
  sub->add_option("RUN_A", args->a, "run folder written by `ejectid identify`")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("RUN_B", args->b, "the run folder to set against it")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--out", args->out, "the page to write")->capture_default_str();
  sub->add_flag("--force", args->force, "replace an existing page");
  sub->callback([args] {
    if (!args->force && std::filesystem::exists(args->out))
      throw InputError(args->out, "exists; pass --force to replace it");
    reports::WriteCompareReport(args->a, args->b, args->out);
    std::cout << args->out << "\n";
  });
}

}  // namespace ejectid::cli
