#pragma once
// Digitising test film: calibrate the camera on the surveyed targets, track
// the seat's quadrant targets frame by frame (read in order, never by
// seeking), and fit the seat's x, z, pitch of point C with an honest
// standard deviation per frame. A target under smoke or flame gives no
// measurement and a reason, never its last value.

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "digitised/digitised_csv.h"
#include "case/case_file.h"

namespace ejectid::footage {

struct DigitiseOptions {
  double min_score = 0.55;         // normalised cross-correlation to accept a target
  double max_ambiguity = 0.93;     // second peak / first peak above this: ambiguous
  double reject_contrast = 0.45;   // contrast vs the target's own at rest: below, no measurement
  double suspect_contrast = 0.75;  // below: measured, but the frame is suspect
  double min_search_px = 4;        // search radius around the prediction
  double max_search_px = 16;
  double outlier_sigma = 5;        // a target this far off the rigid fit is dropped
  double shutter = 0.5;            // assumed exposure, fraction of a frame, for blur templates
  int max_consecutive_read_failures = 8;  // then the film is taken to end
  std::filesystem::path overlay_file;  // film with the detections drawn; empty: none
  std::filesystem::path frames_dir;    // a few PNG frames with detections; empty: none
  int n_snapshots = 4;
};

// One seat target in one frame.
struct TargetDetection {
  bool measured = false;
  Eigen::Vector2d px = Eigen::Vector2d::Zero();  // distorted image px (as seen)
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  double search_px = 0;
  double score = 0, contrast = 0;
  std::string reason;  // why not measured, or why doubtful
};

struct FrameResult {
  int frame = 0;
  int exposure = 0;  // frame counter corrected for duplicates and drops
  double t_s = 0;
  bool read = false, duplicate = false, measured = false, suspect = false;
  std::string reason;  // not measured or suspect: why
  std::vector<TargetDetection> targets;  // one per case target
  Eigen::Vector3d x_z_theta = Eigen::Vector3d::Zero();  // m, m, deg
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();
  double brightness = 0;
  Eigen::Vector2d shake_px = Eigen::Vector2d::Zero();
};

struct DigitiseQa {
  double calib_rms_px = 0, calib_max_px = 0, calib_rms_mm = 0, calib_max_mm = 0;
  int survey_found = 0;
  bool focal_estimated = false;
  double focal_px = 0;
  double ignition_frame = 0;
  bool ignition_from_flash = false;
  // The charge's flash, when found: ignition lies in the frame interval
  // before its first lit frame, so at flash_ignition_frame +- 0.5. A declared
  // ignition frame more than a frame from it is noted (the time base).
  std::optional<double> flash_ignition_frame;
  int frames_read = 0, frames_expected = 0, frames_unreadable = 0;
  int measured = 0, suspect = 0;
  std::vector<int> duplicate_frames;
  std::vector<int> dropped_after_frames;  // a frame is missing after each of these
  std::map<std::string, int> missing;     // reason -> frames
  double sigma_px = 0;                    // pooled target measurement noise
  std::vector<std::string> notes;
  std::string Summary() const;
};

struct DigitiseResult {
  digitised::Record record;
  DigitiseQa qa;
  std::vector<FrameResult> frames;  // every frame read, in film order
};

// Called after each frame: frames done and the film's announced count (0 if unknown).
using ProgressCallback = std::function<void(int done, int total)>;

// Throws ejectid::InputError for a film that cannot be opened or read at
// all, a survey with fewer than 4 targets (or 4 image guesses), a
// degenerate survey, a survey not found in the first frame, or a seat not
// found at C0. A film damaged part-way is digitised up to where it can be
// read, and the rest reported in the QA.
DigitiseResult Digitise(const cases::Case& c, const DigitiseOptions& opt, const ProgressCallback& progress = {});

}  // namespace ejectid::footage
