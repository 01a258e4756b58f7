#include "reports/simulation_report.h"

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

constexpr size_t kMaxCurvePoints = 1500;

using Bands = std::map<std::string, std::vector<run_folder::BandRow>>;  // by quantity

// A quantity of the run against time, the band of the draws behind it
// when bands.csv has that quantity.
struct Curve {
  std::string title;
  double (*value)(const run_folder::TrajectoryRow&);
  std::string band;  // bands.csv's quantity; empty: none
};

std::string CurveData(const std::vector<run_folder::TrajectoryRow>& traj,
                      double (*x)(const run_folder::TrajectoryRow&),
                      double (*y)(const run_folder::TrajectoryRow&)) {
  std::string d;
  const size_t step = std::max<size_t>(1, traj.size() / kMaxCurvePoints);
  for (size_t k = 0; k < traj.size(); k += step) {
    const double v = y(traj[k]);
    // A blank (under the parachute, attitude not modelled) breaks the line.
    d += std::isfinite(v) ? fmt::format("{:.9g} {:.9g}\n", x(traj[k]), v) : std::string("\n");
  }
  return d;
}

std::string TimePlot(const std::vector<run_folder::TrajectoryRow>& traj, const Bands& bands,
                     const std::string& id, const std::string& caption, const std::string& ylabel,
                     const std::vector<Curve>& curves) {
  const char* const colours[] = {"#08519c", "#d95f02", "#1b9e77"};
  std::vector<PlotData> data;
  std::vector<std::string> plots;
  for (size_t i = 0; i < curves.size(); ++i) {
    const Curve& c = curves[i];
    const auto b = c.band.empty() ? bands.end() : bands.find(c.band);
    if (b != bands.end()) {
      std::string d;
      for (const auto& r : b->second) d += fmt::format("{:.9g} {:.9g} {:.9g}\n", r.t_s, r.p05, r.p95);
      const std::string file = fmt::format("band{}.dat", i);
      data.push_back({file, d});
      plots.push_back(
          fmt::format("'{}' using 1:2:3 with filledcurves fc rgb '{}' fs transparent "
                      "solid 0.25 noborder title {}",
                      file, colours[i % 3], GnuplotQuote(c.title + ": 5–95 % band")));
    }
    const std::string file = fmt::format("c{}.dat", i);
    data.push_back({file, CurveData(
                              traj, [](const run_folder::TrajectoryRow& r) { return r.t_s; }, c.value)});
    plots.push_back(fmt::format("'{}' using 1:2 with lines lw 2 lc rgb '{}' title {}", file, colours[i % 3],
                                GnuplotQuote(c.title)));
  }
  const std::string gp = fmt::format(
      "set xlabel 't (s)'\nset ylabel {}\nset grid lc rgb '#e0e0e0'\n"
      "set key outside top horizontal center box lc rgb '#c0c0c0'\nplot {}\n",
      GnuplotQuote(ylabel), fmt::join(plots, ", \\\n  "));
  return PlotFigure(id, caption, gp, data, {1100, 420});
}

std::string TrajectoryPlot(const std::vector<run_folder::TrajectoryRow>& traj, const Bands& bands) {
  std::vector<PlotData> data = {{"zx.dat", CurveData(
                                               traj, [](const run_folder::TrajectoryRow& r) { return r.x_m; },
                                               [](const run_folder::TrajectoryRow& r) { return r.z_m; })}};
  std::string plot = "'zx.dat' using 1:2 with lines lw 2 lc rgb '#08519c' title 'point C'";
  const auto bx = bands.find("x_m"), bz = bands.find("z_m");
  if (bx != bands.end() && bz != bands.end() && bx->second.size() == bz->second.size()) {
    std::string d;  // the 5 % and 95 % corners at each time: the band's spread in the plane
    for (size_t i = 0; i < bx->second.size(); ++i)
      d += fmt::format("{:.9g} {:.9g}\n{:.9g} {:.9g}\n", bx->second[i].p05, bz->second[i].p05,
                       bx->second[i].p95, bz->second[i].p95);
    data.push_back({"spread.dat", d});
    plot = "'spread.dat' using 1:2 with dots lc rgb '#9ecae1' title 'draws: 5 % and 95 % of x, z', " + plot;
  }
  const std::string gp =
      "set xlabel 'x (m), world, + forward'\nset ylabel 'z (m), up'\nset size ratio -1\n"
      "set grid lc rgb '#e0e0e0'\nset key outside top horizontal center box lc rgb '#c0c0c0'\nplot " +
      plot + "\n";
  return PlotFigure("sim_zx", "Trajectory z(x) of point C (equal scales).", gp, data, {1100, 520});
}

std::string EventTable(const std::vector<run_folder::Event>& events) {
  std::string h = "<table class=\"num\"><tr><th>Event</th><th>t (s)</th></tr>\n";
  for (const auto& e : events)
    h += fmt::format("<tr><td class=\"text\">{}</td><td>{:.4f}</td></tr>\n", HtmlEscape(e.event), e.t_s);
  return h + "</table>\n";
}

}  // namespace

void WriteSimulationReport(const fs::path& dir, const SimulationFacts& f) {
  const std::vector<run_folder::TrajectoryRow> traj = run_folder::ReadTrajectoryCsv(dir / "trajectory.csv");
  if (traj.empty()) throw InputError((dir / "trajectory.csv").string(), "no rows");
  Bands bands;
  const bool with_bands = fs::exists(dir / "bands.csv");
  if (with_bands)
    for (const auto& r : run_folder::ReadBandsCsv(dir / "bands.csv")) bands[r.quantity].push_back(r);
  double peak_nz = 0, peak_dri = 0, apex = traj.front().z_m;
  for (const auto& r : traj) {
    peak_nz = std::max(peak_nz, std::abs(r.nz_g));
    peak_dri = std::max(peak_dri, r.dri);
    apex = std::max(apex, r.z_m);
  }
  std::string h = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<title>Forward simulation: {}</title>\n<style>\n{}</style>\n</head>\n<body>\n"
      "<header>\n<h1>Forward simulation: {}</h1>\n</header>\n",
      HtmlEscape(f.seat), kReportCss, HtmlEscape(f.seat));
  h += fmt::format(
      "<section id=\"conditions\">\n<h2>Conditions</h2>\n<table class=\"facts\">"
      "<tr><th>Seat</th><td>{}</td></tr><tr><th>Parameters</th><td>{}</td></tr>"
      "<tr><th>Flight</th><td>{:.1f} m/s, bank {:.0f}°, headwind {:.1f} m/s, C0 {:.1f} m above the "
      "ground</td></tr>"
      "<tr><th>Bands</th><td>{}</td></tr>"
      "<tr><th>Apex of C</th><td>{:.2f} m</td></tr><tr><th>Peak |n_z|</th><td>{:.1f} g</td></tr>"
      "<tr><th>Peak DRI</th><td>{:.1f}</td></tr></table>\n",
      HtmlEscape(f.seat), HtmlEscape(f.params), f.speed_mps, f.bank_deg, f.wind_mps, f.altitude_m,
      with_bands ? "5–95 % over the parameter draws (bands.csv; parameter uncertainty only)" +
                       (f.bands_note.empty() ? "" : "; " + HtmlEscape(f.bands_note))
                 : std::string("none (simulate --params fitted.json --samples N draws them)"),
      apex, peak_nz, peak_dri);
  h += EventTable(fs::exists(dir / "events.csv") ? run_folder::ReadEventsCsv(dir / "events.csv")
                                                 : std::vector<run_folder::Event>{}) +
       "</section>\n";
  h += "<section id=\"trajectory\">\n<h2>Trajectory</h2>\n" + TrajectoryPlot(traj, bands);
  h += TimePlot(traj, bands, "sim_x", "x of point C against time.", "x (m)",
                {{"x", [](const run_folder::TrajectoryRow& r) { return r.x_m; }, "x_m"}});
  h += TimePlot(traj, bands, "sim_z", "z of point C against time.", "z (m)",
                {{"z", [](const run_folder::TrajectoryRow& r) { return r.z_m; }, "z_m"}});
  h += TimePlot(traj, bands, "sim_pitch", "Seat pitch θ against time (blank under the parachute).",
                "pitch θ (deg)",
                {{"θ", [](const run_folder::TrajectoryRow& r) { return r.theta_deg; }, "theta_deg"}});
  h += "</section>\n<section id=\"loads\">\n<h2>Loads on the occupant</h2>\n";
  h += TimePlot(traj, bands, "sim_loads", "Specific force along the seat's axes, in g.", "n (g)",
                {{"n_z (spine)", [](const run_folder::TrajectoryRow& r) { return r.nz_g; }, "nz_g"},
                 {"n_x (chest)", [](const run_folder::TrajectoryRow& r) { return r.nx_g; }, "nx_g"}});
  h += TimePlot(traj, bands, "sim_dri", "Dynamic response index of the spine.", "DRI",
                {{"DRI", [](const run_folder::TrajectoryRow& r) { return r.dri; }, ""}});
  h += "</section>\n</body>\n</html>\n";
  WriteFileAtomically(dir / "simulation.html", h);
}

}  // namespace ejectid::reports
