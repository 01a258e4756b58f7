// End to end: a synthetic run folder -> report.html -> headless Chromium.
// A report whose plots do not draw (broken data: URI, blank SVG, layout
// that hides them) is worthless to the reviewer even if the HTML looks
// right, so this test looks at pixels. It needs Chromium (Debian's
// `chromium`); without it the test is skipped, saying so.
//
// Set EJECTID_KEEP_SCREENSHOTS=<folder> to keep the screenshot and report.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "reports/calibration_report.h"
#include "reports/envelope_report.h"
#include "reports/simulation_report.h"
#include "reports/testing/synthetic_run.h"

namespace ejectid {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kWindowWidth = 1200;

std::string FindChromium() {
  if (const char* env = std::getenv("EJECTID_CHROMIUM"); env && *env) return env;
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':'))
    for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
      const fs::path candidate = fs::path(dir) / name;
      if (access(candidate.c_str(), X_OK) == 0) return candidate.string();
    }
  return "";
}

std::string Read(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  double Luminance(int u, int v) const {
    const uint8_t* p = &rgb[(static_cast<size_t>(v) * width + u) * 3];
    return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
  }
};

uint32_t Be32(const std::string& s, size_t at) {
  return static_cast<uint32_t>(static_cast<uint8_t>(s[at])) << 24 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[at + 1])) << 16 |
         static_cast<uint32_t>(static_cast<uint8_t>(s[at + 2])) << 8 | static_cast<uint8_t>(s[at + 3]);
}

// Chromium's screenshots: 8-bit RGB or RGBA, not interlaced.
Image DecodePng(const std::string& png) {
  if (png.size() < 8 || png.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) throw std::runtime_error("not a PNG");
  Image img;
  int channels = 0;
  std::string idat;
  for (size_t at = 8; at + 8 <= png.size();) {
    const uint32_t length = Be32(png, at);
    const std::string type = png.substr(at + 4, 4);
    if (type == "IHDR") {
      img.width = static_cast<int>(Be32(png, at + 8));
      img.height = static_cast<int>(Be32(png, at + 12));
      const int depth = static_cast<uint8_t>(png[at + 16]);
      const int color = static_cast<uint8_t>(png[at + 17]);
      if (depth != 8 || (color != 2 && color != 6) || png[at + 20] != 0)
        throw std::runtime_error(fmt::format("unsupported PNG: depth {} colour {}", depth, color));
      channels = color == 6 ? 4 : 3;
    } else if (type == "IDAT") {
      idat += png.substr(at + 8, length);
    }
    at += 12 + length;
  }
  const size_t stride = static_cast<size_t>(img.width) * channels;
  std::vector<uint8_t> raw((stride + 1) * img.height);
  uLongf raw_size = raw.size();
  if (uncompress(raw.data(), &raw_size, reinterpret_cast<const Bytef*>(idat.data()), idat.size()) != Z_OK ||
      raw_size != raw.size())
    throw std::runtime_error("PNG data does not inflate");
  std::vector<uint8_t> pixels(stride * img.height);
  for (int v = 0; v < img.height; ++v) {
    const uint8_t filter = raw[v * (stride + 1)];
    const uint8_t* in = &raw[v * (stride + 1) + 1];
    uint8_t* out = &pixels[v * stride];
    const uint8_t* up = v ? &pixels[(v - 1) * stride] : nullptr;
    for (size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<size_t>(channels) ? out[i - channels] : 0;
      const int b = up ? up[i] : 0;
      const int c = up && i >= static_cast<size_t>(channels) ? up[i - channels] : 0;
      int predictor = 0;
      switch (filter) {
        case 0:
          predictor = 0;
          break;
        case 1:
          predictor = a;
          break;
        case 2:
          predictor = b;
          break;
        case 3:
          predictor = (a + b) / 2;
          break;
        case 4: {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          predictor = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
          break;
        }
        default:
          throw std::runtime_error("bad PNG filter");
      }
      out[i] = static_cast<uint8_t>(in[i] + predictor);
    }
  }
  img.rgb.resize(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t p = 0; p < static_cast<size_t>(img.width) * img.height; ++p)
    for (int k = 0; k < 3; ++k) img.rgb[p * 3 + k] = pixels[p * channels + k];
  return img;
}

class ReportInChromiumTest : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = FindChromium();
    if (chromium_.empty())
      GTEST_SKIP() << "chromium is not installed (apt-get install chromium); the report's "
                      "rendering is not checked";
    std::string pattern = (fs::temp_directory_path() / "ejectid-chromium-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }

  // Runs headless Chromium on `page` with `mode` (--dump-dom or
  // --screenshot=...); returns its stdout.
  std::string RunChromium(const fs::path& page, const std::string& mode, int height) {
    const fs::path profile = dir_ / fmt::format("profile-{}", runs_++);
    fs::create_directories(profile);
    const std::string command = fmt::format(
        "timeout 180 '{}' --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
        "--disable-background-networking --disable-component-update --disable-sync "
        "--hide-scrollbars --force-device-scale-factor=1 --virtual-time-budget=10000 "
        "--user-data-dir='{}' --window-size={},{} {} 'file://{}' 2>'{}'",
        chromium_, profile.string(), kWindowWidth, height, mode, page.string(),
        (dir_ / "chromium.log").string());
    FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) throw std::runtime_error("cannot run chromium");
    std::string out;
    char buf[65536];
    for (size_t n; (n = fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
    const int status = pclose(pipe);
    if (status != 0)
      throw std::runtime_error(fmt::format("chromium failed ({}): {}", status, Read(dir_ / "chromium.log")));
    return out;
  }

  void CheckEveryPlotDraws(const fs::path& page, int min_plots, size_t frames, const std::string& keep_as);

  std::string chromium_;
  fs::path dir_;
  int runs_ = 0;
};

// Where the browser laid out each plot and frame, and whether it decoded
// it: a copy of the report with a probe script appended (after the content,
// so the layout is the same as the report's own).
std::string ProbeLayout(const std::string& html) {
  static const char kProbe[] = R"js(<script>
window.addEventListener('load', () => {
  const items = [...document.querySelectorAll('img[data-plot], img[data-frame]')].map(e => {
    const b = e.getBoundingClientRect();
    return {id: e.dataset.plot || e.dataset.frame, x: b.left + scrollX, y: b.top + scrollY,
            w: b.width, h: b.height, natural: e.naturalWidth, complete: e.complete};
  });
  const p = document.createElement('pre');
  p.id = 'probe';
  p.style.display = 'none';
  p.textContent = JSON.stringify({height: document.documentElement.scrollHeight, items});
  document.body.appendChild(p);
});
</script>)js";
  std::string probe = html;
  probe.insert(probe.rfind("</body>"), kProbe);
  return probe;
}

// Renders `page` and checks that each of its plots and frames is
// laid out at a readable size, decoded, and has visibly drawn.
void ReportInChromiumTest::CheckEveryPlotDraws(const fs::path& page, int min_plots, size_t frames,
                                               const std::string& keep_as) {
  const std::string html = Read(page);
  std::ofstream(dir_ / "probe.html", std::ios::binary) << ProbeLayout(html);

  const std::string dom = RunChromium(dir_ / "probe.html", "--dump-dom", 2000);
  const std::string open_tag = "<pre id=\"probe\" style=\"display: none;\">";
  const size_t begin = dom.find(open_tag);
  ASSERT_NE(begin, std::string::npos) << "the probe did not run; chromium printed:\n" << dom.substr(0, 2000);
  const size_t end = dom.find("</pre>", begin);
  const json layout = json::parse(dom.substr(begin + open_tag.size(), end - begin - open_tag.size()));
  const int height = layout.at("height").get<int>();
  ASSERT_GT(height, 2000);

  int plots_in_html = 0;
  for (size_t at = html.find("data-plot=\""); at != std::string::npos; at = html.find("data-plot=\"", at + 1))
    ++plots_in_html;
  ASSERT_GE(plots_in_html, min_plots);
  ASSERT_EQ(layout.at("items").size(), static_cast<size_t>(plots_in_html) + frames)
      << "every plot and frame is laid out";

  const fs::path shot = dir_ / (keep_as + ".png");
  RunChromium(page, fmt::format("--screenshot='{}'", shot.string()), height);
  const Image img = DecodePng(Read(shot));
  ASSERT_EQ(img.width, kWindowWidth);
  ASSERT_GE(img.height, height);
  if (const char* keep = std::getenv("EJECTID_KEEP_SCREENSHOTS"); keep && *keep) {
    fs::create_directories(keep);
    fs::copy_file(shot, fs::path(keep) / (keep_as + ".png"), fs::copy_options::overwrite_existing);
    fs::copy_file(page, fs::path(keep) / (keep_as + ".html"), fs::copy_options::overwrite_existing);
  }

  for (const json& item : layout.at("items")) {
    const std::string id = item.at("id").get<std::string>();
    EXPECT_TRUE(item.at("complete").get<bool>()) << id;
    EXPECT_GT(item.at("natural").get<int>(), 0) << id << " did not decode";
    // Inset by a few pixels so the image's own border does not count.
    const int x0 = static_cast<int>(std::ceil(item.at("x").get<double>())) + 3;
    const int y0 = static_cast<int>(std::ceil(item.at("y").get<double>())) + 3;
    const int x1 =
        std::min(img.width, static_cast<int>(item.at("x").get<double>() + item.at("w").get<double>()) - 3);
    const int y1 =
        std::min(img.height, static_cast<int>(item.at("y").get<double>() + item.at("h").get<double>()) - 3);
    ASSERT_GT(x1 - x0, 200) << id << " is too narrow to read";
    ASSERT_GT(y1 - y0, 150) << id << " is too short to read";
    double sum = 0, sum2 = 0;
    long dark = 0, n = 0;
    for (int v = y0; v < y1; ++v)
      for (int u = x0; u < x1; ++u) {
        const double l = img.Luminance(u, v);
        sum += l;
        sum2 += l * l;
        dark += l < 160;
        ++n;
      }
    const double mean = sum / n, variance = sum2 / n - mean * mean;
    // A drawn plot has axes, tick labels and curves: dark pixels and a
    // clear spread; a blank or failed one has neither. (A sparse plot, the
    // film's dots alone on a tall frame, has under 1 % dark pixels; what is
    // drawn inside each plot is checked in calibration_report_test.)
    EXPECT_GT(variance, 100.0) << id << ": region looks blank (variance " << variance << ")";
    EXPECT_GT(static_cast<double>(dark) / n, 0.003) << id << ": almost nothing drawn";
  }
}

TEST_F(ReportInChromiumTest, EveryPlotDraws) {
  const fs::path run = dir_ / "run";
  reports::testing::WriteSyntheticRun(run);
  reports::WriteCalibrationReport(run);
  CheckEveryPlotDraws(run / "report.html", 11, 3, "report");
}

// A run folder with only the required parts still yields drawn plots (film,
// trajectory, residuals), not empty frames.
// Reviewers sign a printout: the print stylesheet must give A4 pages, and
// several of them (figures kept whole, not one clipped page).
TEST_F(ReportInChromiumTest, PrintsOnA4) {
  const fs::path run = dir_ / "run";
  reports::testing::WriteSyntheticRun(run);
  reports::WriteCalibrationReport(run);
  const fs::path pdf = dir_ / "report.pdf";
  RunChromium(run / "report.html", fmt::format("--no-pdf-header-footer --print-to-pdf='{}'", pdf.string()),
              1000);
  const std::string bytes = Read(pdf);
  ASSERT_EQ(bytes.compare(0, 5, "%PDF-"), 0) << "no PDF written";
  int pages = 0, a4_pages = 0;
  for (size_t at = bytes.find("/Type /Page"); at != std::string::npos; at = bytes.find("/Type /Page", at + 1))
    pages += bytes.compare(at, 12, "/Type /Pages") != 0;
  for (size_t at = bytes.find("/MediaBox [0 0 59"); at != std::string::npos;
       at = bytes.find("/MediaBox [0 0 59", at + 1))
    a4_pages += bytes.compare(at, 20, "/MediaBox [0 0 594.9") == 0 ||
                bytes.compare(at, 20, "/MediaBox [0 0 595 8") == 0;
  EXPECT_GE(pages, 5);
  EXPECT_EQ(a4_pages, pages) << "pages not A4 (210 x 297 mm = 595 x 842 pt)";
}

TEST_F(ReportInChromiumTest, PlotsDrawWithOptionalPartsMissing) {
  const fs::path run = dir_ / "minimal";
  reports::testing::SyntheticRunOptions options;
  options.with_optional_parts = false;
  reports::testing::WriteSyntheticRun(run, options);
  reports::WriteCalibrationReport(run);
  CheckEveryPlotDraws(run / "report.html", 6, 0, "report_minimal");
}

TEST_F(ReportInChromiumTest, EnvelopePlotsDraw) {
  const fs::path sweep = dir_ / "envelope";
  reports::WriteEnvelopeReport(sweep, reports::testing::WriteSyntheticEnvelope(sweep));
  CheckEveryPlotDraws(sweep / "envelope.html", 9, 0, "envelope");
}

// `ejectid simulate`'s page: every plot draws, with the bands of a
// bands.csv beside the trajectory.
TEST_F(ReportInChromiumTest, SimulationPlotsDraw) {
  const fs::path sim = dir_ / "simulation";
  const std::vector<reports::EnvelopeCondition> conditions = reports::testing::WriteSyntheticEnvelope(sim);
  fs::copy_file(conditions.front().trajectory_csv, sim / "trajectory.csv");
  reports::WriteSimulationReport(sim, {"K-36DM", "nominal", 0.0, 30.0, 0.0, 0.0, ""});
  EXPECT_NE(Read(sim / "simulation.html").find("5–95 % over the parameter draws"), std::string::npos);
  CheckEveryPlotDraws(sim / "simulation.html", 6, 0, "simulation");
}

}  // namespace
}  // namespace ejectid
