#include "cli/commands.h"

namespace ejectid::cli {

void RegisterPlaceholder(CLI::App& app, const std::string& name,
                         const std::string& description) {
  CLI::App* sub = app.add_subcommand(name, description + " (not built yet)");
  // Accept the options the real command will take, so that scripts written
  // against it fail here with "not built yet", not a parse error.
  sub->allow_extras();
  sub->callback([name] { throw CommandFailed(name + ": not built yet"); });
}

}  // namespace ejectid::cli
