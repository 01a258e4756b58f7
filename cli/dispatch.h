#pragma once
// Runs a built CLI::App on argv with the error handling every subcommand
// shares (see commands.h): returns the process exit code.

#include <CLI/CLI.hpp>
#include <iosfwd>

namespace ejectid::cli {

// The flags every subcommand takes, before or after its name.
struct GlobalFlags {
  bool verbose = false;  // glog INFO and VLOG(1) to stderr
  bool quiet = false;    // no progress lines (common/progress.h)
};

// Adds --verbose and --quiet; call before the subcommands are added (they
// inherit the fall-through that lets the flags follow their name).
void AddGlobalFlags(CLI::App& app, GlobalFlags* flags);

// Parses and runs; prints "ejectid: error: <where>: <what>" to `err` for an
// InputError and returns 2; 2 for a command-line error; 1 for anything else
// thrown. Sets glog's level and progress from `*flags` once they are parsed.
int Dispatch(CLI::App& app, int argc, const char* const* argv, const GlobalFlags* flags, std::ostream& out,
             std::ostream& err);

}  // namespace ejectid::cli
