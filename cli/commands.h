#pragma once
// The `ejectid` subcommands. cli/main.cc builds one CLI::App and calls every
// Register* below; each is defined in cli/<name>_command.cc.
//
// A Register function adds one subcommand with a description (shown by
// --help), its options, and a callback that does the work. The callback
// reports failure by throwing, and cli/dispatch.cc maps what it throws to
// the exit code and the one-line message every subcommand shares:
//   ejectid::InputError    bad user input (a file, a field, a line): exit 2
//   ejectid::CommandFailed the run itself failed (a fit diverged): exit 1
//   other std::exception   a bug: exit 1, "internal error"
// Logging is glog to stderr: LOG(WARNING) and above always show, LOG(INFO)
// and VLOG(1) only with the global --verbose flag. Results go to files or
// stdout, never to the log.
//
// To link your stage's library into the executable, append it in your
// stage's CMakeLists.txt (cli/CMakeLists.txt explains):
//   set(EJECTID_STAGE_LIBS ${EJECTID_STAGE_LIBS} ejectid_mystage PARENT_SCOPE)

#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

namespace ejectid::cli {

// The run failed for a reason that is not the input's fault and not a bug.
class CommandFailed : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void RegisterSimulate(CLI::App& app);  // model/: integrate a seat from parameters
void RegisterRender(CLI::App& app);    // footage/: synthetic film of a simulated run
void RegisterDigitise(CLI::App& app);  // footage/: film -> digitised CSV
void RegisterImport(CLI::App& app);    // footage/: another tool's pixel tracks -> digitised CSV
void RegisterSurvey(CLI::App& app);    // footage/: the survey's pixels found in the first frame
void RegisterIdentify(CLI::App& app);  // identify/: fit the model to a digitised CSV
void RegisterReport(CLI::App& app);    // reports/: a run folder -> human-readable report
void RegisterDemo(CLI::App& app);      // the whole pipeline on a synthetic case
void RegisterEffects(CLI::App& app);   // identify/: the documented library of effects
void RegisterEnvelope(CLI::App& app);  // model/: runs over a grid of flight conditions
void RegisterCompare(CLI::App& app);   // reports/: two run folders side by side
void RegisterBatch(CLI::App& app);     // digitise -> identify -> report over many cases

}  // namespace ejectid::cli
