// ejectid demo: the paper's own case end to end. Renders the 0-0 film with
// the headrest charge's impulse concealed (the case says nothing of it),
// digitises it, identifies, diagnoses and writes the report.

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/identify_run.h"
#include "cli/trace.h"
#include "common/atomic_write.h"
#include "common/progress.h"

namespace ejectid::cli {

void RegisterDemo(CLI::App& app) {
  auto out = std::make_shared<std::string>("out/demo");
  auto force = std::make_shared<bool>(false);
  auto seed = std::make_shared<int>(1);
  CLI::App* sub =
      app.add_subcommand("demo",
                         "Render the paper's 0-0 case with the headrest impulse concealed, then digitise, "
                         "identify, diagnose and report");
  sub->add_option("--out", *out, "output folder")->capture_default_str();
  sub->add_option("--seed", *seed, "film seed")->capture_default_str();
  sub->add_flag("--force", *force, "replace a previous demo (its film/ and run/ are removed first)");
  sub->callback([out, force, seed] {
    const auto t0 = std::chrono::steady_clock::now();
    PrepareOutputDir(*out, *force, {"film", "run"});
    const std::filesystem::path dir(*out);
    const std::string cmd =
        fmt::format("'{}' render --out '{}' --effect headrest_charge --seed {} --force{}", SelfExe(),
                    (dir / "film").string(), *seed, ProgressEnabled() ? "" : " --quiet");
    ProgressLine("demo", "rendering the 0-0 film (headrest charge concealed)");
    if (std::system(cmd.c_str()) != 0) throw CommandFailed("demo: rendering failed: " + cmd);
    IdentifyArgs args;
    args.case_dir = (dir / "film" / "case").string();
    args.out = (dir / "run").string();
    args.force = true;
    RunIdentifyCommand(args);  // prints the report's path and the verdict
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << fmt::format(
        "demo finished in {:.0f} s\nthe report: {}\nthe truth (hidden from "
        "the fit): {}\n",
        secs, (dir / "run" / "report.html").string(), (dir / "film" / "truth").string());
  });
}

}  // namespace ejectid::cli
