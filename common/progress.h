// Progress of a long run: one line per stage on stderr, with the time since
// the process started, whether or not stderr is a terminal, so that a log
// file or CI sees it too:
//   ejectid: [  12.3 s] identify: nominal fit, iteration 4, cost 1.23e+03
// On a terminal a count of items (a film's frames) also draws a bar, redrawn
// in place between the lines. `--quiet` turns both off (SetProgressEnabled(false)).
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

// Progress through `total` items of one stage: a line at each further 10 %
// (and at the last item), and on a terminal a bar in between. `total` <= 0
// (not known in advance): a line every 100 items.
class ProgressCounter {
 public:
  ProgressCounter(std::string stage, std::string items);
  ProgressCounter(const ProgressCounter&) = delete;
  ProgressCounter& operator=(const ProgressCounter&) = delete;
  ~ProgressCounter();  // ends the bar's line
  void Update(int done, int total);

 private:
  std::string stage_, items_;
  int next_percent_ = 10;
  int next_count_ = 100;
  bool terminal_;
};

}  // namespace ejectid
