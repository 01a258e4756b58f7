// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterSimulate(CLI::App& app) {
  RegisterPlaceholder(app, "simulate", "Integrate the seat model from a parameter set");
}

}  // namespace ejectid::cli
