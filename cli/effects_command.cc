// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterEffects(CLI::App& app) {
  RegisterPlaceholder(app, "effects", "List the library of effects the diagnosis can add");
}

}  // namespace ejectid::cli
