// Placeholder until the stage lands: its owner overwrites this file with the
// real command (see cli/commands.h).
#include "cli/commands.h"

namespace ejectid::cli {

void RegisterRender(CLI::App& app) {
  RegisterPlaceholder(app, "render", "Render synthetic film of a simulated run into a case folder");
}

}  // namespace ejectid::cli
