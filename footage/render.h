#pragma once
// Synthetic test-range film: a fixed pinhole camera (optional lens
// distortion) on the pilot's left films the surveyed range targets, sky and
// ground, and the seat with its quadrant targets, with what real film has:
// motion blur, optics blur, sensor noise, the charges' flash and flame,
// smoke, JPEG compression, camera shake, duplicated and dropped frames.
// Deterministic for a seed. Knows nothing of the simulator: the seat's
// motion comes in as a function of time.

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "case/case_file.h"

namespace ejectid::footage {

// The seat at one instant. R_WS columns: x_es (forward, knees), y_es
// (pilot's left), z_es (up the back) in world W (x flight direction, y to
// the pilot's left, z up; origin C0).
struct SeatPose {
  double t_s = 0;
  Eigen::Vector3d p_WC = Eigen::Vector3d::Zero();  // point C, in m
  Eigen::Matrix3d R_WS = Eigen::Matrix3d::Identity();
};

// A charge firing: a flash, a flame attached to the seat while it burns,
// and a smoke source that keeps puffing while it burns.
struct FilmEvent {
  std::string name;                                         // "catapult", "rocket", "headrest"
  double t_s = 0;                                           // ignition time
  double burn_s = 0.05;                                     // how long flame and smoke are produced
  double flash = 0.6;                                       // added brightness at the peak, fraction of white
  Eigen::Vector3d p_S_source = Eigen::Vector3d::Zero();     // on the seat, seat axes
  double smoke = 1.0;                                       // smoke density scale (0: none)
  double smoke_radius_m = 0.5;                              // puff radius when it leaves the source
  double flame_length_m = 0.0;                              // 0: no visible flame
  Eigen::Vector3d flame_dir_S = -Eigen::Vector3d::UnitZ();  // seat axes
};

// Where the camera stands and what it looks at (world W).
struct CameraPlacement {
  Eigen::Vector3d p_WK{1.0, 30.0, 8.0};            // on a tower; m
  Eigen::Vector3d p_W_look{1.5, 0.0, 14.2};        // on the image centre, m
  double focal_px = 1060;                          // fx = fy
  Eigen::Vector2d principal_offset_px{3.0, -2.0};  // from the image centre
  std::vector<double> dist;                        // k1 k2 p1 p2 k3; empty: an ideal lens
};

// How the range and its film look. kDefault: the project's own range (grey
// FFVHUFF in film.mkv, four 0.10 m targets on a dark seat, eight survey targets
// on two poles, f <= 1060 px from 30 m, an ideal lens). kRange: another
// range's footage (colour from a Bayer sensor, MJPG in film.avi, the spec's
// two 0.17 m targets on a light grey seat, six survey targets on cream
// plates on posts placed irregularly, f = 2000 px from 62 m or more with k1/k2
// distortion, a blue sky over a runway and grass).
enum class FilmStyle { kDefault, kRange };

struct RenderOptions {
  FilmStyle style = FilmStyle::kDefault;
  unsigned seed = 1;
  int width_px = 1024;  // portrait: a 30 m climb stays in view
  int height_px = 1280;
  double fps = 500;
  double duration_s = 1.5;     // from ignition
  double pre_roll_s = 0.0213;  // film before ignition
  double shutter = 0.5;        // exposure as a fraction of the frame time
  bool motion_blur = true;
  double optics_blur_px = 0.6;    // Gaussian sigma of the lens PSF
  double read_noise_dn = 1.5;     // sensor noise, 8-bit digital numbers
  double shot_noise_gain = 0.04;  // variance per DN of signal
  int jpeg_quality = 88;          // lossy compression of each frame (kRange: MJPG's); 0: none
  double shake_px = 0.3;          // RMS image shake; 0: none
  double shake_corr_frames = 20;  // correlation time of the shake
  double duplicate_rate = 0.004;  // per frame after ignition
  double drop_rate = 0.004;
  bool write_timestamps = false;     // timestamps.csv in the case
  bool write_ignition_frame = true;  // else the digitiser must find the flash
  bool write_intrinsics = true;      // camera: block in case.yaml
  double survey_guess_px = 3.0;      // error of the u_px/v_px guesses
  CameraPlacement camera;
};

// `base` as a clean film: no blur, noise, compression, shake or frame faults.
RenderOptions CleanRenderOptions(RenderOptions base = {});

// The kRange style's film: its camera (p_WK (3, 62, -0.8) m, f = 2000 px,
// k1 = -0.04, k2 = 0.016), MJPG quality 85, optics blur 0.55 px; the rest
// as RenderOptions{}.
RenderOptions RangeRenderOptions();

// A case for a flight filmed with `opt`. kDefault: film.mkv, eight survey
// targets on two poles in the plane y = 0 around the run, four quadrant
// targets of 0.10 m on the seat's left side (y_es = 0.30 m). kRange:
// film.avi, six survey targets placed irregularly around the run, the
// spec's two targets of 0.17 m, head and base, at y_es = 0.31 m. Image
// guesses of the survey are filled in by RenderFilm.
cases::Case DefaultCase(const cases::FlightCondition& flight, const RenderOptions& opt);

// The K-36DM sequence: catapult at t = 0, rocket at 0.2 s, headrest
// charge at 1.0 s.
std::vector<FilmEvent> DefaultEvents();

// An analytic 0-0 flight for tests: C rises ~30 m in 1.5 s along a
// parabola-like curve, drifts back a few m, pitch falls at ~150 deg/s.
// At rest (C0, theta = 16 deg) before t = 0.
SeatPose AnalyticZeroZeroPose(double t_s);

// Renders the film and writes `case_dir` (case.yaml, the film (kDefault:
// grey FFVHUFF in film.mkv; kRange: colour MJPG in film.avi), timestamps.csv
// if asked) and `truth_dir` (trajectory.csv, targets.csv,
// film.json). `c` gives the survey and seat targets and the flight; its
// film and camera blocks are filled in from `opt`. Throws InputError when
// `opt` is out of range, std::runtime_error if the film cannot be written.
void RenderFilm(const cases::Case& c, const std::function<SeatPose(double t_s)>& pose_at,
                const std::vector<FilmEvent>& events, const RenderOptions& opt,
                const std::filesystem::path& case_dir, const std::filesystem::path& truth_dir);

// Pitch of a seat attitude (spec: angle from world +x to x_es in the x-z
// plane), in deg, wrapped to (-180, 180]; callers unwrap over time.
double PitchDeg(const Eigen::Matrix3d& R_WS);

}  // namespace ejectid::footage
