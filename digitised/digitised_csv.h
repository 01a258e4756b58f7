#pragma once
// The digitised trajectory CSV (../shared/spec/case-format.md): what
// `digitise` writes, what `identify` reads, and what a user brings from
// another motion-analysis tool. Reader and writer live together.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace ejectid::digitised {

enum class SampleStatus { kOk, kSuspect };

struct Sample {
  double t_s = 0;
  double x_m = 0, z_m = 0, theta_deg = 0;
  double sigma_x_m = 0, sigma_z_m = 0, sigma_theta_deg = 0;
  SampleStatus status = SampleStatus::kOk;
  // Columns beyond the spec's, by name, kept as text (a reader ignores
  // what it does not know; the writer writes them back).
  std::map<std::string, std::string> extra;
};

// The start of the comment ejectid's digitiser writes when the charge's
// flash contradicts the declared ignition frame; identify's verdict repeats
// what follows it.
inline constexpr char kFlashDisagreesComment[] = "note: the flash disagrees: ";

struct Record {
  std::string case_id;          // from a "# case: ..." comment, if any
  std::vector<std::string> comments;  // other comment lines, without "# "
  std::vector<Sample> samples;  // strictly increasing t_s
};

// Throws ejectid::InputError naming file:line and the column on: a missing
// required column, text or NaN/inf in a number field, a sigma <= 0, an
// unknown status, times not strictly increasing, no samples, a row with the
// wrong number of fields, non-UTF-8 bytes.
Record ReadDigitised(const std::filesystem::path& file);
Record ParseDigitised(const std::string& text, const std::string& name);

// Writes atomically (temporary name, then rename), as FormatDigitised.
void WriteDigitised(const Record& record, const std::filesystem::path& file);
// The file's text: t_s, x_m, z_m to 6 decimals, theta_deg to 5, sigmas in
// their shortest round-trip form (so none rounds to 0), extra columns in
// name order.
std::string FormatDigitised(const Record& record);

}  // namespace ejectid::digitised
