#include "cli/trace.h"

#include <chrono>
#include <ctime>

#include "common/build_info.h"
#include "common/sha256.h"

namespace ejectid::cli {
namespace {

std::string& CommandLine() {
  static std::string line;
  return line;
}

}  // namespace

std::string ShellQuoted(const std::string& arg) {
  if (!arg.empty() && arg.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                            "0123456789-_=+.,/:@%") == std::string::npos)
    return arg;
  std::string q = "'";
  for (char c : arg) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string SelfExe() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("ejectid") : p.string();
}

std::string ToolVersion() { return std::string("ejectid ") + EJECTID_VERSION; }

void SetCommandLine(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) line += (i ? " " : "") + ShellQuoted(argv[i]);
  CommandLine() = line;
}

run_folder::Trace MakeTrace(const std::vector<std::pair<std::string, std::filesystem::path>>& inputs) {
  run_folder::Trace t;
  t.tool = ToolVersion();
  t.commit = EJECTID_GIT_COMMIT;
  t.command_line = CommandLine();
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  t.date_utc = buf;
  for (const auto& [role, path] : inputs) t.inputs.push_back({role, path.string(), Sha256OfPath(path)});
  return t;
}

}  // namespace ejectid::cli
