#pragma once
// Runs a built CLI::App on argv with the error handling every subcommand
// shares (see commands.h): returns the process exit code.

#include <CLI/CLI.hpp>

#include <iosfwd>

namespace ejectid::cli {

// Adds the global --verbose flag; call before Dispatch.
void AddGlobalFlags(CLI::App& app, bool* verbose);

// Parses and runs; prints "ejectid: error: <where>: <what>" to `err` for an
// InputError and returns 2; 2 for a command-line error; 1 for anything else
// thrown. Sets glog's level from `*verbose` once the flags are parsed.
int Dispatch(CLI::App& app, int argc, const char* const* argv, const bool* verbose,
             std::ostream& out, std::ostream& err);

}  // namespace ejectid::cli
