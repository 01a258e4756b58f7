// `ejectid digitise CASE_DIR --out DIR`: film -> DIR/digitised.csv, the
// film with the detections drawn (DIR/overlay.avi), the first frame with
// the survey found and where the seat was looked for at rest
// (DIR/first_frame.png), a few frames as PNG (DIR/frames/), each frame's
// outcome (DIR/frames.csv) and a QA summary (DIR/qa.txt, also printed).
// When digitising fails, the QA, the first frame and the frames' outcomes
// are still written, and the error names the stage and what to check.

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "case/case_file.h"
#include "cli/case_setup.h"
#include "cli/commands.h"
#include "common/atomic_write.h"
#include "common/progress.h"
#include "digitised/digitised_csv.h"
#include "footage/digitise.h"
#include "model/params.h"

namespace ejectid::cli {
namespace {

struct DigitiseArgs {
  std::string case_dir;
  std::string out;
  bool force = false;
  bool overlay = true;
};

// frame,t_s,measured,suspect,n_targets,<target>_u_px,<target>_v_px...,reason:
// each frame's outcome, where each target was measured (empty: not), and
// why a frame was not measured or is suspect.
std::string FramesCsv(const cases::Case& c, const footage::DigitiseResult& r) {
  auto clean = [](std::string s) {
    for (char& ch : s)
      if (ch == ',' || ch == '"' || ch == '\n' || ch == '\r') ch = ';';
    return s;
  };
  std::ostringstream o;
  o << "frame,t_s,measured,suspect,n_targets";
  for (const cases::SeatTarget& t : c.targets)
    o << "," << clean(t.name) << "_u_px," << clean(t.name) << "_v_px";
  o << ",reason\n";
  for (const footage::FrameResult& f : r.frames) {
    int seen = 0;
    std::string px;
    for (size_t j = 0; j < c.targets.size(); ++j) {
      const bool m = j < f.targets.size() && f.targets[j].measured;
      seen += m;
      px += m ? fmt::format(",{:.3f},{:.3f}", f.targets[j].px.x(), f.targets[j].px.y()) : ",,";
    }
    o << fmt::format("{},{:.6f},{},{},{}{},{}\n", f.frame, f.t_s, f.measured ? 1 : 0, f.suspect ? 1 : 0, seen,
                     px, clean(f.reason));
  }
  return o.str();
}

void WriteQa(const cases::Case& c, const footage::DigitiseResult& r, const std::filesystem::path& out) {
  WriteFileAtomically(out / "qa.txt", r.qa.Summary());
  WriteFileAtomically(out / "frames.csv", FramesCsv(c, r));
}

void RunDigitise(const DigitiseArgs& a) {
  const cases::Case c = cases::ReadCase(a.case_dir);
  const std::filesystem::path out(a.out);
  PrepareOutputDir(out, a.force);
  footage::DigitiseOptions opt;
  if (a.overlay) opt.overlay_file = out / "overlay.avi";
  opt.frames_dir = out / "frames";
  opt.first_frame_file = out / "first_frame.png";
  // At rest the seat stands on its rails in the aircraft.
  opt.rest_pitch_deg = SeatFromCase(c).values[model::kSeatAngle] + c.flight.pitch_deg;
  ProgressLine("digitise", "calibrating the camera on the survey of " + c.dir.string());
  footage::DigitiseResult r;
  try {
    ProgressCounter frames("digitise", "frames");
    r = footage::Digitise(c, opt, [&frames](int done, int total) { frames.Update(done, total); });
  } catch (const footage::DigitiseFailed& e) {
    if (e.partial) WriteQa(c, *e.partial, out);
    throw;
  }
  WriteQa(c, r, out);
  if (r.qa.failed_stage)
    throw CommandFailed(std::string(footage::StageName(*r.qa.failed_stage)) + ": " + r.qa.failure);
  digitised::WriteDigitised(r.record, out / "digitised.csv");
  std::cout << r.qa.Summary();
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
