#include "reports/testing/synthetic_run.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <stdexcept>

#include "common/units.h"
#include "run_folder/run_folder.h"

namespace ejectid::reports::testing {
namespace fs = std::filesystem;

namespace {

constexpr double kG = 9.80665;
constexpr double kRailExit_s = 0.17;
constexpr double kRocketBurnout_s = 0.42;
constexpr double kEnd_s = 1.6;
constexpr double kDt_s = 0.001;
constexpr double kHeadrestOnset_s = 0.92;

struct Point {
  double t, x, z, theta, nx, nz, fin, dri;
  const char* phase;
};

// Point C's motion. `with_effect`: the truth, which has an extra pitch-down
// after kHeadrestOnset_s that the nominal model lacks.
std::vector<Point> Simulate(bool with_effect) {
  const double rail_lean = 17.0 * kPi / 180.0;  // rails lean aft
  double x = 0, z = 0, vx = 0, vz = 0;
  double dri_d = 0, dri_v = 0;  // DRI spring: d'' + 2 zeta w d' + w^2 d = a_z
  const double w = 52.9, zeta = 0.224;
  std::vector<Point> out;
  for (int i = 0; i * kDt_s <= kEnd_s + 1e-9; ++i) {
    const double t = i * kDt_s;
    const double ramp = std::min(1.0, std::max(0.0, (t - 0.15) / 1.0));
    double theta_deg = 16.0 - 48.0 * ramp * ramp * (3 - 2 * ramp);
    if (with_effect && t > kHeadrestOnset_s)
      theta_deg -= 9.0 * (1 - std::exp(-(t - kHeadrestOnset_s) / 0.15));
    const double th = theta_deg * kPi / 180.0;
    double ax = 0, az = -kG;
    const char* phase = "ballistic";
    if (t < kRailExit_s) {
      phase = "catapult";
      ax = -14.0 * kG * std::sin(rail_lean);
      az = 14.0 * kG * std::cos(rail_lean) - kG;
    } else if (t < kRocketBurnout_s) {
      phase = "rocket";
      const double thrust = 11.0 * kG;  // along the seat's z_es axis
      ax = -thrust * std::sin(th);
      az = thrust * std::cos(th) - kG;
    }
    const double speed = std::hypot(vx, vz);
    ax -= 0.012 * speed * vx;
    az -= 0.012 * speed * vz;
    // Specific force in seat axes, in g.
    const double fx = ax, fz = az + kG;
    const double nx = (fx * std::cos(th) + fz * std::sin(th)) / kG;
    const double nz = (-fx * std::sin(th) + fz * std::cos(th)) / kG;
    dri_v += kDt_s * (nz * kG - 2 * zeta * w * dri_v - w * w * dri_d);
    dri_d += kDt_s * dri_v;
    const double fin = std::hypot(x - (-7.5), z - 1.8);
    out.push_back({t, x, z, theta_deg, nx, nz, fin, w * w * dri_d / kG, phase});
    vx += ax * kDt_s;
    vz += az * kDt_s;
    x += vx * kDt_s;
    z += vz * kDt_s;
  }
  return out;
}

// The nominal model, fitted: close to the truth, but its pitch has no late
// pitch-down, and it trades a little z for it.
std::vector<Point> NominalFit(const std::vector<Point>& truth) {
  std::vector<Point> nominal = Simulate(false);
  for (size_t i = 0; i < nominal.size(); ++i) {
    nominal[i].z += 0.03 * std::max(0.0, truth[i].t - kHeadrestOnset_s);
    nominal[i].theta -= 1.5 * std::max(0.0, truth[i].t - 0.5);
  }
  return nominal;
}

void WriteText(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

std::string TrajectoryCsv(const std::vector<Point>& points) {
  std::string s =
      "t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,vz_mps,nx_g,nz_g,"
      "fin_distance_m,dri\n";
  for (size_t i = 0; i < points.size(); ++i) {
    const Point& p = points[i];
    const Point& q = points[std::min(i + 1, points.size() - 1)];
    s += fmt::format("{:.3f},{},{:.5f},0,{:.5f},{:.4f},0,0,{:.4f},{:.4f},{:.4f},{:.4f},{:.4f},{:.4f}\n", p.t,
                     p.phase, p.x, p.z, p.theta, (q.x - p.x) / kDt_s, (q.z - p.z) / kDt_s, p.nx, p.nz, p.fin,
                     p.dri);
  }
  return s;
}

run_folder::ParameterEstimate Param(const std::string& name, double value, double sigma,
                                    const std::string& unit, double nominal, bool determined = true) {
  run_folder::ParameterEstimate p;
  p.name = name;
  p.value = value;
  p.sigma = sigma;
  p.sigma_raw = sigma / 1.6;
  p.unit = unit;
  p.ci95_lo = value - 1.96 * sigma;
  p.ci95_hi = value + 1.96 * sigma;
  p.nominal = nominal;
  p.determined = determined;
  return p;
}

run_folder::Candidate Candidate(const std::string& id, const std::string& physics, double score,
                                double p_value, bool distinguishable, const std::string& decision,
                                const std::string& reason) {
  run_folder::Candidate c;
  c.id = id;
  c.physics = physics;
  c.score = score;
  c.p_value = p_value;
  c.distinguishable = distinguishable;
  c.decision = decision;
  c.reason = reason;
  return c;
}

// The fit and the diagnosis of the synthetic run: a late pitch-down the
// nominal model misses, found as the headrest's impulse.
void FillFitAndDiagnosis(run_folder::RunReport& r, int n_obs) {
  r.seat = "K-36DM";
  r.flight = run_folder::FlightSummary{0.0, 0.0, 0.0, 0.0, 2.6, std::nullopt};
  r.converged = true;
  r.n_obs = n_obs;
  r.rms = {{"x_m", 0.021}, {"z_m", 0.034}, {"theta_deg", 1.9}};
  r.parameters = {Param("T_I_N", 27480.0, 310.0, "N", 27150.0), Param("T_II_N", 19850.0, 420.0, "N", 20400.0),
                  Param("CdS_m2", 0.412, 0.021, "m2", 0.45),
                  Param("Iy_kgm2", 21.0, 9.5, "kg m2", 18.5, false),
                  Param("Cm_q", -4.1, 2.2, "1/rad", -3.0, false)};
  r.fixed = {{"m_seat_kg", 103.0, "kg", std::nullopt}, {"x_cg_es_m", 0.21, "m", std::nullopt}};
  r.correlation = run_folder::Correlation{{"T_I_N", "T_II_N", "CdS_m2", "Iy_kgm2", "Cm_q"},
                                          {{1.0, -0.31, 0.12, 0.05, -0.02},
                                           {-0.31, 1.0, 0.58, 0.11, 0.07},
                                           {0.12, 0.58, 1.0, -0.21, 0.15},
                                           {0.05, 0.11, -0.21, 1.0, 0.97},
                                           {-0.02, 0.07, 0.15, 0.97, 1.0}}};
  r.undetermined = {{{"Iy_kgm2", "Cm_q"},
                     "a larger pitch inertia with proportionally stronger pitch damping gives the "
                     "same pitch history: the film fixes only their ratio"}};
  r.multistart_starts = 8;
  r.multistart_agreed = 7;
  r.noise_scale = {{"x_m", 1.3}, {"z_m", 1.1}, {"theta_deg", 0.9}};
  // The rest of the thrust profile, held: T_I over t_I, then T_II's knots over t_II.
  r.fixed.push_back({"t_I_s", 0.17, "s", std::nullopt});
  r.fixed.push_back({"t_II_s", 0.25, "s", std::nullopt});
  const double knots_N[6] = {30000, 33000, 24000, 6000, 2000, 500};
  for (int k = 0; k < 6; ++k) r.fixed.push_back({fmt::format("T_II_{}_N", k), knots_N[k], "N", std::nullopt});
  r.systematic_error = run_folder::SystematicError{0.0005, 0.0005, 0.02, 0.1};
  r.priors = std::vector<run_folder::PriorCheck>{{"T_I_N", 26000.0, 500.0, "N", 27480.0, 310.0, 3.4}};
  for (auto& p : r.parameters) p.at_bound = run_folder::Bound::kNone;
  r.parameters.back().at_bound = run_folder::Bound::kUpper;  // Cm_q stopped at its bound
  r.trace = run_folder::Trace{"ejectid 0.1",
                              "0123456789ab",
                              "ejectid identify case --out run",
                              "2026-01-01T00:00:00Z",
                              {{"case.yaml (synthetic-ground-01)", "case/case.yaml",
                                "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"}}};
  for (int k = 0; k < 2; ++k) {  // a joint fit with a second film
    run_folder::FilmSummary f;
    f.index = k;
    f.case_id = k == 0 ? "synthetic-ground-01" : "synthetic-ground-02";
    f.flight = *r.flight;
    f.n_obs = n_obs;
    f.rms = r.rms;
    f.rms_final = {{"x_m", 0.014}, {"z_m", 0.016}, {"theta_deg", 0.36}};
    f.nuisances = {k == 0 ? "film_x_offset_m" : "film_x_offset_m[1]"};
    f.mismatch = std::vector<run_folder::MismatchWindow>{};
    if (k > 0) f.files = "films/1";
    r.films.push_back(f);
  }
  r.diagnosis_scope = "the first film of the 2 fitted together";
  r.fit_message = "function tolerance reached";
  r.has_diagnosis = true;
  r.mismatch = {{"theta_deg", 0.92, 1.40, "ballistic", "the seat pitches down faster than the model"},
                {"z_m", 1.05, 1.6, "ballistic", "slow drift above the film"}};
  run_folder::EffectAdded headrest;
  headrest.id = "headrest_impulse";
  headrest.explanation =
      "the headrest's pyrotechnic release gave the seat a nose-down kick the nominal model "
      "leaves out";
  headrest.parameters = {Param("headrest_impulse_Nms", 14.2, 1.1, "N m s", 0.0)};
  headrest.rms_after = {{"x_m", 0.014}, {"z_m", 0.016}, {"theta_deg", 0.36}};
  headrest.delta_bic = -850.0;
  r.effects_added = {headrest};
  r.candidates = {Candidate("headrest_impulse", "pitch impulse at headrest release", -850.0, 1e-12, true,
                            "added", "explains the pitch window; ΔBIC −850"),
                  Candidate("drogue_early", "drogue chute opens before schedule", -12.0, 0.21, true,
                            "not significant", "improvement within noise"),
                  Candidate("cg_shift", "centre of mass further forward", -610.0, 1e-6, false,
                            "indistinguishable", "same pitch signature as headrest_impulse over this film"),
                  Candidate("rocket_misalignment", "rocket thrust line tilted", 35.0, 0.9, true, "rejected",
                            "makes x worse during the burn")};
  run_folder::Fallback fallback;
  fallback.description = "a constant extra lift after drogue deploy";
  fallback.axis = "z";
  fallback.t_start_s = 1.05;
  fallback.t_end_s = 1.6;
  fallback.size = 3.5;
  fallback.unit = "N";
  r.fallback = fallback;
  r.verdict =
      "The nominal K-36DM model misses a nose-down kick at headrest release (0.92 s); with it "
      "added the film is matched within its noise.";
}

uint32_t Crc32(const std::string& bytes) {
  uint32_t crc = 0xffffffffu;
  for (unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = crc & 1 ? (crc >> 1) ^ 0xedb88320u : crc >> 1;
  }
  return crc ^ 0xffffffffu;
}

void PutBe32(std::string& s, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) s += static_cast<char>(v >> shift & 0xff);
}

void PutChunk(std::string& png, const char* type, const std::string& data) {
  PutBe32(png, static_cast<uint32_t>(data.size()));
  const std::string body = std::string(type) + data;
  png += body;
  PutBe32(png, Crc32(body));
}

// A film frame as a test range would see it, cropped around the seat: the
// seat's back and base at its pitch, two quadrant targets, and the tracker's
// red crosses on them.
std::string Frame(const Point& p) {
  const int w = 360, h = 270;
  const double scale = 110.0;  // px per m
  std::vector<uint8_t> rgb(w * h * 3);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      uint8_t* px = &rgb[(v * w + u) * 3];
      px[0] = static_cast<uint8_t>(150 + 60 * v / h);
      px[1] = static_cast<uint8_t>(180 + 50 * v / h);
      px[2] = 235;
    }
  const double th = p.theta * kPi / 180.0;
  // Seat axes in the image: the camera looks from +y, so world +x runs left.
  auto to_px = [&](double xes, double zes, double& u, double& v) {
    const double dx = xes * std::cos(th) - zes * std::sin(th);
    const double dz = xes * std::sin(th) + zes * std::cos(th);
    u = w / 2.0 - scale * (dx - 0.2);
    v = h / 2.0 + 40 - scale * dz;
  };
  auto disc = [&](double cu, double cv, double r, bool quadrants) {
    for (int v = std::max(0, int(cv - r)); v < std::min(h, int(cv + r) + 1); ++v)
      for (int u = std::max(0, int(cu - r)); u < std::min(w, int(cu + r) + 1); ++u) {
        if (std::hypot(u - cu, v - cv) > r) continue;
        const bool dark = !quadrants || ((u < cu) != (v < cv));
        uint8_t* px = &rgb[(v * w + u) * 3];
        px[0] = px[1] = px[2] = dark ? 25 : 245;
      }
  };
  for (double s = 0; s <= 1.0; s += 0.004) {  // the back, then the base
    double u, v;
    to_px(0.0, s, u, v);
    disc(u, v, 4, false);
    if (s <= 0.5) {
      to_px(s, 0.0, u, v);
      disc(u, v, 4, false);
    }
  }
  for (auto [xes, zes] : {std::array<double, 2>{0.10, 0.95}, {0.35, 0.05}}) {
    double u, v;
    to_px(xes, zes, u, v);
    disc(u, v, 9, true);
    for (int d = -13; d <= 13; ++d)
      for (auto [du, dv] : {std::array<int, 2>{d, 0}, {0, d}}) {
        const int uu = int(u) + du, vv = int(v) + dv;
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        uint8_t* px = &rgb[(vv * w + uu) * 3];
        px[0] = 230, px[1] = 20, px[2] = 20;
      }
  }
  return EncodePng(w, h, rgb);
}

}  // namespace

std::string EncodePng(int width, int height, const std::vector<std::uint8_t>& rgb) {
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  PutBe32(ihdr, width);
  PutBe32(ihdr, height);
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);
  PutChunk(png, "IHDR", ihdr);
  std::string raw;
  for (int v = 0; v < height; ++v) {
    raw += '\0';  // filter: none
    raw.append(reinterpret_cast<const char*>(&rgb[v * width * 3]), width * 3);
  }
  // zlib stream of stored (uncompressed) deflate blocks.
  std::string z = "\x78\x01";
  for (size_t i = 0; i < raw.size() || i == 0; i += 65535) {
    const size_t n = std::min<size_t>(65535, raw.size() - i);
    z += static_cast<char>(i + n >= raw.size() ? 1 : 0);
    z += static_cast<char>(n & 0xff);
    z += static_cast<char>(n >> 8);
    z += static_cast<char>(~n & 0xff);
    z += static_cast<char>(~n >> 8 & 0xff);
    z.append(raw, i, n);
  }
  uint32_t a = 1, b = 0;
  for (unsigned char c : raw) a = (a + c) % 65521, b = (b + a) % 65521;
  PutBe32(z, b << 16 | a);
  PutChunk(png, "IDAT", z);
  PutChunk(png, "IEND", "");
  return png;
}

namespace {

// A digitised sample of the synthetic film: truth[i] plus noise.
struct FilmSample {
  size_t i;
  double x, z, theta, sx, sz, stheta;
  bool suspect;
};

// The film: 200 frames/s, noise growing with distance from the camera's aim
// point; a few frames blurred by the rocket's flame are suspect.
std::vector<FilmSample> FilmOf(const std::vector<Point>& truth, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit_normal;
  std::vector<FilmSample> film;
  for (size_t i = 0; i < truth.size(); i += 5) {
    const Point& p = truth[i];
    FilmSample s{i,
                 0,
                 0,
                 0,
                 0.012 + 0.0015 * std::abs(p.z),
                 0.012 + 0.0015 * std::abs(p.z),
                 0.35,
                 p.t > 0.2 && p.t < 0.23};
    s.x = p.x + s.sx * unit_normal(rng);
    s.z = p.z + s.sz * unit_normal(rng);
    s.theta = p.theta + s.stheta * unit_normal(rng);
    film.push_back(s);
  }
  return film;
}

void WriteDigitised(const std::vector<Point>& truth, const std::vector<FilmSample>& film,
                    const fs::path& file) {
  std::string digitised =
      "# ejectid-digitised/1\n# case: synthetic-ground-01\n"
      "t_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,status\n";
  for (const auto& s : film)
    digitised += fmt::format("{:.3f},{:.4f},{:.4f},{:.3f},{:.4f},{:.4f},{:.3f},{}\n", truth[s.i].t, s.x, s.z,
                             s.theta, s.sx, s.sz, s.stheta, s.suspect ? "suspect" : "ok");
  WriteText(file, digitised);
}

// Residuals of the nominal fit, the headrest step's and the final (the truth).
void WriteResiduals(const std::vector<Point>& truth, const std::vector<Point>& nominal,
                    const std::vector<FilmSample>& film, const fs::path& file) {
  std::vector<run_folder::ResidualRow> residuals;
  const std::vector<std::pair<std::string, const std::vector<Point>*>> fits = {
      {"nominal", &nominal}, {"after_headrest_impulse", &truth}, {"final", &truth}};
  for (const auto& [fit, model] : fits)
    for (const auto& s : film) {
      const Point& m = (*model)[s.i];
      const std::array<std::tuple<const char*, double, double, double>, 3> channels = {
          {{"x_m", s.x, m.x, s.sx}, {"z_m", s.z, m.z, s.sz}, {"theta_deg", s.theta, m.theta, s.stheta}}};
      for (const auto& [channel, measured, simulated, sigma] : channels)
        residuals.push_back({fit, m.t, channel, measured, simulated, simulated - measured,
                             (simulated - measured) / sigma, m.phase});
    }
  run_folder::WriteResidualsCsv(residuals, file);
}

// The run's events, in report.json and events.csv.
void WriteEvents(run_folder::RunReport& report, const fs::path& file) {
  const std::vector<run_folder::Event> events = {{"catapult_ignition", 0.0},
                                                 {"rail_exit", kRailExit_s},
                                                 {"rocket_ignition", 0.175},
                                                 {"stabiliser_deploy", 0.35},
                                                 {"rocket_burnout", kRocketBurnout_s},
                                                 {"headrest_release", kHeadrestOnset_s},
                                                 {"drogue_deploy", 1.05}};
  std::string events_csv = "event,t_s\n";
  for (const run_folder::Event& e : events) {
    report.events.push_back(e);
    events_csv += fmt::format("{},{:.4f}\n", e.event, e.t_s);
  }
  WriteText(file, events_csv);
}

run_folder::Loads LoadsOf(const std::vector<Point>& truth) {
  double peak_nz = 0, peak_nx = 0, peak_dri = 0, fin_min = 1e9, fin_t = 0;
  for (const auto& p : truth) {
    peak_nz = std::max(peak_nz, p.nz);
    peak_nx = std::max(peak_nx, std::abs(p.nx));
    peak_dri = std::max(peak_dri, p.dri);
    if (p.fin < fin_min) fin_min = p.fin, fin_t = p.t;
  }
  return run_folder::Loads{peak_nz, peak_nx, peak_dri, fin_min, fin_t};
}

// The files identify leaves beside a film it digitised: the QA summary and
// the film's frames.
void WriteFilmFiles(const std::vector<Point>& truth, const fs::path& dir) {
  WriteText(dir / "digitise_qa.txt",
            "calibration: 4 survey targets, residual RMS 0.412 px (max 0.731), 3.1 mm (max 5.6)\n"
            "focal length: 1650.0 px (estimated from the survey)\n"
            "ignition frame: 10.02 (found from the flash)\n"
            "frames: 321 read of 322 announced, 0 unreadable; 318 measured, 6 of them suspect\n"
            "target noise (pooled): 0.180 px\n"
            "duplicate frames: 1 140\n"
            "dropped frames after: 1 23\n"
            "not measured:\n"
            "  seat hidden by smoke: 3 frames\n"
            "note: the flash puts ignition 0.4 frames after the declared one\n");
  fs::create_directories(dir / "frames");
  for (double t : {0.1, 0.5, 1.0}) {
    const Point& p = truth[static_cast<size_t>(std::lround(t / kDt_s))];
    WriteText(dir / "frames" / fmt::format("frame_{:04d}.png", std::lround(t * 200)), Frame(p));
  }
}

}  // namespace

void WriteSyntheticRun(const fs::path& dir, const SyntheticRunOptions& options) {
  fs::create_directories(dir);
  const std::vector<Point> truth = Simulate(true);
  const std::vector<Point> nominal = NominalFit(truth);
  const std::vector<FilmSample> film = FilmOf(truth, options.seed);
  WriteDigitised(truth, film, dir / "digitised.csv");
  WriteResiduals(truth, nominal, film, dir / "residuals.csv");

  run_folder::RunReport report;
  report.case_id = "synthetic-ground-01";
  if (!options.with_optional_parts) {
    run_folder::ParameterEstimate p;
    p.name = "T_I_N";
    p.value = 27480.0;
    p.sigma = 310.0;
    p.unit = "N";
    report.parameters = {p};
    run_folder::WriteRunReport(report, dir / "report.json");
    return;
  }
  FillFitAndDiagnosis(report, static_cast<int>(film.size() * 3));
  WriteEvents(report, dir / "events.csv");
  report.loads = LoadsOf(truth);
  run_folder::WriteRunReport(report, dir / "report.json");
  WriteFilmFiles(truth, dir);
  WriteText(dir / "trajectory_nominal.csv", TrajectoryCsv(nominal));
  WriteText(dir / "trajectory_final.csv", TrajectoryCsv(truth));
}

std::vector<EnvelopeCondition> WriteSyntheticEnvelope(const fs::path& dir) {
  fs::create_directories(dir);
  std::vector<EnvelopeCondition> conditions;
  std::map<int, std::vector<std::array<double, 3>>> bands;  // step -> (x, z, theta) per run
  for (double speed : {0.0, 100.0, 200.0})
    for (double bank : {0.0, 90.0, 180.0}) {
      // The seat leaves along its spine, which the bank turns in the y-z
      // plane; air drag slows it relative to the still air.
      const double b = bank * kPi / 180.0;
      double x = 0, y = 0, z = 0, vx = speed, vy = 18.0 * std::sin(b), vz = 18.0 * std::cos(b);
      double theta = 16.0;
      std::string csv =
          "t_s,phase,x_m,y_m,z_m,theta_deg,phi_deg,psi_deg,vx_mps,vz_mps,nx_g,nz_g,"
          "fin_distance_m,dri\n";
      for (int i = 0; i <= 2000; ++i) {
        const double t = i * kDt_s;
        const double v = std::sqrt(vx * vx + vy * vy + vz * vz);
        const double k = 0.004;
        const double ax = -k * v * vx, ay = -k * v * vy, az = -k * v * vz - kG;
        const double nz = std::sqrt(ax * ax + ay * ay + (az + kG) * (az + kG)) / kG;
        // The fin sits 7.5 m aft and 1.8 m up in the aircraft, which flies on at `speed`.
        const double fin = std::hypot(x - speed * t + 7.5, y, z - 1.8);
        csv += fmt::format(
            "{:.3f},{},{:.4f},{:.4f},{:.4f},{:.3f},{:.1f},0,{:.3f},{:.3f},0,{:.3f},"
            "{:.3f},{:.3f}\n",
            t, t < 0.2 ? "rocket" : "ballistic", x, y, z, theta, bank, vx, vz, nz, fin, nz * 0.9);
        if (i % 20 == 0) bands[i].push_back({x - speed * t, z, theta});
        theta -= (20.0 + 0.1 * speed) * kDt_s;
        vx += ax * kDt_s, vy += ay * kDt_s, vz += az * kDt_s;
        x += vx * kDt_s, y += vy * kDt_s, z += vz * kDt_s;
      }
      EnvelopeCondition c;
      c.label = fmt::format("{:.0f} m/s, bank {:.0f}°", speed, bank);
      c.speed_mps = speed;
      c.bank_deg = bank;
      c.altitude_m = 30.0;
      c.trajectory_csv = dir / fmt::format("trajectory_v{:.0f}_b{:.0f}.csv", speed, bank);
      WriteText(c.trajectory_csv, csv);
      conditions.push_back(c);
    }
  std::string csv = "t_s,quantity,p05,p50,p95\n";
  const char* const names[] = {"x_rel_aircraft_m", "z_m", "theta_deg"};
  for (int q = 0; q < 3; ++q)
    for (auto& [step, values] : bands) {
      std::vector<double> v;
      for (const auto& s : values) v.push_back(s[q]);
      std::sort(v.begin(), v.end());
      auto pct = [&](double p) { return v[static_cast<size_t>(std::lround(p * (v.size() - 1)))]; };
      csv += fmt::format("{:.3f},{},{:.4f},{:.4f},{:.4f}\n", step * kDt_s, names[q], pct(0.05), pct(0.5),
                         pct(0.95));
    }
  WriteText(dir / "bands.csv", csv);
  return conditions;
}

}  // namespace ejectid::reports::testing
