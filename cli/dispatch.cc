#include "cli/dispatch.h"

#include <glog/logging.h>

#include <ostream>

#include "cli/commands.h"
#include "common/input_error.h"
#include "common/progress.h"

namespace ejectid::cli {

void AddGlobalFlags(CLI::App& app, GlobalFlags* flags) {
  app.fallthrough();
  app.add_flag("-v,--verbose", flags->verbose, "Log details (glog INFO and VLOG(1)) to stderr");
  app.add_flag("-q,--quiet", flags->quiet, "No progress lines on stderr");
}

int Dispatch(CLI::App& app, int argc, const char* const* argv, const GlobalFlags* flags, std::ostream& out,
             std::ostream& err) {
  // Flags are parsed before any subcommand callback runs, so the level is
  // set before a stage logs anything.
  app.parse_complete_callback([flags] {
    FLAGS_minloglevel = flags->verbose ? google::GLOG_INFO : google::GLOG_WARNING;
    FLAGS_v = flags->verbose ? 1 : 0;
    SetProgressEnabled(!flags->quiet);
  });
  try {
    app.parse(argc, argv);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, with exit code 0.
    const int code = app.exit(e, out, err);
    return code == 0 ? kExitOk : kExitBadInput;
  } catch (const InputError& e) {
    err << "ejectid: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const CommandFailed& e) {
    err << "ejectid: error: " << e.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    err << "ejectid: internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace ejectid::cli
