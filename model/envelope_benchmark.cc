// The envelope of `ejectid envelope`: 16 flight conditions (speeds 0, 50,
// 100, 200 m/s x banks 0, 30, 60, 90 deg, level flight from 100 m, each run
// to the ground or 20 s, output every 10 ms) with the seat's nominal
// parameters, on one thread and on two (model::SweepFlights), measured in
// the same run; the two-core speed-up is printed at the end. The
// simulations only: the command also writes a CSV per condition and the
// HTML page.
//
//   cmake -S . -B build -DEJECTID_BENCHMARKS=ON -DCMAKE_BUILD_TYPE=Release
//   cmake --build build -j2 --target envelope_benchmark
//   build/model/envelope_benchmark

#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "common/benchmark_times.h"
#include "model/simulator.h"
#include "model/sweep.h"

namespace ejectid::model {
namespace {

const SeatDefinition& Def() {
  static const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  return def;
}

std::vector<Flight> EnvelopeFlights() {
  std::vector<Flight> flights;
  for (double bank : {0.0, 30.0, 60.0, 90.0})
    for (double speed : {0.0, 50.0, 100.0, 200.0})
      flights.push_back(LevelFlight(Def().aircraft, speed, 100.0, bank));
  return flights;
}

void RunEnvelope(benchmark::State& state, int threads) {
  const ParamVector<double> p = NominalParams(Def(), 0.0);
  const std::vector<Flight> flights = EnvelopeFlights();
  std::size_t samples = 0;
  for (auto _ : state) {
    const std::vector<DenseRun> runs = SweepFlights(Def(), p, flights, 20.0, 0.01, threads);
    for (const DenseRun& r : runs) {
      if (r.sim.status != SimStatus::kOk) state.SkipWithError(r.sim.message.c_str());
      samples += r.sim.samples.size();
    }
  }
  benchmark::DoNotOptimize(samples);
}
void BM_EnvelopeOneThread(benchmark::State& state) { RunEnvelope(state, 1); }
void BM_EnvelopeTwoThreads(benchmark::State& state) { RunEnvelope(state, 2); }
// Wall time (the point of two threads) and the whole process's CPU time.
BENCHMARK(BM_EnvelopeOneThread)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EnvelopeTwoThreads)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ejectid::model

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ejectid::TimesReporter t;
  benchmark::RunSpecifiedBenchmarks(&t);
  if (t.Has("BM_EnvelopeOneThread") && t.Has("BM_EnvelopeTwoThreads")) {
    const double w1 = t.Wall("BM_EnvelopeOneThread"), w2 = t.Wall("BM_EnvelopeTwoThreads");
    std::printf(
        "16-condition envelope: one thread %.0f ms wall (%.0f ms CPU), two threads %.0f ms "
        "wall (%.0f ms CPU); one / two = %.2f (wall)\n",
        w1 * 1e3, t.Cpu("BM_EnvelopeOneThread") * 1e3, w2 * 1e3, t.Cpu("BM_EnvelopeTwoThreads") * 1e3,
        w1 / w2);
  }
  std::ifstream load("/proc/loadavg");
  std::string l1;
  if (load >> l1) std::printf("load average (1 min) at the end: %s\n", l1.c_str());
  benchmark::Shutdown();
  return 0;
}
