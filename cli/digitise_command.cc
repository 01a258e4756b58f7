// `ejectid digitise CASE_DIR --out DIR`: film -> DIR/digitised.csv, the
// film with the detections drawn (DIR/overlay.avi), a few frames as PNG
// (DIR/frames/) and a QA summary (DIR/qa.txt, also printed).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli/commands.h"
#include "common/atomic_write.h"
#include "digitised/digitised_csv.h"
#include "case/case_file.h"
#include "footage/digitise.h"

namespace ejectid::cli {
namespace {

struct DigitiseArgs {
  std::string case_dir;
  std::string out;
  bool force = false;
  bool overlay = true;
};

void RunDigitise(const DigitiseArgs& a) {
  const cases::Case c = cases::ReadCase(a.case_dir);
  const std::filesystem::path out(a.out);
  PrepareOutputDir(out, a.force);
  footage::DigitiseOptions opt;
  if (a.overlay) opt.overlay_file = out / "overlay.avi";
  opt.frames_dir = out / "frames";
  const bool tty = isatty(fileno(stderr)) != 0;
  const footage::DigitiseResult r = footage::Digitise(c, opt, [tty](int done, int total) {
    if (!tty || (done % 10 != 0 && done != total)) return;
    constexpr int kWidth = 40;
    const double f = total > 0 ? std::min(1.0, static_cast<double>(done) / total) : 0.0;
    const int filled = static_cast<int>(f * kWidth);
    std::cerr << fmt::format("\rdigitising [{}{}] {}/{}", std::string(filled, '#'),
                             std::string(kWidth - filled, ' '), done, total)
              << std::flush;
  });
  if (tty) std::cerr << "\n";
  if (r.record.samples.empty()) throw CommandFailed("no frame of the film could be measured");
  digitised::WriteDigitised(r.record, out / "digitised.csv");
  const std::string qa = r.qa.Summary();
  WriteFileAtomically(out / "qa.txt", qa);
  std::cout << qa;
}

}  // namespace

void RegisterDigitise(CLI::App& app) {
  auto args = std::make_shared<DigitiseArgs>();
  CLI::App* sub = app.add_subcommand("digitise", "Digitise a case's film into a trajectory CSV");
  sub->add_option("case_dir", args->case_dir, "Case folder (case.yaml and the film)")->required();
  sub->add_option("--out", args->out, "Output folder")->required();
  sub->add_flag("--force", args->force, "Write into a non-empty output folder");
  sub->add_flag("!--no-overlay", args->overlay, "Skip the overlay film (faster)");
  sub->callback([args] { RunDigitise(*args); });
}

}  // namespace ejectid::cli
