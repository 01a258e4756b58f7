#include "reports/calibration_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/progress.h"
#include "common/units.h"
#include "model/dynamics.h"
#include "model/params.h"
#include "reports/gnuplot.h"
#include "reports/html.h"
#include "reports/report_style.h"

namespace ejectid::reports {
namespace fs = std::filesystem;

namespace {

// Seat outline for the chronophotograph, from point C: the back along z_es
// and the base along x_es (lengths roughly those of the K-36DM).
constexpr double kSeatBackLength_m = 1.0;
constexpr double kSeatBaseLength_m = 0.5;
constexpr double kOutlineInterval_s = 0.1;
// The short-duration +Gz tolerance band that reviewers check against.
constexpr double kShortDurationLimitLow_g = 15.0;
constexpr double kShortDurationLimitHigh_g = 20.0;
// SVG stays small and quick to draw with no more model points than this.
constexpr size_t kMaxCurvePoints = 1500;
constexpr size_t kMaxFrames = 6;

const char* const kChannels[] = {"x_m", "z_m", "theta_deg"};

std::string ChannelLabel(const std::string& channel) {
  if (channel == "x_m") return "x (m)";
  if (channel == "z_m") return "z (m)";
  if (channel == "theta_deg") return "pitch θ (deg)";
  return channel;
}

std::string Na(const std::string& what) {
  return fmt::format("<p class=\"na\">{}: not available.</p>\n", HtmlEscape(what));
}

std::string Num(double v, int significant = 4) {
  if (!std::isfinite(v)) return "–";
  if (v == 0) return "0";
  return fmt::format("{:.{}g}", v, significant);
}
std::string Num(const std::optional<double>& v, int significant = 4) {
  return v ? Num(*v, significant) : std::string("–");
}

double ChannelValue(const run_folder::TrajectoryRow& r, const std::string& channel) {
  if (channel == "x_m") return r.x_m;
  if (channel == "z_m") return r.z_m;
  return r.theta_deg;
}

// A model curve t -> value for one channel: the dense trajectory where the
// run folder has it, else the model's values at the film's samples.
std::vector<std::pair<double, double>> ModelCurve(
    const run_folder::RunFolder& run, const std::optional<std::vector<run_folder::TrajectoryRow>>& trajectory,
    const std::string& fit, const std::string& channel) {
  std::vector<std::pair<double, double>> curve;
  if (trajectory && !trajectory->empty()) {
    const size_t step = std::max<size_t>(1, trajectory->size() / kMaxCurvePoints);
    for (size_t i = 0; i < trajectory->size(); i += step)
      curve.emplace_back((*trajectory)[i].t_s, ChannelValue((*trajectory)[i], channel));
    curve.emplace_back(trajectory->back().t_s, ChannelValue(trajectory->back(), channel));
    // Blank attitude (NaN) is not plotted.
    curve.erase(
        std::remove_if(curve.begin(), curve.end(), [](const auto& p) { return !std::isfinite(p.second); }),
        curve.end());
    return curve;
  }
  for (const auto& r : run.residuals)
    if (r.fit == fit && r.channel == channel) curve.emplace_back(r.t_s, r.simulated);
  std::sort(curve.begin(), curve.end());
  return curve;
}

std::string CurveData(const std::vector<std::pair<double, double>>& curve) {
  std::string out;
  for (const auto& [t, v] : curve) out += fmt::format("{:.9g} {:.9g}\n", t, v);
  return out;
}

struct TimeRange {
  double t0 = 0, t1 = 1;
};

// The film's span, a little padded: film and residual plots show what was
// measured, not the model running on past the last frame.
TimeRange FilmTimeRange(const run_folder::RunFolder& run) {
  const double t0 = run.digitised.front().t_s, t1 = run.digitised.back().t_s;
  const double pad = std::max(0.02 * (t1 - t0), 1e-3);
  return {t0 - pad, t1 + pad};
}

// The model's span, for loads, which matter beyond the film too.
TimeRange ModelTimeRange(const std::vector<run_folder::TrajectoryRow>& traj) {
  const double t0 = traj.front().t_s, t1 = traj.back().t_s;
  return {t0, t1 > t0 ? t1 : t0 + 1e-3};
}

// Vertical lines at the events, labelled with their names; labels of events
// closer together than a label's width step sideways so they stay legible.
std::string EventMarkers(const std::vector<run_folder::Event>& events, TimeRange range, bool labels) {
  std::string gp;
  const double min_gap = 0.025 * (range.t1 - range.t0);
  double last_t = -1e300;
  double offset = 0;
  for (const auto& e : events) {
    if (e.t_s < range.t0 || e.t_s > range.t1) continue;
    gp += fmt::format(
        "set arrow from {0:.9g}, graph 0 to {0:.9g}, graph 1 nohead dt 3 lw 1 "
        "lc rgb '#6f6f6f' back\n",
        e.t_s);
    if (labels) {
      offset = e.t_s - last_t < min_gap ? offset + 1.1 : 0.6;
      gp += fmt::format(
          "set label {} at {:.9g}, graph 0.98 rotate by 90 right font ',10' "
          "tc rgb '#404040' offset char {:.2f},0 front\n",
          GnuplotQuote(e.event), e.t_s, offset);
      last_t = e.t_s;
    }
  }
  return gp;
}

std::string MismatchShading(const std::vector<run_folder::MismatchWindow>& windows,
                            const std::string& channel) {
  std::string gp;
  for (const auto& w : windows)
    if (w.channel == channel)
      gp += fmt::format(
          "set object rect from {:.9g}, graph 0 to {:.9g}, graph 1 fc rgb '#fdd49e' "
          "fs solid 0.6 noborder behind\n",
          w.t_start_s, w.t_end_s);
  return gp;
}

std::string FitLabel(const std::string& fit) {
  if (fit == "nominal") return "nominal model, fitted (before any effect was added)";
  if (fit == "final") return "final model (all effects kept)";
  if (fit.rfind("after_", 0) == 0) return "after adding " + fit.substr(6);
  if (fit == "with_fallback_load")
    return "with the localised load the diagnosis fitted (no library effect kept)";
  return fit;
}

// nominal, then after_<id> in the order the effects were added, then any
// other stage, then final: the story of the diagnosis in order.
std::vector<std::string> FitsInOrder(const run_folder::RunFolder& run) {
  std::set<std::string> present;
  for (const auto& r : run.residuals) present.insert(r.fit);
  std::vector<std::string> order;
  auto take = [&](const std::string& fit) {
    if (present.erase(fit)) order.push_back(fit);
  };
  take("nominal");
  for (const auto& e : run.report.effects_added) take("after_" + e.id);
  std::vector<std::string> rest;
  for (const auto& fit : present)
    if (fit != "final") rest.push_back(fit);
  for (const auto& fit : rest) take(fit);
  take("final");
  return order;
}

std::string Header(const run_folder::RunFolder& run) {
  const run_folder::RunReport& r = run.report;
  std::string h;
  h += fmt::format("<header>\n<h1>Calibration report: {}</h1>\n", HtmlEscape(r.case_id));
  h += fmt::format(
      "<p class=\"verdict\" id=\"verdict\">{}</p>\n",
      r.verdict.empty() ? "Verdict: not available (no diagnosis in report.json)." : HtmlEscape(r.verdict));
  h += "<table class=\"facts\">\n";
  h += fmt::format("<tr><th>Case</th><td>{}</td></tr>\n", HtmlEscape(r.case_id));
  h += fmt::format("<tr><th>Seat</th><td>{}</td></tr>\n",
                   r.seat.empty() ? "not available" : HtmlEscape(r.seat));
  if (r.flight) {
    const run_folder::FlightSummary& f = *r.flight;
    h += fmt::format(
        "<tr><th>Flight condition</th><td>speed {} m/s, angle of attack {}°, pitch {}°, "
        "bank {}°, C0 at {} m above ground, headwind {}</td></tr>\n",
        Num(f.speed_mps), Num(f.alpha_deg), Num(f.pitch_deg), Num(f.bank_deg), Num(f.altitude_m),
        f.wind_mps ? Num(*f.wind_mps) + " m/s" : "not measured");
  } else {
    h += "<tr><th>Flight condition</th><td class=\"na\">not available</td></tr>\n";
  }
  std::vector<std::string> free_names;
  for (const auto& p : r.parameters) free_names.push_back(HtmlEscape(p.name));
  h += fmt::format("<tr><th>Free (fitted)</th><td>{}</td></tr>\n",
                   free_names.empty() ? "none" : fmt::format("{}", fmt::join(free_names, ", ")));
  // Names only here; the values are in the parameters section.
  std::vector<std::string> fixed;
  for (const auto& p : r.fixed) fixed.push_back(HtmlEscape(p.name));
  h += fmt::format("<tr><th>Fixed</th><td>{}</td></tr>\n",
                   fixed.empty() ? "not available"
                                 : fmt::format("{} parameters (values in <a href=\"#parameters\">"
                                               "section 4</a>): {}",
                                               fixed.size(), fmt::join(fixed, ", ")));
  std::string fit_status =
      r.converged ? (*r.converged ? "converged" : "<b>did not converge</b>") : "convergence not recorded";
  if (r.n_obs) fit_status += fmt::format(", {} observations", *r.n_obs);
  if (r.multistart_starts)
    fit_status +=
        fmt::format(", {} of {} starts agreed",
                    r.multistart_agreed ? std::to_string(*r.multistart_agreed) : "?", *r.multistart_starts);
  if (!r.fit_message.empty()) fit_status += " — " + HtmlEscape(r.fit_message);
  h += fmt::format("<tr><th>Fit</th><td>{}</td></tr>\n", fit_status);
  h += fmt::format("<tr><th>Run folder</th><td><code>{}</code></td></tr>\n",
                   HtmlEscape(fs::absolute(run.dir).lexically_normal().string()));
  h += "</table>\n</header>\n";
  return h;
}

std::string EventTable(const run_folder::RunFolder& run) {
  std::string h = "<h3>Event timeline</h3>\n";
  if (run.events.empty()) return h + Na("Event timeline");
  h += "<table class=\"events\"><tr><th>Event</th><th>t (s)</th></tr>\n";
  for (const auto& e : run.events)
    h += fmt::format("<tr><td>{}</td><td class=\"num\">{:.4f}</td></tr>\n", HtmlEscape(e.event), e.t_s);
  return h + "</table>\n";
}

std::string FilmPlot(const run_folder::RunFolder& run, const std::string& channel, TimeRange range) {
  std::string ok, suspect;
  for (const auto& d : run.digitised) {
    const double v = channel == "x_m" ? d.x_m : channel == "z_m" ? d.z_m : d.theta_deg;
    const double s = channel == "x_m" ? d.sigma_x_m : channel == "z_m" ? d.sigma_z_m : d.sigma_theta_deg;
    (d.suspect ? suspect : ok) += fmt::format("{:.9g} {:.9g} {:.9g}\n", d.t_s, v, s);
  }
  std::vector<PlotData> data{{"ok.dat", ok}};
  std::vector<std::string> plots;
  if (!ok.empty())
    plots.push_back(
        "'ok.dat' using 1:2:3 with yerrorbars pt 7 ps 0.35 lw 0.8 lc rgb '#303030' "
        "title 'film, ±1σ'");
  if (!suspect.empty()) {
    data.push_back({"suspect.dat", suspect});
    plots.push_back(
        "'suspect.dat' using 1:2:3 with yerrorbars pt 6 ps 0.5 lw 0.8 lc rgb '#c51b7d' "
        "title 'film, suspect'");
  }
  const auto nominal = ModelCurve(run, run.trajectory_nominal, "nominal", channel);
  const auto final_curve = ModelCurve(run, run.trajectory_final, "final", channel);
  if (!nominal.empty()) {
    data.push_back({"nominal.dat", CurveData(nominal)});
    plots.push_back(
        "'nominal.dat' using 1:2 with lines dt 2 lw 2.2 lc rgb '#d95f02' "
        "title 'nominal model, fitted'");
  }
  if (!final_curve.empty()) {
    data.push_back({"final.dat", CurveData(final_curve)});
    plots.push_back("'final.dat' using 1:2 with lines lw 2.2 lc rgb '#1b7837' title 'final model'");
  }
  std::string gp = fmt::format(
      "set xrange [{:.9g}:{:.9g}]\nset xlabel 't (s)'\nset ylabel {}\nset grid lc rgb "
      "'#e0e0e0'\nset key outside top horizontal center box lc rgb '#c0c0c0'\n",
      range.t0, range.t1, GnuplotQuote(ChannelLabel(channel)));
  gp += MismatchShading(run.report.mismatch, channel);
  gp += EventMarkers(run.events, range, true);
  gp += fmt::format("plot {}\n", fmt::join(plots, ", \\\n  "));
  const std::string name = channel == "x_m" ? "x" : channel == "z_m" ? "z" : "pitch";
  return PlotFigure("film_" + name,
                    fmt::format("{}(t) of point C: digitised film (error bars ±1σ) over the fitted "
                                "nominal model and the final model; shaded: mismatch windows of "
                                "the nominal fit; dotted lines: events.",
                                name),
                    gp, data, {1100, 470});
}

struct Box {
  double x0 = 1e300, x1 = -1e300, z0 = 1e300, z1 = -1e300;
  void Add(double x, double z) {
    x0 = std::min(x0, x), x1 = std::max(x1, x), z0 = std::min(z0, z), z1 = std::max(z1, z);
  }
  std::string Ranges(double pad) const {
    return fmt::format("set xrange [{:.6g}:{:.6g}]\nset yrange [{:.6g}:{:.6g}]\n", x0 - pad, x1 + pad,
                       z0 - pad, z1 + pad);
  }
};

constexpr double kTrajectoryZoom_s = 0.6;  // the enlarged panel's span from the film's start

// The seat's back and base at its pitch every kOutlineInterval_s, their time
// labels (every fifth; all of those in the zoom's span, which they widen)
// and the path of C.
struct SeatOutlines {
  std::string outline, labels, zoom_labels, path;
};
SeatOutlines OutlinesOf(const std::vector<run_folder::TrajectoryRow>& traj, double t_start, Box& zoom) {
  SeatOutlines o;
  double next_t = std::ceil(traj.front().t_s / kOutlineInterval_s - 1e-9) * kOutlineInterval_s;
  int count = 0;
  for (size_t i = 0; i < traj.size(); ++i) {
    const run_folder::TrajectoryRow& r = traj[i];
    const bool last = i + 1 == traj.size();
    if (r.t_s + 1e-9 < next_t && !last) continue;
    next_t += kOutlineInterval_s;
    if (!std::isfinite(r.theta_deg)) continue;  // attitude not tracked here
    const double th = r.theta_deg * kPi / 180.0;
    const double back_x = r.x_m - kSeatBackLength_m * std::sin(th);
    const double back_z = r.z_m + kSeatBackLength_m * std::cos(th);
    const double base_x = r.x_m + kSeatBaseLength_m * std::cos(th);
    const double base_z = r.z_m + kSeatBaseLength_m * std::sin(th);
    o.outline += fmt::format("{:.6g} {:.6g}\n{:.6g} {:.6g}\n{:.6g} {:.6g}\n\n", back_x, back_z, r.x_m, r.z_m,
                             base_x, base_z);
    const std::string label = fmt::format("{:.6g} {:.6g} \"{:.1f} s\"\n", back_x, back_z, r.t_s);
    if (count % 5 == 0) o.labels += label;
    if (r.t_s <= t_start + kTrajectoryZoom_s + 1e-9) {
      o.zoom_labels += label;
      zoom.Add(back_x, back_z);
      zoom.Add(base_x, base_z);
      zoom.Add(r.x_m, r.z_m);
    }
    ++count;
  }
  const size_t step = std::max<size_t>(1, traj.size() / kMaxCurvePoints);
  for (size_t i = 0; i < traj.size(); i += step)
    o.path += fmt::format("{:.6g} {:.6g}\n", traj[i].x_m, traj[i].z_m);
  return o;
}

// The z(x) figure's data files and layers, whole flight and zoom, and its caption.
struct TrajectoryLayers {
  std::vector<PlotData> data;
  std::vector<std::string> plots, zoom_plots;
  std::string caption = "Trajectory z(x) of point C";
};

// The model's seat outlines and path of C, in green.
void AddModelLayers(const run_folder::RunFolder& run, const std::vector<run_folder::TrajectoryRow>& traj,
                    Box& zoom, TrajectoryLayers& l) {
  SeatOutlines o = OutlinesOf(traj, run.digitised.front().t_s, zoom);
  l.data.push_back({"outline.dat", o.outline});
  l.data.push_back({"labels.dat", o.labels});
  l.data.push_back({"zoom_labels.dat", o.zoom_labels});
  l.data.push_back({"path.dat", o.path});
  const char* which = run.trajectory_final ? "final model" : "nominal model";
  const std::string seat = fmt::format(
      "'outline.dat' using 1:2 with lines lw 2 lc rgb '#1b7837' title 'seat back and base, "
      "every {:.1f} s'",
      kOutlineInterval_s);
  const std::string c_path =
      fmt::format("'path.dat' using 1:2 with lines lw 1 lc rgb '#1b7837' dt 2 title 'C, {}'", which);
  l.plots = {seat, c_path,
             "'labels.dat' using 1:2:3 with labels offset char 0,0.8 font ',10' tc rgb "
             "'#1b7837' notitle"};
  l.zoom_plots = {seat, c_path,
                  "'zoom_labels.dat' using 1:2:3 with labels offset char 0,0.8 font ',10' tc rgb "
                  "'#1b7837' notitle"};
  l.caption += fmt::format(
      ", with the seat's outline (back {:.1f} m along z_es, base {:.1f} m along x_es, from "
      "C) every {:.1f} s from the {}, in green; dashed: the path of C; dots: digitised film; "
      "brown: the ground, where in view.",
      kSeatBackLength_m, kSeatBaseLength_m, kOutlineInterval_s, which);
}

// Near the ground the ground itself belongs in the picture.
void AddGroundLayer(const run_folder::RunFolder& run, Box& zoom, TrajectoryLayers& l) {
  if (!run.report.flight || run.report.flight->altitude_m >= 20.0) return;
  double x0 = run.digitised.front().x_m, x1 = x0;
  for (const auto& d : run.digitised) x0 = std::min(x0, d.x_m), x1 = std::max(x1, d.x_m);
  const double pad = 0.2 * (x1 - x0) + 1.0;
  const double ground_z = -run.report.flight->altitude_m;
  l.data.push_back(
      {"ground.dat", fmt::format("{:.6g} {:.6g}\n{:.6g} {:.6g}\n", x0 - pad, ground_z, x1 + pad, ground_z)});
  l.plots.push_back("'ground.dat' using 1:2 with lines lw 3 lc rgb '#8c510a' title 'ground'");
  l.zoom_plots.push_back("'ground.dat' using 1:2 with lines lw 3 lc rgb '#8c510a' notitle");
  zoom.Add(zoom.x0, ground_z);
}

// z(x) as a chronophotograph: the seat's back and base at its pitch every
// kOutlineInterval_s, over the whole flight (left) and, where the seat is
// still near the aircraft, the first kTrajectoryZoom_s at a scale where the
// outlines are large enough to read (right). Both panels keep x and z to one scale.
std::string TrajectoryPlot(const run_folder::RunFolder& run) {
  const auto& traj = run.trajectory_final ? run.trajectory_final : run.trajectory_nominal;
  const double t_start = run.digitised.front().t_s;
  TrajectoryLayers l;
  std::string film;
  Box zoom;
  for (const auto& d : run.digitised) {
    film += fmt::format("{:.9g} {:.9g}\n", d.x_m, d.z_m);
    if (d.t_s <= t_start + kTrajectoryZoom_s) zoom.Add(d.x_m, d.z_m);
  }
  l.data.push_back({"film.dat", film});
  const bool outlines = traj && !traj->empty();
  if (outlines) {
    AddModelLayers(run, *traj, zoom, l);
  } else {
    l.caption +=
        " from the film only (dots; no model trajectory in the run folder); brown: the "
        "ground, where in view.";
  }
  const std::string film_plot = "'film.dat' using 1:2 with points pt 7 ps 0.3 lc rgb '#303030' title 'film'";
  l.plots.push_back(film_plot);
  l.zoom_plots.push_back(film_plot);
  AddGroundLayer(run, zoom, l);
  std::string gp =
      "set size ratio -1\nset clip two\nset xlabel 'x (m), world, + forward'\n"
      "set ylabel 'z (m), up'\n"
      "set grid lc rgb '#e0e0e0'\nunset key\n";
  const bool zoom_helps = outlines && traj->back().t_s - traj->front().t_s > 2 * kTrajectoryZoom_s;
  if (!zoom_helps) {
    gp += fmt::format("set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.02\nplot {}\n",
                      fmt::join(l.plots, ", \\\n  "));
    return PlotFigure("trajectory_zx", l.caption, gp, l.data, {1100, 760});
  }
  l.caption +=
      fmt::format(" Left: the whole flight; right: its first {:.1f} s, enlarged.", kTrajectoryZoom_s);
  gp += fmt::format(
      "set multiplot layout 1,2\nset title 'whole film'\n"
      "set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.02\nplot {}\n"
      "set offsets 0, 0, 0, 0\nunset key\nset title {}\n{}plot {}\nunset multiplot\n",
      fmt::join(l.plots, ", \\\n  "),
      GnuplotQuote(fmt::format("first {:.1f} s, enlarged", kTrajectoryZoom_s)), zoom.Ranges(0.5),
      fmt::join(l.zoom_plots, ", \\\n  "));
  return PlotFigure("trajectory_zx", l.caption, gp, l.data, {1100, 820});
}

std::string Frames(const run_folder::RunFolder& run) {
  std::string h = "<h3>Film frames with the tracked targets</h3>\n";
  if (run.frames.empty()) return h + Na("Film frames (frames/*.png)");
  h += "<div class=\"frames\">\n";
  size_t shown = 0;
  for (const auto& file : run.frames) {
    if (shown == kMaxFrames) break;
    std::ifstream in(file, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    const std::string bytes = s.str();
    // Only real PNGs are embedded; anything else would show as a broken image.
    if (bytes.size() < 8 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) {
      h += fmt::format("<p class=\"na\">{}: not a PNG file, not shown.</p>\n",
                       HtmlEscape(file.filename().string()));
      continue;
    }
    h += fmt::format(
        "<figure class=\"frame\"><img data-frame=\"{0}\" alt=\"{0}\" "
        "src=\"data:image/png;base64,{1}\"><figcaption>{0}</figcaption></figure>\n",
        HtmlEscape(file.filename().string()), Base64Encode(bytes));
    ++shown;
  }
  if (run.frames.size() > shown)
    h += fmt::format("<p class=\"note\">{} more frames in <code>frames/</code>.</p>\n",
                     run.frames.size() - shown);
  return h + "</div>\n";
}

std::string ResidualPlot(const run_folder::RunFolder& run, const std::string& fit, TimeRange range) {
  std::vector<PlotData> data;
  std::string gp = fmt::format(
      "set multiplot layout 3,1 title {} font ',14'\nset xrange [{:.9g}:{:.9g}]\n"
      "set grid lc rgb '#e0e0e0'\nset xzeroaxis lt 1 lc rgb '#909090'\n"
      "set lmargin 12\nset rmargin 3\n",
      GnuplotQuote("Standardised residuals (residual/σ): " + FitLabel(fit)), range.t0, range.t1);
  for (size_t c = 0; c < 3; ++c) {
    const std::string channel = kChannels[c];
    std::string points;
    for (const auto& r : run.residuals)
      if (r.fit == fit && r.channel == channel)
        points += fmt::format("{:.9g} {:.9g}\n", r.t_s, r.standardised);
    const std::string file = fmt::format("res_{}.dat", c);
    gp += "unset object\nunset arrow\nunset label\n";
    gp += MismatchShading(run.report.mismatch, channel);
    gp += EventMarkers(run.events, range, c == 0);
    gp +=
        "set arrow from graph 0, first 2 to graph 1, first 2 nohead dt 2 lc rgb '#b2182b' back\n"
        "set arrow from graph 0, first -2 to graph 1, first -2 nohead dt 2 lc rgb '#b2182b' "
        "back\n";
    gp += fmt::format("set ylabel {}\n", GnuplotQuote(ChannelLabel(channel) + " /σ"));
    gp += c == 2 ? "set xlabel 't (s)'\n" : "unset xlabel\n";
    if (points.empty()) {
      // An empty panel still keeps the three channels aligned; say why.
      gp +=
          "set label 'no residuals for this channel' at graph 0.5, graph 0.5 center\n"
          "set yrange [-3:3]\nplot NaN notitle\nset autoscale y\n";
    } else {
      data.push_back({file, points});
      gp += fmt::format("plot '{}' using 1:2 with points pt 7 ps 0.35 lc rgb '#2166ac' notitle\n", file);
    }
  }
  gp += "unset multiplot\n";
  const std::string id = "residuals_" + fit;
  return PlotFigure(id,
                    fmt::format("Standardised residuals per channel, {}; dashed: ±2σ; shaded: "
                                "mismatch windows of the nominal fit; dotted lines: events.",
                                FitLabel(fit)),
                    gp, data, {1100, 760});
}

std::string RmsTable(const run_folder::RunFolder& run, const std::vector<std::string>& fits) {
  std::string h =
      "<table class=\"num\"><tr><th>Fit</th><th>RMS x (m)</th><th>RMS z (m)</th><th>RMS θ "
      "(deg)</th><th>RMS x/σ</th><th>RMS z/σ</th><th>RMS θ/σ</th><th>samples</th></tr>\n";
  for (const auto& fit : fits) {
    double sum[3] = {0, 0, 0}, sum_std[3] = {0, 0, 0};
    int n[3] = {0, 0, 0};
    for (const auto& r : run.residuals) {
      if (r.fit != fit) continue;
      for (int c = 0; c < 3; ++c)
        if (r.channel == kChannels[c]) {
          sum[c] += r.residual * r.residual;
          sum_std[c] += r.standardised * r.standardised;
          ++n[c];
        }
    }
    auto rms = [&](const double* s, int c) {
      return n[c] ? Num(std::sqrt(s[c] / n[c]), 3) : std::string("–");
    };
    h += fmt::format(
        "<tr><td class=\"text\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{}</td></tr>\n",
        HtmlEscape(FitLabel(fit)), rms(sum, 0), rms(sum, 1), rms(sum, 2), rms(sum_std, 0), rms(sum_std, 1),
        rms(sum_std, 2), n[0] + n[1] + n[2]);
  }
  return h +
         "</table>\n<p class=\"note\">Computed from residuals.csv. RMS/σ near 1 means the "
         "model explains the film down to its measurement noise.</p>\n";
}

std::string MismatchTable(const run_folder::RunFolder& run) {
  std::string h = "<h3>Mismatch windows of the nominal fit</h3>\n";
  if (run.report.mismatch.empty())
    return h + "<p>None: the nominal model agrees with the film within its noise.</p>\n";
  h += "<table><tr><th>Channel</th><th>From (s)</th><th>To (s)</th><th>Phase</th>"
       "<th>Reason</th></tr>\n";
  for (const auto& w : run.report.mismatch)
    h += fmt::format(
        "<tr><td>{}</td><td class=\"num\">{:.3f}</td><td class=\"num\">{:.3f}</td><td>{}</td>"
        "<td>{}</td></tr>\n",
        HtmlEscape(w.channel), w.t_start_s, w.t_end_s, HtmlEscape(w.phase), HtmlEscape(w.reason));
  return h + "</table>\n";
}

std::string ParameterRow(const run_folder::ParameterEstimate& p) {
  std::string change = "–";
  if (p.nominal && std::isfinite(p.value)) {
    const double d = p.value - *p.nominal;
    change = fmt::format("{:+.3g}", d);
    if (*p.nominal != 0) change += fmt::format(" ({:+.1f} %)", 100.0 * d / std::abs(*p.nominal));
    if (p.sigma && *p.sigma > 0) change += fmt::format(", {:+.1f}σ", d / *p.sigma);
  }
  const std::string ci =
      p.ci95_lo && p.ci95_hi ? fmt::format("[{}, {}]", Num(*p.ci95_lo), Num(*p.ci95_hi)) : std::string("–");
  const bool determined = p.determined.value_or(true);
  const char* bound = !p.at_bound                                ? "–"
                      : *p.at_bound == run_folder::Bound::kLower ? "<b>at its lower bound</b>"
                      : *p.at_bound == run_folder::Bound::kUpper ? "<b>at its upper bound</b>"
                                                                 : "inside";
  return fmt::format(
      "<tr class=\"{}\"><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
      "<td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}</td>"
      "<td class=\"num\">{}</td><td>{}</td><td>{}</td></tr>\n",
      determined ? "determined" : "undetermined", HtmlEscape(p.name), Num(p.value, 5), Num(p.sigma, 3),
      Num(p.sigma_raw, 3), ci, HtmlEscape(p.unit), Num(p.nominal, 5), change,
      determined ? "yes" : "<b>no</b>", bound);
}

std::string ParameterTableHead() {
  return "<table class=\"params\"><tr><th>Parameter</th><th>Value</th><th>σ (corrected)</th>"
         "<th>σ (raw)</th><th>95 % interval</th><th>Unit</th><th>Nominal</th>"
         "<th>Change from nominal</th><th>Determined</th><th>Bounds</th></tr>\n";
}

std::string CorrelationPlot(const run_folder::Correlation& corr) {
  const size_t n = corr.names.size();
  std::string matrix, tics;
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < n; ++k)
      matrix += std::isfinite(corr.matrix[i][k]) ? fmt::format("{}{:.4f}", k ? " " : "", corr.matrix[i][k])
                                                 : std::string(k ? " NaN" : "NaN");
    matrix += "\n";
    tics += fmt::format("{}{} {}", i ? ", " : "", GnuplotQuote(corr.names[i]), i);
  }
  const int cell_font = n <= 8 ? 11 : n <= 14 ? 9 : 7;
  const std::string gp = fmt::format(
      "set palette defined (-1 '#2166ac', 0 '#f7f7f7', 1 '#b2182b')\nset cbrange [-1:1]\n"
      "set cblabel 'correlation'\nset xrange [-0.5:{0}-0.5]\nset yrange [{0}-0.5:-0.5]\n"
      "set size ratio -1\nset xtics ({1}) rotate by 45 right\nset ytics ({1})\n"
      "set tics scale 0\nunset key\nset title 'Correlation of the fitted parameters'\n"
      "plot 'corr.dat' matrix with image pixels, 'corr.dat' matrix using 1:2:(sprintf('%.2f', $3)) "
      "with labels font ',{2}'\n",
      n, tics, cell_font);
  const int side = static_cast<int>(std::clamp<size_t>(300 + 45 * n, 520, 900));
  return PlotFigure("correlation",
                    "Correlation matrix of the fitted parameters (red: positive, blue: negative); "
                    "|r| near 1 means the film cannot tell those parameters apart.",
                    gp, {{"corr.dat", matrix}}, {side + 300, side});
}

// A fitted or fixed parameter's value and sigma (0 when fixed); nullopt
// when report.json has neither.
std::optional<std::pair<double, double>> ValueOf(const run_folder::RunReport& r, const std::string& name) {
  for (const auto& p : r.parameters)
    if (p.name == name) return std::make_pair(p.value, p.sigma.value_or(0.0));
  for (const auto& p : r.fixed)
    if (p.name == name) return std::make_pair(p.value, 0.0);
  return std::nullopt;
}

// The two stages' force as fitted: T_I constant over t_I, then T_II through
// its knots over t_II as the model runs it (model::Thrust2: each interior
// knot moved by T_II_knot_k_shift, bowed by T_II_smooth, scaled by
// 1 + eff_T2_scale, where the report has them). The band is each knot
// value's own 95 % interval (its sigma alone; the times held at their
// fitted values).
std::string ThrustPlot(const run_folder::RunFolder& run) {
  const run_folder::RunReport& r = run.report;
  const auto t1 = ValueOf(r, "T_I_N"), d1 = ValueOf(r, "t_I_s"), d2 = ValueOf(r, "t_II_s");
  std::vector<std::pair<double, double>> knots;
  for (size_t k = 0; k < model::kThrust2Knots.size(); ++k)
    if (const auto v = ValueOf(r, fmt::format("T_II_{}_N", k))) knots.push_back(*v);
  if (!t1 || !d1 || !d2 || knots.size() != model::kThrust2Knots.size())
    return Na("Thrust curves (T_I_N, t_I_s, T_II_k_N and t_II_s in report.json)");
  auto value_or_0 = [&](const std::string& name) {
    return ValueOf(r, name).value_or(std::make_pair(0.0, 0.0)).first;
  };
  model::ParamVector<double> p{};
  p[model::kTIDuration] = d1->first;
  p[model::kTIIDuration] = d2->first;
  for (size_t k = 0; k < knots.size(); ++k) p[model::kTII0 + k] = knots[k].first;
  for (int g = model::kTIIKnot1Shift; g <= model::kTIIKnot4Shift; ++g)
    p[g] = value_or_0(std::string(model::ParamInfos()[g].name));
  p[model::kTIISmooth] = value_or_0("T_II_smooth");
  p[model::kEffThrust2Scale] = value_or_0("eff_T2_scale");
  const double scale = 1 + p[model::kEffThrust2Scale];
  // Block 0: the band at T_I and at T_II's knots; block 1: the force.
  std::string band = fmt::format("0 {0:.9g} {1:.9g}\n{2:.9g} {0:.9g} {1:.9g}\n\n", t1->first - 1.96 * t1->second,
                                 t1->first + 1.96 * t1->second, d1->first);
  for (size_t k = 0; k < knots.size(); ++k) {
    const auto& [v, s] = knots[k];
    band += fmt::format("{:.9g} {:.9g} {:.9g}\n", d1->first + model::Thrust2Knot(p, static_cast<int>(k)) * d2->first,
                        (v - 1.96 * s) * scale, (v + 1.96 * s) * scale);
  }
  std::string force = fmt::format("0 {0:.9g}\n{1:.9g} {0:.9g}\n\n", t1->first, d1->first);
  const int n = 200;
  for (int i = 0; i <= n; ++i) {
    const double t = d1->first + d2->first * i / n;
    force += fmt::format("{:.9g} {:.9g}\n", t, model::Thrust2(p, t));
  }
  const std::string gp =
      "set xlabel 't (s), from catapult ignition'\nset ylabel 'force (N)'\nset grid lc rgb '#e0e0e0'\n"
      "set key outside top horizontal center box lc rgb '#c0c0c0'\n"
      "plot 'thrust_band.dat' using 1:2:3 with filledcurves fc rgb '#9ecae1' fs solid 0.5 noborder "
      "title '95 % of each value', 'thrust.dat' using 1:2 with lines lw 2 "
      "lc rgb '#08519c' title 'T_I then T_II, as fitted'\n";
  return PlotFigure("thrust", "The catapult's force T_I and the rocket's T_II through its knots, as fitted.",
                    gp, {{"thrust.dat", force}, {"thrust_band.dat", band}}, {1100, 420});
}

std::string ParametersSection(const run_folder::RunFolder& run) {
  const run_folder::RunReport& r = run.report;
  std::string h = "<section id=\"parameters\">\n<h2>4. Parameters</h2>\n";
  if (r.parameters.empty()) {
    h += Na("Fitted parameters");
  } else {
    h += ParameterTableHead();
    for (const auto& p : r.parameters) h += ParameterRow(p);
    h += "</table>\n<p class=\"note\">σ (corrected) is the standard deviation after correcting "
         "for correlated residuals; the change from nominal is also given in corrected σ.</p>\n";
  }
  h += "<h3>What the film could not determine</h3>\n";
  if (r.undetermined.empty()) {
    std::vector<std::string> names;
    for (const auto& p : r.parameters)
      if (!p.determined.value_or(true)) names.push_back(HtmlEscape(p.name));
    h += names.empty() ? "<p>Every fitted parameter was determined by the film.</p>\n"
                       : fmt::format(
                             "<p>Not determined: {} (no near-null direction "
                             "recorded).</p>\n",
                             fmt::join(names, ", "));
  } else {
    h += "<ul class=\"undetermined\">\n";
    for (const auto& u : r.undetermined) {
      std::vector<std::string> names;
      for (const auto& n : u.parameters) names.push_back("<b>" + HtmlEscape(n) + "</b>");
      h += fmt::format("<li>{}: {}</li>\n", fmt::join(names, ", "),
                       u.direction.empty() ? "direction not recorded" : HtmlEscape(u.direction));
    }
    h += "</ul>\n";
  }
  h += "<h3>Correlations</h3>\n";
  h += r.correlation && !r.correlation->names.empty() ? CorrelationPlot(*r.correlation)
                                                      : Na("Correlation matrix");
  h += "<h3>Thrust as fitted</h3>\n" + ThrustPlot(run);
  h += "<h3>Fixed parameters</h3>\n";
  if (r.fixed.empty()) {
    h += Na("Fixed parameters");
  } else {
    h += "<table><tr><th>Parameter</th><th>Value</th><th>Unit</th></tr>\n";
    for (const auto& p : r.fixed)
      h += fmt::format("<tr><td>{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n", HtmlEscape(p.name),
                       Num(p.value, 6), HtmlEscape(p.unit));
    h += "</table>\n";
  }
  return h + "</section>\n";
}

std::string ChannelCells(const run_folder::ChannelValues& v, int significant = 3) {
  auto at = [&](const char* c) {
    const auto it = v.find(c);
    return it == v.end() ? std::string("–") : Num(it->second, significant);
  };
  return fmt::format("<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>", at("x_m"),
                     at("z_m"), at("theta_deg"));
}

// What the fit assumed beyond the film: priors (and how far the fit sits
// from each), the records' slowly varying error, the noise scale it found
// per channel, and any parameter stopped at a bound.
std::string AssumptionsSection(const run_folder::RunFolder& run) {
  const run_folder::RunReport& r = run.report;
  std::string h = "<section id=\"assumptions\">\n<h2>What the fit assumed</h2>\n<h3>Priors</h3>\n";
  if (!r.priors) {
    h += Na("Priors (report.json: fit.priors)");
  } else if (r.priors->empty()) {
    h += "<p>None: every free parameter was left to the film.</p>\n";
  } else {
    h += "<table class=\"num\"><tr><th>Parameter</th><th>Prior</th><th>Fitted (with it)</th>"
         "<th>Film alone from the prior</th></tr>\n";
    for (const auto& c : *r.priors)
      h += fmt::format(
          "<tr><td class=\"text\">{}</td><td>{} ± {} {}</td><td>{} ± {}</td><td>{}{:.1f} σ</td></tr>\n",
          HtmlEscape(c.name), Num(c.mean, 6), Num(c.sd, 3), HtmlEscape(c.unit), Num(c.value, 6),
          Num(c.sigma, 3), c.conflict_sigma >= 3 ? "<b>conflict</b> " : "", c.conflict_sigma);
    h += "</table>\n<p class=\"note\">Film alone from the prior: the film's own estimate against "
         "the prior's mean, in their combined σ; 3 σ or more says something the film sees acts "
         "against the prior.</p>\n";
  }
  h += "<h3>Measurement error</h3>\n<table class=\"num\"><tr><th></th><th>x (m)</th><th>z (m)</th>"
       "<th>θ (deg)</th><th>τ (s)</th></tr>\n";
  if (const auto& s = r.systematic_error)
    h += fmt::format(
        "<tr><td class=\"text\">Systematic error (slowly varying, counted in σ)</td>"
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        Num(s->x_m, 3), Num(s->z_m, 3), Num(s->theta_deg, 3), Num(s->tau_s, 3));
  else
    h += "<tr><td class=\"text\">Systematic error</td><td colspan=\"4\">not available</td></tr>\n";
  h += "<tr><td class=\"text\">Noise scale found (× the record's σ)</td>" +
       (r.noise_scale.empty() ? std::string("<td colspan=\"3\">not available</td>")
                              : ChannelCells(r.noise_scale)) +
       "<td></td></tr>\n";
  if (const auto& along = r.noise_profile) {
    h += "<tr><td class=\"text\">Along the film (× the scale, where the record's σ do not follow its noise; "
         "report.json: fit.noise_profile)</td>";
    for (const char* c : {"x_m", "z_m", "theta_deg"}) {
      auto it = along->factor.find(c);
      if (it == along->factor.end() || it->second.empty()) {
        h += "<td>1</td>";
        continue;
      }
      const auto [lo, hi] = std::minmax_element(it->second.begin(), it->second.end());
      h += fmt::format("<td>{}–{}</td>", Num(*lo, 2), Num(*hi, 2));
    }
    h += "<td></td></tr>\n";
  }
  h += "</table>\n";
  std::vector<std::string> bound;
  for (const auto& p : r.parameters)
    if (p.at_bound && *p.at_bound != run_folder::Bound::kNone)
      bound.push_back(fmt::format("<b>{}</b> ({})", HtmlEscape(p.name),
                                  *p.at_bound == run_folder::Bound::kLower ? "lower" : "upper"));
  h += "<h3>Parameters at their bounds</h3>\n";
  const bool said = std::any_of(r.parameters.begin(), r.parameters.end(),
                                [](const auto& p) { return p.at_bound.has_value(); });
  h += !said           ? Na("Bounds (report.json: fit.parameters[].at_bound)")
       : bound.empty() ? "<p>None: every fitted value lies inside its bounds.</p>\n"
                       : fmt::format(
                             "<p>Stopped at a bound, so the film pointed further than the "
                             "model allows and its σ understates the doubt: {}.</p>\n",
                             fmt::join(bound, ", "));
  return h + "</section>\n";
}

// Each film of a joint fit (--also): its case, flight, how well the fits
// match it and its own nuisances.
std::string FilmsSection(const run_folder::RunFolder& run) {
  const auto& films = run.report.films;
  if (films.size() < 2) return "";
  std::string h =
      "<section id=\"films\">\n<h2>Every film of the joint fit</h2>\n"
      "<table class=\"num\"><tr><th>Film</th><th>Case</th><th>Speed (m/s)</th>"
      "<th>Samples</th><th colspan=\"3\">RMS nominal: x (m), z (m), θ (deg)</th>"
      "<th colspan=\"3\">RMS final: x (m), z (m), θ (deg)</th><th>Mismatch windows</th>"
      "<th>Own nuisances</th></tr>\n";
  for (const auto& f : films)
    h += fmt::format(
        "<tr><td>{}</td><td class=\"text\">{}</td><td>{}</td><td>{}</td>{}{}<td>{}</td>"
        "<td class=\"text\">{}</td></tr>\n",
        f.index, HtmlEscape(f.case_id), f.flight ? Num(f.flight->speed_mps, 4) : "–",
        f.n_obs ? std::to_string(*f.n_obs / 3) : "–", ChannelCells(f.rms), ChannelCells(f.rms_final),
        f.mismatch ? std::to_string(f.mismatch->size()) : "–",
        HtmlEscape(fmt::format("{}", fmt::join(f.nuisances, ", "))));
  h += "</table>\n";
  if (!run.report.diagnosis_scope.empty())
    h += "<p class=\"note\">The diagnosis: " + HtmlEscape(run.report.diagnosis_scope) + "</p>\n";
  return h + "</section>\n";
}

// How good the film measurement was (digitise_qa.txt): calibration
// residuals, frames measured, lost, dropped and suspect, the flash against
// the declared ignition.
std::string FilmQaSection(const run_folder::RunFolder& run) {
  std::string h = "<section id=\"qa\">\n<h2>Film measurement (digitiser QA)</h2>\n";
  if (!run.qa) {
    const std::string source = run.report.films.empty() ? "" : run.report.films.front().digitised;
    return h +
           Na("Digitiser QA (digitise_qa.txt: the record was given" +
              (source.empty() ? std::string(")") : ", " + source + ")")) +
           "</section>\n";
  }
  const run_folder::FilmQa& q = *run.qa;
  auto opt = [](const std::optional<int>& v) { return v ? std::to_string(*v) : std::string("–"); };
  h += "<table class=\"facts\">\n";
  h += fmt::format(
      "<tr><th>Calibration</th><td>{} survey targets; residual RMS {} px (max {}), "
      "{} mm (max {})</td></tr>\n",
      opt(q.survey_targets), Num(q.calib_rms_px, 3), Num(q.calib_max_px, 3), Num(q.calib_rms_mm, 3),
      Num(q.calib_max_mm, 3));
  h += fmt::format("<tr><th>Ignition</th><td>frame {}</td></tr>\n",
                   q.ignition.empty() ? "–" : HtmlEscape(q.ignition));
  h += fmt::format(
      "<tr><th>Frames</th><td>{} read of {} announced, {} unreadable; {} measured, "
      "{} of them suspect</td></tr>\n",
      opt(q.frames_read), opt(q.frames_announced), opt(q.frames_unreadable), opt(q.measured), opt(q.suspect));
  h += fmt::format("<tr><th>Dropped frames</th><td>{}</td></tr>\n",
                   q.dropped_after_frames.empty()
                       ? std::string("none")
                       : fmt::format("after frame {}", fmt::join(q.dropped_after_frames, ", ")));
  h += fmt::format("<tr><th>Duplicated frames</th><td>{}</td></tr>\n",
                   q.duplicate_frames.empty() ? std::string("none")
                                              : fmt::format("{}", fmt::join(q.duplicate_frames, ", ")));
  std::vector<std::string> lost;
  for (const auto& [why, n] : q.not_measured) lost.push_back(fmt::format("{}: {}", HtmlEscape(why), n));
  h += fmt::format("<tr><th>Not measured</th><td>{}</td></tr>\n",
                   lost.empty() ? std::string("none") : fmt::format("{}", fmt::join(lost, "; ")));
  h += fmt::format("<tr><th>Target noise</th><td>{} px (pooled)</td></tr>\n", Num(q.target_noise_px, 3));
  for (const auto& n : q.notes) h += "<tr><th>Note</th><td>" + HtmlEscape(n) + "</td></tr>\n";
  h += "</table>\n";
  if (!q.calib_rms_px) {
    std::string raw;
    for (const auto& l : q.lines) raw += HtmlEscape(l) + "\n";
    h += "<p class=\"note\">digitise_qa.txt as written:</p>\n<pre>" + raw + "</pre>\n";
  }
  return h + "</section>\n";
}

// Point C's speed and the seat's pitch rate as it leaves the rails, from
// the final trajectory.
std::string RailExitState(const run_folder::RunFolder& run) {
  std::string h = "<h3>Rail exit</h3>\n";
  const auto exit = std::find_if(run.events.begin(), run.events.end(),
                                 [](const run_folder::Event& e) { return e.event == "rail_exit"; });
  if (exit == run.events.end() || !run.trajectory_final || run.trajectory_final->size() < 3)
    return h + Na("Rail-exit state (rail_exit in events and trajectory_final.csv)");
  const auto& traj = *run.trajectory_final;
  size_t i = 1;
  while (i + 1 < traj.size() && traj[i].t_s < exit->t_s) ++i;
  const auto& a = traj[i - 1];
  const auto& b = traj[i + 1];
  const double speed = std::hypot(traj[i].vx_mps, traj[i].vz_mps);
  const double rate = (b.theta_deg - a.theta_deg) / (b.t_s - a.t_s);
  return h + fmt::format(
                 "<table class=\"facts\"><tr><th>Time</th><td>{:.4f} s</td></tr>"
                 "<tr><th>Speed of C</th><td>{:.2f} m/s</td></tr>"
                 "<tr><th>Pitch rate</th><td>{:.1f} deg/s</td></tr>"
                 "<tr><th>Pitch</th><td>{:.2f} deg</td></tr></table>\n",
                 exit->t_s, speed, rate, traj[i].theta_deg);
}

// What the report traces to: the tool and commit that made the run, its
// command line, when, and the SHA-256 of every input file.
std::string TraceSection(const run_folder::RunFolder& run) {
  std::string h = "<section id=\"trace\">\n<h2>Traceability</h2>\n";
  if (!run.report.trace) return h + Na("Traceability (report.json: trace)") + "</section>\n";
  const run_folder::Trace& t = *run.report.trace;
  h += fmt::format(
      "<table class=\"facts\"><tr><th>Tool</th><td>{}</td></tr><tr><th>Commit</th>"
      "<td><code>{}</code></td></tr><tr><th>Command line</th><td><code>{}</code></td></tr>"
      "<tr><th>Run made</th><td>{}</td></tr></table>\n",
      HtmlEscape(t.tool), HtmlEscape(t.commit), HtmlEscape(t.command_line), HtmlEscape(t.date_utc));
  h += "<table><tr><th>Input</th><th>Path</th><th>SHA-256</th></tr>\n";
  for (const auto& i : t.inputs)
    h += fmt::format("<tr><td>{}</td><td>{}</td><td><code>{}</code></td></tr>\n", HtmlEscape(i.role),
                     HtmlEscape(i.path), HtmlEscape(i.sha256));
  return h + "</table>\n</section>\n";
}

std::string DecisionBadge(const std::string& decision) {
  std::string cls = "other";
  if (decision == "added")
    cls = "added";
  else if (decision == "rejected")
    cls = "rejected";
  else if (decision == "not significant" || decision == "indistinguishable")
    cls = "neutral";
  return fmt::format("<span class=\"badge {}\">{}</span>", cls,
                     decision.empty() ? "–" : HtmlEscape(decision));
}

std::string EffectsSection(const run_folder::RunFolder& run) {
  const run_folder::RunReport& r = run.report;
  std::string h = "<section id=\"effects\">\n<h2>5. Effects tried</h2>\n";
  if (r.candidates.empty()) {
    h += Na("Candidate effects");
  } else {
    h += "<table class=\"effects\"><tr><th>Effect</th><th>Physics</th><th>Score</th>"
         "<th>p</th><th>Distinguishable</th><th>Decision</th><th>Why</th></tr>\n";
    for (const auto& c : r.candidates)
      h += fmt::format(
          "<tr><td><code>{}</code></td><td>{}</td><td class=\"num\">{}</td><td "
          "class=\"num\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
          HtmlEscape(c.id), HtmlEscape(c.physics), Num(c.score), Num(c.p_value, 2),
          c.distinguishable ? (*c.distinguishable ? "yes" : "no") : "–", DecisionBadge(c.decision),
          HtmlEscape(c.reason));
    h += "</table>\n";
  }
  h += "<h3>Effects added to the model</h3>\n";
  if (r.effects_added.empty() && r.outcome == "unexplained") {
    h += "<p class=\"unexplained\">None: the nominal model was kept, but it does not fit this film. "
         "The mismatch above is beyond the noise, and no library effect or localised load explains "
         "it; the verdict lists what was tried.</p>\n";
  } else if (r.effects_added.empty()) {
    h += "<p>None: the nominal model was kept.</p>\n";
  } else {
    for (const auto& e : r.effects_added) {
      h += fmt::format("<div class=\"effect\"><h4><code>{}</code></h4>\n<p>{}</p>\n", HtmlEscape(e.id),
                       HtmlEscape(e.explanation));
      std::vector<std::string> rms;
      for (const auto& [channel, v] : e.rms_after)
        rms.push_back(fmt::format("{} {}", HtmlEscape(channel), Num(v, 3)));
      h += fmt::format("<p>RMS after adding it: {}; ΔBIC {}.</p>\n",
                       rms.empty() ? "not available" : fmt::format("{}", fmt::join(rms, ", ")),
                       Num(e.delta_bic));
      if (!e.parameters.empty()) {
        h += ParameterTableHead();
        for (const auto& p : e.parameters) h += ParameterRow(p);
        h += "</table>\n";
      }
      h += "</div>\n";
    }
  }
  if (r.fallback) {
    const run_folder::Fallback& f = *r.fallback;
    h += fmt::format(
        "<h3>Unexplained remainder</h3>\n<p class=\"fallback\">No effect in the library "
        "explained all of the mismatch; the tool fitted a generic correction instead: {} "
        "(axis {}, {} to {} s, size {} {}).</p>\n",
        HtmlEscape(f.description), f.axis.empty() ? "–" : HtmlEscape(f.axis), Num(f.t_start_s),
        Num(f.t_end_s), Num(f.size), HtmlEscape(f.unit));
  }
  return h + "</section>\n";
}

std::string LoadPlot(const std::vector<run_folder::TrajectoryRow>& traj,
                     const std::vector<run_folder::Event>& events, TimeRange range, bool dri) {
  std::string curve;
  double lo = 0, hi = kShortDurationLimitHigh_g;
  const size_t step = std::max<size_t>(1, traj.size() / kMaxCurvePoints);
  for (size_t i = 0; i < traj.size(); i += step) {
    const run_folder::TrajectoryRow& r = traj[i];
    curve += dri ? fmt::format("{:.9g} {:.9g}\n", r.t_s, r.dri)
                 : fmt::format("{:.9g} {:.9g} {:.9g}\n", r.t_s, r.nx_g, r.nz_g);
    for (double v : dri ? std::vector<double>{r.dri} : std::vector<double>{r.nx_g, r.nz_g})
      lo = std::min(lo, v), hi = std::max(hi, v);
  }
  std::string gp = fmt::format(
      "set xrange [{:.9g}:{:.9g}]\nset yrange [{:.6g}:{:.6g}]\nset xlabel 't (s)'\n"
      "set grid lc rgb '#e0e0e0'\nset key outside top horizontal center box lc rgb '#c0c0c0'\n"
      "set object rect from graph 0, first {} to graph 1, first {} fc rgb '#f4a6a6' "
      "fs solid 0.45 noborder behind\n"
      "set label 'short-duration limit {}–{} g' at graph 0.99, first {} right "
      "font ',11' tc rgb '#a50f15' front\n",
      range.t0, range.t1, lo - 0.05 * (hi - lo), hi + 0.08 * (hi - lo), kShortDurationLimitLow_g,
      kShortDurationLimitHigh_g, kShortDurationLimitLow_g, kShortDurationLimitHigh_g,
      0.5 * (kShortDurationLimitLow_g + kShortDurationLimitHigh_g));
  gp += EventMarkers(events, range, true);
  if (dri) {
    gp +=
        "set ylabel 'DRI'\nplot 'loads.dat' using 1:2 with lines lw 2 lc rgb '#6a3d9a' "
        "title 'Dynamic Response Index'\n";
    return PlotFigure("loads_dri",
                      "Dynamic Response Index against time (final model); shaded: the 15–20 g "
                      "short-duration limit band.",
                      gp, {{"loads.dat", curve}}, {1100, 440});
  }
  gp +=
      "set ylabel 'load factor (g)'\nplot 'loads.dat' using 1:2 with lines lw 2 lc rgb "
      "'#e08214' title 'n_x (along the seat base)', 'loads.dat' using 1:3 with lines lw 2 "
      "lc rgb '#2166ac' title 'n_z (along the spine)'\n";
  return PlotFigure("loads_n",
                    "Load factors n_x and n_z against time (final model); shaded: the 15–20 g "
                    "short-duration limit band.",
                    gp, {{"loads.dat", curve}}, {1100, 440});
}

std::string FinPlot(const std::vector<run_folder::TrajectoryRow>& traj,
                    const std::vector<run_folder::Event>& events, TimeRange range,
                    const std::optional<run_folder::Loads>& loads) {
  std::string curve;
  const size_t step = std::max<size_t>(1, traj.size() / kMaxCurvePoints);
  size_t min_i = 0;
  for (size_t i = 0; i < traj.size(); ++i)
    if (traj[i].fin_distance_m < traj[min_i].fin_distance_m) min_i = i;
  for (size_t i = 0; i < traj.size(); i += step)
    curve += fmt::format("{:.9g} {:.9g}\n", traj[i].t_s, traj[i].fin_distance_m);
  const double d_min =
      loads && loads->fin_min_distance_m ? *loads->fin_min_distance_m : traj[min_i].fin_distance_m;
  const double t_min = loads && loads->fin_min_t_s ? *loads->fin_min_t_s : traj[min_i].t_s;
  std::string gp = fmt::format(
      "set xrange [{:.9g}:{:.9g}]\nset xlabel 't (s)'\nset ylabel 'distance to the fin (m)'\n"
      "set grid lc rgb '#e0e0e0'\nset key outside top horizontal center box lc rgb '#c0c0c0'\n",
      range.t0, range.t1);
  gp += EventMarkers(events, range, true);
  gp += fmt::format(
      "plot 'fin.dat' using 1:2 with lines lw 2 lc rgb '#01665e' title 'seat to fin', "
      "'min.dat' using 1:2 with points pt 7 ps 1.6 lc rgb '#b2182b' title {}\n",
      GnuplotQuote(fmt::format("nearest approach {:.2f} m at {:.3f} s", d_min, t_min)));
  return PlotFigure("fin_distance",
                    "Distance from the seat to the aircraft's fin against time (final model), "
                    "with the nearest approach marked.",
                    gp, {{"fin.dat", curve}, {"min.dat", fmt::format("{:.9g} {:.9g}\n", t_min, d_min)}},
                    {1100, 440});
}

std::string LoadsSection(const run_folder::RunFolder& run) {
  std::string h = "<section id=\"loads\">\n<h2>6. Loads on the occupant</h2>\n";
  const auto& l = run.report.loads;
  if (l) {
    h += fmt::format(
        "<table class=\"facts\"><tr><th>Peak n_z</th><td>{} g</td></tr><tr><th>Peak "
        "n_x</th><td>{} g</td></tr><tr><th>Dynamic Response Index</th><td>{}</td></tr>"
        "<tr><th>Nearest approach to the fin</th><td>{} m at {} s</td></tr></table>\n",
        Num(l->peak_nz_g, 3), Num(l->peak_nx_g, 3), Num(l->dri, 3), Num(l->fin_min_distance_m, 3),
        Num(l->fin_min_t_s, 3));
  } else {
    h += Na("Load summary (report.json: loads)");
  }
  const auto& traj = run.trajectory_final;
  if (!traj || traj->empty())
    return h + Na("Load and fin-distance plots (trajectory_final.csv)") + "</section>\n";
  const TimeRange range = ModelTimeRange(*traj);
  h += LoadPlot(*traj, run.events, range, false);
  h += LoadPlot(*traj, run.events, range, true);
  h += FinPlot(*traj, run.events, range, l);
  return h + "</section>\n";
}

std::string GeneratedAt() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

}  // namespace

std::string RenderCalibrationReport(const run_folder::RunFolder& run) {
  const TimeRange range = FilmTimeRange(run);
  const std::vector<std::string> fits = FitsInOrder(run);
  std::string h;
  h += fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
      "<title>Calibration report: {}</title>\n<style>\n{}</style>\n</head>\n<body>\n",
      HtmlEscape(run.report.case_id), kReportCss);
  h += "<nav><a href=\"#film\">Film against model</a> <a href=\"#residuals\">Residuals</a> "
       "<a href=\"#parameters\">Parameters</a> <a href=\"#effects\">Effects tried</a> "
       "<a href=\"#loads\">Loads</a> <a href=\"#qa\">Film QA</a> <a href=\"#assumptions\">"
       "Assumptions</a> <a href=\"#trace\">Traceability</a></nav>\n";
  h += Header(run);

  h += "<section id=\"run\">\n<h2>1. The run</h2>\n";
  h += EventTable(run);
  h += RailExitState(run);
  h += "</section>\n";
  h += FilmQaSection(run);

  h += "<section id=\"film\">\n<h2>2. Film against model</h2>\n";
  for (const char* channel : kChannels) h += FilmPlot(run, channel, range);
  h += TrajectoryPlot(run);
  h += Frames(run);
  h += "</section>\n";

  h += "<section id=\"residuals\">\n<h2>3. Residuals</h2>\n";
  h += MismatchTable(run);
  if (fits.empty()) {
    h += Na("Residuals (residuals.csv has no rows)");
  } else {
    h += RmsTable(run, fits);
    for (const auto& fit : fits) h += ResidualPlot(run, fit, range);
  }
  h += "</section>\n";

  h += ParametersSection(run);
  h += AssumptionsSection(run);
  h += FilmsSection(run);
  h += EffectsSection(run);
  h += LoadsSection(run);
  h += TraceSection(run);

  h += fmt::format(
      "<footer>\n<div class=\"signoff\"><div>Test engineer: <span "
      "class=\"line\"></span></div><div>Reviewer: <span class=\"line\"></span></div>"
      "<div>Date: <span class=\"line\"></span></div></div>\n<p class=\"note\">Generated by "
      "ejectid report on {} from report.json ({}), residuals.csv, digitised.csv{}{}.</p>\n"
      "</footer>\n</body>\n</html>\n",
      GeneratedAt(), HtmlEscape(run.report.format), run.trajectory_nominal ? ", trajectory_nominal.csv" : "",
      run.trajectory_final ? ", trajectory_final.csv" : "");
  return h;
}

void WriteCalibrationReport(const std::filesystem::path& run_dir) {
  ProgressLine("report", "reading " + run_dir.string());
  const run_folder::RunFolder run = run_folder::ReadRunFolder(run_dir);
  WriteFileAtomically(run_dir / "report.html", RenderCalibrationReport(run));
  ProgressLine("report", "wrote " + (run_dir / "report.html").string());
}

}  // namespace ejectid::reports
