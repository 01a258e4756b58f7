// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterDigitise(CLI::App& app) {
  RegisterPlaceholder(app, "digitise", "Digitise a case's film into a trajectory CSV");
}

}  // namespace ejectid::cli
