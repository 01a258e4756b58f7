#pragma once
// The traceability of a run (report.json's trace): the tool's version and
// commit, the command line, the date, and the SHA-256 of every input.

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "run_folder/run_folder.h"

namespace ejectid::cli {

// `arg` as a shell needs it to read it as one word, quoted only when it must be.
std::string ShellQuoted(const std::string& arg);

// The running executable's path, to run a further subcommand ("ejectid" if unknown).
std::string SelfExe();

// "ejectid 0.1", as --version prints it.
std::string ToolVersion();

// Kept from main() for the trace.
void SetCommandLine(int argc, const char* const* argv);

// `inputs`: (role, path) of every file (or folder of frames) the run read.
run_folder::Trace MakeTrace(const std::vector<std::pair<std::string, std::filesystem::path>>& inputs);

}  // namespace ejectid::cli
