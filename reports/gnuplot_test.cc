#include "reports/gnuplot.h"

#include <gtest/gtest.h>
#include <stdlib.h>

namespace ejectid::reports {
namespace {

TEST(RenderSvgTest, DrawsDataFromItsFiles) {
  const std::string svg = RenderSvg("plot 'd.dat' using 1:2 with lines title 'T_I_N'",
                                    {{"d.dat", "0 0\n1 1\n2 4\n"}}, {400, 300});
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("width=\"400\""), std::string::npos);
  EXPECT_NE(svg.find("<path"), std::string::npos);
  // noenhanced: underscores print as written, not as subscripts.
  EXPECT_NE(svg.find("T_I_N"), std::string::npos);
}

TEST(RenderSvgTest, GnuplotErrorsAreReported) {
  try {
    RenderSvg("plot 'missing.dat' using 1:2", {}, {400, 300});
    ADD_FAILURE() << "no error for a missing data file";
  } catch (const PlotError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.dat"), std::string::npos) << e.what();
  }
}

TEST(RenderSvgTest, MissingGnuplotIsNamed) {
  setenv("EJECTID_GNUPLOT", "/nonexistent/gnuplot", 1);
  try {
    RenderSvg("plot x", {}, {400, 300});
    ADD_FAILURE() << "no error without gnuplot";
  } catch (const PlotError& e) {
    EXPECT_NE(std::string(e.what()).find("gnuplot not found"), std::string::npos) << e.what();
  }
  // A plot that cannot be drawn becomes a visible note, not a broken image.
  const std::string html = PlotFigure("p", "a caption", "plot x", {}, {400, 300});
  EXPECT_EQ(html.find("data-plot"), std::string::npos);
  EXPECT_NE(html.find("Plot not drawn"), std::string::npos);
  unsetenv("EJECTID_GNUPLOT");
}

TEST(GnuplotQuoteTest, QuotesCannotEndTheString) {
  EXPECT_EQ(GnuplotQuote("pilot's seat"), "'pilot''s seat'");
  EXPECT_EQ(GnuplotQuote("a\nplot"), "'a plot'");
}

}  // namespace
}  // namespace ejectid::reports
