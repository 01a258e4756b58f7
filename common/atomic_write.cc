#include "common/atomic_write.h"

#include <unistd.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/input_error.h"

namespace ejectid {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  const fs::path tmp = path.string() + ".tmp-" + std::to_string(static_cast<long>(getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path.string() + ": cannot open for writing");
    try {
      write(out);
    } catch (...) {
      out.close();
      fs::remove(tmp);
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      fs::remove(tmp);
      throw std::runtime_error(path.string() + ": write failed");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp);
    throw std::runtime_error(path.string() + ": rename failed: " + ec.message());
  }
}

void WriteFileAtomically(const fs::path& path, const std::string& contents) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << contents; });
}

void PrepareOutputDir(const fs::path& dir, bool force) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw InputError(dir.string(), "exists and is not a folder");
    if (!force && !fs::is_empty(dir, ec))
      throw InputError(dir.string(),
                       "already holds a previous run's outputs; pass --force to "
                       "overwrite them");
    return;
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string(), "cannot create folder: " + ec.message());
}

void PrepareOutputDir(const fs::path& dir, bool force, const std::vector<fs::path>& outputs) {
  PrepareOutputDir(dir, force);
  for (const fs::path& name : outputs) {
    if (name.empty() || name.is_absolute() || *name.begin() == "..")
      throw std::logic_error("an output name must lie inside its folder: " + name.string());
    std::error_code ec;
    fs::remove_all(dir / name, ec);
    if (ec)
      throw InputError((dir / name).string(), "cannot remove the earlier run's output: " + ec.message());
  }
}

}  // namespace ejectid
