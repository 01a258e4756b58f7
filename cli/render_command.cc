// ejectid render: a synthetic test-range film of a simulated run, with
// concealed effects (synthetic/truth_effects.h) switched on in the true run.
//
//   DIR/case/   what the range would have: case.yaml (declared flight, wind
//               and time base), film.mkv, timestamps.csv if asked
//   DIR/truth/  what only the test knows: trajectory.csv, targets.csv,
//               film.json (the renderer's), params.json, events.csv

#include <fmt/format.h>
#include <glog/logging.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "case/case_file.h"
#include "cli/commands.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "footage/render.h"
#include "model/run.h"
#include "model/simulator.h"
#include "run_folder/run_folder.h"
#include "synthetic/truth_effects.h"

namespace ejectid::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using synthetic::ApplyTruthEffectSpec;
using synthetic::DeclaredTime;
using synthetic::NominalTruth;
using synthetic::RunTruth;
using synthetic::Truth;
using synthetic::TruthEffect;
using synthetic::TruthEffects;

struct RenderArgs {
  std::string out, seat_file, style = "default";
  std::vector<std::string> effects;
  double speed = 0, altitude = 2.6, bank = 0, wind = 0, duration = 1.5, fps = 500;
  unsigned seed = 1;
  bool clean = false, no_ignition_frame = false, timestamps = false, force = false;
};

constexpr double kDt = 2.5e-4;  // pose samples and integration step

std::string Num(double v) { return fmt::format("{:.6g}", v); }

// Uniformly sampled true poses; linear in position, slerp in attitude.
class PoseTrack {
 public:
  PoseTrack(double t0, std::vector<model::Sample<double>> samples) : t0_(t0), samples_(std::move(samples)) {
    for (const auto& s : samples_) q_.emplace_back(Eigen::Quaterniond(s.R_WS).normalized());
  }
  footage::SeatPose operator()(double t) const {
    const double u = (t - t0_) / kDt;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(samples_.size());
    std::ptrdiff_t i = static_cast<std::ptrdiff_t>(std::floor(u));
    i = std::clamp<std::ptrdiff_t>(i, 0, n - 2);
    const double w = std::clamp(u - static_cast<double>(i), 0.0, 1.0);
    footage::SeatPose p;
    p.t_s = t;
    p.p_WC = (1 - w) * samples_[i].p_WC + w * samples_[i + 1].p_WC;
    p.R_WS = q_[i].slerp(w, q_[i + 1]).toRotationMatrix();
    return p;
  }

 private:
  double t0_;
  std::vector<model::Sample<double>> samples_;
  std::vector<Eigen::Quaterniond> q_;
};

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json TruthJson(const synthetic::Truth& truth, const RenderArgs& a, const footage::RenderOptions& opt,
               const model::SimResult<double>& sim) {
  json j;
  j["format"] = "ejectid-truth/1";
  j["seat"] = truth.seat->name;
  j["seed"] = a.seed;
  json params = json::object(), units = json::object();
  for (int i = 0; i < model::kNumParams; ++i) {
    const auto& info = model::ParamInfos()[i];
    params[std::string(info.name)] = truth.p[i];
    units[std::string(info.name)] = std::string(info.unit);
  }
  j["parameters"] = params;
  j["parameter_units"] = units;
  const model::Flight& f = truth.flight;
  j["flight"] = {{"speed_mps", f.speed_mps},    {"alpha_deg", f.alpha_deg},
                 {"pitch_deg", f.pitch_deg},    {"bank_deg", f.bank_deg},
                 {"altitude_m", f.altitude_m},  {"temperature_K", f.temperature_K},
                 {"pressure_Pa", f.pressure_Pa}};
  j["wind"] = {{"true_headwind_mps", truth.p[model::kWind]},
               {"declared_headwind_mps", truth.declared_wind_mps},
               {"true_vertical_wind_mps", truth.p[model::kEffVerticalWind]}};
  const double true_ignition = opt.pre_roll_s * opt.fps;
  j["time_base"] = {
      {"true_fps", truth.true_fps},
      {"declared_fps", truth.declared_fps},
      {"true_ignition_frame", true_ignition},
      {"declared_ignition_frame",
       a.no_ignition_frame ? json(nullptr) : json(true_ignition + truth.ignition_offset_frames)},
      {"ignition_offset_frames", truth.ignition_offset_frames}};
  json effects = json::array();
  for (const synthetic::Truth::Applied& e : truth.applied)
    effects.push_back({{"id", e.id},
                       {"value", e.value},
                       {"unit", e.unit},
                       {"description", e.description},
                       {"expected_library_id", e.expected_library_id},
                       {"details", e.details}});
  j["effects"] = effects;
  json loads = json::array();
  for (const auto& e : truth.extra)
    loads.push_back({{"point_C_m", Vec(e.point_C)},
                     {e.impulse ? "force_Ns" : "force_N", Vec(e.force)},
                     {e.impulse ? "moment_Nms" : "moment_Nm", Vec(e.moment)},
                     {"t_start_s", e.t_start_s},
                     {"duration_s", e.duration_s},
                     {"shape", e.impulse ? "raised cosine, unit area" : "constant"}});
  j["extra_loads"] = loads;
  json events = json::object();
  for (const auto& e : sim.events) events[e.name] = e.t_s;
  j["events"] = events;
  j["film"] = {{"duration_s", a.duration},
               {"clean", a.clean},
               {"timestamps", a.timestamps},
               {"ignition_frame_written", !a.no_ignition_frame}};
  return j;
}

// case.yaml (and timestamps.csv) as the range would have them under the
// truth's time base: declared fps, declared ignition frame, time codes.
void DeclareTimeBase(const synthetic::Truth& truth, const fs::path& case_dir) {
  if (truth.declared_fps == truth.true_fps && truth.ignition_offset_frames == 0) return;
  cases::Case c = cases::ReadCase(case_dir);
  c.fps = truth.declared_fps;
  if (c.ignition_frame) *c.ignition_frame += truth.ignition_offset_frames;
  cases::WriteCase(c, case_dir);
  const fs::path stamps = case_dir / "timestamps.csv";
  if (fs::exists(stamps)) {
    std::ostringstream out;
    out << "frame,t_s\n";
    for (const cases::FrameTimestamp& s : cases::ReadTimestamps(stamps))
      out << fmt::format("{},{:.7f}\n", s.frame, synthetic::DeclaredTime(truth, s.t_s));
    WriteFileAtomically(stamps, out.str());
  }
}

void CheckRenderArgs(const RenderArgs& a) {
  if (!(a.speed >= 0 && a.speed <= 400)) throw InputError("--speed", "must be in [0, 400] m/s");
  if (!(a.altitude >= 0 && a.altitude <= 15000)) throw InputError("--altitude", "must be in [0, 15000] m");
  if (!(a.bank >= -180 && a.bank <= 180)) throw InputError("--bank", "must be in [-180, 180] deg");
  if (!(a.wind >= -40 && a.wind <= 40)) throw InputError("--wind", "must be in [-40, 40] m/s");
  if (!(a.fps >= 50 && a.fps <= 20000)) throw InputError("--fps", "must be in [50, 20000]");
}

// The true run's physics: the nominal model with the concealed effects of
// --effect, checked against what the film needs of it.
synthetic::Truth TruthOf(const RenderArgs& a, const model::SeatDefinition& seat, const model::Flight& flight,
                         double declared_wind) {
  synthetic::Truth truth = synthetic::NominalTruth(seat, flight, declared_wind, a.fps);
  for (const std::string& spec : a.effects) synthetic::ApplyTruthEffectSpec(spec, &truth);
  if (truth.ignition_offset_frames != 0 && a.no_ignition_frame)
    throw InputError("--effect",
                     "ignition_offset needs an ignition frame in case.yaml; drop --no-ignition-frame");
  const double t_sep = truth.p[model::kSeparationTime];
  if (!(a.duration > 0 && a.duration < t_sep - 0.02))
    throw InputError("--duration", fmt::format("must be in (0, {}) s: the seat's attitude is not "
                                               "modelled after seat-man separation at {} s",
                                               Num(t_sep - 0.02), Num(t_sep)));
  return truth;
}

footage::RenderOptions FilmOptions(const RenderArgs& a, const synthetic::Truth& truth) {
  footage::RenderOptions opt = a.style == "range" ? footage::RangeRenderOptions() : footage::RenderOptions();
  if (a.clean) opt = footage::CleanRenderOptions(opt);
  opt.seed = a.seed;
  opt.fps = truth.true_fps;
  opt.duration_s = a.duration;
  opt.write_timestamps = a.timestamps;
  opt.write_ignition_frame = !a.no_ignition_frame;
  return opt;
}

// The true run over the film: at rest in the aircraft before ignition
// (from the film's pre-roll), then the model to just past its end.
struct TrueRun {
  model::DenseRun run;
  PoseTrack track;
};

TrueRun SimulateTrueRun(const model::SeatDefinition& seat, const synthetic::Truth& truth,
                        const footage::RenderOptions& opt) {
  const double t_end = opt.duration_s + 0.01;
  const int n_pre = static_cast<int>(std::ceil((opt.pre_roll_s + 0.01) / kDt));
  std::vector<double> pre_times;
  for (int i = n_pre; i >= 1; --i) pre_times.push_back(-i * kDt);
  model::SimOptions pre_opt;
  pre_opt.step_s = kDt;
  pre_opt.t_end_s = kDt;
  const model::SimResult<double> pre =
      model::Simulate<double>(seat, truth.p, truth.flight, truth.extra, pre_times, pre_opt);
  model::DenseRun run = synthetic::RunTruth(truth, t_end, kDt, kDt);
  if (run.sim.status != model::SimStatus::kOk) throw CommandFailed("simulation failed: " + run.sim.message);
  if (pre.samples.size() != pre_times.size() ||
      run.sim.samples.size() < static_cast<std::size_t>(std::floor(t_end / kDt)))
    throw CommandFailed("the true run ended before the film did");
  std::vector<model::Sample<double>> samples = pre.samples;
  samples.insert(samples.end(), run.sim.samples.begin(), run.sim.samples.end());
  PoseTrack track(-n_pre * kDt, std::move(samples));
  return {std::move(run), std::move(track)};
}

// The charges' flashes, flames and smoke at the true run's event times.
std::vector<footage::FilmEvent> FilmEventsOf(const model::SimResult<double>& sim,
                                             const synthetic::Truth& truth) {
  auto event_time = [&](const char* name, double fallback) {
    for (const auto& e : sim.events)
      if (e.name == name) return e.t_s;
    return fallback;
  };
  std::vector<footage::FilmEvent> events = footage::DefaultEvents();
  for (footage::FilmEvent& e : events) {
    if (e.name == "catapult") e.t_s = 0;
    if (e.name == "rocket") e.t_s = event_time(model::kEventStage1Out, truth.p[model::kTIDuration]);
    if (e.name == "headrest") e.t_s = event_time(model::kEventHeadrest, truth.p[model::kHeadrestTime]);
  }
  return events;
}

// Keeps the whole run in view: aims the camera at the middle of what it
// must see (the true path of the seat, the ground and the survey) and
// widens the lens when the default one would lose the seat at the top (the
// range style's long lens stays: its camera moves back instead).
void FrameTheRun(const PoseTrack& track, const model::Flight& flight, const cases::Case& c,
                 footage::RenderOptions* opt) {
  double x0 = -9.5, x1 = 10.0, z0 = -flight.altitude_m, z1 = 29.0;
  if (opt->style == footage::FilmStyle::kRange) {
    x0 = x1 = 0;
    z1 = 0;
    for (const cases::SurveyTarget& s : c.survey) {
      x0 = std::min(x0, s.x_m - 0.6);
      x1 = std::max(x1, s.x_m + 0.6);
      z1 = std::max(z1, s.z_m + 0.6);
    }
  }
  for (double t = 0; t <= opt->duration_s + 1e-9; t += 0.005) {
    const Eigen::Vector3d p = track(t).p_WC;
    x0 = std::min(x0, p.x() - 1.3);
    x1 = std::max(x1, p.x() + 1.3);
    z0 = std::min(z0, p.z() - 1.3);
    z1 = std::max(z1, p.z() + 1.3);
  }
  footage::CameraPlacement& cam = opt->camera;
  const double dist = std::abs(cam.p_WK.y());
  const double fit =
      std::min(opt->height_px * dist / (1.15 * (z1 - z0)), opt->width_px * dist / (1.15 * (x1 - x0)));
  if (opt->style == footage::FilmStyle::kRange) {
    cam.p_WK.y() *= std::max(1.0, cam.focal_px / fit);
  } else {
    cam.focal_px = std::max(200.0, std::min(cam.focal_px, fit));
  }
  cam.p_W_look = Eigen::Vector3d(0.5 * (x0 + x1), 0, 0.5 * (z0 + z1));
}

// The case as the range declares it: the flight and wind it knows of, the
// seat file if one was given (copied into the case).
cases::Case DeclaredCase(const RenderArgs& a, const model::Flight& flight, double declared_wind,
                         const footage::RenderOptions& opt, const fs::path& case_dir) {
  cases::FlightCondition declared;
  declared.speed_mps = flight.speed_mps;
  declared.alpha_deg = flight.alpha_deg;
  declared.pitch_deg = flight.pitch_deg;
  declared.bank_deg = flight.bank_deg;
  declared.altitude_m = flight.altitude_m;
  declared.wind_mps = declared_wind;
  cases::Case c = footage::DefaultCase(declared, opt);
  if (!a.seat_file.empty()) {
    fs::create_directories(case_dir);
    fs::copy_file(a.seat_file, case_dir / "seat.yaml", fs::copy_options::overwrite_existing);
    c.seat = "seat.yaml";
  }
  return c;
}

void RunRender(const RenderArgs& a, const CLI::App& sub) {
  const auto t_start = std::chrono::steady_clock::now();
  CheckRenderArgs(a);
  const model::SeatDefinition seat =
      a.seat_file.empty() ? model::BuiltinSeatDefinition("k36dm") : model::ReadSeatDefinition(a.seat_file);
  const model::Flight flight = model::LevelFlight(seat.aircraft, a.speed, a.altitude, a.bank);
  if (model::LevelFlightIsStalled(seat.aircraft, a.speed, a.altitude))
    std::cerr << fmt::format("ejectid: note: {} m/s is below level-flight speed; alpha held at {} deg\n",
                             a.speed, seat.aircraft.alpha_max_deg);
  const double declared_wind = sub.count("--wind") > 0 ? a.wind : 0.0;
  const synthetic::Truth truth = TruthOf(a, seat, flight, declared_wind);
  footage::RenderOptions opt = FilmOptions(a, truth);

  const fs::path out(a.out), case_dir = out / "case", truth_dir = out / "truth";
  PrepareOutputDir(out, a.force);
  fs::remove_all(case_dir);
  fs::remove_all(truth_dir);

  const TrueRun true_run = SimulateTrueRun(seat, truth, opt);
  const cases::Case c = DeclaredCase(a, flight, declared_wind, opt, case_dir);
  FrameTheRun(true_run.track, flight, c, &opt);
  const auto t_sim = std::chrono::steady_clock::now();
  ProgressLine("render", "filming the run into " + case_dir.string());
  footage::RenderFilm(
      c, [&true_run](double t) { return true_run.track(t); }, FilmEventsOf(true_run.run.sim, truth), opt,
      case_dir, truth_dir);
  ProgressLine("render", "film written");
  DeclareTimeBase(truth, case_dir);

  WriteFileAtomically(truth_dir / "params.json", TruthJson(truth, a, opt, true_run.run.sim).dump(2) + "\n");
  run_folder::WriteEventsCsv(true_run.run.sim, truth_dir / "events.csv");
  const auto t_done = std::chrono::steady_clock::now();
  std::string applied;
  for (const auto& e : truth.applied)
    applied += fmt::format(" {}={}{}", e.id, Num(e.value), e.unit == "-" ? "" : " " + e.unit);
  std::cout << fmt::format(
      "wrote {} and {} ({:.2f} s of film at {} fps); concealed:{} ({:.1f} s, "
      "of which simulation {:.2f} s)\n",
      case_dir.string(), truth_dir.string(), a.duration, Num(truth.true_fps),
      applied.empty() ? " nothing" : applied, std::chrono::duration<double>(t_done - t_start).count(),
      std::chrono::duration<double>(t_sim - t_start).count());
}

}  // namespace

void RegisterRender(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* sub =
      app.add_subcommand("render",
                         "Render synthetic film of a simulated run into a case folder, optionally with a "
                         "concealed effect in the true run (DIR/case for the pipeline, DIR/truth for tests)");
  sub->add_option("--out", args->out, "output folder (gets case/ and truth/)")->required();
  sub->add_option("--speed", args->speed, "aircraft speed, m/s (level flight trim)")->capture_default_str();
  sub->add_option("--altitude", args->altitude, "height of C0 above ground, m (2.6: on the runway)")
      ->capture_default_str();
  sub->add_option("--bank", args->bank, "bank angle, deg (right wing down +)")->capture_default_str();
  sub->add_option("--wind", args->wind, "headwind, m/s: true and declared in case.yaml (0 if not given)");
  sub->add_option("--seat", args->seat_file,
                  "seat definition YAML (default: built-in k36dm); copied into the case");
  std::string effect_help = "concealed effect ID=VALUE (or ID for its default), repeatable; known: ";
  for (const synthetic::TruthEffect& e : synthetic::TruthEffects())
    effect_help +=
        fmt::format("\n  {} ({} {}; library: {})", e.id, e.default_value, e.unit, e.expected_library_id);
  sub->add_option("--effect", args->effects, effect_help);
  sub->add_option("--seed", args->seed, "random seed of the film's noise and faults")->capture_default_str();
  sub->add_option("--duration", args->duration, "film after ignition, s")->capture_default_str();
  sub->add_option("--fps", args->fps, "nominal frame rate, declared in case.yaml")->capture_default_str();
  sub->add_option(
         "--style", args->style,
         "how the range and its film look: default (grey lossless FFVHUFF, four 0.1 m targets on a dark "
         "seat, "
         "survey on two poles) or range (colour MJPG, the spec's two 0.17 m targets on a light seat, "
         "survey plates placed irregularly, a 2000 px lens with k1/k2 from 62 m or more)")
      ->check(CLI::IsMember({"default", "range"}))
      ->capture_default_str();
  sub->add_flag("--clean", args->clean, "no blur, noise, compression, shake or frame faults");
  sub->add_flag("--no-ignition-frame", args->no_ignition_frame,
                "leave the ignition frame out of case.yaml (the digitiser finds the flash)");
  sub->add_flag("--timestamps", args->timestamps, "write the camera's time codes (timestamps.csv)");
  sub->add_flag("--force", args->force, "overwrite a previous render in --out");
  sub->callback([args, sub] { RunRender(*args, *sub); });
}

}  // namespace ejectid::cli
