#pragma once
// A footage case (docs/formats.md, "case.yaml"): what the range
// knows about a run. Read and written here; no OpenCV. Field names follow
// the spec exactly.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ejectid::cases {

struct CameraIntrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // px
  std::vector<double> dist;               // k1 k2 p1 p2 [k3]; empty: none
};

// A surveyed range target in the plane y = 0 (world frame W, z up).
struct SurveyTarget {
  std::string name;
  double x_m = 0, z_m = 0, radius_m = 0;
  std::optional<double> u_px, v_px;  // a guess of its image position
};

// A quadrant target on the seat, in seat axes with origin at C.
struct SeatTarget {
  std::string name;
  double x_es_m = 0, y_es_m = 0, z_es_m = 0, radius_m = 0;
};

struct FlightCondition {
  double speed_mps = 0, alpha_deg = 0, pitch_deg = 0, bank_deg = 0;
  double altitude_m = 0;
  std::optional<double> wind_mps;  // headwind; nullopt: unknown
};

struct Atmosphere {
  double temperature_K = 288.15;
  double pressure_Pa = 101325.0;
};

struct Case {
  std::string format = "ejectid-case/1";
  std::string id;
  std::string seat = "k36dm";  // built-in name, or a file name in the case folder
  std::string film_file;
  double fps = 0;
  std::optional<double> ignition_frame;  // nullopt: find the flash
  std::optional<CameraIntrinsics> camera;
  std::vector<SurveyTarget> survey;
  std::vector<SeatTarget> targets;
  FlightCondition flight;
  std::optional<Atmosphere> atmosphere;

  std::filesystem::path dir;  // the case folder it was read from
};

// Reads `<dir>/case.yaml` (or a path to the yaml itself). Throws
// ejectid::InputError naming the file and the field on anything missing,
// of the wrong type, non-finite or out of range (fps <= 0, radius <= 0,
// fewer than 4 survey targets, a survey whose points are collinear, no seat
// targets, an unknown format version).
// `seat` may be left out (the built-in k36dm); a field the spec does not
// name is refused with its line (a misspelt `ignition_frame` would else
// read as absent and switch to finding the flash). A later version names
// itself in `format`. Errors name the field's path with 0-based list
// indices and its line: "survey[2].x_m (line 17)".
Case ReadCase(const std::filesystem::path& dir_or_file);

// The same from text in memory; `name` stands for the file in errors.
// `dir` of the result is empty.
Case ParseCase(const std::string& text, const std::string& name);

// Writes `<dir>/case.yaml` atomically (creating `dir`), as FormatCase.
void WriteCase(const Case& c, const std::filesystem::path& dir);
// The text of case.yaml: every number in its shortest round-trip form,
// every string double-quoted, so ParseCase(FormatCase(c)) gives back c.
std::string FormatCase(const Case& c);

// timestamps.csv (`frame,t_s`, the header optional, `#` comments and blank
// lines skipped): frame index -> time from the camera's time code. Throws
// InputError naming file:line on bad rows (text or NaN/inf in a number,
// |t_s| > 1e9, a wrong field count, control or non-UTF-8 bytes, a header
// with other names), frames not increasing, times not increasing, and on an
// empty file or one without rows.
struct FrameTimestamp {
  int frame;
  double t_s;
};
// `name` is the file name used in errors.
std::vector<FrameTimestamp> ParseTimestamps(const std::string& text, const std::string& name);
std::vector<FrameTimestamp> ReadTimestamps(const std::filesystem::path& file);

}  // namespace ejectid::cases
