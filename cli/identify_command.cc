// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterIdentify(CLI::App& app) {
  RegisterPlaceholder(app, "identify", "Fit the seat model to a digitised trajectory");
}

}  // namespace ejectid::cli
