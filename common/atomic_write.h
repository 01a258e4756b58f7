#pragma once
// Outputs are written under a temporary name and renamed when complete, so
// an interrupted run never leaves a half-written file that looks whole.

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace ejectid {

// Writes `path` by calling `write` on a stream to `path.tmp-<pid>`, then
// renames it over `path`. Throws std::runtime_error (naming the file) when
// the stream fails; the temporary is removed.
void WriteFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);
void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents);

// Prepares an output folder: creates it, or, if it already holds files,
// refuses (InputError naming it) unless `force` is set.
void PrepareOutputDir(const std::filesystem::path& dir, bool force);
// The same, and with `force` the earlier run's outputs are removed first:
// each of `outputs` (names relative to `dir`, files or folders the command
// writes whole), so the folder never mixes two runs. Anything else in
// `dir` is left alone.
void PrepareOutputDir(const std::filesystem::path& dir, bool force,
                      const std::vector<std::filesystem::path>& outputs);

}  // namespace ejectid
