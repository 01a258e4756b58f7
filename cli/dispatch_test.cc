#include "cli/dispatch.h"

#include <glog/logging.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "common/input_error.h"
#include "common/progress.h"

namespace ejectid::cli {
namespace {

// One App with fake subcommands that throw each kind of error.
struct Outcome {
  int code = -1;
  std::string out, err;
};

Outcome RunWith(std::vector<const char*> args) {
  CLI::App app{"test"};
  app.require_subcommand(1);
  GlobalFlags flags;
  AddGlobalFlags(app, &flags);
  app.add_subcommand("ok", "succeeds")->callback([] {});
  app.add_subcommand("bad_input", "input error")->callback([] {
    throw InputError("case/case.yaml: film.fps", "must be > 0, got 0");
  });
  app.add_subcommand("failed", "run failed")->callback([] { throw CommandFailed("fit diverged"); });
  app.add_subcommand("bug", "a bug")->callback([] { throw std::logic_error("index out of range"); });
  std::string value;
  app.add_subcommand("opt", "takes --n")->add_option("--n", value)->required();
  args.insert(args.begin(), "ejectid");
  std::ostringstream out, err;
  Outcome r;
  r.code = Dispatch(app, static_cast<int>(args.size()), args.data(), &flags, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

TEST(DispatchTest, SuccessExitsZero) {
  const Outcome r = RunWith({"ok"});
  EXPECT_EQ(r.code, kExitOk);
  EXPECT_EQ(r.err, "");
}

TEST(DispatchTest, InputErrorExitsTwoWithOneLine) {
  const Outcome r = RunWith({"bad_input"});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_EQ(r.err, "ejectid: error: case/case.yaml: film.fps: must be > 0, got 0\n");
}

TEST(DispatchTest, CommandFailedExitsOne) {
  const Outcome r = RunWith({"failed"});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_EQ(r.err, "ejectid: error: fit diverged\n");
}

TEST(DispatchTest, OtherExceptionIsAnInternalErrorExitingOne) {
  const Outcome r = RunWith({"bug"});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_EQ(r.err, "ejectid: internal error: index out of range\n");
}

TEST(DispatchTest, ParseErrorsExitTwo) {
  EXPECT_EQ(RunWith({"no_such_command"}).code, kExitBadInput);
  EXPECT_EQ(RunWith({}).code, kExitBadInput);       // a subcommand is required
  EXPECT_EQ(RunWith({"opt"}).code, kExitBadInput);  // --n is required
  EXPECT_EQ(RunWith({"ok", "--no-such-flag"}).code, kExitBadInput);
}

TEST(DispatchTest, HelpExitsZeroAndListsSubcommands) {
  const Outcome r = RunWith({"--help"});
  EXPECT_EQ(r.code, kExitOk);
  EXPECT_NE(r.out.find("bad_input"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--verbose"), std::string::npos) << r.out;
  EXPECT_EQ(RunWith({"opt", "--help"}).code, kExitOk);
}

TEST(DispatchTest, VerboseFlagIsAcceptedBeforeTheSubcommand) {
  EXPECT_EQ(RunWith({"--verbose", "ok"}).code, kExitOk);
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_INFO);
  EXPECT_EQ(RunWith({"ok"}).code, kExitOk);
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_WARNING);
}

TEST(DispatchTest, GlobalFlagsAreAcceptedAfterTheSubcommandToo) {
  EXPECT_EQ(RunWith({"ok", "--verbose"}).code, kExitOk);
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_INFO);
  EXPECT_EQ(RunWith({"opt", "--n", "3", "-v"}).code, kExitOk);
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_INFO);
  EXPECT_EQ(RunWith({"ok", "--quiet"}).code, kExitOk);
  EXPECT_FALSE(ProgressEnabled());
  EXPECT_EQ(RunWith({"--quiet", "ok"}).code, kExitOk);
  EXPECT_FALSE(ProgressEnabled());
  EXPECT_EQ(RunWith({"ok"}).code, kExitOk);
  EXPECT_TRUE(ProgressEnabled());
  EXPECT_EQ(FLAGS_minloglevel, google::GLOG_WARNING);
}

// The built executable: every real stage registers, --help exits 0.
TEST(DispatchTest, ExecutableListsEveryStage) {
  const char* bin = std::getenv("EJECTID_BIN");
  if (bin == nullptr) GTEST_SKIP() << "EJECTID_BIN not set (run through ctest)";
  const std::string cmd = std::string(bin) + " --help > dispatch_test_help.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in("dispatch_test_help.txt");
  const std::string help((std::istreambuf_iterator<char>(in)), {});
  for (const char* name : {"simulate", "render", "digitise", "identify", "report", "demo", "effects",
                           "envelope", "compare", "batch"})
    EXPECT_NE(help.find(name), std::string::npos) << name << " missing from:\n" << help;
  EXPECT_NE(std::system((std::string(bin) + " no_such_command 2>/dev/null").c_str()), 0);
}

}  // namespace
}  // namespace ejectid::cli
