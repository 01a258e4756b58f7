#pragma once
// Two run folders side by side (`ejectid compare RUN_A RUN_B`): the
// parameters both fitted and how far apart they are in their combined
// sigma, the final trajectories overlaid, and the final fits' standardised
// residuals overlaid. Self-contained HTML, A4-printable.

#include <filesystem>
#include <string>

namespace ejectid::reports {

// Reads both run folders (run_folder::ReadRunFolder) and writes `page`
// atomically. Throws InputError naming the file and field of a malformed one.
void WriteCompareReport(const std::filesystem::path& run_a, const std::filesystem::path& run_b,
                        const std::filesystem::path& page);

}  // namespace ejectid::reports
