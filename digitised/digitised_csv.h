#pragma once
// The digitised trajectory CSV (docs/formats.md): what
// `digitise` writes, what `identify` reads, and what a user brings from
// another motion-analysis tool. Reader and writer live together.

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ejectid::digitised {

enum class SampleStatus { kOk, kSuspect };

struct Sample {
  double t_s = 0;
  double x_m = 0, z_m = 0, theta_deg = 0;
  double sigma_x_m = 0, sigma_z_m = 0, sigma_theta_deg = 0;
  SampleStatus status = SampleStatus::kOk;
  // With a record's `pose`: which of its targets this sample's pose was
  // fitted to, bit k for pose->targets[k] (column pose_targets, names joined
  // by "+"); 0: all of them.
  std::uint32_t pose_targets = 0;
  // Columns beyond the spec's, by name, kept as text (a reader ignores
  // what it does not know; the writer writes them back).
  std::map<std::string, std::string> extra;
};

// The start of the comment ejectid's digitiser writes when the charge's
// flash contradicts the declared ignition frame; identify's verdict repeats
// what follows it.
inline constexpr char kFlashDisagreesComment[] = "note: the flash disagrees: ";

// How the record's pose of C was measured, when its digitiser says so (a
// "# pose: ..." comment before the header): a rigid fit of the seat in the
// film's plane (x, z of C and the pitch; every target taken to lie in its own
// plane y = y_es) to the targets' undistorted images, equal weights in
// pixels, through the camera given here (centre, axes R_KW by rows, focal
// lengths in px). ejectid's digitiser writes it; identify then simulates
// what such a fit would see of the model's 3-D attitude (a seat rolled out
// of the plane moves the targets' images), not the model's pitch and C
// directly. Without it, the record's x, z, theta are C and the pitch
// themselves (spec).
//   # pose: camera 1 30 8; axes 1 0 0 0 0 -1 0 -1 0; focal 1060 1060;
//   #   target head -0.03 0.3 1.15; target base 0.4 0.3 0.07   (one line)
struct PoseTarget {
  std::string name;
  std::array<double, 3> p_S{0, 0, 0};  // seat axes, origin C, m
};
struct PoseSource {
  std::array<double, 3> camera_W{0, 0, 0};                // the camera's centre, world, m
  std::array<double, 9> R_KW{1, 0, 0, 0, 1, 0, 0, 0, 1};  // world -> camera axes, by rows
  double fx_px = 1000, fy_px = 1000;
  std::vector<PoseTarget> targets;  // 2..32, names unique
};
inline constexpr char kPoseTargetsColumn[] = "pose_targets";

// What makes `pose` one the reader rejects, or "" when it is usable: the
// axes a rotation, the focal lengths > 0, 2 to 32 targets with unique names
// free of '+', none within 0.1 m of the camera's plane y (its ray could not
// be followed). The reader and ejectid's digitiser, which writes the
// comment, share it.
std::string PoseProblem(const PoseSource& pose);

struct Record {
  std::string case_id;                // from a "# case: ..." comment, if any
  std::vector<std::string> comments;  // other comment lines, without "# "
  std::optional<PoseSource> pose;     // from a "# pose: ..." comment
  std::vector<Sample> samples;        // strictly increasing t_s
};

// Throws ejectid::InputError naming file:line and the column on: a missing
// required column, text or NaN/inf in a number field, a sigma <= 0, an
// unknown status, times not strictly increasing, no samples, a row with the
// wrong number of fields, non-UTF-8 bytes; a "# pose:" comment after the
// header, malformed, with fewer than 2 targets, a name twice, axes that are
// not a rotation, a focal length <= 0 or the camera within 0.1 m of a
// target's plane; a pose_targets field naming a target the
// pose does not declare, or fewer than 2.
Record ReadDigitised(const std::filesystem::path& file);
Record ParseDigitised(const std::string& text, const std::string& name);

// Writes atomically (temporary name, then rename), as FormatDigitised.
void WriteDigitised(const Record& record, const std::filesystem::path& file);
// The file's text: t_s, x_m, z_m to 6 decimals, theta_deg to 5, sigmas in
// their shortest round-trip form (so none rounds to 0), extra columns in
// name order.
std::string FormatDigitised(const Record& record);

}  // namespace ejectid::digitised
