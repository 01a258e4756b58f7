// The fit's cost: a 12-parameter fit (the default free set) of one 1.5 s
// film at 500 fps, a synthetic digitised record of an off-nominal 0-0 run
// with Gaussian noise, and the cost of the residuals with their Jacobian
// by autodiff (one double run plus two Jet<double, 6> passes, what the fit
// uses, side by side on two cores and one after the other on one) against
// central differences (one double run plus 24), measured in the same run;
// the ratios are printed at the end. Times are wall clock: Google
// Benchmark's CPU time counts the main thread only, so it would hide the
// second core's share. Also a joint fit of two
// such films (0-0 and 150 m/s, `identify --also`).
//
//   cmake -S . -B build -DEJECTID_BENCHMARKS=ON -DCMAKE_BUILD_TYPE=Release
//   cmake --build build -j2 --target fit_benchmark
//   build/identify/fit_benchmark

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "common/benchmark_times.h"
#include "identify/fit.h"
#include "identify/jet.h"
#include "model/simulator.h"

namespace ejectid::identify {
namespace {

const model::SeatDefinition& Seat() {
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  return seat;
}

// The catapult 4 % weaker and the rocket 5 % stronger than nominal.
model::ParamVector<double> Truth() {
  model::ParamVector<double> p = model::NominalParams(Seat(), 0.0);
  p[model::kTI] *= 0.96;
  for (int k = model::kTII0; k <= model::kTII5; ++k) p[k] *= 1.05;
  return p;
}

// 500 fps from 10 frames before ignition to 1.5 s; x, z 5 mm, pitch 0.3 deg.
Film SyntheticFilm(const model::Flight& flight, unsigned seed, int index) {
  std::vector<double> t;
  for (int i = -10; i / 500.0 <= 1.5; ++i) t.push_back(i / 500.0);
  model::SimOptions opt;
  opt.t_end_s = t.back() + 1e-3;
  const auto sim = model::Simulate<double>(Seat(), Truth(), flight, {}, t, opt);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  Film film;
  film.case_id = "benchmark" + std::to_string(index);
  film.index = index;
  film.seat = &Seat();
  film.flight = flight;
  if (index > 0) film.wind_mps = 0.0;
  for (std::size_t k = 0; k < sim.samples.size(); ++k) {
    digitised::Sample s;
    s.t_s = t[k];
    s.x_m = sim.samples[k].p_WC(0) + 0.005 * n01(rng);
    s.z_m = sim.samples[k].p_WC(2) + 0.005 * n01(rng);
    s.theta_deg = sim.samples[k].theta_rad * 180 / M_PI + 0.3 * n01(rng);
    s.sigma_x_m = s.sigma_z_m = 0.005;
    s.sigma_theta_deg = 0.3;
    film.record.samples.push_back(s);
  }
  return film;
}

model::Flight ZeroZero() {
  model::Flight f;
  f.altitude_m = 2.6;
  return f;
}

const char* kFree[] = {"T_I_N",    "t_I_s",           "T_II_0_N",        "T_II_1_N",
                       "T_II_2_N", "T_II_3_N",        "T_II_4_N",        "C_D",
                       "CA_scale", "film_x_offset_m", "film_z_offset_m", "film_theta_bias_deg"};

std::vector<int> FreeSet(int n_films) {
  std::vector<int> free;
  for (const char* name : kFree) {
    const int g = GlobalFromName(name, 0, 1);
    if (FilmOf(g, 1) == 0)
      for (int k = 0; k < n_films; ++k) free.push_back(g + k * kNumFilmParams);
    else
      free.push_back(g);
  }
  return free;
}

Values Start(int n_films) {
  Values v;
  v.model = model::NominalParams(Seat(), 0.0);
  v.other_films.assign(n_films - 1, kNominalFilm);
  return v;
}

const Film& OneFilm() {
  static const Film film = [] {
    Film f = SyntheticFilm(ZeroZero(), 7, 0);
    SelectSamples(&f, Start(1));
    return f;
  }();
  return film;
}

void BM_Fit12(benchmark::State& state) {
  const std::vector<int> free = FreeSet(1);
  int iterations = 0;
  bool converged = true;
  double ti_error = 0;
  for (auto _ : state) {
    Film film = OneFilm();  // fresh noise scales
    const FitResult fit = Fit(film, Start(1), free, FitOptions{});
    iterations += fit.iterations;
    converged = converged && fit.converged;
    ti_error = fit.values.model[model::kTI] / Truth()[model::kTI] - 1;
  }
  state.counters["free"] = static_cast<double>(free.size());
  state.counters["samples"] = static_cast<double>(OneFilm().used.size());
  state.counters["lm_iterations"] = iterations / static_cast<double>(state.iterations());
  state.counters["converged"] = converged;
  state.counters["T_I_error_pct"] = 100 * ti_error;
}
BENCHMARK(BM_Fit12)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// A benchmark run with the Jet passes one after another (one core).
void OnOneCore(void (*bm)(benchmark::State&), benchmark::State& state) {
  const int threads = JacobianThreads();
  SetJacobianThreads(1);
  bm(state);
  SetJacobianThreads(threads);
}

void BM_Fit12OneCore(benchmark::State& state) { OnOneCore(BM_Fit12, state); }
BENCHMARK(BM_Fit12OneCore)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// The residuals alone (one double simulation at the fit's 2 ms step).
void BM_Residuals(benchmark::State& state) {
  const Values v = Start(1);
  for (auto _ : state) {
    const Evaluation e = Evaluate(OneFilm(), v, {});
    benchmark::DoNotOptimize(e.r.data());
  }
}
BENCHMARK(BM_Residuals)->Unit(benchmark::kMillisecond);

// The residuals of `film` and their Jacobian in the default free set and `more`, by autodiff.
void JacobianLoop(benchmark::State& state, const Film& film, const std::vector<int>& more) {
  const Values v = Start(1);
  std::vector<int> free = FreeSet(1);
  free.insert(free.end(), more.begin(), more.end());
  for (auto _ : state) {
    const Evaluation e = Evaluate(film, v, free);
    benchmark::DoNotOptimize(e.J.data());
  }
}

// Residuals and their Jacobian in the 12 free parameters by autodiff.
void BM_JacobianAutodiff(benchmark::State& state) { JacobianLoop(state, OneFilm(), {}); }
BENCHMARK(BM_JacobianAutodiff)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same record as ejectid's digitiser would declare it (`# pose:`: the
// range camera and the case's four seat targets), so that the fit compares
// it with what the digitiser's planar fit sees (identify/apparent_pose.h):
// the cost of the observation model, against BM_JacobianAutodiff. The free
// set has nothing lateral, so the seat stays in the plane and the model's
// pose is taken as it is; see BM_JacobianAutodiffRolledSeenByTheDigitiser.
const Film& OneFilmWithPose() {
  static const Film film = [] {
    Film f = OneFilm();
    digitised::PoseSource pose;
    pose.camera_W = {1.0, 30.0, 8.0};
    pose.R_KW = {-0.9998611400396,     -0.016664352333993337, 0.0,
                 0.003372244330285982, -0.20233465981715887,  -0.9793106317225662,
                 0.01631957741145043,  -0.9791746446870258,   0.2023627599019853};
    pose.fx_px = pose.fy_px = 1060;
    pose.targets = {{"base_front", {0.40, 0.30, 0.07}},
                    {"base_rear", {-0.04, 0.30, 0.07}},
                    {"back", {-0.03, 0.30, 0.62}},
                    {"head", {-0.03, 0.30, 1.15}}};
    f.record.pose = pose;
    return f;
  }();
  return film;
}
void BM_JacobianAutodiffSeenByTheDigitiser(benchmark::State& state) {
  JacobianLoop(state, OneFilmWithPose(), {});
}
BENCHMARK(BM_JacobianAutodiffSeenByTheDigitiser)->Unit(benchmark::kMillisecond)->UseRealTime();
// With the roll impulse free as well (a seat-roll candidate's refit): the
// rigid fit's iterations run for every sample after rail exit.
void BM_JacobianAutodiffRolledSeenByTheDigitiser(benchmark::State& state) {
  JacobianLoop(state, OneFilmWithPose(), {model::kEffRollImpulse});
}
BENCHMARK(BM_JacobianAutodiffRolledSeenByTheDigitiser)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same on one core: the Jet passes one after another.
void BM_JacobianAutodiffOneCore(benchmark::State& state) { OnOneCore(BM_JacobianAutodiff, state); }
BENCHMARK(BM_JacobianAutodiffOneCore)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same by central differences: the residuals plus 2 runs per parameter.
Eigen::MatrixXd CentralJacobian(const Values& v, const std::vector<int>& free, Eigen::VectorXd* r) {
  *r = Evaluate(OneFilm(), v, {}).r;
  Eigen::MatrixXd J(r->size(), free.size());
  for (std::size_t k = 0; k < free.size(); ++k) {
    const double h = 1e-3 * InfoOf(free[k], 0).scale;
    Values vp = v, vm = v;
    vp[free[k]] += h;
    vm[free[k]] -= h;
    J.col(k) = (Evaluate(OneFilm(), vp, {}).r - Evaluate(OneFilm(), vm, {}).r) / (2 * h);
  }
  return J;
}

void BM_JacobianCentral(benchmark::State& state) {
  const Values v = Start(1);
  const std::vector<int> free = FreeSet(1);
  Eigen::VectorXd r;
  for (auto _ : state) {
    const Eigen::MatrixXd J = CentralJacobian(v, free, &r);
    benchmark::DoNotOptimize(J.data());
  }
  // How far apart the two are (relative to each column's largest entry).
  const Eigen::MatrixXd ad = Evaluate(OneFilm(), v, free).J, cd = CentralJacobian(v, free, &r);
  double worst = 0;
  for (int k = 0; k < ad.cols(); ++k)
    worst = std::max(worst, (ad.col(k) - cd.col(k)).cwiseAbs().maxCoeff() / ad.col(k).cwiseAbs().maxCoeff());
  state.counters["max_rel_diff_vs_autodiff"] = worst;
}
BENCHMARK(BM_JacobianCentral)->Unit(benchmark::kMillisecond);

// Two films together (0-0 and 150 m/s at 500 m): 9 shared + 2 x 3 nuisances.
void BM_FitTwoFilms(benchmark::State& state) {
  static const std::vector<Film> base = [] {
    std::vector<Film> films = {SyntheticFilm(ZeroZero(), 7, 0),
                               SyntheticFilm(model::LevelFlight(Seat().aircraft, 150, 500, 0), 8, 1)};
    for (Film& f : films) SelectSamples(&f, Start(2));
    return films;
  }();
  const std::vector<int> free = FreeSet(2);
  int iterations = 0;
  for (auto _ : state) {
    std::vector<Film> films = base;
    const FitResult fit = Fit(films, Start(2), free, FitOptions{});
    iterations += fit.iterations;
  }
  state.counters["free"] = static_cast<double>(free.size());
  state.counters["lm_iterations"] = iterations / static_cast<double>(state.iterations());
}
BENCHMARK(BM_FitTwoFilms)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

}  // namespace
}  // namespace ejectid::identify

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ejectid::TimesReporter t;
  benchmark::RunSpecifiedBenchmarks(&t);
  if (t.Has("BM_Fit12") && t.Has("BM_Fit12OneCore"))
    std::printf(
        "fit of 12 parameters to one 1.5 s film at 500 fps: %.2f s wall on %d cores, "
        "%.2f s on one (%.2fx)\n",
        t.Wall("BM_Fit12"), ejectid::identify::JacobianThreads(), t.Wall("BM_Fit12OneCore"),
        t.Wall("BM_Fit12OneCore") / t.Wall("BM_Fit12"));
  if (t.Has("BM_FitTwoFilms"))
    std::printf("joint fit of two such films (15 parameters): %.2f s wall\n", t.Wall("BM_FitTwoFilms"));
  if (t.Has("BM_Residuals") && t.Has("BM_JacobianAutodiff") && t.Has("BM_JacobianCentral") &&
      t.Has("BM_JacobianAutodiffOneCore")) {
    const double r = t.Wall("BM_Residuals"), ad = t.Wall("BM_JacobianAutodiff"),
                 ad1 = t.Wall("BM_JacobianAutodiffOneCore"), cd = t.Wall("BM_JacobianCentral");
    std::printf(
        "residuals: %.2f ms; with the Jacobian in 12 parameters: autodiff %.1f ms "
        "(%.1f residual runs; one core %.1f ms, %.1f runs), central differences %.1f ms "
        "(%.1f); central / autodiff = %.2f (one core %.2f)\n",
        r * 1e3, ad * 1e3, ad / r, ad1 * 1e3, ad1 / r, cd * 1e3, cd / r, cd / ad, cd / ad1);
    if (t.Has("BM_Fit12")) std::printf("one fit costs %.0f autodiff Jacobians\n", t.Wall("BM_Fit12") / ad);
    if (t.Has("BM_JacobianAutodiffSeenByTheDigitiser"))
      std::printf(
          "the same Jacobian through the observation model (the record's # pose:, four "
          "targets): %.1f ms, %.2fx\n",
          t.Wall("BM_JacobianAutodiffSeenByTheDigitiser") * 1e3,
          t.Wall("BM_JacobianAutodiffSeenByTheDigitiser") / ad);
    if (t.Has("BM_JacobianAutodiffRolledSeenByTheDigitiser"))
      std::printf("and with the roll impulse free too (13 parameters, the iterations run): %.1f ms, %.2fx\n",
                  t.Wall("BM_JacobianAutodiffRolledSeenByTheDigitiser") * 1e3,
                  t.Wall("BM_JacobianAutodiffRolledSeenByTheDigitiser") / ad);
  }
  benchmark::Shutdown();
  return 0;
}
