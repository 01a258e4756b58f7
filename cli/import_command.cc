// `ejectid import CASE_DIR --tracks FILE --out DIR`: pixel tracks from
// another tool (footage/tracks_csv.h: a plain `frame,target,u_px,v_px`
// CSV, or DLTdv8's xypts CSV with --points naming its points) ->
// DIR/digitised.csv through the digitiser's calibration and rigid fit,
// with DIR/qa.txt (also printed): the digitiser's QA, with the dropped
// frames the tracks' frame numbers or the case's time codes show.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "case/case_file.h"
#include "cli/case_setup.h"
#include "cli/commands.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "digitised/digitised_csv.h"
#include "footage/digitise.h"
#include "footage/film_reader.h"
#include "footage/tracks_csv.h"
#include "model/params.h"

namespace ejectid::cli {
namespace {

struct ImportArgs {
  std::string case_dir, tracks, out, points;
  int camera = 1;
  double image_height = 0;
  bool frame_counter = false;
  bool force = false;
};

// The image's height for DLTdv's Y: given, or the film's.
double ImageHeight(const ImportArgs& a, const cases::Case& c) {
  if (a.image_height > 0) return a.image_height;
  const std::filesystem::path film = c.dir / c.film_file;
  std::error_code ec;
  if (!std::filesystem::exists(film, ec))
    throw InputError("--image-height",
                     "needed for DLTdv tracks when the case has no film (" + film.string() + ")");
  footage::FilmReader reader(film);
  cv::Mat gray;
  if (!reader.Next(&gray))
    throw InputError(film.string(), "cannot read its first frame for the image height");
  return gray.rows;
}

struct Tracks {
  std::vector<footage::TrackPoint> points;
  std::vector<int> frames;  // those the file holds
};

Tracks ReadTracks(const ImportArgs& a, const cases::Case& c) {
  const std::string text = footage::ReadTracksFile(a.tracks);
  const bool dltdv = text.find("_cam") != std::string::npos && text.rfind("frame", 0) != 0;
  Tracks t;
  if (!dltdv) {
    if (!a.points.empty())
      throw InputError("--points", "is for DLTdv tracks; " + a.tracks + " is a plain CSV");
    t.points = footage::ParsePlainTracks(text, a.tracks);
    t.frames = footage::FramesOfPlainTracks(t.points);
    return t;
  }
  if (a.points.empty())
    throw InputError("--points",
                     a.tracks + " is a DLTdv xypts file: name its points, e.g. --points 1=head,2=base");
  if (a.frame_counter)
    throw InputError("--frame-counter", "is for plain CSV tracks; " + a.tracks +
                                            " is a DLTdv xypts file, whose "
                                            "rows are the video's frames");
  t.points = footage::ParseDltdvTracks(text, a.tracks, footage::ParsePointMap(a.points, "--points"),
                                       ImageHeight(a, c), a.camera);
  t.frames = footage::FramesOfDltdvTracks(t.points);
  return t;
}

// The drops the tracks' frame numbers or the case's time codes show, in
// the QA as the digitiser reports its own (the frames missing are absent
// from the record).
void NoteDroppedFrames(const cases::Case& c, const Tracks& t, const ImportArgs& a, footage::DigitiseQa* qa) {
  std::map<int, double> time_codes;
  const std::filesystem::path stamps = c.dir / "timestamps.csv";
  if (std::filesystem::exists(stamps))
    for (const cases::FrameTimestamp& s : cases::ReadTimestamps(stamps)) time_codes[s.frame] = s.t_s;
  qa->dropped_after_frames =
      footage::DroppedAfterFrames(t.frames, time_codes, c.fps, a.frame_counter, a.tracks);
  qa->notes.push_back(
      !time_codes.empty() ? "dropped frames: steps of the time codes (timestamps.csv) over a frame interval"
      : a.frame_counter
          ? "dropped frames: gaps in the tracks' frame numbers, the camera's frame counter"
          : "dropped frames: not looked for (no timestamps.csv, and the tracks' frame numbers are "
            "the film's frame index: a gap in them is frames not tracked; --frame-counter when they "
            "count exposures)");
}

void RunImport(const ImportArgs& a) {
  const cases::Case c = cases::ReadCase(a.case_dir);
  const Tracks tracks = ReadTracks(a, c);
  footage::DigitiseOptions opt;
  // Hand-digitised tracks may be a pixel or two off; beyond this the case's
  // layout does not fit them.
  opt.max_noise_px = 3;
  opt.rest_pitch_deg = SeatFromCase(c).values[model::kSeatAngle] + c.flight.pitch_deg;
  footage::DigitiseResult r = footage::DigitiseTracks(c, tracks.points, a.tracks, opt);
  NoteDroppedFrames(c, tracks, a, &r.qa);
  const std::filesystem::path out(a.out);
  PrepareOutputDir(out, a.force);
  WriteFileAtomically(out / "qa.txt", r.qa.Summary());
  if (r.qa.failed_stage)
    throw CommandFailed(std::string(footage::StageName(*r.qa.failed_stage)) + ": " + r.qa.failure);
  digitised::WriteDigitised(r.record, out / "digitised.csv");
  std::cout << r.qa.Summary();
}

}  // namespace

void RegisterImport(CLI::App& app) {
  auto args = std::make_shared<ImportArgs>();
  CLI::App* sub =
      app.add_subcommand("import", "Pixel tracks from another tool -> a digitised trajectory CSV");
  sub->add_option("case_dir", args->case_dir,
                  "Case folder (case.yaml; the film, if the survey is not tracked)")
      ->required();
  sub->add_option("--tracks", args->tracks, "frame,target,u_px,v_px[,sigma_px] CSV, or a DLTdv8 xypts CSV")
      ->required();
  sub->add_option("--out", args->out, "Output folder")->required();
  sub->add_option("--points", args->points, "DLTdv point numbers to target names: 1=head,2=base,3=S1");
  sub->add_option("--camera", args->camera, "DLTdv camera whose columns are read")
      ->check(CLI::PositiveNumber);
  sub->add_option("--image-height", args->image_height,
                  "Image height, px, for DLTdv's Y (default: the film's)")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--frame-counter", args->frame_counter,
                "The plain CSV's frame numbers are the camera's frame counter (one per exposure) and every "
                "frame the film has has a row (the survey tracked through, say): a gap in them is a dropped "
                "frame (default: they are the film's frame index, a gap is frames not tracked)");
  sub->add_flag("--force", args->force, "Write into a non-empty output folder");
  sub->callback([args] { RunImport(*args); });
}

}  // namespace ejectid::cli
