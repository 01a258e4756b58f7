#include "common/progress.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>

namespace ejectid {
namespace {

std::atomic<bool> g_enabled{true};

std::chrono::steady_clock::time_point Start() {
  static const std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  return start;
}

// Fixes the start when the program loads, not at the first line.
const bool kStartFixed = (Start(), true);

}  // namespace

double ProgressElapsedSeconds() {
  (void)kStartFixed;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - Start()).count();
}

void SetProgressEnabled(bool enabled) { g_enabled = enabled; }
bool ProgressEnabled() { return g_enabled; }

void ProgressLine(const std::string& stage, const std::string& what) {
  if (!g_enabled) return;
  static std::mutex mutex;
  const std::lock_guard<std::mutex> lock(mutex);
  std::fprintf(stderr, "ejectid: [%7.1f s] %s: %s\n", ProgressElapsedSeconds(), stage.c_str(),
               what.c_str());
  std::fflush(stderr);
}

}  // namespace ejectid
