#pragma once
// Errors in what the user gave the tool: a file, a field, a line. The CLI
// turns an InputError into a one-line message and exit code 2; anything
// else that escapes is a bug.

#include <stdexcept>
#include <string>

namespace ejectid {

class InputError : public std::runtime_error {
 public:
  // `where` names the file and, where known, the line or field:
  // "case/case.yaml: film.fps" or "run.csv:17".
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where + ": " + what), where_(where), what_(what) {}
  const std::string& where() const { return where_; }
  const std::string& reason() const { return what_; }

 private:
  std::string where_;
  std::string what_;
};

// Exit codes shared by every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the run itself failed (fit diverged...)
inline constexpr int kExitBadInput = 2;  // an InputError

}  // namespace ejectid
