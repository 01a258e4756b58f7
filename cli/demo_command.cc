// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterDemo(CLI::App& app) {
  RegisterPlaceholder(app, "demo", "Run the whole pipeline on a synthetic case");
}

}  // namespace ejectid::cli
