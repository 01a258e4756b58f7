// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterReport(CLI::App& app) {
  RegisterPlaceholder(app, "report", "Write the human-readable report of a run folder");
}

}  // namespace ejectid::cli
