#pragma once
// Google Benchmark's console output, plus each benchmark's time per
// iteration kept for ratios printed after the run (CPU and wall; on the
// shared build machine CPU is the one to compare, the wall clock waits).
// Header only: for the *_benchmark executables, which link benchmark.

#include <benchmark/benchmark.h>

#include <map>
#include <string>
#include <vector>

namespace ejectid {

class TimesReporter : public benchmark::ConsoleReporter {
 public:
  struct Times {
    double cpu_s = 0, wall_s = 0;
  };
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs)
      if (r.iterations > 0 && r.run_type == Run::RT_Iteration)
        times_[r.run_name.function_name] = {r.cpu_accumulated_time / double(r.iterations),
                                            r.real_accumulated_time / double(r.iterations)};
    ConsoleReporter::ReportRuns(runs);
  }
  bool Has(const std::string& function_name) const { return times_.count(function_name) > 0; }
  // Per iteration, by the benchmark's function name (BM_...).
  double Cpu(const std::string& function_name) const { return times_.at(function_name).cpu_s; }
  double Wall(const std::string& function_name) const { return times_.at(function_name).wall_s; }

 private:
  std::map<std::string, Times> times_;
};

}  // namespace ejectid
