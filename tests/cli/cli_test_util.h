#pragma once
// Helpers of the command-line end-to-end tests: running the built
// executable (EJECTID_BIN) with its stderr kept, and case folders without
// a film (the digitised CSVs are given).

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ejectid::testing {

// Exit code of `ejectid ARGS`; its stderr in *err when asked.
inline int RunEjectid(const std::string& args, std::string* err = nullptr) {
  namespace fs = std::filesystem;
  const char* bin = std::getenv("EJECTID_BIN");
  const fs::path err_file = fs::temp_directory_path() / ("ejectid_cli_stderr_" + std::to_string(getpid()));
  const std::string cmd =
      std::string(bin ? bin : "ejectid") + " " + args + " >/dev/null 2>" + err_file.string();
  const int status = std::system(cmd.c_str());
  if (err) {
    std::ifstream in(err_file);
    std::stringstream ss;
    ss << in.rdbuf();
    *err = ss.str();
  }
  fs::remove(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

inline std::string ZeroZeroFlight(const std::string& wind = "0.0") {
  return "{speed_mps: 0.0, alpha_deg: 0.0, pitch_deg: 0.0, bank_deg: 0.0, altitude_m: 2.6, "
         "wind_mps: " +
         wind + "}";
}

// The whole of a text file ("" when it cannot be read).
inline std::string ReadText(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A case folder (no film: the tests give --digitised) with `flight` and
// `seat` (a built-in name or a file in the folder).
inline std::filesystem::path CaseFolder(const std::string& name, const std::string& flight,
                                        const std::string& seat = "k36dm") {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / ("ejectid_cli_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  std::ofstream(d / "case.yaml") << "format: ejectid-case/1\nid: " << name << "\nseat: " << seat << R"(
film: {file: film.mkv, fps: 500.0, ignition_frame: 10.0}
survey:
  - {name: P1, x_m: -6.0, z_m: 0.0, radius_m: 0.35}
  - {name: P2, x_m: 14.0, z_m: 0.0, radius_m: 0.35}
  - {name: P3, x_m: -6.0, z_m: 30.0, radius_m: 0.35}
  - {name: P4, x_m: 14.0, z_m: 30.0, radius_m: 0.35}
targets:
  - {name: head, x_es_m: 0.10, y_es_m: 0.30, z_es_m: 0.95, radius_m: 0.06}
flight: )" << flight << "\n";
  return d;
}

// A valid digitised CSV of 40 samples of a seat at rest.
inline void WriteSmallCsv(const std::filesystem::path& f) {
  std::ofstream out(f);
  out << "# ejectid-digitised/1\nt_s,x_m,z_m,theta_deg,sigma_x_m,sigma_z_m,sigma_theta_deg,"
         "status\n";
  for (int i = 0; i < 40; ++i) out << 0.002 * i << ",0,0,16,0.01,0.01,0.3,ok\n";
}

}  // namespace ejectid::testing
