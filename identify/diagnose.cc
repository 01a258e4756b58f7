#include "identify/diagnose.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include "Eigen/QR"
#include "common/chi_square.h"
#include "common/progress.h"
#include "fmt/format.h"
#include "fmt/ranges.h"
#include "glog/logging.h"
#include "identify/effects.h"
#include "identify/jet.h"
#include "model/params.h"
#include "nlohmann/json.hpp"

namespace ejectid::identify {
namespace {

using Events = model::EventTimes;

const char* kChannels[3] = {"x_m", "z_m", "theta_deg"};
const char* kChannelWords[3] = {"horizontal position", "height", "pitch"};
const char* kChannelUnits[3] = {"m", "m", "deg"};

// Chi-square at p = 1e-3 (10.83 for 1 dof, 13.82 for 2, 16.27 for 3).
double ChiSquareCritical(int dof) { return ChiSquareQuantile(1e-3, dof); }

Eigen::VectorXd Weighted(const FitResult& f) { return f.eval.r.cwiseProduct(f.weights); }

// The variance factor of a direction `v` over the samples' rows (the first
// n_data, inflated by the residuals' autocorrelation along it) and the
// priors' (white), each weighted by its share of |v|^2; 1 for v = 0.
double InflationAlong(const Eigen::VectorXd& v, const Eigen::VectorXd& res, int n_data) {
  const double all = v.squaredNorm(), data = v.head(n_data).squaredNorm();
  if (!(all > 0)) return 1.0;
  return (ColouredVarianceFactor(v.head(n_data), res.head(n_data)) * data + (all - data)) / all;
}

// The share of a signature's norm outside the span of `given`'s columns.
double ShareOutside(const Eigen::MatrixXd& S, const Eigen::MatrixXd& given) {
  const double all = S.norm();
  if (!(all > 0)) return 0;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(given);
  return (S - given * qr.solve(S)).norm() / all;
}

// Below this share outside another's, two candidates' signatures are one
// to first order (a parachute delay and a slower fill: 0 to rounding).
constexpr double kTwinShare = 0.01;

}  // namespace

double ScoreGiven(const Eigen::MatrixXd& S, const Eigen::VectorXd& res, const Eigen::MatrixXd& given) {
  Eigen::MatrixXd St = S;
  Eigen::VectorXd r = res;
  if (given.cols() > 0) {
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(given);
    St -= given * qr.solve(S);
    r -= given * qr.solve(res);
  }
  const Eigen::MatrixXd F = St.transpose() * St;
  if (!(F.norm() > 1e-12 * S.squaredNorm())) return 0;
  const Eigen::VectorXd g = St.transpose() * r;
  return g.dot(F.ldlt().solve(g));
}

namespace {

// Half the sum of squared weighted residuals over the samples fitted
// (holdout_only false) or over the held-out ones (true).
double WeightedCost(const Evaluation& e, const Eigen::VectorXd& w, const Film& film, bool holdout_only) {
  double c = 0;
  for (int i = 0; i < e.r.size(); ++i) {
    const bool held = !film.holdout.empty() && film.holdout[i / 3];
    if (holdout_only != held) continue;
    c += 0.5 * std::pow(e.r(i) * w(i), 2);
  }
  return c;
}

// The Jacobian's rows scaled by `w` (whitened and Huber-weighted).
Eigen::MatrixXd RowsWeighted(const Eigen::MatrixXd& J, const Eigen::VectorXd& w) {
  Eigen::MatrixXd Jw = J;
  for (int i = 0; i < Jw.rows(); ++i) Jw.row(i) *= w(i);
  return Jw;
}

// The covariance of a fit over `free`, its Jacobian's rows weighted by `w`.
Uncertainty UncertaintyOf(const FitResult& f, const std::vector<int>& free, const Eigen::VectorXd& w,
                          int n_loads) {
  std::vector<std::string> names;
  std::vector<double> scales;
  for (int g : free) {
    names.push_back(InfoOf(g, n_loads).name);
    scales.push_back(InfoOf(g, n_loads).scale);
  }
  return ComputeUncertainty(RowsWeighted(f.eval.J, w), Weighted(f), names, scales, {}, PriorRows(f));
}

// The prior on a free parameter that the fit sits furthest from, in its sd.
struct PriorOff {
  int global = -1;
  double mean = 0, sd = 1, z = 0;
  double ZAt(const FitResult& f) const { return global < 0 ? 0 : (f.values[global] - mean) / sd; }
};
PriorOff WorstPrior(const FitResult& f) {
  PriorOff worst;
  for (const Prior& prior : f.priors) {
    const int g = prior.global;
    if (std::find(f.free.begin(), f.free.end(), g) == f.free.end()) continue;
    const double z = (f.values[g] - prior.mean) / prior.sd;
    if (std::abs(z) > std::abs(worst.z)) worst = {g, prior.mean, prior.sd, z};
  }
  return worst;
}

std::vector<int> Union(std::vector<int> a, const std::vector<int>& b) {
  for (int g : b)
    if (std::find(a.begin(), a.end(), g) == a.end()) a.push_back(g);
  return a;
}

bool Contains(const std::vector<int>& v, int g) { return std::find(v.begin(), v.end(), g) != v.end(); }

// An effect's parameters, as global indices.
std::vector<int> EffectDirs(const EffectSpec& spec, int n_loads) {
  std::vector<int> dirs;
  for (const auto& name : spec.params) dirs.push_back(GlobalFromName(name, n_loads));
  return dirs;
}

int PhaseAt(double t, const Events& events) {
  auto at = [&](const char* name) {
    for (const auto& [n, te] : events)
      if (n == name) return te;
    return 1e9;
  };
  if (t < at("upper_rollers_leave")) return 1;
  if (t < at("rail_exit")) return 2;
  if (t < at("seat_man_separation")) return 3;
  return 4;
}

// The event within 0.08 s of `t` nearest it; empty when none is.
std::string NearestEvent(double t, const Events& events) {
  std::string best;
  double d = 0.08;
  for (const auto& [n, te] : events)
    if (std::abs(te - t) < d) {
      d = std::abs(te - t);
      best = n;
    }
  return best;
}

// The frame rate the record's time stamps assume: 1 / the median step
// between consecutive samples (a dropped frame is a double step); 0 with
// fewer than two samples.
double RecordFps(const Film& film) {
  std::vector<double> dt;
  const auto& s = film.record.samples;
  for (std::size_t k = 1; k < s.size(); ++k) dt.push_back(s[k].t_s - s[k - 1].t_s);
  if (dt.empty()) return 0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  const double step = dt[dt.size() / 2];
  return step > 0 ? 1.0 / step : 0;
}

// The longest of the windows; null when there are none.
const MismatchWindow* LongestWindow(const std::vector<MismatchWindow>& windows) {
  const MismatchWindow* longest = nullptr;
  for (const MismatchWindow& w : windows)
    if (!longest || w.t_end_s - w.t_start_s > longest->t_end_s - longest->t_start_s) longest = &w;
  return longest;
}

// The longest window if it spans more than long_mismatch_samples at the
// record's frame rate (not a null film's); null otherwise.
const MismatchWindow* LongMismatch(const std::vector<MismatchWindow>& windows, double fps,
                                   const DiagnosisOptions& o) {
  const MismatchWindow* longest = LongestWindow(windows);
  if (!longest || (longest->t_end_s - longest->t_start_s) * fps <= o.long_mismatch_samples) return nullptr;
  return longest;
}

// A long window (LongMismatch) at remaining_rms times the noise or more: a
// mismatch the effects named still leave, beyond what films the model fits
// show.
const MismatchWindow* RemainingMismatch(const std::vector<MismatchWindow>& windows, double fps,
                                        const DiagnosisOptions& o) {
  const MismatchWindow* longest = LongMismatch(windows, fps, o);
  return longest && longest->rms_std >= o.remaining_rms ? longest : nullptr;
}

// The samples' length of a window at the record's frame rate; 0 for none.
double WindowSamples(const MismatchWindow* w, double fps) {
  return w ? (w->t_end_s - w->t_start_s) * fps : 0.0;
}

int ChannelIndex(const std::string& channel) {
  return static_cast<int>(std::find(kChannels, kChannels + 2, channel) - kChannels);  // theta_deg: 2
}

std::string JoinList(const std::vector<std::string>& items) {
  std::string list;
  for (std::size_t k = 0; k < items.size(); ++k) list += (k ? ", " : "") + items[k];
  return list;
}

// Runs `work` on `n_threads` threads (this one among them); an exception is
// rethrown once all have stopped.
void OnThreads(int n_threads, const std::function<void()>& work) {
  std::vector<std::exception_ptr> failed(n_threads);
  auto run = [&](int t) {
    try {
      work();
    } catch (...) {
      failed[t] = std::current_exception();
    }
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < n_threads; ++t) helpers.emplace_back(run, t);
  run(0);
  for (std::thread& h : helpers) h.join();
  for (const std::exception_ptr& f : failed)
    if (f) std::rethrow_exception(f);
}

// Runs the tasks on up to `n_threads` threads, each taking the next task
// not yet started.
void RunTasks(const std::vector<std::function<void()>>& tasks, int n_threads) {
  std::atomic<std::size_t> next{0};
  OnThreads(std::max(1, std::min(n_threads, static_cast<int>(tasks.size()))), [&] {
    for (std::size_t i = next++; i < tasks.size(); i = next++) tasks[i]();
  });
}

// How many of a round's refits run at once: two where the process may use
// two cores or more (each refit's Jacobian is itself two Jet passes side by
// side, which leave a core idle while the rest of an iteration runs).
int RefitThreads() { return std::min(JacobianThreads(), 2); }

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string SimulationsWords(const SimulationCount& c) {
  return fmt::format("{} simulations and {} Jet passes", c.runs, c.jet_passes);
}

}  // namespace

bool DiagnosisOptions::Check() const {
  auto share = [](double s) { return s > 0 && s <= 1; };
  return window_samples > 0 && long_mismatch_samples > 0 && remaining_rms > 0 && holdout_block_samples > 0 &&
         holdout_every > 1 && max_p > 0 && max_p < 1 && beyond_doubt_p > 0 && beyond_doubt_p <= max_p &&
         share(own_signature) && min_own >= 0 && min_own <= own_signature && share(prior_own_share) &&
         prior_conflict_sd > 0 && prior_agreed_sd > 0 && prior_agreed_sd <= prior_conflict_sd &&
         max_effects >= 0 && max_refits_per_round > 0 && max_second_order_refits >= 0 &&
         refit_iterations > 0 && start_band >= 0 && share(enough_of_expected) && share(rival_score) &&
         share(explained_share) && share(min_misfit_share) && min_sigma > 0 && share(named_left_share) &&
         share(confounded_left_share) && prior_heldout_slack >= 0 && share(near_tie) && detect_power >= 0.5 &&
         detect_power < 1 && pulse_step_s > 0 && max_pulses > 0 && seen_after_s >= 0 &&
         pulse_prior_force_Ns > 0 && pulse_prior_moment_Nms > 0 && fallback_iterations > 0;
}

const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kAdequate:
      return "adequate";
    case Outcome::kEffects:
      return "effects";
    case Outcome::kFallback:
      return "fallback";
    case Outcome::kUnexplained:
      return "unexplained";
  }
  return "adequate";
}

const char* DecisionName(Decision d) {
  switch (d) {
    case Decision::kCandidate:
      return "candidate";
    case Decision::kNotTried:
      return "not tried";
    case Decision::kIndistinguishable:
      return "indistinguishable";
    case Decision::kNotSignificant:
      return "not significant";
    case Decision::kRejected:
      return "rejected";
    case Decision::kAdded:
      return "added";
  }
  return "candidate";
}

void to_json(nlohmann::json& j, Decision d) { j = DecisionName(d); }

double MismatchSeverity(const std::vector<MismatchWindow>& windows) {
  double s = 0;
  for (const MismatchWindow& w : windows)
    s += (w.t_end_s - w.t_start_s) * std::max(w.rms_std * w.rms_std - 1.0, 0.0);
  return s;
}

std::string VerdictNearTies(const Diagnosis& d, double near_tie) {
  std::string out;
  for (const AddedEffect& a : d.added) {
    std::vector<std::string> close;
    for (const CandidateScore& c : d.candidates) {
      if (c.id == a.id || c.refit_round != a.round || c.decision != Decision::kRejected) continue;
      if (c.lr > a.lr)
        out += fmt::format(
            " {} fits the film better than {} (likelihood ratio {:.0f} against "
            "{:.0f}) but is not kept: {}.",
            c.id, a.id, c.lr, a.lr, c.reason);
      else if (c.lr >= near_tie * a.lr)
        close.push_back(fmt::format("{} (likelihood ratio {:.0f} against {:.0f})", c.id, c.lr, a.lr));
    }
    if (!close.empty()) out += fmt::format(" The film barely tells {} from {}.", a.id, JoinList(close));
  }
  return out;
}

namespace {

// For an "adequate after all" or "unexplained" verdict: the candidates
// refitted whose likelihood ratio passed its test but that failed another,
// with why, so that the reader sees what nearly explained the windows.
std::string VerdictRefittedNotKept(const Diagnosis& d) {
  std::string list;
  for (const CandidateScore& c : d.candidates)
    if (c.decision == Decision::kRejected && c.lr >= 0 && c.rejection != Rejection::kLikelihoodRatio &&
        c.rejection != Rejection::kSimulationFailed)
      list += fmt::format("{}{} ({}{})", list.empty() ? "" : "; ", c.id,
                          c.reason.find("likelihood ratio") == std::string::npos
                              ? fmt::format("likelihood ratio {:.0f}: ", c.lr)
                              : "",
                          c.reason);
  return list.empty() ? "" : " Refitted and not kept: " + list + ".";
}

}  // namespace

std::string VerdictNotTestable(const Diagnosis& d) {
  std::vector<std::string> ids;
  for (const CandidateScore& c : d.candidates)
    if (c.decision == Decision::kIndistinguishable) ids.push_back(c.id);
  if (ids.empty()) return "";
  return fmt::format(
      " Not testable on this film, their signature being the free parameters' "
      "(had one acted, the fitted values would have taken it): {}.",
      JoinList(ids));
}

double TwoSidedZ(double p) {
  if (!(p > 0)) return std::numeric_limits<double>::infinity();
  if (p >= 1) return 0.0;
  return std::sqrt(ChiSquareQuantile(p, 1));  // P(|Z| > z) = P(Z^2 > z^2)
}

std::string SizeWords(const std::string& name, const std::string& unit, double size) {
  if (name == "film_time_scale" || (unit == "-" && name != "eff_rail_friction"))
    return fmt::format("{:.2g} %", 100 * size);
  if (unit == "m" && size < 0.1) return fmt::format("{:.2g} mm", 1000 * size);
  if (unit == "s" && size < 0.1) return fmt::format("{:.2g} ms", 1000 * size);
  if (unit == "-") return fmt::format("{:.2g}", size);
  return fmt::format("{:.2g} {}", size, unit);
}

std::string VerdictSmallestNamed(const Diagnosis& d, int n_loads, double power) {
  std::vector<std::string> items, beyond;
  for (const EffectSpec& spec : EffectLibrary())
    for (const CandidateScore& c : d.candidates) {
      if (c.id != spec.id || c.decision == Decision::kIndistinguishable || c.decision == Decision::kNotTried)
        continue;
      const GlobalInfo info = InfoOf(GlobalFromName(spec.params.front(), n_loads), n_loads);
      if (c.smallest_named > 0 && c.smallest_named <= std::max(info.upper, -info.lower))
        items.push_back(c.id + " " + SizeWords(info.name, info.unit, c.smallest_named));
      else
        beyond.push_back(c.id);
    }
  std::string out;
  if (!items.empty())
    out = fmt::format(
        " To first order, the smallest size of each effect this film names {:.0f} % of the time "
        "(smaller ones it leaves room for): {}.",
        100 * power, JoinList(items));
  if (!beyond.empty())
    out += fmt::format(
        " To first order it shows no size within their range of {} (one seen at second order only, as a "
        "roll out of the plane of C and pitch is, shows when large).",
        JoinList(beyond));
  return out;
}

std::vector<std::vector<double>> EffectStarts(const Values& at, const std::vector<int>& dirs, int n_loads,
                                              double start_band) {
  std::vector<std::vector<double>> starts;
  std::vector<double> here;
  for (int g : dirs) here.push_back(at[g]);
  starts.push_back(here);
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    const GlobalInfo info = InfoOf(dirs[k], n_loads);
    for (double steps : {-start_band, start_band}) {
      std::vector<double> s = here;
      s[k] = std::clamp(here[k] + steps * info.scale, info.lower, info.upper);
      if (std::abs(s[k] - here[k]) < 1e-12) continue;
      bool dup = false;
      for (const auto& o : starts) dup = dup || o == s;
      if (!dup) starts.push_back(s);
    }
  }
  return starts;
}

namespace {

// One refit start: a fit from `v`, carried on when it runs out of
// iterations (a refit stopped short is not a fair test of its effect).
FitResult RefitFrom(Film& film, const Values& v, const EffectRefit& q, const std::atomic<bool>* cancel) {
  FitOptions options = q.options;
  options.cancel = cancel;
  return CarryOn(film, Fit(film, v, q.free, options), q.free, options, kCarryOnIterations);
}

// `at` with the model's free parameters (not the effects, nor the localised
// loads) at their definition values.
Values AtDefinition(const EffectRefit& q, int n_loads) {
  Values v = q.at;
  for (int g : q.free) {
    if (Contains(q.dirs, g)) continue;
    const bool effect = g < model::kNumParams && InfoOf(g, n_loads).name.rfind("eff_", 0) == 0;
    const bool load = g >= NumGlobal(0, 1);
    if (!effect && !load) v[g] = (*q.definition)[g];
  }
  return v;
}

// A refit's starts (EffectStarts, then the definition's), two at a time. The
// starts are taken as one after another: a further start only while the
// best so far has gained less than enough_of_expected of the expected
// likelihood ratio, the definition's only when the best of them costs more
// than enough_cost or sits prior_conflict_sd or more from a prior. A start whose turn is not yet known is
// begun anyway and cancelled once the starts before it say it is not needed, so the result is that of the
// starts one after another.
class RefitStarts {
 public:
  RefitStarts(const Film& film, const EffectRefit& q) : film_(film), q_(q) {
    const int n_loads = static_cast<int>(film.loads.size());
    for (const std::vector<double>& s : EffectStarts(q.at, q.dirs, n_loads, q.start_band)) {
      Values v = q.at;
      for (std::size_t k = 0; k < q.dirs.size(); ++k) v[q.dirs[k]] = s[k];
      from_.push_back(v);
      names_.push_back(fmt::format("refit start {}", fmt::join(s, ",")));
    }
    n_starts_ = static_cast<int>(from_.size());
    if (q.definition) {
      from_.push_back(AtDefinition(q, n_loads));
      names_.push_back("refit from the definition");
    }
    const int n = static_cast<int>(from_.size());
    fits_.resize(n);
    running_.assign(n, 0);
    cancel_ = std::make_unique<std::atomic<bool>[]>(n);
    for (int i = 0; i < n; ++i) cancel_[i] = false;
  }

  // The best of the starts taken, by the weighted cost; nullopt when every
  // one's simulation failed.
  std::optional<FitResult> Run(int n_threads) {
    OnThreads(std::max(n_threads, 1), [this] {
      try {
        Work();
      } catch (...) {  // the other thread's fit stops too
        std::lock_guard<std::mutex> lock(mutex_);
        for (std::size_t i = 0; i < from_.size(); ++i) cancel_[i] = true;
        throw;
      }
    });
    const Taken taken = Walk();
    CHECK(taken.complete);
    double best_cost = std::numeric_limits<double>::infinity();
    for (int i : taken.used) {
      const FitResult& f = *fits_[i];
      const double c = Cost(f);
      LOG(INFO) << names_[i] << ": " << f.message << " (" << f.iterations << " iterations), cost "
                << q_.cost_at << " -> " << c
                << (i == n_starts_ ? fmt::format(" (best of the other starts {})", best_cost) : "");
      best_cost = std::min(best_cost, c);
    }
    if (taken.best < 0) return std::nullopt;
    return *fits_[taken.best];
  }

 private:
  // The starts as one after another take them, over the fits done so far:
  // per start 1 (taken), 0 (not taken) or -1 (not yet known); those taken
  // with a successful simulation (`used`) and the best of them.
  struct Taken {
    std::vector<int> wanted, used;
    int best = -1;
    bool complete = false;  // every start's turn known and every one taken done
  };
  Taken Walk() const {
    const int n = static_cast<int>(from_.size());
    Taken t;
    t.wanted.assign(n, -1);
    double best_cost = std::numeric_limits<double>::infinity();
    auto take = [&](int i) {
      if (!fits_[i]->eval.sim_ok) return;
      t.used.push_back(i);
      if (const double c = Cost(*fits_[i]); c < best_cost) best_cost = c, t.best = i;
    };
    int i = 0;
    for (; i < n_starts_; ++i) {
      if (i > 0 && q_.expected_white_lr > 0 && std::isfinite(best_cost) &&
          2 * (q_.cost_at - best_cost) >= q_.enough_of_expected * q_.expected_white_lr)
        break;
      t.wanted[i] = 1;
      if (!fits_[i]) return t;
      take(i);
    }
    for (int j = i; j < n_starts_; ++j) t.wanted[j] = 0;
    if (n > n_starts_) {
      const bool definition =
          std::isfinite(best_cost) &&
          (best_cost > q_.enough_cost || std::abs(WorstPrior(*fits_[t.best]).z) >= q_.prior_conflict_sd);
      t.wanted[n_starts_] = definition ? 1 : 0;
      if (definition) {
        if (!fits_[n_starts_]) return t;
        take(n_starts_);
      }
    }
    t.complete = true;
    return t;
  }

  // Takes the first start not begun whose turn may come, until none is left.
  void Work() {
    for (;;) {
      int i = -1;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const Taken t = Walk();
        if (t.complete) return;
        for (std::size_t j = 0; j < from_.size() && i < 0; ++j)
          if (!running_[j] && !fits_[j] && !cancel_[j] && t.wanted[j] != 0) i = static_cast<int>(j);
        if (i < 0) return;  // the other thread runs what is left; it walks again when done
        running_[i] = 1;
      }
      Film film = film_;
      FitResult f = RefitFrom(film, from_[i], q_, &cancel_[i]);
      std::lock_guard<std::mutex> lock(mutex_);
      running_[i] = 0;
      if (cancel_[i]) continue;
      fits_[i] = std::move(f);
      const Taken t = Walk();
      for (std::size_t j = 0; j < from_.size(); ++j)
        if (t.wanted[j] == 0 && running_[j]) cancel_[j] = true;
    }
  }

  double Cost(const FitResult& f) const {
    return WeightedCost(f.eval, q_.weights, film_, false) + 0.5 * PriorResiduals(f).squaredNorm();
  }

  const Film& film_;
  const EffectRefit& q_;
  std::vector<Values> from_;
  std::vector<std::string> names_;
  int n_starts_ = 0;  // from_[n_starts_], if there, is the definition's
  std::mutex mutex_;
  std::vector<std::optional<FitResult>> fits_;
  std::vector<char> running_;
  std::unique_ptr<std::atomic<bool>[]> cancel_;
};

}  // namespace

FitResult RefitWithEffect(Film& film, const EffectRefit& q) {
  std::optional<FitResult> best = RefitStarts(film, q).Run(q.threads);
  if (!best) return Fit(film, q.at, q.free, q.options);
  return *std::move(best);
}

std::array<double, 3> PhysicalRms(const Film& film, const Evaluation& e) {
  std::array<double, 3> rms{0, 0, 0};
  std::array<int, 3> n{0, 0, 0};
  for (std::size_t k = 0; k < film.used.size(); ++k) {
    const auto& m = film.record.samples[film.used[k]];
    const double meas[3] = {m.x_m, m.z_m, m.theta_deg};
    for (int c = 0; c < 3; ++c) {
      const double s = e.simulated[3 * k + c];
      if (!std::isfinite(s)) continue;
      rms[c] += std::pow(s - meas[c], 2);
      ++n[c];
    }
  }
  for (int c = 0; c < 3; ++c) rms[c] = n[c] ? std::sqrt(rms[c] / n[c]) : NAN;
  return rms;
}

std::vector<MismatchWindow> LocateMismatch(const Film& film, const FitResult& fit, const Events& events,
                                           const DiagnosisOptions& options) {
  std::vector<MismatchWindow> out;
  const Eigen::VectorXd e = Weighted(fit);
  const int n = static_cast<int>(film.used.size());
  const int win = options.window_samples;
  for (int c = 0; c < 3; ++c) {
    // Unit noise correlated rho_h at lag h: a window's mean has variance
    // f1 / W and its mean square sd sqrt(2 f2 / W), with f1 = 1 + 2 sum
    // (1 - h/W) rho_h and f2 the same in rho_h^2 (white: both 1).
    double f1 = 1, f2 = 1;
    const std::vector<double>& rho = fit.noise_correlation[c];
    for (std::size_t h = 1; h <= rho.size() && static_cast<int>(h) < win; ++h) {
      const double taper = 1.0 - static_cast<double>(h) / win;
      f1 += 2 * taper * rho[h - 1];
      f2 += 2 * taper * rho[h - 1] * rho[h - 1];
    }
    std::vector<char> flagged(n, 0);
    for (int start = 0; start + win <= n; start += win / 5) {
      double sum = 0, sum2 = 0;
      for (int k = start; k < start + win; ++k) {
        sum += e(3 * k + c);
        sum2 += e(3 * k + c) * e(3 * k + c);
      }
      const double mean = sum / win, ms = sum2 / win;
      if (std::abs(mean) > 5.0 * std::sqrt(f1 / win) || ms > 1.0 + 6.0 * std::sqrt(2.0 * f2 / win))
        for (int k = start; k < start + win; ++k) flagged[k] = 1;
    }
    for (int k = 0; k < n;) {
      if (!flagged[k]) {
        ++k;
        continue;
      }
      int j = k;
      double s2 = 0;
      while (j < n && flagged[j]) {
        s2 += e(3 * j + c) * e(3 * j + c);
        ++j;
      }
      MismatchWindow w;
      w.channel = kChannels[c];
      w.t_start_s = film.record.samples[film.used[k]].t_s;
      w.t_end_s = film.record.samples[film.used[j - 1]].t_s;
      w.phase = PhaseAt(w.t_start_s, events);
      w.rms_std = std::sqrt(s2 / (j - k));
      out.push_back(w);
      k = j;
    }
  }
  return out;
}

namespace {

// The fallback's localised load: raised-cosine pulses two steps wide, one
// step apart (so that neighbours sum to a flat load), over the record from
// ignition, each scored as a candidate is; the best grows into a neighbour
// while that adds a chi-square (3 dof) of 16 (p 1e-3); the cluster's
// amplitudes are then fitted with the free parameters, and kept on the
// tests an effect must pass. One cluster, not every flagged window at once:
// a sum over windows misplaces a single blow
// (ConcealedEffects.AnUnlistedBlowIsLocatedAndDescribedByTheFallback).
class LocalisedLoad {
 public:
  LocalisedLoad(const Film& film, const FitResult& current, const FitOptions& refit_options,
                const Events& events, double severity_before, const DiagnosisOptions& o)
      : current_(current),
        refit_options_(refit_options),
        events_(events),
        severity_before_(severity_before),
        o_(o),
        film_(film),
        w_(current.weights),
        r_(Weighted(current)) {
    film_.holdout.clear();
  }

  Fallback Run() {
    Fallback f;
    if (!Scan()) return f;
    GrowCluster();
    if (!FitCluster()) return f;
    ShiftCluster();
    if (!Assess(&f)) return f;
    Describe(&f);
    return f;
  }

 private:
  static int LoadGlobal(int i) { return model::kNumParams + kNumFilmParams + i; }
  double PriorSd(int i) const { return i % 3 == 2 ? o_.pulse_prior_moment_Nms : o_.pulse_prior_force_Ns; }
  int Pulses() const { return b_ - a_ + 1; }

  // Every pulse of the grid, its sensitivities in one evaluation with what
  // the free parameters explain projected out (St_); false when the record
  // is too short for a pulse or the simulation fails.
  bool Scan() {
    const double t_last = film_.record.samples[film_.used.back()].t_s;
    for (double t = 0; t + 2 * o_.pulse_step_s + o_.seen_after_s <= t_last; t += o_.pulse_step_s)
      grid_.push_back({t, 2 * o_.pulse_step_s});
    if (grid_.empty()) return false;
    const int n_grid = static_cast<int>(grid_.size());
    film_.loads = grid_;
    values_ = current_.values;
    values_.loads.assign(3 * n_grid, 0.0);
    std::vector<int> dirs;
    for (int i = 0; i < 3 * n_grid; ++i) dirs.push_back(LoadGlobal(i));
    const Evaluation sens = Evaluate(film_, values_, dirs);
    if (!sens.sim_ok) return false;
    J_ = RowsWeighted(current_.eval.J, w_);
    S_ = RowsWeighted(sens.J, w_);
    St_ = S_ - J_ * Eigen::ColPivHouseholderQR<Eigen::MatrixXd>(J_).solve(S_);
    return true;
  }

  // The score of pulses a..b together (their variance inflated for coloured residuals).
  double ScoreOf(int a, int b) const {
    const Eigen::MatrixXd B = St_.middleCols(3 * a, 3 * (b - a + 1));
    const Eigen::VectorXd g = B.transpose() * r_;
    const Eigen::MatrixXd F = B.transpose() * B;
    if (F.norm() <= 0) return 0.0;
    const Eigen::VectorXd sol = F.ldlt().solve(g);
    return g.dot(sol) / ColouredVarianceFactor(B * sol, r_);
  }

  // The best pulse, grown into its better neighbour while that pays.
  void GrowCluster() {
    const int n_grid = static_cast<int>(grid_.size());
    double s = -1;
    for (int i = 0; i < n_grid; ++i)
      if (const double si = ScoreOf(i, i); si > s) s = si, a_ = i;
    b_ = a_;
    while (Pulses() < o_.max_pulses) {
      const double left = a_ > 0 ? ScoreOf(a_ - 1, b_) : -1;
      const double right = b_ + 1 < n_grid ? ScoreOf(a_, b_ + 1) : -1;
      if (std::max(left, right) - s < ChiSquareCritical(3)) break;
      if (left >= right)
        --a_;
      else
        ++b_;
      s = std::max(left, right);
    }
    LOG(INFO) << "fallback: a load at " << grid_[a_].t_start_s << "-"
              << grid_[b_].t_start_s + grid_[b_].duration_s << " s scores " << s << " (" << Pulses()
              << " pulses)";
  }

  // The cluster's amplitudes fitted with the free parameters from two
  // starts: the amplitudes at zero, and the Gauss-Newton step from the
  // current fit over its free parameters and the amplitudes together (from a
  // nominal fit the missing load has distorted, the first alone crawls).
  bool FitCluster() {
    const int nl = Pulses();
    film_.loads.assign(grid_.begin() + a_, grid_.begin() + b_ + 1);
    values_.loads.assign(3 * nl, 0.0);
    free_ = current_.free;
    options_ = refit_options_;
    options_.max_iterations = o_.fallback_iterations;
    for (int i = 0; i < 3 * nl; ++i) {
      free_.push_back(LoadGlobal(i));
      options_.priors.push_back({LoadGlobal(i), 0.0, PriorSd(i)});
    }
    Eigen::MatrixXd A(J_.rows(), J_.cols() + 3 * nl);
    A << J_, S_.middleCols(3 * a_, 3 * nl);
    const Eigen::VectorXd step = -A.colPivHouseholderQr().solve(r_);
    Values v_gn = values_;
    for (std::size_t k = 0; k < current_.free.size(); ++k) {
      const GlobalInfo info = InfoOf(current_.free[k], nl);
      v_gn[current_.free[k]] =
          std::clamp(values_[current_.free[k]] + step(static_cast<int>(k)), info.lower, info.upper);
    }
    for (int i = 0; i < 3 * nl; ++i) v_gn.loads[i] = step(static_cast<int>(current_.free.size()) + i);
    FitNull(v_gn);
    fit_ = Fit(film_, values_, free_, options_);
    LOG(INFO) << "fallback fit from zero: " << fit_.message << " (" << fit_.iterations
              << " iterations), cost " << Cost(fit_, film_);
    if (FitResult fb_gn = Fit(film_, v_gn, free_, options_);
        fb_gn.eval.sim_ok && (!fit_.eval.sim_ok || Cost(fb_gn, film_) < Cost(fit_, film_))) {
      LOG(INFO) << "fallback fit from the Gauss-Newton step: " << fb_gn.message << " (" << fb_gn.iterations
                << " iterations), cost " << Cost(fb_gn, film_);
      fit_ = std::move(fb_gn);
    }
    return fit_.eval.sim_ok;
  }

  // What the load is judged against: the fit without it, or the free
  // parameters alone refitted from the Gauss-Newton step's values (the
  // amplitudes dropped) with the load fit's iterations, whichever costs
  // less. A nominal fit stopped in a slow valley gains from that step
  // without any load, and that gain is not the load's.
  void FitNull(const Values& v_gn) {
    Film bare = film_;
    bare.loads.clear();
    Values start = v_gn;
    start.loads.clear();
    FitOptions options = refit_options_;
    options.max_iterations = o_.fallback_iterations;
    const FitResult null_fit = Fit(bare, start, current_.free, options);
    cost_null_ = Cost(current_, film_);
    if (null_fit.eval.sim_ok) cost_null_ = std::min(cost_null_, Cost(null_fit, bare));
    LOG(INFO) << "fallback null: the free parameters alone from the Gauss-Newton step cost "
              << Cost(null_fit, bare) << " (" << null_fit.iterations << " iterations), the fit scored "
              << Cost(current_, film_);
  }

  // The grid puts a blow's time no closer than half a step: the cluster
  // shifted half a step either way, from the fit's values, the best kept.
  void ShiftCluster() {
    for (const double shift : {-o_.pulse_step_s / 2, o_.pulse_step_s / 2}) {
      Film shifted = film_;
      for (LocalLoad& l : shifted.loads) l.t_start_s += shift;
      if (shifted.loads.front().t_start_s < 0) continue;
      FitResult fs = Fit(shifted, fit_.values, free_, options_);
      if (fs.eval.sim_ok && Cost(fs, shifted) < Cost(fit_, film_)) {
        LOG(INFO) << "fallback shifted by " << shift << " s: cost " << Cost(fs, shifted);
        film_ = std::move(shifted);
        fit_ = std::move(fs);
      }
    }
  }

  // Kept on the tests an effect must pass: it pays for its 3 parameters per
  // pulse (BIC with coloured residuals), explains min_misfit_share of the
  // misfit beyond the noise, and, since a load free in every direction over
  // its span can imitate any structure there, as a mostly confounded
  // candidate does, leaves at most confounded_left_share of the mismatch.
  // False (and f->rejected_because) when it fails one.
  bool Assess(Fallback* f) {
    const int n_used = static_cast<int>(film_.used.size());
    const int nl = Pulses();
    const double cost0 = cost_null_;
    const double cost1 = Cost(fit_, film_);
    const double inflate =
        std::max(1.0, ColouredVarianceFactor(Weighted(current_) - Weighted(fit_), Weighted(current_)));
    lr_ = 2.0 * (cost0 - cost1) / inflate;
    dbic_ = -lr_ + 3.0 * nl * std::log(std::max(3.0 * n_used / inflate, 2.0));
    const double left =
        MismatchSeverity(LocateMismatch(film_, fit_, events_, o_)) / std::max(severity_before_, 1e-12);
    const double share = (cost0 - cost1) / std::max(cost0 - 1.5 * n_used, 1e-9);
    LOG(INFO) << "fallback: likelihood ratio " << lr_ << ", BIC " << dbic_ << ", " << 100 * share
              << " % of the misfit beyond the noise, " << 100 * left << " % of the mismatch left";
    f->left_share = left;
    if (!(dbic_ >= 0 || share < o_.min_misfit_share || left > o_.confounded_left_share)) return true;
    f->rejected_because = fmt::format(
        "a load at {:.2f}-{:.2f} s {}", film_.loads.front().t_start_s,
        film_.loads.back().t_start_s + film_.loads.back().duration_s,
        dbic_ >= 0 ? fmt::format("does not pay for its {} parameters (BIC {:+.0f})", 3 * nl, dbic_)
        : share < o_.min_misfit_share
            ? fmt::format("takes only {:.0f} % of the misfit beyond the noise", 100 * share)
            : fmt::format("leaves {:.0f} % of the mismatch", 100 * left));
    return false;
  }

  // The load's components, each summed over the pulses, with their sigmas.
  std::vector<LoadComponent> Components() const {
    static const char* kAxes[3] = {"force along x_es", "force along z_es", "pitch moment about y_es"};
    const int nl = Pulses();
    const Uncertainty unc = UncertaintyOf(fit_, fit_.free, fit_.weights, nl);
    std::vector<LoadComponent> comps;
    for (int c = 0; c < 3; ++c) {
      Eigen::VectorXd sum_of = Eigen::VectorXd::Zero(static_cast<int>(fit_.free.size()));
      for (int i = 0; i < nl; ++i)
        sum_of(static_cast<int>(std::find(fit_.free.begin(), fit_.free.end(), LoadGlobal(3 * i + c)) -
                                fit_.free.begin())) = 1;
      LoadComponent lc;
      lc.axis = kAxes[c];
      lc.unit = c == 2 ? "N m s" : "N s";
      for (int i = 0; i < nl; ++i) lc.value += fit_.values.loads[3 * i + c];
      lc.sigma = std::sqrt(std::max(sum_of.dot(unc.cov * sum_of), 0.0));
      comps.push_back(lc);
      LOG(INFO) << "fallback " << lc.axis << ": " << lc.value << " +- " << lc.sigma << " " << lc.unit;
    }
    return comps;
  }

  // The load's centre in time, each pulse weighted by its size against its prior.
  double Centre(double t_start_s, double t_end_s) const {
    double wsum = 0, tc = 0;
    for (int i = 0; i < Pulses(); ++i) {
      const double mag = std::abs(fit_.values.loads[3 * i]) / o_.pulse_prior_force_Ns +
                         std::abs(fit_.values.loads[3 * i + 1]) / o_.pulse_prior_force_Ns +
                         std::abs(fit_.values.loads[3 * i + 2]) / o_.pulse_prior_moment_Nms;
      wsum += mag;
      tc += mag * (film_.loads[i].t_start_s + film_.loads[i].duration_s / 2);
    }
    return wsum > 0 ? tc / wsum : 0.5 * (t_start_s + t_end_s);
  }

  static std::string Words(const LoadComponent& lc) {
    const double v = std::abs(lc.value);
    if (lc.unit == "N m s")
      return fmt::format("a {} angular impulse of {:.3g} +- {:.2g} N m s",
                         lc.value > 0 ? "nose-up" : "nose-down", v, lc.sigma);
    if (lc.axis == "force along x_es")
      return fmt::format("{:.3g} +- {:.2g} N s {}", v, lc.sigma,
                         lc.value > 0 ? "forward (along +x_es)" : "aft (along -x_es)");
    return fmt::format("{:.3g} +- {:.2g} N s {}", v, lc.sigma,
                       lc.value > 0 ? "up the back (along +z_es)" : "down the back (along -z_es)");
  }

  // The load kept: its components min_sigma or more from zero (the most
  // significant at least), its span, centre and description.
  void Describe(Fallback* f) const {
    const std::vector<LoadComponent> comps = Components();
    std::vector<double> zs;
    for (const LoadComponent& lc : comps) zs.push_back(lc.sigma > 0 ? std::abs(lc.value) / lc.sigma : 0);
    std::vector<int> order = {0, 1, 2};
    std::sort(order.begin(), order.end(), [&](int x, int y) { return zs[x] > zs[y]; });
    for (int c : order)
      if (c == order[0] || zs[c] >= o_.min_sigma) f->components.push_back(comps[c]);
    f->used = true;
    f->t_start_s = film_.loads.front().t_start_s;
    f->t_end_s = film_.loads.back().t_start_s + film_.loads.back().duration_s;
    f->t_centre_s = Centre(f->t_start_s, f->t_end_s);
    f->rms_after = PhysicalRms(film_, fit_.eval);
    f->fit = fit_;
    std::string list;
    for (std::size_t k = 0; k < f->components.size(); ++k)
      list += (k == 0 ? "" : k + 1 == f->components.size() ? " and " : ", ") + Words(f->components[k]);
    const std::string near = NearestEvent(f->t_centre_s, events_);
    f->description = fmt::format(
        "an unmodelled load on the seat centred at {:.2f} s (between {:.2f} and {:.2f} s{}): {}, at its "
        "centre of mass; no library effect explains it (likelihood ratio {:.0f}, BIC {:+.0f})",
        f->t_centre_s, f->t_start_s, f->t_end_s, near.empty() ? "" : ", near " + near, list, lr_, dbic_);
  }

  double Cost(const FitResult& fit, const Film& film) const {
    return WeightedCost(fit.eval, w_, film, false);
  }

  const FitResult& current_;
  const FitOptions& refit_options_;
  const Events& events_;
  const double severity_before_;
  const DiagnosisOptions& o_;
  Film film_;                    // the film with the grid's (then the cluster's) loads, no held-out spans
  const Eigen::VectorXd w_, r_;  // the current fit's weights and weighted residuals
  std::vector<LocalLoad> grid_;
  Values values_;               // the current fit's, the loads' amplitudes at zero
  Eigen::MatrixXd J_, S_, St_;  // weighted: the free parameters', the pulses', the pulses' own
  int a_ = 0, b_ = 0;           // the cluster: pulses a_..b_ of the grid
  std::vector<int> free_;
  FitOptions options_;  // the cluster's fit
  FitResult fit_;
  double lr_ = 0, dbic_ = 0;
  double cost_null_ = 0;  // FitNull's
};

}  // namespace

namespace {

// The diagnosis in rounds: score every candidate, gate those worth a refit,
// refit and assess them, apply the rival rule, keep the best; then the
// fallback and the verdict.
class Diagnoser {
 public:
  Diagnoser(Film& film, const FitResult& nominal, const FitOptions& options, const Events& events,
            const Values* definition, const DiagnosisOptions& o)
      : film_(film),
        nominal_(nominal),
        events_(events),
        definition_(definition),
        o_(o),
        n_loads_(static_cast<int>(film.loads.size())),
        n_used_(static_cast<int>(film.used.size())),
        fps_(RecordFps(film)),
        current_(nominal),
        refit_options_(options) {
    refit_options_.reestimate_noise = false;  // keep the noise the nominal fit found
    refit_options_.multistart = 0;
    refit_options_.max_iterations = o.refit_iterations;
    refit_options_.progress.clear();  // a line per refit instead (AssessRefit)
  }

  Diagnosis Run() {
    d_.mismatch = LocateMismatch(film_, nominal_, events_, o_);
    if (const MismatchWindow* longest = LongestWindow(d_.mismatch))
      LOG(INFO) << "mismatch: " << d_.mismatch.size() << " windows, the longest "
                << longest->t_end_s - longest->t_start_s << " s, severity " << MismatchSeverity(d_.mismatch);
    HoldOutSpans();
    for (int round = 0; round < o_.max_effects; ++round)
      if (!RunRound(round)) break;
    const auto t0 = std::chrono::steady_clock::now();
    const SimulationCount sims0 = SimulationsSoFar();
    TryFallback();
    if (d_.fallback.used || !d_.fallback.rejected_because.empty())
      ProgressLine("identify", fmt::format("diagnosis fallback: {:.1f} s, {}", SecondsSince(t0),
                                           SimulationsWords(SimulationsSoFar() - sims0)));
    d_.final_fit = current_;
    film_.holdout.clear();
    WriteVerdict();
    return d_;
  }

 private:
  // A candidate's refit with some of its parameters free, and what the tests need of it.
  struct Assessed {
    FitResult with;
    double cost1 = 0, lr = 0, dbic = 0, min_z = 1e9;
    std::vector<double> vals, sigs, z;
  };
  // A mostly confounded candidate rejected only for what it leaves (a share
  // of the mismatch or a long window), which the rival rule may name after all.
  struct Rival {
    CandidateScore* cs = nullptr;
    std::vector<int> dirs;
    Assessed a;
    std::vector<std::string> held;
    double longest = 0;  // samples
  };
  // One round: the fit it starts from, and what its refits found.
  struct Round {
    int index = 0;
    Eigen::VectorXd w;                            // the current fit's weights
    Eigen::VectorXd z0;                           // its priors' whitened residuals
    double cost0 = 0;                             // its weighted cost over the samples fitted
    std::vector<CandidateScore> scores;           // the refit candidates first, best score first
    std::vector<MismatchWindow> mismatch;         // the current fit's
    const MismatchWindow* long_window = nullptr;  // LongMismatch of it
    const MismatchWindow* remaining = nullptr;    // after the first round: RemainingMismatch of it
    double severity = 0;                          // MismatchSeverity of it
    PriorOff prior_off;  // the prior from elsewhere the current fit sits furthest from
    bool prior_conflict = false;
    int refitted = 0;               // first-order candidates refitted
    int refitted_second_order = 0;  // and those seen at second order only
    double top_score = 0;           // the score of the round's first refit
    // Each scored candidate's projected weighted sensitivities (ScoreTest's
    // St) and the residuals they were scored on: what PlanRefits conditions
    // the later candidates on.
    std::map<std::string, Eigen::MatrixXd> signature;
    Eigen::VectorXd scored_res;
    std::optional<double> ho_base;  // held-out cost without the round's candidates (fitted once, when needed)
    CandidateScore* best_cs = nullptr;  // the effect kept so far
    AddedEffect best_added;
    double best_lr = -1;
    double best_longest = 0;  // samples in the longest window it leaves
    double best_ho = 0;       // its held-out cost
    std::optional<Rival> rival;
  };
  // The mismatch a refit leaves, located once when a test asks; its share of
  // the round's mismatch goes to the candidate's left_share.
  class MismatchLeft {
   public:
    MismatchLeft(const Diagnoser& d, const Round& r, const FitResult& with, CandidateScore& cs)
        : d_(d), r_(r), with_(with), cs_(cs) {}
    const std::vector<MismatchWindow>& Windows() {
      if (!windows_) {
        windows_ = LocateMismatch(d_.film_, with_, d_.events_, d_.o_);
        cs_.left_share = MismatchSeverity(*windows_) / std::max(r_.severity, 1e-12);
      }
      return *windows_;
    }
    double Share() {
      Windows();
      return cs_.left_share;
    }
    // Samples in the longest window left, when located; 0 otherwise.
    double LongestSamples() const {
      return windows_ ? WindowSamples(LongestWindow(*windows_), d_.fps_) : 0.0;
    }
    bool located() const { return windows_.has_value(); }

   private:
    const Diagnoser& d_;
    const Round& r_;
    const FitResult& with_;
    CandidateScore& cs_;
    std::optional<std::vector<MismatchWindow>> windows_;
  };
  struct Failed {
    Rejection rejection = Rejection::kNone;
    std::string reason;
  };
  // A candidate the gates let through, and whether its refit tries the further starts.
  struct Planned {
    CandidateScore* cs = nullptr;
    bool starts = false;
  };
  // A candidate's refit as run (RefitCandidate), before the tests.
  struct Refitted {
    Assessed a;
    std::vector<int> dirs;  // its parameters left free (HoldUnresolved)
    std::vector<std::string> held;
    double seconds = 0;
    SimulationCount sims;
  };

  // Held-out spans: every holdout_every-th block of holdout_block_samples.
  void HoldOutSpans() {
    film_.holdout.assign(n_used_, 0);
    for (int k = 0; k < n_used_; ++k)
      film_.holdout[k] = (k / o_.holdout_block_samples) % o_.holdout_every == 2;
  }

  // One round; false when the diagnosis stops after it.
  bool RunRound(int index) {
    Round r;
    r.index = index;
    r.w = current_.weights;
    r.z0 = PriorResiduals(current_);
    r.cost0 = WeightedCost(current_.eval, r.w, film_, false);
    auto t0 = std::chrono::steady_clock::now();
    SimulationCount sims0 = SimulationsSoFar();
    ScoreCandidates(&r);
    LookAtTheFit(&r);
    const std::vector<Planned> plan = PlanRefits(&r);
    ProgressLine("identify",
                 fmt::format("diagnosis round {}: {} candidates scored in {:.1f} s ({}), {} to refit", index,
                             r.scores.size(), SecondsSince(t0), SimulationsWords(SimulationsSoFar() - sims0),
                             plan.size()));
    t0 = std::chrono::steady_clock::now();
    sims0 = SimulationsSoFar();
    std::vector<Refitted> refits = RefitAll(&r, plan);
    for (std::size_t k = 0; k < plan.size(); ++k) AssessRefit(&r, *plan[k].cs, std::move(refits[k]));
    ApplyRivalRule(&r);
    if (!plan.empty())
      ProgressLine("identify", fmt::format("diagnosis round {}: refits and tests in {:.1f} s ({}){}", index,
                                           SecondsSince(t0), SimulationsWords(SimulationsSoFar() - sims0),
                                           r.best_cs ? ", keeps " + r.best_cs->id : ", keeps none"));
    return EndRound(&r);
  }

  // The candidates the gates let through, best first: the best score, then
  // each time the candidate whose score is the highest given those already
  // planned (its signature and the residuals with theirs taken out), so
  // that three candidates imitating one another (a mass, a time scale, a
  // vertical wind on one broad misfit) do not take every refit from one
  // with a signature of another shape
  // (OracleFilm.ACandidateLikeOneRefittedGivesWayToOneOfAnotherShape).
  // The first and those whose own score rivals it (rival_score) get the
  // further starts.
  std::vector<Planned> PlanRefits(Round* r) const {
    std::vector<Planned> plan;
    std::vector<CandidateScore*> left;
    for (CandidateScore& cs : r->scores)
      if (cs.decision == Decision::kCandidate) left.push_back(&cs);
    Eigen::MatrixXd chosen(r->scored_res.size(), 0);  // the planned candidates' signatures
    const Eigen::MatrixXd* last = nullptr;  // the signature chosen last
    while (!left.empty()) {
      // Ranked by (twin of the last chosen, score): a candidate whose
      // signature is the last one's to first order (a parachute delay and a
      // slower fill at zero) ties it on any score, and only the refits tell
      // them apart, so it comes next on its own score
      // (LateChutesFilm.TheBestFittingSpreadFillIsNamedAlone).
      std::size_t best = 0;
      std::pair<bool, double> best_rank{false, -1};
      double best_given = 0;  // its score beside those chosen
      for (std::size_t k = 0; k < left.size(); ++k) {
        const auto it = r->signature.find(left[k]->id);
        const bool twin = last && it != r->signature.end() && ShareOutside(it->second, *last) < kTwinShare;
        const double given = chosen.cols() == 0 ? left[k]->score : ScoreGiven(*r, *left[k], chosen);
        const std::pair<bool, double> rank{twin, twin ? left[k]->score : given};
        if (rank > best_rank) best = k, best_rank = rank, best_given = given;
      }
      CandidateScore& cs = *left[best];
      left.erase(left.begin() + static_cast<std::ptrdiff_t>(best));
      if (!Gate(r, cs)) {
        if (!plan.empty() && cs.reason.rfind("ranked below", 0) == 0)
          cs.reason += fmt::format(" (given theirs, its score {:.1f})", best_given);
        continue;
      }
      if (plan.empty()) r->top_score = cs.score;
      plan.push_back({&cs, plan.empty() || cs.score >= o_.rival_score * r->top_score || cs.second_order});
      const auto it = r->signature.find(cs.id);
      if (it == r->signature.end()) continue;
      last = &it->second;
      Eigen::MatrixXd grown(chosen.rows(), chosen.cols() + it->second.cols());
      grown << chosen, it->second;
      chosen = std::move(grown);
    }
    return plan;
  }

  // A candidate's score beside the signatures `chosen` (ScoreGiven), the
  // samples' part of its variance inflated as its own score's was.
  static double ScoreGiven(const Round& r, const CandidateScore& cs, const Eigen::MatrixXd& chosen) {
    const auto it = r.signature.find(cs.id);
    if (it == r.signature.end() || !(cs.white_score > 0)) return cs.score;
    return identify::ScoreGiven(it->second, r.scored_res, chosen) * (cs.score / cs.white_score);
  }

  // The round's refits, which depend on the fit the round starts from
  // alone, side by side (RefitThreads); with them, the held-out fit of the
  // model without the candidates, which the first to pass the other tests
  // needs.
  std::vector<Refitted> RefitAll(Round* r, const std::vector<Planned>& plan) {
    std::vector<Refitted> out(plan.size());
    std::vector<std::function<void()>> tasks;
    for (std::size_t k = 0; k < plan.size(); ++k)
      tasks.push_back([this, r, &plan, &out, k] { out[k] = RefitCandidate(*r, plan[k]); });
    if (!plan.empty()) tasks.push_back([this, r] { r->ho_base = HeldOutBaseCost(*r); });
    RunTasks(tasks, RefitThreads());
    return out;
  }

  // One candidate's refit (with its unresolved parameters held, if any), on
  // a copy of the film of its own.
  Refitted RefitCandidate(const Round& r, const Planned& p) const {
    const auto t0 = std::chrono::steady_clock::now();
    const SimulationCount sims0 = SimulationsOnThisThread();
    Film film = film_;
    Refitted out;
    out.dirs = EffectDirs(*FindEffect(p.cs->id), n_loads_);
    out.a = Refit(film, r, *p.cs, out.dirs, p.starts);
    out.held = HoldUnresolved(film, r, *p.cs, &out.dirs, &out.a, p.starts);
    out.seconds = SecondsSince(t0);
    out.sims = SimulationsOnThisThread() - sims0;
    return out;
  }

  // Every candidate's score test on the autodiff sensitivities (one
  // evaluation for all), after projecting out what the free parameters
  // explain. The priors from elsewhere are rows of the problem as the
  // samples are: a candidate that a free parameter could imitate on the film
  // may not be imitable against that parameter's prior, and its evidence is
  // then in the prior's residual.
  void ScoreCandidates(Round* r) {
    const Eigen::MatrixXd P = PriorRows(current_);
    const int n_data = static_cast<int>(current_.eval.r.size());
    Eigen::MatrixXd J(n_data + P.rows(), current_.eval.J.cols());
    J << current_.eval.J, P;
    for (int i = 0; i < n_data; ++i) J.row(i) *= r->w(i);
    Eigen::VectorXd res(n_data + P.rows());
    res << Weighted(current_), r->z0;
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(J);
    std::vector<int> all_dirs;
    for (const EffectSpec& spec : EffectLibrary())
      for (int g : EffectDirs(spec, n_loads_))
        if (!Contains(all_dirs, g) && !Contains(current_.free, g)) all_dirs.push_back(g);
    const Evaluation sens = Evaluate(film_, current_.values, all_dirs);
    r->scored_res = res;
    // The largest free column, each in its parameter's scale: what a
    // first-order signature is measured against.
    double J_scale = 0;
    for (std::size_t k = 0; k < current_.free.size(); ++k)
      J_scale =
          std::max(J_scale, J.col(static_cast<int>(k)).norm() * InfoOf(current_.free[k], n_loads_).scale);
    for (const EffectSpec& spec : EffectLibrary()) {
      CandidateScore cs;
      cs.id = spec.id;
      cs.physics = spec.physics;
      const std::vector<int> dirs = EffectDirs(spec, n_loads_);
      bool already = std::find(tried_.begin(), tried_.end(), spec.id) != tried_.end();
      for (int g : dirs) already = already || Contains(current_.free, g);
      if (already) {
        cs.decision = Decision::kNotTried;
        cs.reason = "its parameters are already free in this fit";
        r->scores.push_back(cs);
        continue;
      }
      Eigen::MatrixXd S = Eigen::MatrixXd::Zero(J.rows(), dirs.size());  // no prior of its own
      for (std::size_t k = 0; k < dirs.size(); ++k)
        S.col(k).head(n_data) =
            sens.J.col(std::find(all_dirs.begin(), all_dirs.end(), dirs[k]) - all_dirs.begin());
      for (int i = 0; i < n_data; ++i) S.row(i) *= r->w(i);
      // An effect seen at second order only (a roll, out of the plane of C
      // and pitch) has no first-order signature where it is zero: it is
      // scored on its sensitivities one parameter scale away, the shape of
      // what it does there. What the film can show is first-order, so it
      // gets no size (SmallestNamed).
      cs.second_order = SecondOrderOnly(S, dirs, J_scale);
      if (cs.second_order) S = SensitivitiesAway(dirs, r->w, static_cast<int>(J.rows()), n_data);
      const Eigen::MatrixXd St = ScoreTest(J, qr, S, res, n_data, &cs);
      if (cs.decision == Decision::kCandidate) r->signature[cs.id] = St;
      if (r->index == 0 && cs.decision != Decision::kIndistinguishable && !cs.second_order)
        SmallestNamed(St.col(0), res, n_data, &cs);
      r->scores.push_back(cs);
    }
    std::sort(r->scores.begin(), r->scores.end(), [](const auto& a, const auto& b) {
      const bool ca = a.decision == Decision::kCandidate, cb = b.decision == Decision::kCandidate;
      if (ca != cb) return ca;
      return a.score > b.score;
    });
  }

  // True when none of a candidate's weighted columns S (physical units)
  // reaches 1e-9 of the largest free column, each in its parameter's scale.
  bool SecondOrderOnly(const Eigen::MatrixXd& S, const std::vector<int>& dirs, double J_scale) const {
    for (std::size_t k = 0; k < dirs.size(); ++k)
      if (S.col(static_cast<int>(k)).norm() * InfoOf(dirs[k], n_loads_).scale > 1e-9 * J_scale) return false;
    return true;
  }

  // A candidate's weighted sensitivities (rows as ScoreCandidates' J) with
  // its first parameter one scale from its value in the current fit.
  Eigen::MatrixXd SensitivitiesAway(const std::vector<int>& dirs, const Eigen::VectorXd& w, int rows,
                                    int n_data) const {
    Values v = current_.values;
    v[dirs[0]] += InfoOf(dirs[0], n_loads_).scale;
    const Evaluation e = Evaluate(film_, v, dirs);
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(rows, static_cast<int>(dirs.size()));
    if (!e.sim_ok) return S;
    S.topRows(n_data) = e.J;
    for (int i = 0; i < n_data; ++i) S.row(i) *= w(i);
    return S;
  }

  // The score statistic r' St (St'St)^-1 St' r of a candidate's weighted
  // sensitivities S (St: with what the free parameters explain, by the QR of
  // their weighted Jacobian J, taken out), the samples' part of its variance inflated by the
  // residuals' autocorrelation along the score direction (the priors'
  // residuals are white); and whether it is worth a refit: a candidate with
  // a signature of its own competes, one with between min_own and
  // own_signature of its own may compete, kept only when its refit leaves
  // (almost) no mismatch, one with less cannot be told from the free
  // parameters on this film. Returns St.
  Eigen::MatrixXd ScoreTest(const Eigen::MatrixXd& J, const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr,
                            const Eigen::MatrixXd& S, const Eigen::VectorXd& res, int n_data,
                            CandidateScore* cs) const {
    const int n_prior = static_cast<int>(res.size()) - n_data;
    const Eigen::MatrixXd St = S - J * qr.solve(S);
    cs->distinguishable_ratio = S.norm() > 0 ? St.norm() / S.norm() : 0;
    cs->distinguishable = cs->distinguishable_ratio > o_.own_signature;
    const Eigen::VectorXd g = St.transpose() * res;
    const Eigen::MatrixXd F = St.transpose() * St;
    const Eigen::VectorXd a = F.ldlt().solve(g);
    const double inflate = InflationAlong(St * a, res, n_data);
    cs->white_score = F.norm() > 0 ? g.dot(a) : 0;
    cs->score = cs->white_score / inflate;
    cs->p_value = ChiSquareSf(cs->score, static_cast<int>(S.cols()));
    const double own_in_priors = St.norm() > 0 ? St.bottomRows(n_prior).norm() / St.norm() : 0;
    if (cs->distinguishable_ratio <= o_.min_own && own_in_priors < o_.prior_own_share) {
      cs->decision = Decision::kIndistinguishable;
      cs->reason = fmt::format(
          "on this film it looks like the parameters already free (only {:.1f} % of its "
          "signature is its own)",
          100 * cs->distinguishable_ratio);
    } else if (cs->p_value > o_.max_p) {
      cs->decision = Decision::kNotSignificant;
      cs->reason =
          fmt::format("score {:.1f}, p = {:.2g}: the residuals do not ask for it", cs->score, cs->p_value);
    } else {
      cs->decision = Decision::kCandidate;
    }
    return St;
  }

  // What the film can show of a candidate's first parameter alone, from its
  // column s0 of the projected weighted sensitivities: its sigma (the
  // samples' part inflated by the residuals' autocorrelation along s0), and
  // the size whose score statistic, noncentral chi-square with 1 dof and
  // noncentrality (size / sigma)^2, exceeds the critical value of the p its
  // first-round gate asks with probability detect_power.
  void SmallestNamed(const Eigen::VectorXd& s0, const Eigen::VectorXd& res, int n_data,
                     CandidateScore* cs) const {
    const double f = s0.squaredNorm();
    if (!(f > 0)) return;
    cs->sigma_alone = std::sqrt(InflationAlong(s0, res, n_data) / f);
    const double p = cs->distinguishable ? o_.max_p : o_.beyond_doubt_p;
    cs->smallest_named = (TwoSidedZ(p) + TwoSidedZ(2 * (1 - o_.detect_power))) * cs->sigma_alone;
  }

  // What the round's gates ask of the fit it starts from: its mismatch, and
  // the prior from elsewhere it contradicts.
  void LookAtTheFit(Round* r) const {
    r->mismatch = LocateMismatch(film_, current_, events_, o_);
    r->long_window = LongMismatch(r->mismatch, fps_, o_);
    // After an effect is added, what it leaves is worth a further refit only
    // if it is a mismatch that remains, not a long window at the level films
    // the model fits show.
    r->remaining = r->index > 0 ? RemainingMismatch(r->mismatch, fps_, o_) : nullptr;
    if (r->index > 0)
      LOG(INFO) << "round " << r->index << ": "
                << (r->long_window
                        ? fmt::format(
                              "the longest window left, in {}, {:.0f} samples at {:.1f} times the noise, {}",
                              r->long_window->channel, WindowSamples(r->long_window, fps_),
                              r->long_window->rms_std,
                              r->remaining ? "is a mismatch that remains" : "is as films the model fits show")
                        : std::string("no long window left"));
    r->prior_off = WorstPrior(current_);
    r->prior_conflict = std::abs(r->prior_off.z) >= o_.prior_conflict_sd;
    if (r->prior_conflict)
      LOG(INFO) << "round " << r->index << ": the fit sits " << r->prior_off.z << " sd from the prior on "
                << InfoOf(r->prior_off.global, n_loads_).name;
    r->severity = MismatchSeverity(r->mismatch);
  }

  // A mostly confounded candidate where the fit contradicts a prior and the
  // residuals show no long mismatch: its case is that prior, and it is
  // judged on it, not on the windows (a film the model fits leaves short
  // ones).
  static bool PriorDriven(const Round& r, const CandidateScore& cs) {
    return r.prior_conflict && !r.long_window && !cs.distinguishable;
  }

  // Whether a candidate is refitted this round (false: marked not significant, with why).
  bool Gate(Round* r, CandidateScore& cs) const {
    const bool beyond_doubt = cs.p_value < o_.beyond_doubt_p;
    // In the first round a mostly confounded candidate is refitted only if
    // the fit without it shows a mismatch, its score is beyond doubt (the
    // windows are an omnibus test, the score one aimed at its own
    // signature) or a prior is contradicted.
    if (r->index == 0 && !cs.distinguishable && r->mismatch.empty() && !beyond_doubt && !r->prior_conflict) {
      cs.decision = Decision::kNotSignificant;
      cs.reason = fmt::format(
          "only {:.0f} % of its signature is its own on this film and the fit without it "
          "leaves no mismatch for it to explain (score p = {:.2g})",
          100 * cs.distinguishable_ratio, cs.p_value);
      return false;
    }
    // Once an effect has been added, any candidate is refitted only while a
    // mismatch remains, or, if it has a signature of its own, while its
    // score is beyond doubt: what the effect named leaves at the level of
    // films the model fits, any candidate takes part of.
    if (r->index > 0 && !r->remaining && !(cs.distinguishable && beyond_doubt)) {
      cs.decision = Decision::kNotSignificant;
      cs.reason = fmt::format(
          "after an effect is added, candidates are tried only while a long mismatch at {:g} times "
          "the noise or more remains, or, with a signature of their own, while their score is beyond "
          "doubt (p < {:g}); this one: {:.0f} % its own, score p = {:.2g}",
          o_.remaining_rms, o_.beyond_doubt_p, 100 * cs.distinguishable_ratio, cs.p_value);
      return false;
    }
    int& refitted = cs.second_order ? r->refitted_second_order : r->refitted;
    const int cap = cs.second_order ? o_.max_second_order_refits : o_.max_refits_per_round;
    if (refitted++ >= cap) {
      cs.decision = Decision::kNotSignificant;
      cs.reason = fmt::format("ranked below the {} {}candidates refitted", cap,
                              cs.second_order ? "second-order " : "");
      return false;
    }
    return true;
  }

  // The refit with `try_dirs` free beside the current fit's, its likelihood
  // ratio (coloured-residual corrected; the priors' part white), BIC and how
  // far each effect parameter is from zero. `starts`: the further starts
  // (EffectStarts and the definition's) are tried.
  Assessed Refit(Film& film, const Round& r, const CandidateScore& cs, const std::vector<int>& try_dirs,
                 bool starts) const {
    // A refit explains the misfit when it takes explained_share of what is
    // beyond the noise, to a cost of at most `explained_cost`: the
    // definition's start is tried when the others do not reach it.
    const double explained_cost = r.cost0 - o_.explained_share * std::max(r.cost0 - 1.5 * n_used_, 0.0);
    Assessed a;
    EffectRefit q;
    q.at = current_.values;
    // From zero an effect seen at second order only sits on a saddle (its
    // gradient is zero there): its refit starts one scale away.
    if (cs.second_order) q.at[try_dirs[0]] += InfoOf(try_dirs[0], n_loads_).scale;
    q.free = Union(current_.free, try_dirs);
    q.dirs = try_dirs;
    q.options = refit_options_;
    q.weights = r.w;
    q.expected_white_lr = starts ? cs.white_score : 1e-300;
    // The starts are ranked by the fit's own objective: the priors' part
    // (none without priors) is added to both costs.
    const double prior_cost = 0.5 * r.z0.squaredNorm();
    q.cost_at = r.cost0 + prior_cost;
    q.definition = starts ? definition_ : nullptr;
    q.enough_cost = explained_cost + prior_cost;
    q.prior_conflict_sd = o_.prior_conflict_sd;
    q.start_band = o_.start_band;
    q.enough_of_expected = o_.enough_of_expected;
    q.threads = RefitThreads();
    a.with = RefitWithEffect(film, q);
    a.cost1 = WeightedCost(a.with.eval, r.w, film, false);
    const Uncertainty unc = UncertaintyOf(a.with, q.free, r.w, n_loads_);
    const double inflate = ColouredVarianceFactor(Weighted(current_) - Weighted(a.with), Weighted(current_));
    a.lr = 2.0 * (r.cost0 - a.cost1) / std::max(inflate, 1.0) +
           (r.z0.squaredNorm() - PriorResiduals(a.with).squaredNorm());
    const double n_eff = 3.0 * n_used_ / std::max(inflate, 1.0);
    a.dbic = -a.lr + try_dirs.size() * std::log(std::max(n_eff, 2.0));
    for (int g : try_dirs) {
      const int k = static_cast<int>(std::find(q.free.begin(), q.free.end(), g) - q.free.begin());
      const double v = a.with.values[g] - nominal_.values[g];
      const double sd = std::sqrt(std::max(unc.cov(k, k), 0.0));
      a.vals.push_back(a.with.values[g]);
      a.sigs.push_back(sd);
      a.z.push_back(sd > 0 ? std::abs(v) / sd : 0.0);
      a.min_z = std::min(a.min_z, a.z.back());
    }
    return a;
  }

  // Whether a refit that passed the tests takes the round's place from the
  // effect kept so far: by its likelihood ratio, except between two
  // candidates seen at second order only (a turn out of the plane), where an
  // open form is the one kept unless the concealed event's ratio is the
  // larger by a chi-square of one parameter at p 0.001 (10.8), the film not
  // telling them apart otherwise (OracleForms.ASeatTurnedByItsSideTablesNamesNoImpulse:
  // 85 against 75; the own suite's roll of 20 N m s is told from the form).
  bool Outranks(const Round& r, const CandidateScore& cs, double lr) const {
    if (!r.best_cs) return lr > r.best_lr;
    if (cs.second_order && r.best_cs->second_order) {
      const EffectSpec* spec = FindEffect(cs.id);
      const EffectSpec* best = FindEffect(r.best_cs->id);
      const bool form = spec && spec->open_form, best_form = best && best->open_form;
      const double apart = ChiSquareCritical(1);
      if (form && !best_form) return lr > r.best_lr - apart;
      if (!form && best_form) return lr >= r.best_lr + apart;
    }
    return lr > r.best_lr;
  }

  // An effect's further parameters (after its first) that this film cannot
  // tell from zero are held there and the effect refitted without them (a
  // roll started at rail exit shows on the C and pitch of a digitised
  // record, its yaw part only on film); of an effect whose parameters are
  // peers (EffectSpec::peers), any such, the first too, while one is left.
  // Returns those held, in words.
  std::vector<std::string> HoldUnresolved(Film& film, const Round& r, const CandidateScore& cs,
                                          std::vector<int>* dirs, Assessed* a, bool starts) const {
    std::vector<std::string> held;
    if (!a->with.eval.sim_ok || a->min_z >= o_.min_sigma || dirs->size() <= 1) return held;
    const EffectSpec* spec = FindEffect(cs.id);
    const bool peers = spec && spec->peers;
    std::vector<int> fewer;
    for (std::size_t k = 0; k < dirs->size(); ++k)
      if ((k == 0 && !peers) || a->z[k] >= o_.min_sigma)
        fewer.push_back((*dirs)[k]);
      else
        held.push_back(
            fmt::format("{} (only {:.1f} sigma from zero)", InfoOf((*dirs)[k], n_loads_).name, a->z[k]));
    if (fewer.empty()) return {};  // peers, none resolved: nothing to keep
    if (fewer.size() < dirs->size()) {
      Assessed b = Refit(film, r, cs, fewer, starts);
      if (b.with.eval.sim_ok) {
        *a = b;
        *dirs = fewer;
      } else {
        held.clear();
      }
    }
    return held;
  }

  // Puts a candidate's refit to the tests and keeps it when it passes them
  // all and explains more than the round's effect kept so far.
  void AssessRefit(Round* r, CandidateScore& cs, Refitted refit) {
    tried_.push_back(cs.id);
    Assessed& a = refit.a;
    const std::vector<int>& dirs = refit.dirs;
    std::vector<std::string>& held = refit.held;
    const std::vector<int> free = Union(current_.free, dirs);
    if (a.with.eval.sim_ok) {
      cs.lr = a.lr;
      cs.refit_round = r->index;
    }
    MismatchLeft left(*this, *r, a.with, cs);
    Failed failed = Judge(*r, cs, a, &left);
    double ho_cost = 0;
    if (failed.reason.empty() && Outranks(*r, cs, a.lr)) {
      failed.reason = HeldOut(r, cs, a.with, free, &ho_cost);
      if (!failed.reason.empty()) failed.rejection = Rejection::kHeldOut;
    } else if (failed.reason.empty()) {
      failed = {Rejection::kOutranked,
                r->best_lr >= a.lr
                    ? fmt::format("another candidate explains more (likelihood ratio {:.0f} vs {:.0f})", a.lr,
                                  r->best_lr)
                    : fmt::format("the film does not tell it from {}, an open form, which is kept (likelihood "
                                  "ratio {:.0f} vs {:.0f})",
                                  r->best_cs->id, a.lr, r->best_lr)};
    }
    const double longest_samples = left.LongestSamples();
    LOG(INFO) << "round " << r->index << " refit " << cs.id << ": likelihood ratio " << a.lr << ", "
              << (left.located()
                      ? fmt::format("{:.0f} % of the mismatch left, the longest window {:.0f} samples",
                                    100 * cs.left_share, longest_samples)
                      : std::string("mismatch left not located"))
              << "; " << (failed.reason.empty() ? "passes" : failed.reason);
    ProgressLine("identify",
                 fmt::format("refit {} (score {:.1f}): likelihood ratio {:.1f}, {}; {:.1f} s, {}", cs.id,
                             cs.score, a.lr, failed.reason.empty() ? "passes" : failed.reason, refit.seconds,
                             SimulationsWords(refit.sims)));
    if (!failed.reason.empty()) {
      cs.decision = Decision::kRejected;
      cs.rejection = failed.rejection;
      cs.reason = failed.reason;
      const bool leftover_only = failed.rejection == Rejection::kConfoundedLeftShare ||
                                 failed.rejection == Rejection::kConfoundedLongMismatch;
      if (leftover_only && (!r->rival || a.lr > r->rival->a.lr))
        r->rival = Rival{&cs, refit.dirs, std::move(a), std::move(held), longest_samples};
      return;
    }
    Keep(r, cs, dirs, a, held, longest_samples, "");
    r->best_ho = ho_cost;
  }

  // The tests of a refit, in order; the first it fails (none: kNone).
  Failed Judge(const Round& r, const CandidateScore& cs, const Assessed& a, MismatchLeft* left) const {
    const FitResult& with = a.with;
    const int n_dirs = static_cast<int>(a.z.size());
    // The misfit counts the priors' residuals as the samples' (a prior's
    // expected share of the cost is 1/2, as a sample channel's).
    const double gain = (r.cost0 - a.cost1) + 0.5 * (r.z0.squaredNorm() - PriorResiduals(with).squaredNorm());
    const double beyond_noise = (r.cost0 - 0.5 * 3.0 * n_used_) + 0.5 * (r.z0.squaredNorm() - r.z0.size());
    const bool prior_driven = PriorDriven(r, cs);
    if (!with.eval.sim_ok) return {Rejection::kSimulationFailed, "the refit's simulation failed"};
    // Where the fit without it shows no long mismatch (a film its model fits
    // to the noise, as far as the windows tell), the open forms' misfit alone
    // gives some candidate a likelihood ratio of 20 or so: the ratio must then
    // be beyond doubt (beyond_doubt_p), as the first round's gate asks of a
    // score with no window to explain. A prior-driven candidate is judged on
    // its prior instead.
    const bool beyond_doubt = !r.long_window && !prior_driven;
    const double critical =
        beyond_doubt ? ChiSquareQuantile(o_.beyond_doubt_p, n_dirs) : ChiSquareCritical(n_dirs);
    if (a.lr < critical)
      return {Rejection::kLikelihoodRatio,
              fmt::format("likelihood ratio {:.1f} below {:.1f}{}", a.lr, critical,
                          beyond_doubt ? " (beyond doubt: the fit without it shows no long mismatch)" : "")};
    if (a.dbic >= 0) return {Rejection::kBic, fmt::format("BIC does not improve ({:+.1f})", a.dbic)};
    // Against a badly wrong model any term is "significant": an effect must
    // also explain a real share of the misfit beyond the noise.
    if (gain < o_.min_misfit_share * beyond_noise)
      return {Rejection::kMisfitShare, fmt::format("it explains only {:.0f} % of the misfit beyond the noise",
                                                   100.0 * gain / std::max(beyond_noise, 1e-9))};
    if (a.min_z < o_.min_sigma)
      return {Rejection::kSigma, fmt::format("its parameter is only {:.1f} sigma from zero", a.min_z)};
    // An effect is named for the structure the film shows: where the fit
    // without it shows a mismatch, it must take away named_left_share of it.
    if (!r.mismatch.empty() && !prior_driven && left->Share() > o_.named_left_share)
      return {Rejection::kNamedLeftShare,
              fmt::format("it does not take away half of the mismatch: with it {:.0f} % remains (likelihood "
                          "ratio {:.0f})",
                          100 * left->Share(), a.lr)};
    if (prior_driven) return JudgePriorDriven(r, cs, a, left);
    if (!cs.distinguishable) return JudgeConfounded(r, cs, a, left);
    return {};
  }

  // Why a mostly confounded candidate is rejected for the long window `w` it leaves.
  static std::string LongWindowWords(const CandidateScore& cs, const MismatchWindow& w, const char* verb,
                                     double lr) {
    return fmt::format(
        "only {:.0f} % of its signature is its own on this film and with it a mismatch in "
        "{} {} from {:.2f} to {:.2f} s (likelihood ratio {:.0f})",
        100 * cs.distinguishable_ratio, kChannelWords[ChannelIndex(w.channel)], verb, w.t_start_s, w.t_end_s,
        lr);
  }

  // Refitted for the prior the film contradicts, it must resolve that and
  // leave no long mismatch (ConcealedEffects.RailFrictionIsNamedAgainstABenchTestOfTheCatapult).
  Failed JudgePriorDriven(const Round& r, const CandidateScore& cs, const Assessed& a,
                          MismatchLeft* left) const {
    if (std::abs(r.prior_off.ZAt(a.with)) >= o_.prior_agreed_sd)
      return {
          Rejection::kPriorNotResolved,
          fmt::format("only {:.0f} % of its signature is its own on this film and with it the fit is still "
                      "{:.1f} sd from the prior on {} (without it {:.1f})",
                      100 * cs.distinguishable_ratio, r.prior_off.ZAt(a.with),
                      InfoOf(r.prior_off.global, n_loads_).name, r.prior_off.z)};
    if (const MismatchWindow* longest = LongMismatch(left->Windows(), fps_, o_))
      return {Rejection::kPriorLongMismatch, LongWindowWords(cs, *longest, "appears", a.lr)};
    return {};
  }

  // Mostly confounded with the free parameters: a partial improvement could
  // be any such term soaking up structure left by another cause, so as the
  // first effect it must take away nearly all the mismatch (what is left no
  // more than confounded_left_share of it, as a null film's short windows),
  // or, where the fit without it left a long mismatch, leave only short
  // windows; nor may what it leaves be a long mismatch, which a null film
  // does not show. After a first effect, what that effect's own form leaves
  // is not the later candidate's to take away: the half every effect must
  // take is the test (ConcealedEffects.MostlyConfoundedEffectsAreNamedWhenTheyTakeTheMismatch).
  Failed JudgeConfounded(const Round& r, const CandidateScore& cs, const Assessed& a,
                         MismatchLeft* left) const {
    const MismatchWindow* long_left = LongMismatch(left->Windows(), fps_, o_);
    const bool only_short_left = r.long_window && !long_left;
    if (r.index == 0 && left->Share() > o_.confounded_left_share && !only_short_left)
      return {Rejection::kConfoundedLeftShare,
              fmt::format("only {:.0f} % of its signature is its own on this film and with it {:.0f} % of "
                          "the mismatch remains (likelihood ratio {:.0f})",
                          100 * cs.distinguishable_ratio, 100 * left->Share(), a.lr)};
    if (const MismatchWindow* longest = r.index == 0 ? long_left : nullptr)
      return {Rejection::kConfoundedLongMismatch, LongWindowWords(cs, *longest, "remains", a.lr)};
    return {};
  }

  // The held-out check: both models fitted without the held-out spans; empty
  // when the one with the candidate predicts them better (a prior-driven
  // one: no worse than prior_heldout_slack, its evidence being the prior's,
  // which the film's spans cannot show). Its held-out cost in `*ho_cost`.
  std::string HeldOut(Round* r, const CandidateScore& cs, const FitResult& with, const std::vector<int>& free,
                      double* ho_cost) {
    if (!r->ho_base) r->ho_base = HeldOutBaseCost(*r);
    const FitResult with_ho = Fit(film_, with.values, free, HeldOutOptions());
    const bool prior_evidence = PriorDriven(*r, cs);
    const double ho_with = WeightedCost(with_ho.eval, r->w, film_, true);
    LOG(INFO) << cs.id << ": held-out cost " << ho_with << " with, " << *r->ho_base << " without";
    *ho_cost = ho_with;
    if (ho_with >= *r->ho_base + (prior_evidence ? o_.prior_heldout_slack : 0.0))
      return prior_evidence ? "it predicts the held-out spans worse"
                            : "it does not predict the held-out spans better";
    return "";
  }

  FitOptions HeldOutOptions() const {
    FitOptions ho = refit_options_;
    ho.use_holdout = true;
    return ho;
  }

  // The held-out cost of the model without the round's candidates, fitted
  // without the held-out spans (on a copy of the film of its own).
  double HeldOutBaseCost(const Round& r) const {
    Film film = film_;
    return WeightedCost(Fit(film, current_.values, current_.free, HeldOutOptions()).eval, r.w, film, true);
  }

  // Makes `cs` the effect the round keeps (demoting the one kept before);
  // `because`, if not empty, says why a mostly confounded one is named.
  void Keep(Round* r, CandidateScore& cs, const std::vector<int>& dirs, const Assessed& a,
            const std::vector<std::string>& held, double longest_samples, const std::string& because) {
    if (r->best_cs) {
      r->best_cs->decision = Decision::kRejected;
      r->best_cs->rejection = Rejection::kOutranked;
      r->best_cs->reason =
          a.lr >= r->best_lr
              ? fmt::format("{} explains more (likelihood ratio {:.0f} vs {:.0f})", cs.id, a.lr, r->best_lr)
              : fmt::format("the film does not tell it from {}, an open form, which is kept (likelihood ratio "
                            "{:.0f} vs {:.0f})",
                            cs.id, r->best_lr, a.lr);
    }
    cs.decision = Decision::kAdded;
    cs.rejection = Rejection::kNone;
    cs.reason.clear();
    r->best_cs = &cs;
    r->best_lr = a.lr;
    r->best_longest = longest_samples;
    r->best_added = Explain(*r, cs, dirs, a, held, because);
  }

  // The effect kept, in numbers and words.
  AddedEffect Explain(const Round& r, const CandidateScore& cs, const std::vector<int>& dirs,
                      const Assessed& a, const std::vector<std::string>& held,
                      const std::string& because) const {
    const EffectSpec* spec = FindEffect(cs.id);
    AddedEffect ae;
    ae.id = cs.id;
    ae.params = dirs;
    ae.round = r.index;
    ae.values = a.vals;
    ae.sigmas = a.sigs;
    ae.rms_after = PhysicalRms(film_, a.with.eval);
    ae.delta_bic = a.dbic;
    ae.lr = a.lr;
    // The channel whose residual it improves most.
    int worst = 0;
    const std::array<double, 3> before = PhysicalRms(film_, current_.eval);
    for (int c = 1; c < 3; ++c)
      if (before[c] / std::max(ae.rms_after[c], 1e-9) > before[worst] / std::max(ae.rms_after[worst], 1e-9))
        worst = c;
    std::string params_words;
    for (std::size_t k = 0; k < dirs.size(); ++k)
      params_words += fmt::format("{}{} = {:.4g} +- {:.2g} {}", k ? ", " : "", InfoOf(dirs[k], n_loads_).name,
                                  a.vals[k], a.sigs[k], InfoOf(dirs[k], n_loads_).unit);
    // In the spec's order, a held parameter as 0 +- 0 (EffectMeaning leaves it out).
    std::vector<double> spec_vals, spec_sigs;
    for (const auto& name : spec->params) {
      const auto it = std::find(dirs.begin(), dirs.end(), GlobalFromName(name, n_loads_));
      spec_vals.push_back(it == dirs.end() ? 0.0 : a.vals[it - dirs.begin()]);
      spec_sigs.push_back(it == dirs.end() ? 0.0 : a.sigs[it - dirs.begin()]);
    }
    ae.meaning = EffectMeaning(cs.id, spec_vals, spec_sigs, fps_);
    if (!held.empty())
      params_words += "; held at zero, which this film cannot tell it from: " + JoinList(held);
    // "Falls" only where it does (by 5 % or more): where the evidence is a
    // prior's, the residuals may barely move.
    const bool falls = ae.rms_after[worst] <= 0.95 * before[worst];
    const std::string change = falls ? fmt::format("falls from {:.3g} to {:.3g} {} RMS", before[worst],
                                                   ae.rms_after[worst], kChannelUnits[worst])
                                     : fmt::format("stays at {:.3g} {} RMS ({:.3g} without it)",
                                                   ae.rms_after[worst], kChannelUnits[worst], before[worst]);
    ae.explanation =
        fmt::format("{}: {}; {}with it the {} residual {} (likelihood ratio {:.0f}, BIC {:+.0f}).",
                    spec->physics, params_words, ae.meaning.empty() ? "" : ae.meaning + "; ",
                    kChannelWords[worst], change, a.lr, a.dbic);
    if (PriorDriven(r, cs))
      ae.prior_evidence = fmt::format(
          "without it the fit puts {} {:.1f} sd from its prior from elsewhere, "
          "with it {:.1f} sd",
          InfoOf(r.prior_off.global, n_loads_).name, r.prior_off.z, r.prior_off.ZAt(a.with));
    if (!cs.distinguishable)
      ae.explanation += fmt::format(
          " Only {:.0f} % of its signature is its own on this film (the rest the free "
          "parameters could imitate); it is named because {}.",
          100 * cs.distinguishable_ratio,
          !because.empty()             ? because
          : !ae.prior_evidence.empty() ? ae.prior_evidence
          : cs.left_share <= o_.confounded_left_share
              ? std::string("with it almost no mismatch remains")
              : fmt::format("with it only short windows remain, as on a film the model fits ({:.0f} % of "
                            "the mismatch)",
                            100 * cs.left_share));
    ae.fit = a.with;
    return ae;
  }

  // The rival rule: a mostly confounded candidate rejected only for what it
  // leaves, where the effect kept fits the film worse on the likelihood
  // ratio (the ranking of the round) and the share of the mismatch left, and
  // leaves a long window if the rival does, is the better account of it:
  // naming the worse one because the better one is confounded would be
  // backwards. It is named instead if it predicts the held-out spans better
  // than the model without it (the test every effect passes; the two forms'
  // held-out costs are reported, not ranked).
  void ApplyRivalRule(Round* r) {
    if (!r->best_cs || !r->rival) return;
    Rival& rival = *r->rival;
    const bool rival_long = rival.longest > o_.long_mismatch_samples;
    const bool kept_long = r->best_longest > o_.long_mismatch_samples;
    if (!(rival.a.lr > r->best_lr && rival.cs->left_share < r->best_cs->left_share &&
          (!rival_long || kept_long)))
      return;
    const std::string named = r->best_cs->id;
    const double named_lr = r->best_lr, named_left = r->best_cs->left_share, named_longest = r->best_longest;
    const double named_ho = r->best_ho;
    double rival_ho = 0;
    const std::string why = HeldOut(r, *rival.cs, rival.a.with, Union(current_.free, rival.dirs), &rival_ho);
    LOG(INFO) << "round " << r->index << ": " << rival.cs->id << " fits better than " << named
              << " on the likelihood ratio and the share of the mismatch left; "
              << (why.empty() ? "named instead" : why);
    if (!why.empty()) {
      rival.cs->reason += fmt::format("; it explains more than {}, but {}", named, why);
      return;
    }
    Keep(r, *rival.cs, rival.dirs, rival.a, rival.held, rival.longest,
         fmt::format("it fits the film better than {}, which has a signature of its own: likelihood "
                     "ratio {:.0f} against {:.0f}, {:.0f} % of the mismatch left against {:.0f} %, the "
                     "longest window left {:.0f} samples against {:.0f} (held-out cost {:.0f} against "
                     "{:.0f}; without either {:.0f}); what it leaves says the missing physics is "
                     "near this form, not exactly it",
                     named, rival.a.lr, named_lr, 100 * rival.cs->left_share, 100 * named_left, rival.longest,
                     named_longest, rival_ho, named_ho, *r->ho_base));
    r->best_ho = rival_ho;
  }

  // The effect kept becomes the fit the next round starts from; false when
  // none was, or none of the mismatch is left.
  bool EndRound(Round* r) {
    const bool kept = r->best_cs != nullptr;
    if (kept) {
      d_.added.push_back(r->best_added);
      current_ = r->best_added.fit;
    }
    if (r->index == 0)
      d_.candidates = r->scores;
    else
      for (const auto& s : r->scores)
        for (auto& c : d_.candidates)
          if (c.id == s.id && (s.decision == Decision::kAdded || s.decision == Decision::kRejected)) {
            // What the film can show stays the first round's (SmallestNamed).
            const CandidateScore first = c;
            c = s;
            c.sigma_alone = first.sigma_alone;
            c.smallest_named = first.smallest_named;
          }
    if (!kept) return false;
    return !LocateMismatch(film_, current_, events_, o_).empty();
  }

  // With no effect kept, a short load where it explains most of the
  // nominal fit's mismatch; dropped when a library effect that was refitted
  // left less of the mismatch, though it failed another test: the verdict
  // then says so instead of describing a generic load.
  void TryFallback() {
    if (d_.added.empty() && !d_.mismatch.empty())
      d_.fallback =
          LocalisedLoad(film_, current_, refit_options_, events_, MismatchSeverity(d_.mismatch), o_).Run();
    if (!d_.fallback.used) return;
    for (const CandidateScore& c : d_.candidates)
      if (c.left_share >= 0 && c.left_share < d_.fallback.left_share) {
        LOG(INFO) << "fallback dropped: " << c.id << " left " << 100 * c.left_share << " % of the mismatch";
        Fallback dropped;
        dropped.rejected_because =
            fmt::format("a load at {:.2f}-{:.2f} s leaves {:.0f} % of the mismatch, more than {} does",
                        d_.fallback.t_start_s, d_.fallback.t_end_s, 100 * d_.fallback.left_share, c.id);
        d_.fallback = dropped;
        return;
      }
  }

  void WriteVerdict() {
    const std::array<double, 3> rms0 = PhysicalRms(film_, nominal_.eval);
    if (!d_.added.empty()) {
      VerdictEffects(rms0);
    } else if (d_.fallback.used) {
      d_.outcome = Outcome::kFallback;
      d_.verdict = "The film shows " + d_.fallback.description + ".";
    } else if (const MismatchWindow* longest = LongMismatch(d_.mismatch, fps_, o_)) {
      VerdictUnexplained(rms0, *longest);
    } else {
      d_.verdict = d_.mismatch.empty() ? fmt::format(
                                             "The model is adequate: the nominal fit leaves residuals the "
                                             "film's noise explains (x {:.1f} cm, z {:.1f} cm, pitch {:.2f} "
                                             "deg RMS).",
                                             100 * rms0[0], 100 * rms0[1], rms0[2])
                                       : std::string(
                                             "The model is adequate within the noise after all: the windows "
                                             "flagged are short and no candidate effect or localised load "
                                             "explains them.") +
                                             VerdictRefittedNotKept(d_);
      d_.verdict += VerdictNotTestable(d_);
      d_.verdict += VerdictSmallestNamed(d_, n_loads_, o_.detect_power);
    }
  }

  void VerdictEffects(const std::array<double, 3>& rms0) {
    const std::array<double, 3> rms1 = PhysicalRms(film_, current_.eval);
    std::string ids;
    for (std::size_t i = 0; i < d_.added.size(); ++i)
      ids += (i ? " and " : "") + d_.added[i].id +
             (d_.added[i].meaning.empty() ? "" : " (" + d_.added[i].meaning + ")") +
             (d_.added[i].prior_evidence.empty() ? "" : ": " + d_.added[i].prior_evidence);
    d_.outcome = Outcome::kEffects;
    bool any_falls = false;  // by 5 % or more, in some channel
    for (int c = 0; c < 3; ++c) any_falls = any_falls || rms1[c] <= 0.95 * rms0[c];
    d_.verdict = fmt::format(
        "The film shows physics the nominal model left out: {}; with it the residuals {} x "
        "{:.1f} cm, z {:.1f} cm, pitch {:.2f} deg RMS ({} {:.1f} cm, {:.1f} cm, {:.2f} deg).",
        ids, any_falls ? "fall to" : "are", 100 * rms1[0], 100 * rms1[1], rms1[2],
        any_falls ? "from" : "without it", 100 * rms0[0], 100 * rms0[1], rms0[2]);
    d_.verdict += VerdictNearTies(d_, o_.near_tie);
    // What the effects named leave, when it is still a mismatch: they
    // describe the film better, not fully.
    const std::vector<MismatchWindow> left = LocateMismatch(film_, current_, events_, o_);
    if (const MismatchWindow* longest = RemainingMismatch(left, fps_, o_))
      d_.verdict += fmt::format(
          " A mismatch remains in {} from {:.2f} to {:.2f} s at {:.1f} times the noise: the film's physics "
          "is near this form, not exactly it.",
          kChannelWords[ChannelIndex(longest->channel)], longest->t_start_s, longest->t_end_s,
          longest->rms_std);
  }

  // Not the noise's short windows: the model does not fit, and the reader
  // hears that, with what was tried, rather than "adequate"
  // (ConcealedEffects.AMismatchNothingExplainsIsReportedAsUnexplained).
  void VerdictUnexplained(const std::array<double, 3>& rms0, const MismatchWindow& longest) {
    const int c = ChannelIndex(longest.channel);
    d_.outcome = Outcome::kUnexplained;
    d_.verdict = fmt::format(
        "The film disagrees with the model beyond its noise, and neither a library effect nor a "
        "localised load explains it: the nominal fit leaves x {:.1f} mm, z {:.1f} mm, pitch {:.2f} deg "
        "RMS, the longest mismatch in {} from {:.2f} to {:.2f} s at {:.1f} times the noise.",
        1000 * rms0[0], 1000 * rms0[1], rms0[2], kChannelWords[c], longest.t_start_s, longest.t_end_s,
        longest.rms_std);
    d_.verdict += VerdictRefittedNotKept(d_);
    if (!d_.fallback.rejected_because.empty())
      d_.verdict += " A localised load was fitted and not kept: " + d_.fallback.rejected_because + ".";
    d_.verdict += VerdictNotTestable(d_);
  }

  Film& film_;
  const FitResult& nominal_;
  const Events& events_;
  const Values* definition_;
  const DiagnosisOptions& o_;
  const int n_loads_, n_used_;
  const double fps_;
  FitResult current_;               // the fit with the effects added so far
  FitOptions refit_options_;        // of the refits: the nominal fit's noise kept, one start
  std::vector<std::string> tried_;  // candidates refitted in an earlier round
  Diagnosis d_;
};

}  // namespace

Diagnosis Diagnose(Film& film, const FitResult& nominal, const FitOptions& options, const Events& events,
                   const Values* definition, const DiagnosisOptions& diagnosis) {
  // One film (a joint fit diagnoses its first film alone: identify.cc).
  CHECK_EQ(nominal.values.n_films(), 1) << "the diagnosis works on a single-film fit";
  CHECK(diagnosis.Check()) << "DiagnosisOptions out of range";
  return Diagnoser(film, nominal, options, events, definition, diagnosis).Run();
}

}  // namespace ejectid::identify
