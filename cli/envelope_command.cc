// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterEnvelope(CLI::App& app) {
  RegisterPlaceholder(app, "envelope", "Simulate over a grid of flight conditions");
}

}  // namespace ejectid::cli
