// Progress of a long run: one line per stage on stderr, with the time since
// the process started, whether or not stderr is a terminal, so that a log
// file or CI sees it too:
//   ejectid: [  12.3 s] identify: nominal fit, iteration 4, cost 1.23e+03
// `--quiet` turns the lines off (SetProgressEnabled(false)).
#pragma once

#include <string>

namespace ejectid {

// Writes one progress line for `stage` (e.g. "identify") saying `what`.
// Thread-safe; a no-op while progress is disabled.
void ProgressLine(const std::string& stage, const std::string& what);

// On by default. Tests and `--quiet` turn it off.
void SetProgressEnabled(bool enabled);
bool ProgressEnabled();

// Seconds since the first call of any function here (about process start).
double ProgressElapsedSeconds();

}  // namespace ejectid
