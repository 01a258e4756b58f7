// ejectid: fits a physical model of an ejection seat to test-range film.
// One executable; each pipeline stage adds a subcommand (cli/commands.h).

#include <glog/logging.h>

#include <iostream>

#include "cli/commands.h"
#include "cli/dispatch.h"
#include "cli/trace.h"

int main(int argc, char** argv) {
#if EJECTID_SIMULATOR_AVX2
  // The simulator was compiled for the AVX2 of the machine that built it.
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("avx2")) {
    std::cerr << "ejectid: error: this build's simulator needs AVX2, which this machine lacks; "
                 "rebuild here, or with cmake -DEJECTID_AVX2=OFF\n";
    return 1;
  }
#endif
  FLAGS_logtostderr = true;
  FLAGS_minloglevel = google::GLOG_WARNING;
  google::InitGoogleLogging(argv[0]);

  CLI::App app{"ejectid: fit a 6-DOF model of the K-36DM ejection seat to test-range film"};
  app.require_subcommand(1);
  app.set_version_flag("--version", ejectid::cli::ToolVersion());
  ejectid::cli::SetCommandLine(argc, argv);
  ejectid::cli::GlobalFlags flags;
  ejectid::cli::AddGlobalFlags(app, &flags);

  ejectid::cli::RegisterSimulate(app);
  ejectid::cli::RegisterRender(app);
  ejectid::cli::RegisterDigitise(app);
  ejectid::cli::RegisterImport(app);
  ejectid::cli::RegisterSurvey(app);
  ejectid::cli::RegisterIdentify(app);
  ejectid::cli::RegisterReport(app);
  ejectid::cli::RegisterDemo(app);
  ejectid::cli::RegisterEffects(app);
  ejectid::cli::RegisterEnvelope(app);
  ejectid::cli::RegisterCompare(app);
  ejectid::cli::RegisterBatch(app);

  return ejectid::cli::Dispatch(app, argc, argv, &flags, std::cout, std::cerr);
}
