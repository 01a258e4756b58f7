// Simulator throughput and the cost of a trajectory Jacobian: autodiff
// (one pass of Jet<double, 12>) against central differences (24 runs in
// double), side by side in one run, at the default step (the simulation also
// at 0.5 ms, `ejectid simulate`'s --step default, for scale); the ratios are
// printed at the end with the aims of issue 24.
//
//   cmake -S . -B build-model -DEJECTID_BENCHMARKS=ON -DCMAKE_BUILD_TYPE=Release
//   cmake --build build-model -j2 --target simulator_benchmark
//   build-model/model/simulator_benchmark

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "ceres/jet.h"
#include "common/benchmark_times.h"
#include "model/simulator_impl.h"

namespace ejectid::model {

using Jet12 = ceres::Jet<double, 12>;
template SimResult<Jet12> Simulate<Jet12>(const SeatDefinition&, const ParamVector<Jet12>&, const Flight&,
                                          const std::vector<ExtraLoad<Jet12>>&, const std::vector<Jet12>&,
                                          const SimOptions&);

namespace {

constexpr int kSamples = 750;  // every 2 ms over 0-1.5 s
constexpr int kChannels = 3;   // x, z of C and theta
const std::array<Param, 12> kFree = {kTI, kTIDuration, kTII1,    kNozzleAngle, kCmX,       kCmZ,
                                     kIy, kL1,         kCAScale, kCmScale,     kChuteFill, kPilotMass};

const SeatDefinition& Def() {
  static const SeatDefinition def = BuiltinSeatDefinition("k36dm");
  return def;
}

std::vector<double> Times() {
  std::vector<double> t;
  for (int i = 0; i < kSamples; ++i) t.push_back(1e-3 + 2e-3 * i);  // 0.001 .. 1.499 s
  return t;
}

SimOptions Options(double step_s = kDefaultStep_s) {
  SimOptions o;
  o.t_end_s = 1.5;
  o.step_s = step_s;
  return o;
}

std::vector<double> Outputs(const ParamVector<double>& p) {
  const SimResult<double> r = Simulate<double>(Def(), p, Flight{}, {}, Times(), Options());
  std::vector<double> y;
  for (const auto& s : r.samples) {
    y.push_back(s.p_WC(0));
    y.push_back(s.p_WC(2));
    y.push_back(s.theta_rad);
  }
  return y;
}

void Simulate00(benchmark::State& state, double step_s) {
  const ParamVector<double> p = NominalParams(Def(), 0.0);
  const std::vector<double> times = Times();
  for (auto _ : state) {
    SimResult<double> r = Simulate<double>(Def(), p, Flight{}, {}, times, Options(step_s));
    if (static_cast<int>(r.samples.size()) != kSamples) state.SkipWithError("short run");
    benchmark::DoNotOptimize(r.samples.data());
  }
  state.SetItemsProcessed(state.iterations());
}
void BM_Simulate00(benchmark::State& state) { Simulate00(state, kDefaultStep_s); }
void BM_Simulate00Step05ms(benchmark::State& state) { Simulate00(state, 5e-4); }
BENCHMARK(BM_Simulate00)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Simulate00Step05ms)->Unit(benchmark::kMillisecond);

void BM_JacobianAutodiff(benchmark::State& state) {
  const ParamVector<double> p0 = NominalParams(Def(), 0.0);
  std::vector<Jet12> times;
  for (double t : Times()) times.push_back(Jet12(t));
  double sum = 0;
  for (auto _ : state) {
    ParamVector<Jet12> p = CastParams<Jet12>(p0);
    for (int j = 0; j < 12; ++j) p[kFree[j]].v[j] = 1.0;
    const SimResult<Jet12> r = Simulate<Jet12>(Def(), p, Flight{}, {}, times, Options());
    if (static_cast<int>(r.samples.size()) != kSamples) state.SkipWithError("short run");
    for (const auto& s : r.samples) sum += s.p_WC(0).v[0] + s.p_WC(2).v[1] + s.theta_rad.v[2];
  }
  benchmark::DoNotOptimize(sum);
}
BENCHMARK(BM_JacobianAutodiff)->Unit(benchmark::kMillisecond);

void BM_JacobianCentral(benchmark::State& state) {
  const ParamVector<double> p0 = NominalParams(Def(), 0.0);
  std::vector<std::vector<double>> jac(12);
  for (auto _ : state) {
    for (int j = 0; j < 12; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(p0[kFree[j]]));
      ParamVector<double> pp = p0, pm = p0;
      pp[kFree[j]] += h;
      pm[kFree[j]] -= h;
      const std::vector<double> yp = Outputs(pp), ym = Outputs(pm);
      jac[j].resize(yp.size());
      for (std::size_t i = 0; i < yp.size() && i < ym.size(); ++i) jac[j][i] = (yp[i] - ym[i]) / (2 * h);
    }
    benchmark::DoNotOptimize(jac.data());
  }
}
BENCHMARK(BM_JacobianCentral)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ejectid::model

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ejectid::TimesReporter t;
  benchmark::RunSpecifiedBenchmarks(&t);
  using ejectid::model::kDefaultStep_s;
  if (t.Has("BM_Simulate00"))
    std::printf(
        "0-0 simulation to 1.5 s (double, h = %.1f ms): %.3f ms CPU, %.0f per CPU second "
        "(aim: <= 1 ms)\n",
        kDefaultStep_s * 1e3, t.Cpu("BM_Simulate00") * 1e3, 1.0 / t.Cpu("BM_Simulate00"));
  if (t.Has("BM_Simulate00") && t.Has("BM_Simulate00Step05ms"))
    std::printf("  the same at h = 0.5 ms: %.3f ms CPU (%.1fx the default step's)\n",
                t.Cpu("BM_Simulate00Step05ms") * 1e3,
                t.Cpu("BM_Simulate00Step05ms") / t.Cpu("BM_Simulate00"));
  if (t.Has("BM_JacobianAutodiff") && t.Has("BM_JacobianCentral")) {
    const double ad = t.Cpu("BM_JacobianAutodiff"), cd = t.Cpu("BM_JacobianCentral");
    std::printf(
        "Jacobian 750 x 3 outputs by 12 parameters (CPU): autodiff %.1f ms, central "
        "differences %.1f ms; autodiff / central = %.2f (aim: <= 0.35)\n",
        ad * 1e3, cd * 1e3, ad / cd);
    if (t.Has("BM_Simulate00"))
      std::printf("  in simulations: autodiff %.1f, central differences %.1f (24 runs)\n",
                  ad / t.Cpu("BM_Simulate00"), cd / t.Cpu("BM_Simulate00"));
  }
  benchmark::Shutdown();
  return 0;
}
