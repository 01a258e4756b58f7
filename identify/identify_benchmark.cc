// The cost of `identify` on a fixed digitised record: the suites' concealed
// headrest charge (synthetic/concealed.h, seed 1: 1.5 s at 500 fps with the
// digitiser's Gaussian noise), the nominal fit alone (`identify
// --no-diagnose`) and the whole identification with the diagnosis. Times are
// wall clock (the refits and Jet passes run on two cores); the counters give
// the nominal fit's iterations and the simulations each run spent.
//
//   cmake --build build -j1 --target identify_benchmark
//   build/identify/identify_benchmark

#include <benchmark/benchmark.h>

#include "common/progress.h"
#include "identify/fit.h"
#include "identify/identify.h"
#include "synthetic/concealed.h"

namespace ejectid::identify {
namespace {

const IdentifyRequest& HeadrestChargeRecord() {
  static const IdentifyRequest req = [] {
    const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
    model::Flight flight;
    flight.altitude_m = 2.6;
    synthetic::Truth truth = synthetic::NominalTruth(seat, flight, 0.0, 500.0);
    const synthetic::TruthEffect* effect = synthetic::FindTruthEffect("headrest_charge");
    synthetic::ApplyTruthEffect(*effect, effect->default_value, &truth);
    IdentifyRequest r;
    r.case_id = "benchmark-headrest_charge";
    r.seat = seat;
    r.flight = flight;
    r.declared_wind_mps = truth.declared_wind_mps;
    r.record = synthetic::SyntheticRecord(truth, 1, {});
    return r;
  }();
  return req;
}

void RunIdentify(benchmark::State& state, bool diagnose) {
  SetProgressEnabled(false);
  IdentifyRequest req = HeadrestChargeRecord();
  req.diagnose = diagnose;
  const SimulationCount before = SimulationsSoFar();
  int iterations = 0;
  std::size_t added = 0;
  for (auto _ : state) {
    const IdentifyOutcome o = Identify(req);
    iterations += o.nominal.iterations;
    added = o.diagnosis.added.size();
  }
  const SimulationCount spent = SimulationsSoFar() - before;
  const double n = static_cast<double>(state.iterations());
  state.counters["nominal_iterations"] = iterations / n;
  state.counters["simulations"] = spent.runs / n;
  state.counters["jet_passes"] = spent.jet_passes / n;
  if (diagnose) state.counters["effects_named"] = static_cast<double>(added);
}

void BM_NominalFit(benchmark::State& state) { RunIdentify(state, false); }
BENCHMARK(BM_NominalFit)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_IdentifyWithDiagnosis(benchmark::State& state) { RunIdentify(state, true); }
BENCHMARK(BM_IdentifyWithDiagnosis)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace ejectid::identify

BENCHMARK_MAIN();
