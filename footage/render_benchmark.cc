// The time to film one frame at the demo's frame size with everything real
// film has (seat, smoke, flash, shake, noise, JPEG, FFVHUFF), the scene's
// set-up left out: a film of many exposures less one of a single exposure.
//   build/footage/render_benchmark
// Reported time: wall per frame; cpu_ms_per_frame counts the encoder's
// thread too (the process's CPU), setup_s is the one-exposure film.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>

#include "footage/render.h"

namespace ejectid::footage {
namespace {

struct Timed {
  double wall_s, cpu_s;
};

// Renders a film of `exposures` frames from ignition, as the demo does.
Timed RenderExposures(int exposures) {
  const auto root = std::filesystem::temp_directory_path() / "ejectid_render_benchmark";
  std::filesystem::remove_all(root);
  RenderOptions opt;
  opt.pre_roll_s = 0;
  opt.duration_s = exposures / opt.fps;
  cases::FlightCondition flight;
  flight.altitude_m = 2.6;
  const std::clock_t c0 = std::clock();
  const auto t0 = std::chrono::steady_clock::now();
  RenderFilm(DefaultCase(flight, opt), AnalyticZeroZeroPose, DefaultEvents(), opt, root / "case",
             root / "truth");
  const Timed t{std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
                static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC};
  std::filesystem::remove_all(root);
  return t;
}

void BM_RenderFrame(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  double cpu_s = 0, setup_s = 0;
  for (auto _ : state) {
    const Timed one = RenderExposures(1), many = RenderExposures(1 + frames);
    state.SetIterationTime((many.wall_s - one.wall_s) / frames);
    cpu_s += (many.cpu_s - one.cpu_s) / frames;
    setup_s += one.wall_s;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu_s / n;
  state.counters["setup_s"] = setup_s / n;
}
// The first 0.2 s after ignition: flash, the catapult's smoke, the rocket.
BENCHMARK(BM_RenderFrame)->Arg(100)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace ejectid::footage

BENCHMARK_MAIN();
