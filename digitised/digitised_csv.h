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

// Writes atomically (temporary name, then rename).
void WriteDigitised(const Record& record, const std::filesystem::path& file);

}  // namespace ejectid::digitised
