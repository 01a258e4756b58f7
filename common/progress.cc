#include "common/progress.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>

namespace ejectid {
namespace {

std::atomic<bool> g_enabled{true};
std::mutex g_mutex;
bool g_bar_shown = false;  // a bar is on the terminal's last line (guarded by g_mutex)

std::chrono::steady_clock::time_point Start() {
  static const std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  return start;
}

// Fixes the start when the program loads, not at the first line.
const bool kStartFixed = (Start(), true);

// Erases a bar left on the last line, so a line or the end starts clean.
void ClearBarLocked() {
  if (!g_bar_shown) return;
  std::fputs("\r\033[K", stderr);
  g_bar_shown = false;
}

}  // namespace

double ProgressElapsedSeconds() {
  (void)kStartFixed;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - Start()).count();
}

void SetProgressEnabled(bool enabled) { g_enabled = enabled; }
bool ProgressEnabled() { return g_enabled; }

void ProgressLine(const std::string& stage, const std::string& what) {
  if (!g_enabled) return;
  const std::lock_guard<std::mutex> lock(g_mutex);
  ClearBarLocked();
  std::fprintf(stderr, "ejectid: [%7.1f s] %s: %s\n", ProgressElapsedSeconds(), stage.c_str(), what.c_str());
  std::fflush(stderr);
}

ProgressCounter::ProgressCounter(std::string stage, std::string items)
    : stage_(std::move(stage)), items_(std::move(items)), terminal_(isatty(fileno(stderr)) != 0) {}

ProgressCounter::~ProgressCounter() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  ClearBarLocked();
  std::fflush(stderr);
}

void ProgressCounter::Update(int done, int total) {
  if (!g_enabled) return;
  if (total <= 0) {
    if (done >= next_count_) {
      ProgressLine(stage_, std::to_string(done) + " " + items_);
      next_count_ = (done / 100 + 1) * 100;
    }
    return;
  }
  const int percent = static_cast<int>(100.0 * std::min(done, total) / total);
  if (percent >= next_percent_ || done == total) {
    if (next_percent_ <= 100)
      ProgressLine(stage_, std::to_string(done) + "/" + std::to_string(total) + " " + items_ + " (" +
                               std::to_string(percent) + " %)");
    next_percent_ = percent >= 100 ? 101 : (percent / 10 + 1) * 10;
  }
  if (!terminal_) return;
  constexpr int kWidth = 40;
  const int filled = kWidth * std::min(done, total) / total;
  const std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "\r%s [%s%s] %d/%d", stage_.c_str(), std::string(filled, '#').c_str(),
               std::string(kWidth - filled, ' ').c_str(), done, total);
  std::fflush(stderr);
  g_bar_shown = true;
}

}  // namespace ejectid
