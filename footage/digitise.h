#pragma once
// Digitising test film: calibrate the camera on the surveyed targets, track
// the seat's quadrant targets frame by frame (read in order, never by
// seeking), and fit the seat's x, z, pitch of point C with an honest
// standard deviation per frame. A target under smoke or flame gives no
// measurement and a reason, never its last value.

#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "case/case_file.h"
#include "common/input_error.h"
#include "digitised/digitised_csv.h"
#include "footage/tracks_csv.h"

namespace ejectid::footage {

struct DigitiseOptions {
  double min_score = 0.55;      // normalised cross-correlation to accept a target
  double max_ambiguity = 0.93;  // second peak / first peak above this: ambiguous
  // ... unless the first peak lies within this of a seat target's prediction
  // and the second 2x this farther: the prediction from the last fits is
  // good to ~0.5 px. A parachute's riser and pack beside the oracle's range-b
  // head target make a second peak 7 px off within 5 % of the target's, the
  // target 0.3-0.7 px from its prediction. 0: always ambiguous.
  double resolve_near_px = 2;
  double reject_contrast = 0.45;   // contrast vs the target's own at rest: below, no measurement
  double suspect_contrast = 0.75;  // below: measured, but the frame is suspect
  double min_search_px = 4;        // search radius around the prediction
  double max_search_px = 16;
  double outlier_sigma = 5;               // a target this far off the rigid fit is dropped
  double shutter = 0.5;                   // assumed exposure, fraction of a frame, for blur templates
  int max_consecutive_read_failures = 8;  // then the film is taken to end
  // The seat's pitch at rest (the seat definition's phi_es plus the
  // aircraft's pitch), deg; nullopt: searched over the whole circle.
  std::optional<double> rest_pitch_deg;
  double rest_pitch_window_deg = 10;  // searched within this of rest_pitch_deg
  double rest_pitch_step_deg = 2;     // the search's step
  double rest_min_score = 0.7;        // at rest, at least two targets (or all, if fewer) match this well
  double max_noise_px = 1.0;  // pooled rigid-fit residual above this: the layout does not fit the film
  std::filesystem::path overlay_file;  // film with the detections drawn; empty: none
  std::filesystem::path frames_dir;    // a few PNG frames with detections; empty: none
  // The first frame with the survey found and where the seat was looked for
  // at rest, written also when digitising fails there; empty: none.
  std::filesystem::path first_frame_file;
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
  std::string reason;                                   // not measured or suspect: why
  std::vector<TargetDetection> targets;                 // one per case target
  Eigen::Vector3d x_z_theta = Eigen::Vector3d::Zero();  // m, m, deg
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();
  double brightness = 0;
  Eigen::Vector2d shake_px = Eigen::Vector2d::Zero();
};

// A survey target in the first frame.
struct SurveyTargetQa {
  std::string name;
  bool found = false;
  bool inverted = false;  // quadrant phase found (QuadrantLook::inverted)
  Eigen::Vector2d guess_px = Eigen::Vector2d::Zero(), px = Eigen::Vector2d::Zero();
  double search_px = 0, score = 0;
  double residual_px = NAN, residual_mm = NAN;  // of the calibration; NaN: not used
  std::string reason;                           // not found: why
};

// Where the seat was looked for at rest, and what was seen there.
struct RestTargetQa {
  std::string name;
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  double score = 0;
  bool inverted = false;
};

// The stage digitising stopped at.
enum class DigitiseStage { kCalibration, kSeatAtRest, kTracking };
const char* StageName(DigitiseStage stage);

// The noise of the seat targets of one size (footage/digitise.cc's
// SizeGroupsOf: radii within 10 %), over the whole film.
struct SizeNoiseQa {
  double radius_m = 0;               // the group's smallest
  std::vector<std::string> targets;  // the case's names
  double noise_px = 0;               // per axis
};

struct DigitiseQa {
  std::vector<SurveyTargetQa> survey;                   // one per case survey target
  std::optional<double> rest_pitch_expected_deg;        // from the options; nullopt: none given
  double rest_pitch_lo_deg = 0, rest_pitch_hi_deg = 0;  // the range searched
  double rest_pitch_deg = 0;                            // the best found
  double rest_score = 0;                                // mean target score there
  std::vector<RestTargetQa> rest_targets;
  std::optional<DigitiseStage> failed_stage;
  std::string failure;  // what stopped it, and what to check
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
  std::vector<SizeNoiseQa> size_noise;    // the noise per target size, the sigmas' levels
  std::vector<std::string> notes;
  std::string Summary() const;
};

struct DigitiseResult {
  digitised::Record record;
  DigitiseQa qa;
  std::vector<FrameResult> frames;  // every frame read, in film order
};

// Digitising stopped at `stage`: the film does not show what the case
// describes. An InputError (the case or the film is at fault) that keeps
// what was found up to there, so the QA can still be written.
class DigitiseFailed : public InputError {
 public:
  DigitiseFailed(DigitiseStage stage, const std::string& what)
      : InputError(StageName(stage), what), stage_(stage) {}
  DigitiseStage stage() const { return stage_; }
  // What was found before the stage failed (QA, the first frame's overlay).
  std::shared_ptr<const DigitiseResult> partial;

 private:
  DigitiseStage stage_;
};

// Called after each frame: frames done and the film's announced count (0 if unknown).
using ProgressCallback = std::function<void(int done, int total)>;

// Throws ejectid::InputError for a film that cannot be opened or read at
// all, a survey with fewer than 4 targets (or 4 image guesses) or a
// degenerate survey; DigitiseFailed (with what was found) for a survey not
// found in the first frame or a seat not found at rest. A film damaged part-way is digitised up to where it
// can be read, and the rest reported in the QA.
DigitiseResult Digitise(const cases::Case& c, const DigitiseOptions& opt,
                        const ProgressCallback& progress = {});

// The record from pixel tracks another tool made (footage/tracks_csv.h),
// through Digitise's calibration, rigid fit and sigmas (the frames numbered
// as the tracks number them; no drop is looked for in the steps, as one is
// not told apart from tracks' noise: the caller finds and notes the drops,
// as `ejectid import` does from time codes or a frame counter). The
// survey comes from the tracks (at least 4 of its targets tracked, each at
// its median pixel, frame-to-frame shifts taken as shake), else from the
// film's first frame when the case has the film, else from case.yaml's
// u_px/v_px taken as measured. A sample's sigma uses the tracks' sigma_px
// where every target of the frame has one, else the fits' residuals.
// Throws InputError naming `tracks_name` and the line for a target the
// case does not name, and for a case without film.ignition_frame.
DigitiseResult DigitiseTracks(const cases::Case& c, const std::vector<TrackPoint>& tracks,
                              const std::string& tracks_name, const DigitiseOptions& opt);

}  // namespace ejectid::footage
