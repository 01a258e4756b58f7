#include "reports/gnuplot.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <glog/logging.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "reports/html.h"

namespace ejectid::reports {
namespace fs = std::filesystem;

namespace {

std::string ReadFile(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Removes the temporary folder however the plot ends.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "ejectid-plot-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw PlotError("cannot create a temporary folder for gnuplot");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Runs gnuplot on script.gp inside `dir`, stdout and stderr to files; no
// shell, so no quoting of the folder's name is needed.
int RunGnuplot(const fs::path& dir) {
  const char* env = std::getenv("EJECTID_GNUPLOT");
  const std::string binary = env && *env ? env : "gnuplot";
  const std::string out = (dir / "gnuplot.log").string();
  const std::string dir_string = dir.string();
  const pid_t pid = fork();
  if (pid < 0) throw PlotError("cannot start gnuplot: fork failed");
  if (pid == 0) {
    const int fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (fd < 0 || null_fd < 0 || chdir(dir_string.c_str()) != 0) _exit(126);
    dup2(null_fd, STDIN_FILENO);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execlp(binary.c_str(), binary.c_str(), "script.gp", static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError("lost the gnuplot process");
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128;
}

}  // namespace

std::string GnuplotQuote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "''";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out + "'";
}

std::string RenderSvg(const std::string& script, const std::vector<PlotData>& data, PlotSize size) {
  TempDir dir;
  for (const auto& d : data) {
    std::ofstream f(dir.path() / d.name, std::ios::binary);
    f << d.contents;
    if (!f) throw PlotError(fmt::format("cannot write gnuplot data file {}", d.name));
  }
  {
    std::ofstream f(dir.path() / "script.gp", std::ios::binary);
    f << fmt::format(
        "set terminal svg size {},{} fixed noenhanced font 'sans,14' linewidth 1.3 "
        "background rgb 'white'\n"
        "set encoding utf8\n"
        "set output 'plot.svg'\n",
        size.width_px, size.height_px);
    f << script << "\nunset output\n";
  }
  const int rc = RunGnuplot(dir.path());
  const std::string log = ReadFile(dir.path() / "gnuplot.log");
  if (rc == 127) throw PlotError("gnuplot not found (install gnuplot-nox or set EJECTID_GNUPLOT)");
  if (rc != 0) throw PlotError(fmt::format("gnuplot failed (exit {}): {}", rc, log));
  std::string svg = ReadFile(dir.path() / "plot.svg");
  if (svg.find("<svg") == std::string::npos) throw PlotError(fmt::format("gnuplot wrote no SVG: {}", log));
  return svg;
}

// One plot as an <img> holding its SVG as a data: URI (isolated from the
// page's ids and styles, and drawn without any network), or a visible note
// when gnuplot could not draw it.
std::string PlotFigure(const std::string& id, const std::string& caption, const std::string& script,
                       const std::vector<PlotData>& data, PlotSize size) {
  try {
    const std::string svg = RenderSvg(script, data, size);
    return fmt::format(
        "<figure class=\"plot\" id=\"fig-{0}\">\n<img data-plot=\"{0}\" width=\"{1}\" "
        "height=\"{2}\" alt=\"{3}\" src=\"data:image/svg+xml;base64,{4}\">\n"
        "<figcaption>{3}</figcaption>\n</figure>\n",
        id, size.width_px, size.height_px, HtmlEscape(caption), Base64Encode(svg));
  } catch (const PlotError& e) {
    LOG(WARNING) << "plot " << id << " not drawn: " << e.what();
    return fmt::format(
        "<figure class=\"plot failed\" id=\"fig-{}\"><p class=\"na\">Plot not drawn "
        "({}): {}</p></figure>\n",
        id, HtmlEscape(caption), HtmlEscape(e.what()));
  }
}

}  // namespace ejectid::reports
