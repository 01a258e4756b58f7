#include "identify/fit.h"

#include <sched.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <random>
#include <thread>

#include "ceres/ceres.h"
#include "common/chi_square.h"
#include "common/progress.h"
#include "common/units.h"
#include "fmt/format.h"
#include "glog/logging.h"
#include "identify/apparent_pose.h"
#include "identify/jet.h"
#include "model/simulator.h"

namespace ejectid::identify {
namespace {

constexpr double kFailedResidual = 100.0;  // per channel, when the run fails

std::atomic<long> g_runs{0}, g_jet_passes{0};    // SimulationsSoFar()
thread_local long t_runs = 0, t_jet_passes = 0;  // SimulationsOnThisThread()

const char* kFilmNames[kNumFilmParams] = {"film_time_offset_s", "film_time_scale",     "film_x_offset_m",
                                          "film_z_offset_m",    "film_theta_bias_deg", "film_frame_tilt_rad",
                                          "film_z_scale"};
const char* kFilmUnits[kNumFilmParams] = {"s", "-", "m", "m", "deg", "rad", "-"};

template <typename T>
struct TypedValues {
  model::ParamVector<T> model;
  std::vector<std::array<T, kNumFilmParams>> films;
  std::vector<T> loads;
};

template <typename T>
TypedValues<T> Seed(const Values& v, const std::vector<int>& dirs) {
  TypedValues<T> out;
  for (int i = 0; i < model::kNumParams; ++i) out.model[i] = T(v.model[i]);
  const int n_films = v.n_films();
  out.films.resize(n_films);
  for (int f = 0; f < n_films; ++f)
    for (int i = 0; i < kNumFilmParams; ++i) out.films[f][i] = T(v.film_at(f)[i]);
  for (double a : v.loads) out.loads.push_back(T(a));
  if constexpr (!std::is_same_v<T, double>) {
    for (std::size_t k = 0; k < dirs.size(); ++k) {
      const int g = dirs[k];
      const int gf = g - model::kNumParams;
      T* slot = g < model::kNumParams           ? &out.model[g]
                : gf < n_films * kNumFilmParams ? &out.films[gf / kNumFilmParams][gf % kNumFilmParams]
                                                : &out.loads[gf - n_films * kNumFilmParams];
      slot->v[k] = 1.0;
    }
  }
  return out;
}

// Simulates the film's samples in T; fills whitened residuals.
template <typename T>
bool ResidualsT(const Film& film, const TypedValues<T>& v, std::vector<T>* r, std::vector<double>* simulated,
                std::string* message) {
  const auto& samples = film.record.samples;
  const std::array<T, kNumFilmParams>& nuis = v.films[film.index];
  std::vector<T> times;
  times.reserve(film.used.size());
  for (int idx : film.used) times.push_back(nuis[kFilmTimeScale] * samples[idx].t_s + nuis[kFilmTimeOffset]);
  std::vector<model::ExtraLoad<T>> extra;
  for (std::size_t i = 0; i < film.loads.size(); ++i) {
    model::ExtraLoad<T> e;
    e.point_C = model::Vec3<T>(v.model[model::kCmX], T(0), v.model[model::kCmZ]);
    e.force = model::Vec3<T>(v.loads[3 * i], T(0), v.loads[3 * i + 1]);
    e.moment = model::Vec3<T>(T(0), -v.loads[3 * i + 2], T(0));  // nose up +
    e.t_start_s = T(film.loads[i].t_start_s);
    e.duration_s = T(film.loads[i].duration_s);
    e.impulse = true;
    extra.push_back(e);
  }
  // The default 2 ms RK4 step: within 1 mm / 0.01 deg of a fine reference
  // (Simulator.EveryCallersStepHoldsTheAccuracyBudget), far below any film's noise.
  model::SimOptions opt;
  opt.t_end_s = 0.01;
  for (const T& t : times) opt.t_end_s = std::max(opt.t_end_s, model::ValuePart(t) + 0.005);
  model::ParamVector<T> params = v.model;
  if (film.wind_mps) params[model::kWind] = T(*film.wind_mps);  // this film's own headwind
  const model::SimResult<T> sim = model::Simulate<T>(*film.seat, params, film.flight, extra, times, opt);
  r->assign(3 * film.used.size(), T(kFailedResidual));
  if (simulated) simulated->assign(3 * film.used.size(), std::nan(""));
  bool ok = sim.status == model::SimStatus::kOk && sim.samples.size() == times.size();
  if (!ok && message) *message = sim.message.empty() ? "the run ended before the film" : sim.message;
  for (std::size_t k = 0; k < sim.samples.size() && k < film.used.size(); ++k) {
    // A run that went non-finite (parameters far outside any seat's) is a
    // failed run from that sample on, not NaN residuals the optimiser takes
    // for a cost.
    if (!std::isfinite(model::ValuePart(sim.samples[k].p_WC(0))) ||
        !std::isfinite(model::ValuePart(sim.samples[k].p_WC(2))) ||
        !std::isfinite(model::ValuePart(sim.samples[k].theta_rad))) {
      if (ok && message)
        *message = fmt::format("the run went non-finite by t = {:.3f} s", samples[film.used[k]].t_s);
      ok = false;
      break;
    }
    const digitised::Sample& m = samples[film.used[k]];
    const double inflate = m.status == digitised::SampleStatus::kSuspect ? 3.0 : 1.0;
    const auto& s = sim.samples[k];
    // What the record measured: C and the pitch, or, when its digitiser says
    // so, what a rigid fit in the plane sees of the 3-D attitude.
    PlanarPose<T> seen{s.p_WC(0), s.p_WC(2), s.theta_rad};
    if (film.record.pose) {
      seen = ApparentPose<T>(*film.record.pose, m.pose_targets, s.p_WC, s.R_WS, s.theta_rad);
      // Where the digitiser's plane fit has no answer (the seat thrown
      // behind the camera by a step far from any seat's values), the run
      // has failed from that sample on, as a non-finite run has.
      if (!std::isfinite(model::ValuePart(seen.x_m)) || !std::isfinite(model::ValuePart(seen.z_m)) ||
          !std::isfinite(model::ValuePart(seen.theta_rad))) {
        if (ok && message)
          *message = fmt::format("the seat's apparent pose in the film's plane went non-finite by t = {:.3f} s",
                                 m.t_s);
        ok = false;
        break;
      }
    }
    const T x = seen.x_m + nuis[kFilmXOffset] + nuis[kFilmFrameTilt] * seen.z_m;
    const T z = seen.z_m * (1.0 + nuis[kFilmZScale]) + nuis[kFilmZOffset];
    const T th = seen.theta_rad / kDegToRad + nuis[kFilmThetaBias];
    const NoiseProfile& along = film.noise_profile;
    (*r)[3 * k] = (x - m.x_m) / (m.sigma_x_m * inflate * film.noise_scale[0] * along.At(0, m.t_s));
    (*r)[3 * k + 1] = (z - m.z_m) / (m.sigma_z_m * inflate * film.noise_scale[1] * along.At(1, m.t_s));
    (*r)[3 * k + 2] = (th - m.theta_deg) / (m.sigma_theta_deg * inflate * film.noise_scale[2] * along.At(2, m.t_s));
    if (simulated) {
      (*simulated)[3 * k] = model::ValuePart(x);
      (*simulated)[3 * k + 1] = model::ValuePart(z);
      (*simulated)[3 * k + 2] = model::ValuePart(th);
    }
  }
  return ok;
}

// The films of a fit, in index order; the layout they define.
using Films = std::vector<Film*>;

int NumLoads(const Films& films) {
  int n = 0;
  for (const Film* f : films) n += static_cast<int>(f->loads.size());
  return n;
}
int NumFilms(const Films& films) { return static_cast<int>(films.size()); }

Evaluation EvaluateOne(const Film& film, const Values& values, const std::vector<int>& dirs);
template <typename FilmPtr>
Evaluation EvaluateFilms(const std::vector<FilmPtr>& films, const Values& values,
                         const std::vector<int>& dirs);
void AddJacobian(const Films& films, const Values& values, const std::vector<int>& dirs, Evaluation* e);

// Shares one simulation (per film) between all per-sample residual blocks.
// `base` moved by the optimiser's scaled step u over `free`.
Values Moved(const Films& films, const Values& base, const std::vector<int>& free, const double* u) {
  Values v = base;
  for (std::size_t k = 0; k < free.size(); ++k)
    v[free[k]] = base[free[k]] + u[k] * InfoOf(free[k], NumLoads(films), NumFilms(films)).scale;
  return v;
}

class SharedSimulation : public ceres::EvaluationCallback {
 public:
  SharedSimulation(const Films& films, const Values& base, const std::vector<int>& free, const double* u)
      : films_(films), base_(base), free_(free), u_(u) {}

  // Ceres asks up to three times at one point (its projected line search's
  // first trial, the step's cost, the Jacobian once the step is accepted):
  // the last point's evaluation is kept, and its Jacobian added when asked.
  void PrepareForEvaluation(bool evaluate_jacobians, bool /*new_point*/) override {
    const bool same_point = evaluated_ && std::equal(u_evaluated_.begin(), u_evaluated_.end(), u_);
    if (same_point && (has_jacobian_ || !evaluate_jacobians)) return;
    if (same_point && eval_.sim_ok) {
      AddJacobian(films_, ValuesAt(u_), free_, &eval_);
    } else {
      eval_ = EvaluateFilms(films_, ValuesAt(u_), evaluate_jacobians ? free_ : std::vector<int>{});
      u_evaluated_.assign(u_, u_ + free_.size());
      evaluated_ = true;
    }
    has_jacobian_ = evaluate_jacobians;
    if (evaluate_jacobians)
      for (int k = 0; k < static_cast<int>(free_.size()); ++k) eval_.J.col(k) *= Info(free_[k]).scale;
  }

  Values ValuesAt(const double* u) const { return Moved(films_, base_, free_, u); }
  const Evaluation& eval() const { return eval_; }

 private:
  GlobalInfo Info(int g) const { return InfoOf(g, NumLoads(films_), NumFilms(films_)); }
  const Films& films_;
  Values base_;
  std::vector<int> free_;
  const double* u_;
  Evaluation eval_;
  std::vector<double> u_evaluated_;  // the point eval_ is of
  bool evaluated_ = false, has_jacobian_ = false;
};

class SampleCost : public ceres::CostFunction {
 public:
  SampleCost(const SharedSimulation& shared, int row, int n_free) : shared_(shared), row_(row) {
    set_num_residuals(3);
    mutable_parameter_block_sizes()->push_back(n_free);
  }
  bool Evaluate(double const* const* /*params*/, double* residuals, double** jacobians) const override {
    const Evaluation& e = shared_.eval();
    for (int c = 0; c < 3; ++c) residuals[c] = e.r(3 * row_ + c);
    if (jacobians && jacobians[0]) {
      const int n = parameter_block_sizes()[0];
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < n; ++k) jacobians[0][c * n + k] = e.J(3 * row_ + c, k);
    }
    return true;
  }

 private:
  const SharedSimulation& shared_;
  int row_;
};

// A Gaussian prior on one coordinate of the block: a residual, reported as such.
class PriorCost : public ceres::CostFunction {
 public:
  PriorCost(int k, int n, double base, double scale, double mean, double sd)
      : k_(k), base_(base), scale_(scale), mean_(mean), sd_(sd) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(n);
  }
  bool Evaluate(double const* const* u, double* r, double** jacobians) const override {
    r[0] = (base_ + u[0][k_] * scale_ - mean_) / sd_;
    if (jacobians && jacobians[0]) {
      const int n = parameter_block_sizes()[0];
      for (int i = 0; i < n; ++i) jacobians[0][i] = i == k_ ? scale_ / sd_ : 0.0;
    }
    return true;
  }

 private:
  int k_;
  double base_, scale_, mean_, sd_;
};

}  // namespace

bool Stalled(const std::vector<double>& costs, double stall_cost) {
  const std::size_t n = costs.size();
  return stall_cost > 0 && n > kStallSteps && costs[n - 1 - kStallSteps] - costs[n - 1] < stall_cost;
}

namespace {

// Per iteration: the progress line, the caller's cancel, and the stall
// rule. The cost is half the whitened chi-square, so a change in it is a
// statement about the evidence: when the last kStallSteps successful steps
// together lowered it by less than FitOptions::stall_cost, the fit has
// stopped learning from the film (a likelihood ratio moves by twice that)
// and ends as converged. Ceres' own relative tolerance (1e-9 of a cost near
// 1100) is 1e-6 of a chi-square unit, which a fit crawling at 2.5e-5 a step
// through a kinked valley meets only after thousands of steps.
class IterationWatch : public ceres::IterationCallback {
 public:
  explicit IterationWatch(const FitOptions& options) : options_(options) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (!options_.progress.empty())
      ProgressLine("identify",
                   fmt::format("{}, iteration {}, cost {:.6g}", options_.progress, s.iteration, s.cost));
    if (options_.cancel && options_.cancel->load()) return ceres::SOLVER_ABORT;
    if (s.iteration == 0 || !s.step_is_successful) return ceres::SOLVER_CONTINUE;
    costs_.push_back(s.cost);
    if (Stalled(costs_, options_.stall_cost)) {
      stalled_ = true;
      return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }
  bool stalled() const { return stalled_; }

 private:
  const FitOptions& options_;
  std::vector<double> costs_;  // after each successful step
  bool stalled_ = false;
};

struct SolveOutcome {
  std::vector<double> u;
  double cost;
  bool converged;
  bool failed;  // the solver could not evaluate the problem (its cost is no cost)
  // Converged on a step too short to move the parameters: what a trust
  // region shrunk by steps the bounds cut short ends on, as well as a minimum.
  bool step_collapsed = false;
  int iterations;
  std::string message;
};

bool HeldOut(const Film& film, const FitOptions& options, int row) {
  return options.use_holdout && !film.holdout.empty() && film.holdout[row];
}

// How a solve's projected line search (Ceres takes one on every step of a
// bounded problem) interpolates: kFromAStart far from a solution, where it
// shortens steps and a gradient at each trial makes the shorter step a
// better one; kNearASolution where it only ever keeps the step or gives up
// on it, so that its trials need their cost alone, not a Jacobian each.
enum class LineSearch { kFromAStart, kNearASolution };

// One solve's problem over the scaled free parameters u: a residual block
// per sample (Huber), one per prior, and the parameters' bounds.
struct SolveProblem {
  SolveProblem(const Films& films, const Values& base, const std::vector<int>& free,
               const FitOptions& options, std::vector<double> u0)
      : u(std::move(u0)), shared(films, base, free, u.data()), problem(ProblemOptions(&shared)) {
    const int n = static_cast<int>(free.size());
    const int n_loads = NumLoads(films), n_films = NumFilms(films);
    int offset = 0;  // samples of the films before this one
    for (const Film* film : films) {
      for (int row = 0; row < static_cast<int>(film->used.size()); ++row) {
        if (HeldOut(*film, options, row)) continue;
        problem.AddResidualBlock(new SampleCost(shared, offset + row, n),
                                 new ceres::HuberLoss(options.huber), u.data());
      }
      offset += static_cast<int>(film->used.size());
    }
    for (const Prior& prior : options.priors) {
      const int g = prior.global;
      const auto it = std::find(free.begin(), free.end(), g);
      if (it == free.end()) continue;
      const int k = static_cast<int>(it - free.begin());
      auto* cost = new PriorCost(k, n, base[g], InfoOf(g, n_loads, n_films).scale, prior.mean, prior.sd);
      problem.AddResidualBlock(cost, nullptr, u.data());
    }
    for (int k = 0; k < n; ++k) {
      const GlobalInfo info = InfoOf(free[k], n_loads, n_films);
      lower.push_back((info.lower - base[free[k]]) / info.scale);
      upper.push_back((info.upper - base[free[k]]) / info.scale);
      problem.SetParameterLowerBound(u.data(), k, lower.back());
      problem.SetParameterUpperBound(u.data(), k, upper.back());
    }
  }
  static ceres::Problem::Options ProblemOptions(SharedSimulation* shared) {
    ceres::Problem::Options popt;
    popt.evaluation_callback = shared;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    return popt;
  }

  std::vector<double> u;
  SharedSimulation shared;
  ceres::Problem problem;
  std::vector<double> lower, upper;
};

// One Levenberg-Marquardt solve from u0, the coordinates in `held` kept
// where they start.
SolveOutcome SolveOnce(const Films& films, const Values& base, const std::vector<int>& free,
                       const FitOptions& options, std::vector<double> u0, LineSearch line_search,
                       const std::vector<int>& held = {}) {
  SolveProblem p(films, base, free, options, std::move(u0));
  if (!held.empty())
    p.problem.SetManifold(p.u.data(), new ceres::SubsetManifold(static_cast<int>(free.size()), held));
  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::DENSE_QR;
  sopt.max_num_iterations = options.max_iterations;
  sopt.function_tolerance = 1e-9;
  sopt.parameter_tolerance = 1e-9;
  sopt.line_search_interpolation_type =
      line_search == LineSearch::kFromAStart ? ceres::CUBIC : ceres::QUADRATIC;
  sopt.num_threads = 1;
  sopt.logging_type = ceres::SILENT;
  IterationWatch watch(options);
  sopt.callbacks.push_back(&watch);
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &p.problem, &summary);
  SolveOutcome out;
  out.u = p.u;
  out.cost = summary.final_cost;
  out.converged = summary.termination_type == ceres::CONVERGENCE || watch.stalled();
  out.failed = summary.termination_type == ceres::FAILURE || !std::isfinite(summary.final_cost);
  out.step_collapsed = summary.termination_type == ceres::CONVERGENCE &&
                       summary.message.rfind("Parameter tolerance", 0) == 0;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.message = watch.stalled() ? fmt::format("Stalled: the last {} steps lowered the cost by less than {:g} together.",
                                              kStallSteps, options.stall_cost)
                                : summary.message;
  return out;
}

// The coordinates of u on a bound the cost's gradient presses against (at
// the lower bound with the cost rising inward, or at the upper).
std::vector<int> PressedBounds(const Films& films, const Values& base, const std::vector<int>& free,
                               const FitOptions& options, const std::vector<double>& u) {
  SolveProblem p(films, base, free, options, u);
  double cost = 0;
  std::vector<double> g;
  std::vector<int> pressed;
  if (!p.problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, &g, nullptr)) return pressed;
  for (int k = 0; k < static_cast<int>(u.size()); ++k) {
    const double tol = 1e-9 * (p.upper[k] - p.lower[k]);
    if ((u[k] <= p.lower[k] + tol && g[k] > 0) || (u[k] >= p.upper[k] - tol && g[k] < 0)) pressed.push_back(k);
  }
  return pressed;
}

// A solve, and where it ran out of iterations or its steps collapsed with
// parameters pressed on their bounds, a second from where it stopped with
// those held there.
// Ceres projects each Levenberg-Marquardt step onto the bounds: with a
// parameter pressed on one (C_D at 0 or 10), the step it computes wants to
// cross it and what is left after projection lowers the cost a few 1e-4 a
// step, for hundreds of steps, or nothing, until the trust region has
// shrunk to a step too short to move the parameters (Ceres then reports
// convergence on its parameter tolerance). Held, the step is the face's own
// Gauss-Newton step. A held parameter the gradient no longer presses is let
// go in a last solve.
SolveOutcome Solve(const Films& films, const Values& base, const std::vector<int>& free,
                   const FitOptions& options, std::vector<double> u0, LineSearch line_search) {
  SolveOutcome out = SolveOnce(films, base, free, options, std::move(u0), line_search);
  if ((out.converged && !out.step_collapsed) || out.failed || !options.hold_pressed_bounds ||
      (options.cancel && options.cancel->load()))
    return out;
  const std::vector<int> held = PressedBounds(films, base, free, options, out.u);
  if (held.empty() || held.size() == free.size()) return out;  // nothing to hold, or nothing left to move
  SolveOutcome on = SolveOnce(films, base, free, options, out.u, LineSearch::kNearASolution, held);
  if (on.failed || on.cost > out.cost) return out;
  std::string names;
  for (int k : held) names += (names.empty() ? "" : ", ") + InfoOf(free[k], NumLoads(films), NumFilms(films)).name;
  LOG(INFO) << "solve " << (out.converged ? "ended on a collapsed step" : "ran out of iterations") << " at cost "
            << out.cost << " with " << names
            << " pressed on a bound; held there: " << on.message << ", cost " << on.cost;
  on.iterations += out.iterations;
  const std::vector<int> still = PressedBounds(films, base, free, options, on.u);
  if (on.converged && std::includes(still.begin(), still.end(), held.begin(), held.end())) {
    on.message += " (" + names + " held at a bound)";
    return on;
  }
  SolveOutcome last = SolveOnce(films, base, free, options, on.u, LineSearch::kNearASolution);
  if (last.failed || last.cost > on.cost) return on;
  last.iterations += on.iterations;
  return last;
}

int DefaultJacobianThreads() {
  if (const char* env = std::getenv("EJECTID_THREADS")) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && v >= 1 && v <= 64) return static_cast<int>(v);
    LOG(WARNING) << "EJECTID_THREADS='" << env << "' is not a number 1-64: ignored";
  }
  cpu_set_t set;  // the cores this process may run on (a container's, not the host's)
  const int cores = sched_getaffinity(0, sizeof(set), &set) == 0
                        ? CPU_COUNT(&set)
                        : static_cast<int>(std::thread::hardware_concurrency());
  return std::clamp(cores, 1, 4);
}

std::atomic<int> jacobian_threads{0};  // 0: not chosen yet

}  // namespace

int JacobianThreads() {
  int n = jacobian_threads.load();
  if (n == 0) {
    n = DefaultJacobianThreads();
    jacobian_threads.store(n);
  }
  return n;
}

void SetJacobianThreads(int n) { jacobian_threads.store(n > 0 ? std::min(n, 64) : DefaultJacobianThreads()); }

namespace {

// Film's Jacobian rows (from `row0` of *J, one column per direction) for
// the directions that move it (the model parameters, its own nuisances, the
// loads it carries); columns of other films' nuisances are left as they are.
void FillJacobian(const Film& film, const Values& values, const std::vector<int>& dirs, int row0,
                  Eigen::MatrixXd* J) {
  const int m = 3 * static_cast<int>(film.used.size());
  const int n_films = values.n_films();
  std::vector<int> cols;  // of `dirs` that move this film
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    const int owner = FilmOf(dirs[k], n_films);
    const bool is_load = dirs[k] >= model::kNumParams + n_films * kNumFilmParams;
    if (owner == film.index || (owner < 0 && (!is_load || !film.loads.empty())))
      cols.push_back(static_cast<int>(k));
  }
  // One Jet pass per kJetWidth columns, the columns shared evenly, each pass
  // on the narrowest Jet that holds its share; the passes are independent
  // (each writes its own columns of J), so they run on up to JacobianThreads().
  const int n_cols = static_cast<int>(cols.size());
  const int n_chunks = (n_cols + static_cast<int>(kJetWidth) - 1) / static_cast<int>(kJetWidth);
  const int width = n_chunks > 0 ? (n_cols + n_chunks - 1) / n_chunks : 0;
  g_jet_passes += n_chunks;
  t_jet_passes += n_chunks;
  auto pass = [&](int c) {
    const int start = c * width;
    std::vector<int> chunk;
    for (int k = start; k < std::min(n_cols, start + width); ++k) chunk.push_back(dirs[cols[k]]);
    auto fill = [&](auto jet) {
      using Jet = decltype(jet);
      std::vector<Jet> rj;
      ResidualsT<Jet>(film, Seed<Jet>(values, chunk), &rj, nullptr, nullptr);
      for (int i = 0; i < m; ++i)
        for (std::size_t k = 0; k < chunk.size(); ++k) (*J)(row0 + i, cols[start + k]) = rj[i].v[k];
    };
    if (width <= 4)
      fill(FitJet4());
    else if (width <= 6)
      fill(FitJet6());
    else
      fill(FitJet());
  };
  const int n_threads = std::min(JacobianThreads(), n_chunks);
  std::vector<std::exception_ptr> failed(n_threads);
  auto share = [&](int t) {  // passes t, t + n_threads, ...; an exception waits for the join
    try {
      for (int c = t; c < n_chunks; c += n_threads) pass(c);
    } catch (...) {
      failed[t] = std::current_exception();
    }
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < n_threads; ++t) helpers.emplace_back(share, t);
  share(0);  // this thread takes its share
  for (std::thread& h : helpers) h.join();
  for (const std::exception_ptr& f : failed)
    if (f) std::rethrow_exception(f);
}

// One film's residuals and, when `dirs` is not empty, their Jacobian.
Evaluation EvaluateOne(const Film& film, const Values& values, const std::vector<int>& dirs) {
  Evaluation e;
  const int m = 3 * static_cast<int>(film.used.size());
  e.r.resize(m);
  e.film_rows = {0, m};
  std::vector<double> r;
  e.sim_ok = ResidualsT<double>(film, Seed<double>(values, {}), &r, &e.simulated, &e.sim_message);
  ++g_runs;
  ++t_runs;
  for (int i = 0; i < m; ++i) e.r(i) = r[i];
  e.J = Eigen::MatrixXd::Zero(m, dirs.size());
  if (!dirs.empty() && e.sim_ok) FillJacobian(film, values, dirs, 0, &e.J);
  return e;
}

// The Jacobian of an evaluation made without one (every film's run ended
// well), the same as EvaluateFilms(films, values, dirs).J.
void AddJacobian(const Films& films, const Values& values, const std::vector<int>& dirs, Evaluation* e) {
  e->J = Eigen::MatrixXd::Zero(e->r.size(), dirs.size());
  for (std::size_t k = 0; k < films.size(); ++k)
    FillJacobian(*films[k], values, dirs, e->film_rows[k], &e->J);
}

template <typename FilmPtr>
Evaluation EvaluateFilms(const std::vector<FilmPtr>& films, const Values& values,
                         const std::vector<int>& dirs) {
  if (films.size() == 1) return EvaluateOne(*films[0], values, dirs);
  std::vector<Evaluation> parts;
  Evaluation e;
  e.film_rows = {0};
  for (const auto& film : films) {
    parts.push_back(EvaluateOne(*film, values, dirs));
    e.film_rows.push_back(e.film_rows.back() + static_cast<int>(parts.back().r.size()));
    if (!parts.back().sim_ok && e.sim_ok) {
      e.sim_ok = false;
      e.sim_message =
          "film " + std::to_string(film->index) + " (" + film->case_id + "): " + parts.back().sim_message;
    }
  }
  const int m = e.film_rows.back();
  e.r.resize(m);
  e.J.resize(m, dirs.size());
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const int a = e.film_rows[k], rows = e.film_rows[k + 1] - a;
    e.r.segment(a, rows) = parts[k].r;
    e.J.middleRows(a, rows) = parts[k].J;
    e.simulated.insert(e.simulated.end(), parts[k].simulated.begin(), parts[k].simulated.end());
  }
  return e;
}

// The mean square of differences from their median absolute value
// (1.4826 MAD, squared): robust to outliers. Reorders `d`.
double RobustMeanSquare(std::vector<double>& d) {
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  const double s = 1.4826 * d[d.size() / 2];
  return s * s;
}

// Half the mean square of a series' differences `lag` samples apart: the
// variogram at that lag, robust to outliers; NaN when the series is too short.
double RobustVariogram(const std::vector<double>& v, int lag) {
  if (v.size() < 8 + static_cast<std::size_t>(lag)) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> d;
  for (std::size_t i = lag; i < v.size(); ++i) d.push_back(std::abs(v[i] - v[i - lag]));
  return 0.5 * RobustMeanSquare(d);
}

// A series' second differences `lag` samples apart over [a, b), their
// robust mean square over 6: the variance of white noise; a trend linear
// over two lags leaves no trace. NaN when the range is too short.
double RobustCurvatureVariance(const std::vector<double>& v, std::size_t a, std::size_t b, int lag) {
  const std::size_t l = static_cast<std::size_t>(lag);
  if (b < a + 8 + 2 * l) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> d;
  for (std::size_t i = a + 2 * l; i < b; ++i) d.push_back(std::abs(v[i] - 2 * v[i - l] + v[i - 2 * l]));
  return RobustMeanSquare(d) / 6.0;
}

// f, given at increasing times t, at `x`: linear between, constant beyond.
double PiecewiseLinear(const std::vector<double>& t, const std::vector<double>& f, double x) {
  if (x <= t.front()) return f.front();
  if (x >= t.back()) return f.back();
  const std::size_t k = std::upper_bound(t.begin(), t.end(), x) - t.begin();
  const double w = (x - t[k - 1]) / (t[k] - t[k - 1]);
  return (1 - w) * f[k - 1] + w * f[k];
}

// kNoiseLag_s in samples at the film's median step between used samples, at least 1.
int NoiseLag(const Film& film) {
  std::vector<double> dt;
  for (std::size_t k = 1; k < film.used.size(); ++k)
    dt.push_back(film.record.samples[film.used[k]].t_s - film.record.samples[film.used[k - 1]].t_s);
  if (dt.empty()) return 1;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double step = dt[dt.size() / 2];
  return step > 0 ? std::max(1, static_cast<int>(std::lround(kNoiseLag_s / step))) : 1;
}

}  // namespace

NoiseEstimate EstimateNoise(const std::vector<double>& v, int lag) {
  NoiseEstimate e;
  const double sill = RobustVariogram(v, lag);
  if (!(sill > 0) || !std::isfinite(sill)) return e;
  e.scale = std::sqrt(sill);
  for (int h = 1; h < lag; ++h) e.correlation.push_back(std::clamp(1.0 - RobustVariogram(v, h) / sill, 0.0, 1.0));
  return e;
}

double NoiseProfile::At(int channel, double t) const {
  return factor[channel].empty() ? 1.0 : PiecewiseLinear(t_s, factor[channel], t);
}

namespace {

// The noise's correlation at lag h from EstimateNoise's (lags 1 ... below
// the one measured; 0 beyond).
double CorrelationAt(const std::vector<double>& rho, int h) {
  h = std::abs(h);
  if (h == 0) return 1.0;
  return h <= static_cast<int>(rho.size()) ? rho[h - 1] : 0.0;
}

}  // namespace

// The spread of a block's log scale: the median of |second differences| of
// n Gaussian values has a relative sd of 1.166 / sqrt(n) (so its log too),
// times the variance factor of their correlation from one to the next.
// Second differences `lag` apart overlap (-2/3 at one lag, 1/6 at two, and
// the noise's own correlation), and the absolute values of two Gaussians of
// correlation r correlate (2/pi)(r asin r + sqrt(1 - r^2) - 1) / (1 - 2/pi).
NoiseShape EstimateNoiseShape(const std::vector<double>& t_s, const std::vector<double>& v, int lag,
                              const std::vector<double>& correlation) {
  NoiseShape shape;
  const std::size_t n = v.size();
  if (n < 2 || t_s.size() != n || lag < 1) return shape;
  const double step = (t_s.back() - t_s.front()) / static_cast<double>(n - 1);
  if (!(step > 0)) return shape;
  const std::size_t per_block = std::max<std::size_t>(
      kNoiseBlockMinSamples + 2 * lag, static_cast<std::size_t>(std::ceil(kNoiseBlock_s / step)));
  const std::size_t blocks = n / per_block;
  if (blocks < 3) return shape;
  double factor_abs = 1;
  {
    const double gamma0 = 6 - 8 * CorrelationAt(correlation, lag) + 2 * CorrelationAt(correlation, 2 * lag);
    for (int h = 1; h <= 3 * lag; ++h) {
      const double g = 6 * CorrelationAt(correlation, h) -
                       4 * (CorrelationAt(correlation, lag - h) + CorrelationAt(correlation, lag + h)) +
                       CorrelationAt(correlation, 2 * lag - h) + CorrelationAt(correlation, 2 * lag + h);
      const double r = std::clamp(g / gamma0, -1.0, 1.0);
      factor_abs += 2 * (2 / kPi) * (r * std::asin(r) + std::sqrt(1 - r * r) - 1) / (1 - 2 / kPi);
    }
  }
  std::vector<double> log_s, w;
  for (std::size_t j = 0; j < blocks; ++j) {
    const std::size_t a = j * per_block, b = j + 1 == blocks ? n : a + per_block;
    const double var = RobustCurvatureVariance(v, a, b, lag);
    if (!(var > 0) || !std::isfinite(var)) return NoiseShape{};
    const double m = static_cast<double>(b - a - 2 * lag);
    log_s.push_back(0.5 * std::log(var));
    w.push_back(m / (1.166 * 1.166 * factor_abs));
    double t = 0;
    for (std::size_t i = a; i < b; ++i) t += t_s[i];
    shape.t_s.push_back(t / static_cast<double>(b - a));
  }
  double sw = 0, swl = 0;
  for (std::size_t j = 0; j < blocks; ++j) {
    sw += w[j];
    swl += w[j] * log_s[j];
  }
  const double mean = swl / sw;
  for (std::size_t j = 0; j < blocks; ++j) {
    shape.statistic += w[j] * (log_s[j] - mean) * (log_s[j] - mean);
    shape.factor.push_back(std::exp(log_s[j] - mean));
  }
  shape.critical = ChiSquareQuantile(kNoiseShapeP, static_cast<int>(blocks) - 1);
  shape.varies = shape.statistic > shape.critical;
  return shape;
}

namespace {

void CheckLayout(const Films& films, const Values& start) {
  CHECK(!films.empty());
  CHECK_EQ(start.n_films(), NumFilms(films));
  for (int k = 0; k < NumFilms(films); ++k) {
    CHECK_EQ(films[k]->index, k);
    if (films.size() > 1) CHECK(films[k]->loads.empty()) << "localised loads need a single film";
  }
}

// The options with the frame's tilt and z scale carrying their priors when free.
FitOptions WithFramePriors(const FitOptions& options_in, const std::vector<int>& free, int n_films) {
  FitOptions options = options_in;
  for (int f = 0; f < n_films; ++f)
    for (const auto& [p, sd] :
         {std::pair{kFilmFrameTilt, kFrameTiltPriorSd}, std::pair{kFilmZScale, kZScalePriorSd}}) {
      const int g = FilmIndex(p, f);
      const bool has = std::any_of(options.priors.begin(), options.priors.end(),
                                   [g](const Prior& pr) { return pr.global == g; });
      if (!has && std::find(free.begin(), free.end(), g) != free.end())
        options.priors.push_back({g, 0.0, sd});
    }
  return options;
}

// Solves again from `options.multistart` Latin-hypercube starts over a band
// of the bounds around the start; keeps the best in *best and counts the
// starts (and those that agree with the best) in *result.
void Multistart(const Films& films, const Values& start, const std::vector<int>& free,
                const FitOptions& options, SolveOutcome* best, FitResult* result) {
  const int n = static_cast<int>(free.size());
  std::mt19937 rng(12345);
  const int k_starts = options.multistart;
  std::vector<std::vector<double>> lhs(n, std::vector<double>(k_starts));
  for (int d = 0; d < n; ++d) {
    std::vector<int> perm(k_starts);
    for (int i = 0; i < k_starts; ++i) perm[i] = i;
    std::shuffle(perm.begin(), perm.end(), rng);
    std::uniform_real_distribution<double> uni(0, 1);
    const GlobalInfo info = InfoOf(free[d], NumLoads(films), NumFilms(films));
    const double lo = std::max(info.lower, start[free[d]] - 30 * info.scale);
    const double hi = std::min(info.upper, start[free[d]] + 30 * info.scale);
    for (int i = 0; i < k_starts; ++i)
      lhs[d][i] = (lo + (hi - lo) * (perm[i] + uni(rng)) / k_starts - start[free[d]]) / info.scale;
  }
  std::vector<double> costs{best->cost};
  for (int i = 0; i < k_starts; ++i) {
    std::vector<double> u0(n);
    for (int d = 0; d < n; ++d) u0[d] = lhs[d][i];
    SolveOutcome o = SolveOnce(films, start, free, options, u0, LineSearch::kFromAStart);
    ++result->starts;
    if (o.failed) continue;  // a start where the run fails at once
    costs.push_back(o.cost);
    if (o.cost < best->cost) *best = o;
  }
  result->starts_agreed = 0;
  for (double c : costs)
    if (c <= best->cost * 1.001 + 1e-6) ++result->starts_agreed;
}

// Re-estimates each film's and channel's noise from its whitened residuals
// at v: along the film (EstimateNoiseShape, kept in the film's noise_profile
// where the blocks differ), then its scale and correlation from frame to
// frame (EstimateNoise at NoiseLag); true when the profile changed or a
// scale by more than 5 %.
bool ReestimateNoise(const Films& films, const Values& v, const FitOptions& options) {
  const Evaluation e = EvaluateFilms(films, v, {});
  bool changed = false;
  for (int f = 0; f < NumFilms(films); ++f) {
    Film& film = *films[f];
    const int a = e.film_rows[f], b = e.film_rows[f + 1];
    const int lag = NoiseLag(film);
    std::array<NoiseShape, 3> shapes;
    std::array<NoiseEstimate, 3> noise;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> rc, tc;
      for (int i = a + c; i < b; i += 3)
        if (!HeldOut(film, options, (i - a) / 3)) {
          rc.push_back(e.r(i));
          tc.push_back(film.record.samples[film.used[(i - a) / 3]].t_s);
        }
      // Along the film first: where the stated sigmas do not follow the
      // noise, the film-wide scale is measured on the residuals evened out.
      noise[c] = EstimateNoise(rc, lag);
      shapes[c] = EstimateNoiseShape(tc, rc, lag, noise[c].correlation);
      if (shapes[c].varies) {
        const auto [lo, hi] = std::minmax_element(shapes[c].factor.begin(), shapes[c].factor.end());
        LOG(INFO) << "film " << film.case_id << ", channel " << c << ": the stated sigmas do not follow the noise "
                  << "along the film (blocks " << *lo << "-" << *hi << " of its level, chi-square "
                  << shapes[c].statistic << " against " << shapes[c].critical << "): taken per block";
        for (std::size_t i = 0; i < rc.size(); ++i) rc[i] /= PiecewiseLinear(shapes[c].t_s, shapes[c].factor, tc[i]);
        noise[c] = EstimateNoise(rc, lag);
      }
    }
    if (shapes[0].varies || shapes[1].varies || shapes[2].varies) {
      // The blocks are the same for every channel (the same samples).
      const std::vector<double>& centres = std::find_if(shapes.begin(), shapes.end(), [](const NoiseShape& s) {
                                             return s.varies;
                                           })->t_s;
      NoiseProfile next{centres, {}};
      for (int c = 0; c < 3; ++c) {
        if (!shapes[c].varies && film.noise_profile.factor[c].empty()) continue;
        for (std::size_t j = 0; j < centres.size(); ++j)
          next.factor[c].push_back(film.noise_profile.At(c, centres[j]) *
                                   (shapes[c].varies ? shapes[c].factor[j] : 1.0));
      }
      film.noise_profile = next;
      changed = true;
    }
    for (int c = 0; c < 3; ++c) {
      const NoiseEstimate& n = noise[c];
      film.noise_correlation[c] = n.correlation;
      if (n.scale > 0 && std::isfinite(n.scale) && std::abs(n.scale - 1.0) > 0.05) {
        film.noise_scale[c] *= n.scale;
        changed = true;
      }
    }
  }
  return changed;
}

// The result at the solution v: its evaluation with the Jacobian over the
// free parameters, the cost, the Huber weights and the noise scales.
void Conclude(const Films& films, const Values& v, const SolveOutcome& best, const FitOptions& options,
              FitResult* result) {
  result->values = v;
  result->converged = best.converged;
  result->iterations = best.iterations;
  result->message = best.message;
  result->noise_scale = films[0]->noise_scale;
  for (const Film* film : films) result->noise_scales.push_back(film->noise_scale);
  result->noise_correlation = films[0]->noise_correlation;
  for (const Film* film : films) result->noise_correlations.push_back(film->noise_correlation);
  result->noise_profile = films[0]->noise_profile;
  for (const Film* film : films) result->noise_profiles.push_back(film->noise_profile);
  result->eval = EvaluateFilms(films, v, result->free);
  result->cost = 0.5 * result->eval.r.squaredNorm();
  result->objective = best.cost;
  result->weights = Eigen::VectorXd::Ones(result->eval.r.size());
  for (int i = 0; i + 2 < result->eval.r.size(); i += 3) {
    const double norm = result->eval.r.segment<3>(i).norm();
    const double w = norm > options.huber ? std::sqrt(options.huber / norm) : 1.0;
    result->weights.segment<3>(i).setConstant(w);
  }
  if (!result->eval.sim_ok) {
    result->converged = false;
    result->message = "the simulation failed at the solution: " + result->eval.sim_message;
  }
}

FitResult FitFilms(const Films& films, const Values& start, const std::vector<int>& free,
                   const FitOptions& options_in) {
  CheckLayout(films, start);
  const int n = static_cast<int>(free.size());
  const FitOptions options = WithFramePriors(options_in, free, NumFilms(films));
  FitResult result;
  result.free = free;
  result.priors = options.priors;
  // A fit that re-estimates the noise starts from the caller's guess; one
  // that keeps it carries on from (or refits near) a solution.
  const LineSearch first = options.reestimate_noise ? LineSearch::kFromAStart : LineSearch::kNearASolution;
  SolveOutcome best = Solve(films, start, free, options, std::vector<double>(n, 0.0), first);
  if (options.multistart > 0) Multistart(films, start, free, options, &best, &result);
  Values v = Moved(films, start, free, best.u.data());
  // With the noise re-estimated, refit from the solution.
  if (options.reestimate_noise && ReestimateNoise(films, v, options)) {
    const SolveOutcome again =
        Solve(films, v, free, options, std::vector<double>(n, 0.0), LineSearch::kNearASolution);
    v = Moved(films, v, free, again.u.data());
    best.converged = again.converged;
    best.cost = again.cost;
    best.iterations += again.iterations;
    best.message = again.message;
  }
  Conclude(films, v, best, options, &result);
  return result;
}

}  // namespace

int FilmIndex(FilmParam p, int film) { return model::kNumParams + film * kNumFilmParams + p; }
int NumGlobal(int n_loads, int n_films) { return model::kNumParams + n_films * kNumFilmParams + 3 * n_loads; }
int FilmOf(int g, int n_films) {
  const int gf = g - model::kNumParams;
  return gf >= 0 && gf < n_films * kNumFilmParams ? gf / kNumFilmParams : -1;
}

GlobalInfo InfoOf(int g, int n_loads, int n_films) {
  GlobalInfo info;
  if (g < model::kNumParams) {
    const model::ParamInfo& p = model::ParamInfos()[g];
    info.name = std::string(p.name);
    info.unit = std::string(p.unit);
    info.lower = g == model::kCatapultRise ? kCatapultRiseFitLower_s : p.lower;
    info.upper = p.upper;
    const double span = p.upper - p.lower;
    info.scale = std::max(span * 0.01, 1e-6);
    return info;
  }
  g -= model::kNumParams;
  if (g < n_films * kNumFilmParams) {
    const int f = g / kNumFilmParams;
    g %= kNumFilmParams;
    static const double lo[] = {-0.05, 0.9, -1, -1, -5, -0.01, -0.01},
                        hi[] = {0.05, 1.1, 1, 1, 5, 0.01, 0.01};
    static const double sc[] = {1e-3, 1e-3, 0.01, 0.01, 0.1, 1e-5, 1e-5};
    info.name = kFilmNames[g];
    if (n_films > 1) info.name += "[" + std::to_string(f) + "]";
    info.unit = kFilmUnits[g];
    info.lower = lo[g];
    info.upper = hi[g];
    info.scale = sc[g];
    return info;
  }
  g -= n_films * kNumFilmParams;
  CHECK_LT(g, 3 * n_loads);
  static const char* axes[] = {"force_x", "force_z", "moment_y"};
  static const char* units[] = {"N s", "N s", "N m s"};
  info.name = "load" + std::to_string(g / 3) + "_" + axes[g % 3];
  info.unit = units[g % 3];
  info.lower = -2000;
  info.upper = 2000;
  info.scale = 1.0;
  return info;
}

int GlobalFromName(const std::string& name, int n_loads, int n_films) {
  for (int g = 0; g < NumGlobal(n_loads, n_films); ++g)
    if (InfoOf(g, n_loads, n_films).name == name) return g;
  return -1;
}

double& Values::operator[](int g) {
  if (g < model::kNumParams) return model[g];
  g -= model::kNumParams;
  if (g < n_films() * kNumFilmParams) return film_at(g / kNumFilmParams)[g % kNumFilmParams];
  return loads[g - n_films() * kNumFilmParams];
}
double Values::operator[](int g) const { return const_cast<Values&>(*this)[g]; }

model::ParamVector<double> ModelParamsFor(const Film& film, const Values& values) {
  model::ParamVector<double> p = values.model;
  if (film.wind_mps) p[model::kWind] = *film.wind_mps;
  return p;
}

void SelectSamples(Film* film, const Values& nominal) {
  film->used.clear();
  const double t_stop = nominal.model[model::kSeparationTime] - 0.01;
  const FilmNuisances& nuis = nominal.film_at(film->index);
  for (int i = 0; i < static_cast<int>(film->record.samples.size()); ++i) {
    const double t = nuis[kFilmTimeScale] * film->record.samples[i].t_s + nuis[kFilmTimeOffset];
    if (t < t_stop) film->used.push_back(i);
  }
}

SimulationCount SimulationsSoFar() { return {g_runs.load(), g_jet_passes.load()}; }
SimulationCount SimulationsOnThisThread() { return {t_runs, t_jet_passes}; }

Evaluation Evaluate(const Film& film, const Values& values, const std::vector<int>& dirs) {
  return EvaluateOne(film, values, dirs);
}

Evaluation Evaluate(const std::vector<Film>& films, const Values& values, const std::vector<int>& dirs) {
  std::vector<const Film*> ptrs;
  for (const Film& f : films) ptrs.push_back(&f);
  return EvaluateFilms(ptrs, values, dirs);
}

bool DigitisedByEjectid(const digitised::Record& record) {
  for (const std::string& c : record.comments)
    if (c.rfind("digitised by ejectid", 0) == 0) return true;
  return false;
}

Eigen::MatrixXd PriorRows(const FitResult& fit) {
  std::vector<std::pair<int, double>> rows;
  for (const Prior& prior : fit.priors) {
    const auto it = std::find(fit.free.begin(), fit.free.end(), prior.global);
    if (it != fit.free.end()) rows.push_back({static_cast<int>(it - fit.free.begin()), prior.sd});
  }
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(static_cast<int>(rows.size()), static_cast<int>(fit.free.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) P(static_cast<int>(i), rows[i].first) = 1.0 / rows[i].second;
  return P;
}

Eigen::VectorXd PriorResiduals(const FitResult& fit) {
  std::vector<double> z;
  for (const Prior& prior : fit.priors)
    if (std::find(fit.free.begin(), fit.free.end(), prior.global) != fit.free.end())
      z.push_back((fit.values[prior.global] - prior.mean) / prior.sd);
  return Eigen::Map<const Eigen::VectorXd>(z.data(), static_cast<Eigen::Index>(z.size()));
}

FitResult Fit(Film& film, const Values& start, const std::vector<int>& free, const FitOptions& options) {
  return FitFilms({&film}, start, free, options);
}

FitResult Fit(std::vector<Film>& films, const Values& start, const std::vector<int>& free,
              const FitOptions& options) {
  Films ptrs;
  for (Film& f : films) ptrs.push_back(&f);
  return FitFilms(ptrs, start, free, options);
}

namespace {
FitResult CarryOnFilms(const Films& films, const FitResult& stopped, const std::vector<int>& free,
                       const FitOptions& options, int more_iterations) {
  if (stopped.converged || !stopped.eval.sim_ok || stopped.iterations < options.max_iterations)
    return stopped;
  FitOptions more = options;
  more.multistart = 0;
  more.reestimate_noise = false;
  more.max_iterations = more_iterations;
  FitResult cont = FitFilms(films, stopped.values, free, more);
  LOG(INFO) << "fit carried on: " << cont.message << " (" << cont.iterations << " more iterations), objective "
            << stopped.objective << " -> " << cont.objective << ", cost " << stopped.cost << " -> " << cont.cost;
  // Judged on what the solver minimises: with outliers the Huber weights
  // change as it goes, and the unweighted cost can rise while it falls.
  if (!cont.eval.sim_ok || cont.objective > stopped.objective) return stopped;
  cont.iterations += stopped.iterations;
  cont.starts = stopped.starts;
  cont.starts_agreed = stopped.starts_agreed;
  return cont;
}
}  // namespace

FitResult CarryOn(Film& film, const FitResult& stopped, const std::vector<int>& free,
                  const FitOptions& options, int more_iterations) {
  return CarryOnFilms({&film}, stopped, free, options, more_iterations);
}

FitResult CarryOn(std::vector<Film>& films, const FitResult& stopped, const std::vector<int>& free,
                  const FitOptions& options, int more_iterations) {
  Films ptrs;
  for (Film& f : films) ptrs.push_back(&f);
  return CarryOnFilms(ptrs, stopped, free, options, more_iterations);
}

FitResult FilmSlice(const FitResult& joint, int k) {
  FitResult s = joint;
  const int a = joint.eval.film_rows[k], rows = joint.eval.film_rows[k + 1] - a;
  s.eval.r = joint.eval.r.segment(a, rows);
  s.eval.J = joint.eval.J.middleRows(a, rows);
  s.eval.simulated.assign(joint.eval.simulated.begin() + a, joint.eval.simulated.begin() + a + rows);
  s.eval.film_rows = {0, rows};
  s.weights = joint.weights.segment(a, rows);
  if (k < static_cast<int>(joint.noise_scales.size())) s.noise_scale = joint.noise_scales[k];
  if (k < static_cast<int>(joint.noise_correlations.size())) s.noise_correlation = joint.noise_correlations[k];
  if (k < static_cast<int>(joint.noise_profiles.size())) s.noise_profile = joint.noise_profiles[k];
  s.cost = 0.5 * s.eval.r.squaredNorm();
  return s;
}

}  // namespace ejectid::identify
