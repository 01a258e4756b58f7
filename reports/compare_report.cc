#include "reports/compare_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "common/atomic_write.h"
#include "reports/gnuplot.h"
#include "reports/html.h"
#include "reports/report_style.h"
#include "run_folder/run_folder.h"

namespace ejectid::reports {
namespace fs = std::filesystem;

namespace {

constexpr size_t kMaxCurvePoints = 1500;
const char* const kColourA = "#08519c";
const char* const kColourB = "#d95f02";

std::string Num(double v, int significant = 4) {
  if (!std::isfinite(v)) return "–";
  return fmt::format("{:.{}g}", v, significant);
}

// Each parameter fitted in both runs: values, sigmas and B - A in the
// combined sigma sqrt(sA² + sB²) (the runs taken as independent).
std::string ParameterTable(const run_folder::RunReport& a, const run_folder::RunReport& b) {
  std::map<std::string, const run_folder::ParameterEstimate*> in_b;
  for (const auto& p : b.parameters) in_b[p.name] = &p;
  std::string h =
      "<table class=\"num\"><tr><th>Parameter</th><th>Unit</th><th>A</th><th>σ A</th>"
      "<th>B</th><th>σ B</th><th>B − A</th><th>In combined σ</th></tr>\n";
  std::vector<std::string> only_a;
  for (const auto& pa : a.parameters) {
    const auto it = in_b.find(pa.name);
    if (it == in_b.end()) {
      only_a.push_back(pa.name);
      continue;
    }
    const auto& pb = *it->second;
    const double sa = pa.sigma.value_or(NAN), sb = pb.sigma.value_or(NAN);
    const double d = pb.value - pa.value, s = std::hypot(sa, sb);
    const double in_sigma = s > 0 ? d / s : NAN;
    h += fmt::format(
        "<tr{}><td class=\"text\">{}</td><td class=\"text\">{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
        std::abs(in_sigma) >= 3 ? " class=\"undetermined\"" : "", HtmlEscape(pa.name), HtmlEscape(pa.unit),
        Num(pa.value, 6), Num(sa, 3), Num(pb.value, 6), Num(sb, 3), Num(d, 3),
        std::isfinite(in_sigma) ? fmt::format("{:+.1f} σ", in_sigma) : "–");
    in_b.erase(it);
  }
  h += "</table>\n";
  std::vector<std::string> only_b;
  for (const auto& [name, p] : in_b) only_b.push_back(name);
  if (!only_a.empty() || !only_b.empty())
    h += fmt::format(
        "<p class=\"note\">Fitted in A only: {}. Fitted in B only: {}. Rows of 3 σ or "
        "more are shaded.</p>\n",
        only_a.empty() ? "none" : HtmlEscape(fmt::format("{}", fmt::join(only_a, ", "))),
        only_b.empty() ? "none" : HtmlEscape(fmt::format("{}", fmt::join(only_b, ", "))));
  return h;
}

std::string Curve(const std::vector<run_folder::TrajectoryRow>& traj,
                  double (*x)(const run_folder::TrajectoryRow&),
                  double (*y)(const run_folder::TrajectoryRow&)) {
  std::string d;
  const size_t step = std::max<size_t>(1, traj.size() / kMaxCurvePoints);
  for (size_t k = 0; k < traj.size(); k += step)
    d += std::isfinite(y(traj[k])) ? fmt::format("{:.9g} {:.9g}\n", x(traj[k]), y(traj[k])) : "\n";
  return d;
}

std::string OverlayPlot(const std::string& id, const std::string& caption, const std::string& xlabel,
                        const std::string& ylabel, const std::string& data_a, const std::string& data_b,
                        const std::string& style, const std::string& extra = "") {
  const std::string gp = fmt::format(
      "set xlabel {}\nset ylabel {}\n{}set grid lc rgb '#e0e0e0'\n"
      "set key outside top horizontal center box lc rgb '#c0c0c0'\n"
      "plot 'a.dat' using 1:2 with {} lc rgb '{}' title 'A', 'b.dat' using 1:2 with {} lc rgb '{}' title "
      "'B'\n",
      GnuplotQuote(xlabel), GnuplotQuote(ylabel), extra, style, kColourA, style, kColourB);
  return PlotFigure(id, caption, gp, {{"a.dat", data_a}, {"b.dat", data_b}}, {1100, 440});
}

std::string TrajectoriesSection(const run_folder::RunFolder& a, const run_folder::RunFolder& b) {
  std::string h = "<section id=\"trajectories\">\n<h2>Final trajectories</h2>\n";
  if (!a.trajectory_final || !b.trajectory_final)
    return h +
           "<p class=\"na\">Final trajectories (trajectory_final.csv of both runs): not "
           "available.</p>\n</section>\n";
  const auto& ta = *a.trajectory_final;
  const auto& tb = *b.trajectory_final;
  using Row = run_folder::TrajectoryRow;
  auto x = [](const Row& r) { return r.x_m; };
  auto z = [](const Row& r) { return r.z_m; };
  auto t = [](const Row& r) { return r.t_s; };
  auto th = [](const Row& r) { return r.theta_deg; };
  h += OverlayPlot("compare_zx", "Trajectory z(x) of point C under each run's final fit.", "x (m)", "z (m)",
                   Curve(ta, x, z), Curve(tb, x, z), "lines lw 2", "set size ratio -1\n");
  h += OverlayPlot("compare_pitch", "Seat pitch θ against time under each run's final fit.", "t (s)",
                   "pitch θ (deg)", Curve(ta, t, th), Curve(tb, t, th), "lines lw 2");
  return h + "</section>\n";
}

std::string ResidualData(const run_folder::RunFolder& run, const std::string& channel) {
  std::string d;
  for (const auto& r : run.residuals)
    if (r.fit == "final" && r.channel == channel) d += fmt::format("{:.9g} {:.9g}\n", r.t_s, r.standardised);
  return d;
}

std::string ResidualsSection(const run_folder::RunFolder& a, const run_folder::RunFolder& b) {
  std::string h = "<section id=\"residuals\">\n<h2>Standardised residuals of the final fits</h2>\n";
  const std::pair<const char*, const char*> channels[] = {{"x_m", "x"}, {"z_m", "z"}, {"theta_deg", "θ"}};
  for (const auto& [channel, label] : channels)
    h += OverlayPlot(std::string("compare_residuals_") + channel,
                     fmt::format("Standardised residual of {} (residual/σ), final fit of each run.", label),
                     "t (s)", "residual / σ", ResidualData(a, channel), ResidualData(b, channel),
                     "points pt 7 ps 0.4");
  return h + "</section>\n";
}

std::string RunFacts(const char* label, const run_folder::RunFolder& run) {
  const auto& r = run.report;
  return fmt::format("<tr><th>{}</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", label,
                     HtmlEscape(run.dir.string()), HtmlEscape(r.case_id), HtmlEscape(r.seat),
                     r.outcome.empty() ? std::string("–") : HtmlEscape(r.outcome));
}

}  // namespace

void WriteCompareReport(const fs::path& run_a, const fs::path& run_b, const fs::path& page) {
  const run_folder::RunFolder a = run_folder::ReadRunFolder(run_a);
  const run_folder::RunFolder b = run_folder::ReadRunFolder(run_b);
  std::string h = fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
      "<title>Comparison: {} and {}</title>\n<style>\n{}</style>\n</head>\n<body>\n"
      "<header>\n<h1>Two runs compared</h1>\n</header>\n",
      HtmlEscape(a.report.case_id), HtmlEscape(b.report.case_id), kReportCss);
  h += "<section id=\"runs\">\n<h2>The runs</h2>\n<table><tr><th></th><th>Run folder</th><th>Case</th>"
       "<th>Seat</th><th>Diagnosis</th></tr>\n" +
       RunFacts("A", a) + RunFacts("B", b) + "</table>\n</section>\n";
  h += "<section id=\"parameters\">\n<h2>Parameters</h2>\n" + ParameterTable(a.report, b.report) +
       "</section>\n";
  h += TrajectoriesSection(a, b);
  h += ResidualsSection(a, b);
  h += "</body>\n</html>\n";
  WriteFileAtomically(page, h);
}

}  // namespace ejectid::reports
