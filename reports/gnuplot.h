#pragma once
// Plots for the reports come from gnuplot run as a subprocess: each plot is
// a script plus its data files, written to a fresh temporary folder, and
// comes back as SVG text (vector, so it prints sharply and embeds in a
// self-contained HTML file).

#include <stdexcept>
#include <string>
#include <vector>

namespace ejectid::reports {

// A data file the script reads by its bare name (it runs in the folder).
struct PlotData {
  std::string name;
  std::string contents;
};

struct PlotSize {
  int width_px = 1000;
  int height_px = 420;
};

class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Renders `script` with gnuplot's svg terminal (set up here: size, font,
// white background, no enhanced text so that names like T_I_N print as
// written). The gnuplot binary is $EJECTID_GNUPLOT, else `gnuplot` on PATH.
// Throws PlotError with gnuplot's messages when it fails or writes nothing.
std::string RenderSvg(const std::string& script, const std::vector<PlotData>& data, PlotSize size);

// One plot as an HTML <figure>: an <img data-plot="id"> holding the SVG as
// a data: URI (isolated from the page's ids and styles, drawn without any
// network), or a visible note naming the failure when gnuplot could not
// draw it, so that the rest of a report still stands.
std::string PlotFigure(const std::string& id, const std::string& caption, const std::string& script,
                       const std::vector<PlotData>& data, PlotSize size);

// A gnuplot single-quoted string literal ('' escapes a quote).
std::string GnuplotQuote(const std::string& text);

}  // namespace ejectid::reports
