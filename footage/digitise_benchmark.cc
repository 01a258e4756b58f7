// Frames digitised per second at the render's frame size, OpenCV's own
// parallel loops on one thread, and the ratio to decoding the same film
// alone through the same reader (4 frames read ahead, as the digitiser
// reads), timed in the same run:
//   build/footage/digitise_benchmark --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>

#include "footage/digitise.h"
#include "footage/film_reader.h"
#include "footage/render.h"

namespace ejectid::footage {
namespace {

const cases::Case& BenchmarkCase() {
  static const cases::Case c = [] {
    cv::setNumThreads(1);
    const auto root = std::filesystem::temp_directory_path() / "ejectid_digitise_benchmark";
    std::filesystem::remove_all(root);
    RenderOptions opt;  // realistic film, full frame size
    opt.duration_s = 0.3;
    cases::FlightCondition flight;
    flight.altitude_m = 2.6;
    RenderFilm(DefaultCase(flight, opt), AnalyticZeroZeroPose, DefaultEvents(), opt, root / "case",
               root / "truth");
    return cases::ReadCase(root / "case");
  }();
  return c;
}

double DecodeSeconds(const cases::Case& c, int* frames) {
  const auto t0 = std::chrono::steady_clock::now();
  FilmReader film(c.dir / c.film_file, /*read_ahead=*/4);
  cv::Mat gray;
  *frames = 0;
  while (film.Next(&gray)) ++*frames;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_DigitiseVsDecode(benchmark::State& state) {
  const cases::Case& c = BenchmarkCase();
  double decode_s = 0, digitise_s = 0;
  int frames = 0;
  for (auto _ : state) {
    decode_s += DecodeSeconds(c, &frames);
    const auto t0 = std::chrono::steady_clock::now();
    DigitiseResult r = Digitise(c, DigitiseOptions{});
    digitise_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(r);
  }
  const double n = static_cast<double>(state.iterations()) * frames;
  state.counters["decode_fps"] = n / decode_s;
  state.counters["digitise_fps"] = n / digitise_s;
  state.counters["digitise_over_decode"] = digitise_s / decode_s;
  state.counters["frame_px"] = 1024.0 * 1280.0;
}
BENCHMARK(BM_DigitiseVsDecode)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ejectid::footage

BENCHMARK_MAIN();
