#pragma once
// The identify command's work, shared with `ejectid demo`.

#include <string>
#include <vector>

namespace ejectid::cli {

struct IdentifyArgs {
  std::string case_dir, digitised, free, fix, prior, out;
  std::vector<std::string> also;            // more case folders fitted together
  std::vector<std::string> also_digitised;  // empty, or one CSV per --also ("-": digitise it)
  int multistart = 0;
  bool force = false, diagnose = true, free_chute_law = false, free_forms = false;
  std::vector<double> systematic;  // empty, or x_m, z_m, theta_deg, tau_s
};

// Returns the verdict; throws InputError / CommandFailed.
std::string RunIdentifyCommand(const IdentifyArgs& args);

}  // namespace ejectid::cli
