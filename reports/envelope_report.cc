#include "reports/envelope_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "reports/gnuplot.h"
#include "reports/html.h"
#include "reports/report_style.h"
#include "run_folder/run_folder.h"

namespace ejectid::reports {
namespace fs = std::filesystem;

namespace {

constexpr size_t kMaxCurvePoints = 1200;
// Colour-blind-safe qualitative palette; past it, dash types tell curves apart.
const char* const kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a",
                                "#66a61e", "#e6ab02", "#a6761d", "#666666"};

struct Loaded {
  EnvelopeCondition condition;
  std::vector<run_folder::TrajectoryRow> trajectory;
  EnvelopeSummary summary;
};

EnvelopeSummary Summarise(const std::vector<run_folder::TrajectoryRow>& traj) {
  EnvelopeSummary s;
  if (traj.empty()) return s;
  s.apex_z_m = s.lowest_z_m = traj.front().z_m;
  s.fin_min_distance_m = traj.front().fin_distance_m;
  for (const auto& r : traj) {
    if (r.z_m > s.apex_z_m) s.apex_z_m = r.z_m, s.apex_t_s = r.t_s;
    s.lowest_z_m = std::min(s.lowest_z_m, r.z_m);
    if (r.fin_distance_m < s.fin_min_distance_m)
      s.fin_min_distance_m = r.fin_distance_m, s.fin_min_t_s = r.t_s;
    s.max_abs_y_m = std::max(s.max_abs_y_m, std::abs(r.y_m));
    s.peak_nz_g = std::max(s.peak_nz_g, r.nz_g);
    s.peak_dri = std::max(s.peak_dri, r.dri);
  }
  // C starts at z = 0, altitude_m above the ground: it stays clear of the
  // ground from any altitude of at least -lowest z.
  s.min_safe_height_m = std::max(0.0, -s.lowest_z_m);
  return s;
}

std::string Style(size_t i) {
  return fmt::format("lc rgb '{}' dt {} lw 2", kColours[i % std::size(kColours)],
                     1 + i / std::size(kColours));
}

// One curve per condition of `column(row)` against `abscissa(row)`.
template <typename X, typename Y>
std::string SweepPlot(const std::vector<Loaded>& runs, const std::string& id, const std::string& caption,
                      const std::string& xlabel, const std::string& ylabel, X abscissa, Y column) {
  std::vector<PlotData> data;
  std::vector<std::string> plots;
  for (size_t i = 0; i < runs.size(); ++i) {
    const auto& traj = runs[i].trajectory;
    std::string d;
    const size_t step = std::max<size_t>(1, traj.size() / kMaxCurvePoints);
    for (size_t k = 0; k < traj.size(); k += step)
      d += fmt::format("{:.9g} {:.9g}\n", abscissa(traj[k]), column(traj[k]));
    const std::string file = fmt::format("c{}.dat", i);
    data.push_back({file, d});
    plots.push_back(fmt::format("'{}' using 1:2 with lines {} title {}", file, Style(i),
                                GnuplotQuote(runs[i].condition.label)));
  }
  const std::string gp = fmt::format(
      "set xlabel {}\nset ylabel {}\nset grid lc rgb '#e0e0e0'\n"
      "set key outside right top box lc rgb '#c0c0c0'\nplot {}\n",
      GnuplotQuote(xlabel), GnuplotQuote(ylabel), fmt::join(plots, ", \\\n  "));
  return PlotFigure(id, caption, gp, data, {1100, 460});
}

// A summary value against speed, one line per bank angle.
std::string SpeedPlot(const std::vector<Loaded>& runs, const std::string& id, const std::string& caption,
                      const std::string& ylabel, double EnvelopeSummary::*value) {
  std::map<double, std::vector<std::pair<double, double>>> by_bank;
  for (const auto& r : runs)
    by_bank[r.condition.bank_deg].emplace_back(r.condition.speed_mps, r.summary.*value);
  std::vector<PlotData> data;
  std::vector<std::string> plots;
  size_t i = 0;
  for (auto& [bank, points] : by_bank) {
    std::sort(points.begin(), points.end());
    std::string d;
    for (const auto& [speed, v] : points) d += fmt::format("{:.9g} {:.9g}\n", speed, v);
    const std::string file = fmt::format("b{}.dat", i);
    data.push_back({file, d});
    plots.push_back(fmt::format("'{}' using 1:2 with linespoints pt 7 ps 1.2 {} title {}", file, Style(i),
                                GnuplotQuote(fmt::format("bank {:g}°", bank))));
    ++i;
  }
  const std::string gp = fmt::format(
      "set xlabel 'aircraft speed at ejection (m/s)'\nset ylabel {}\nset grid lc rgb '#e0e0e0'\n"
      "set key outside right top box lc rgb '#c0c0c0'\nset offsets graph 0.03, graph 0.03, "
      "graph 0.08, graph 0.05\nplot {}\n",
      GnuplotQuote(ylabel), fmt::join(plots, ", \\\n  "));
  return PlotFigure(id, caption, gp, data, {1100, 460});
}

std::string BandsSection(const fs::path& file) {
  std::string h = "<section id=\"bands\">\n<h2>Dispersion: 5, 50 and 95 % bands</h2>\n";
  const std::vector<run_folder::BandRow> rows = run_folder::ReadBandsCsv(file);
  std::map<std::string, std::string> by_quantity;
  std::vector<std::string> order;
  for (const auto& r : rows) {
    if (!by_quantity.count(r.quantity)) order.push_back(r.quantity);
    by_quantity[r.quantity] += fmt::format("{:.9g} {:.9g} {:.9g} {:.9g}\n", r.t_s, r.p05, r.p50, r.p95);
  }
  if (order.empty()) return h + "<p class=\"na\">bands.csv has no rows: not available.</p>\n</section>\n";
  for (const auto& q : order) {
    const std::string gp = fmt::format(
        "set xlabel 't (s)'\nset ylabel {}\nset grid lc rgb '#e0e0e0'\n"
        "set key outside top horizontal center box lc rgb '#c0c0c0'\n"
        "plot 'band.dat' using 1:2:4 with filledcurves fc rgb '#9ecae1' fs solid 0.6 noborder "
        "title '5–95 %', 'band.dat' using 1:3 with lines lw 2 lc rgb '#08519c' title 'median'\n",
        GnuplotQuote(q));
    h +=
        PlotFigure("band_" + q, fmt::format("{} against time over the sweep: median and the 5–95 % band.", q),
                   gp, {{"band.dat", by_quantity[q]}}, {1100, 420});
  }
  return h + "</section>\n";
}

// Each condition's band of `quantity` (bands_csv) over the draws, one
// colour per condition, its median as a line.
std::string ConditionBandsPlot(const std::vector<Loaded>& runs, const std::string& quantity,
                               const std::string& ylabel) {
  std::vector<PlotData> data;
  std::vector<std::string> plots;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (runs[i].condition.bands_csv.empty()) continue;
    std::string d;
    for (const auto& r : run_folder::ReadBandsCsv(runs[i].condition.bands_csv))
      if (r.quantity == quantity)
        d += fmt::format("{:.9g} {:.9g} {:.9g} {:.9g}\n", r.t_s, r.p05, r.p50, r.p95);
    const std::string file = fmt::format("band{}.dat", i);
    data.push_back({file, d});
    const char* colour = kColours[i % std::size(kColours)];
    plots.push_back(
        fmt::format("'{}' using 1:2:4 with filledcurves fc rgb '{}' fs transparent solid "
                    "0.25 noborder notitle",
                    file, colour));
    plots.push_back(fmt::format("'{}' using 1:3 with lines {} title {}", file, Style(i),
                                GnuplotQuote(runs[i].condition.label)));
  }
  const std::string gp = fmt::format(
      "set xlabel 't (s)'\nset ylabel {}\nset grid lc rgb '#e0e0e0'\n"
      "set key outside right top box lc rgb '#c0c0c0'\nplot {}\n",
      GnuplotQuote(ylabel), fmt::join(plots, ", \\\n  "));
  return PlotFigure("condition_bands_" + quantity,
                    fmt::format("{} against time per condition: median of the draws and its 5–95 % "
                                "band (parameter uncertainty only).",
                                ylabel),
                    gp, data, {1100, 460});
}

}  // namespace

EnvelopeSummary SummariseTrajectory(const fs::path& trajectory_csv) {
  return Summarise(run_folder::ReadTrajectoryCsv(trajectory_csv));
}

void WriteEnvelopeReport(const fs::path& dir, const std::vector<EnvelopeCondition>& conditions) {
  if (conditions.empty()) throw InputError(dir.string(), "no flight conditions to report");
  std::vector<Loaded> runs;
  for (const auto& c : conditions) {
    Loaded l{c, run_folder::ReadTrajectoryCsv(c.trajectory_csv), {}};
    if (l.trajectory.empty()) throw InputError(c.trajectory_csv.string(), "no rows");
    l.summary = Summarise(l.trajectory);
    runs.push_back(std::move(l));
  }
  std::string h = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<title>Ejection envelope</title>\n<style>\n{}</style>\n</head>\n<body>\n"
      "<header>\n<h1>Ejection envelope: {} flight conditions</h1>\n</header>\n",
      kReportCss, runs.size());

  h += "<section id=\"summary\">\n<h2>Summary</h2>\n<table class=\"num\"><tr><th>Condition</th>"
       "<th>Speed (m/s)</th><th>Bank (°)</th><th>Altitude (m)</th><th>Apex z (m)</th>"
       "<th>Lowest z (m)</th><th>Minimum safe height (m)</th><th>Fin clearance (m)</th>"
       "<th>|y| max (m)</th><th>Peak n_z (g)</th><th>Peak DRI</th><th>Clear of the ground</th>"
       "</tr>\n";
  for (const auto& r : runs) {
    const EnvelopeSummary& s = r.summary;
    const bool clear = r.condition.altitude_m >= s.min_safe_height_m;
    h += fmt::format(
        "<tr><td class=\"text\">{}</td><td>{:.0f}</td><td>{:.0f}</td><td>{:.1f}</td>"
        "<td>{:.1f}</td><td>{:.1f}</td><td>{:.1f}</td><td>{:.2f} at {:.2f} s</td><td>{:.2f}</td>"
        "<td>{:.1f}</td><td>{:.1f}</td><td>{}</td></tr>\n",
        HtmlEscape(r.condition.label), r.condition.speed_mps, r.condition.bank_deg, r.condition.altitude_m,
        s.apex_z_m, s.lowest_z_m, s.min_safe_height_m, s.fin_min_distance_m, s.fin_min_t_s, s.max_abs_y_m,
        s.peak_nz_g, s.peak_dri, clear ? "yes" : "<b>no</b>");
  }
  h += "</table>\n<p class=\"note\">Minimum safe height: the height above the ground C0 must "
       "have at ignition for point C to stay above the ground over the simulated time.</p>\n"
       "</section>\n";

  h += "<section id=\"trajectories\">\n<h2>Trajectories</h2>\n";
  h += SweepPlot(
      runs, "envelope_zx", "Trajectory z(x) of point C for each flight condition.", "x (m), world, + forward",
      "z (m), up", [](const run_folder::TrajectoryRow& r) { return r.x_m; },
      [](const run_folder::TrajectoryRow& r) { return r.z_m; });
  h += SweepPlot(
      runs, "envelope_pitch", "Seat pitch θ against time for each flight condition.", "t (s)",
      "pitch θ (deg)", [](const run_folder::TrajectoryRow& r) { return r.t_s; },
      [](const run_folder::TrajectoryRow& r) { return r.theta_deg; });
  h += SweepPlot(
      runs, "envelope_fin", "Distance from the seat to the fin against time.", "t (s)",
      "distance to the fin (m)", [](const run_folder::TrajectoryRow& r) { return r.t_s; },
      [](const run_folder::TrajectoryRow& r) { return r.fin_distance_m; });
  h += SweepPlot(
      runs, "envelope_lateral", "Lateral deviation y of point C against time (+ to the left).", "t (s)",
      "y (m)", [](const run_folder::TrajectoryRow& r) { return r.t_s; },
      [](const run_folder::TrajectoryRow& r) { return r.y_m; });
  h += "</section>\n<section id=\"heights\">\n<h2>Apex and minimum safe height</h2>\n";
  h += SpeedPlot(runs, "envelope_apex", "Apex height of point C against speed, per bank angle.", "apex z (m)",
                 &EnvelopeSummary::apex_z_m);
  h += SpeedPlot(runs, "envelope_min_safe_height", "Minimum safe height against speed, per bank angle.",
                 "minimum safe height (m)", &EnvelopeSummary::min_safe_height_m);
  h += "</section>\n";
  if (std::any_of(runs.begin(), runs.end(), [](const Loaded& l) { return !l.condition.bands_csv.empty(); })) {
    h += "<section id=\"condition_bands\">\n<h2>Bands of the drawn parameter sets</h2>\n";
    h += ConditionBandsPlot(runs, "z_m", "z (m)");
    h += ConditionBandsPlot(runs, "theta_deg", "pitch θ (deg)");
    h += ConditionBandsPlot(runs, "fin_distance_m", "distance to the fin (m)");
    h += "</section>\n";
  }
  if (fs::exists(dir / "bands.csv")) h += BandsSection(dir / "bands.csv");
  h += "</body>\n</html>\n";
  WriteFileAtomically(dir / "envelope.html", h);
}

}  // namespace ejectid::reports
