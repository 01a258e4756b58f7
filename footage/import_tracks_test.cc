// `import`'s pose from pixel tracks against the digitiser's on one film:
// tracks made from the film's true target pixels plus noise.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "footage/digitise.h"
#include "footage/render.h"
#include "footage/tracks_csv.h"

namespace ejectid::footage {
namespace {

namespace fs = std::filesystem;

struct Film {
  fs::path root;
  cases::Case c;
  std::string targets_csv;               // truth: frame,target,u_px,v_px,visible_fraction
  std::map<int, Eigen::Vector3d> truth;  // frame -> x, z, theta
};

const Film& RenderedFilm() {
  static const Film film = [] {
    Film f;
    f.root = fs::temp_directory_path() / ("ejectid_import_test_" + std::to_string(getpid()));
    fs::remove_all(f.root);
    RenderOptions opt;
    opt.duration_s = 0.4;
    opt.duplicate_rate = 0;
    opt.drop_rate = 0;
    // The tracks' frame numbers are taken as they are (no drop search), and
    // the shake is removed only where the survey is tracked too.
    opt.shake_px = 0;
    cases::FlightCondition flight;
    flight.altitude_m = 2.6;
    RenderFilm(DefaultCase(flight, opt), AnalyticZeroZeroPose, DefaultEvents(), opt, f.root / "case",
               f.root / "truth");
    f.c = cases::ReadCase(f.root / "case");
    std::ifstream in(f.root / "truth" / "targets.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    f.targets_csv = ss.str();
    std::ifstream traj(f.root / "truth" / "trajectory.csv");
    std::string line;
    std::getline(traj, line);
    while (std::getline(traj, line)) {
      int frame = 0;
      double t = 0, x = 0, z = 0, th = 0;
      if (std::sscanf(line.c_str(), "%d,%lf,%lf,%lf,%lf", &frame, &t, &x, &z, &th) == 5)
        f.truth[frame] = {x, z, th};
    }
    return f;
  }();
  return film;
}

// The truth's pixels of the targets in full view, plus noise, as a tool
// would export them; the survey's too when asked.
std::vector<TrackPoint> NoisyTracks(const Film& f, bool with_survey, double noise_px) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, noise_px);
  std::ostringstream out;
  out << "frame,target,u_px,v_px\n";
  std::istringstream in(f.targets_csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    char name[64];
    int frame = 0;
    double u = 0, v = 0, vis = 0;
    if (std::sscanf(line.c_str(), "%d,%63[^,],%lf,%lf,%lf", &frame, name, &u, &v, &vis) != 5 || vis < 0.98)
      continue;
    const bool seat =
        std::any_of(f.c.targets.begin(), f.c.targets.end(), [&](auto& t) { return t.name == name; });
    if (!seat && !with_survey) continue;
    out << fmt::format("{},{},{:.4f},{:.4f}\n", frame, name, u + n(rng), v + n(rng));
  }
  return ParsePlainTracks(out.str(), "tracks.csv");
}

// RMS over the frames both measured of (a - b) / a's sigma, per channel, and the
// largest such ratio.
struct Agreement {
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();
  double max = 0;
  int n = 0;
};
Agreement Compare(const digitised::Record& a, const digitised::Record& b) {
  std::map<std::string, const digitised::Sample*> by_frame;
  for (const digitised::Sample& s : b.samples) by_frame[s.extra.at("frame")] = &s;
  Agreement g;
  for (const digitised::Sample& s : a.samples) {
    auto it = by_frame.find(s.extra.at("frame"));
    if (it == by_frame.end()) continue;
    const Eigen::Vector3d z((s.x_m - it->second->x_m) / s.sigma_x_m, (s.z_m - it->second->z_m) / s.sigma_z_m,
                            (s.theta_deg - it->second->theta_deg) / s.sigma_theta_deg);
    g.rms += z.cwiseAbs2();
    g.max = std::max(g.max, z.cwiseAbs().maxCoeff());
    ++g.n;
  }
  if (g.n > 0) g.rms = (g.rms / g.n).cwiseSqrt();
  return g;
}

// The spread of the imported record's errors against the truth, in its own sigmas.
Eigen::Vector3d ZStd(const Film& f, const digitised::Record& r) {
  Eigen::Vector3d ss = Eigen::Vector3d::Zero();
  int n = 0;
  for (const digitised::Sample& s : r.samples) {
    const Eigen::Vector3d& t = f.truth.at(std::stoi(s.extra.at("frame")));
    const Eigen::Vector3d z((s.x_m - t.x()) / s.sigma_x_m, (s.z_m - t.y()) / s.sigma_z_m,
                            (s.theta_deg - t.z()) / s.sigma_theta_deg);
    ss += z.cwiseAbs2();
    ++n;
  }
  return (ss / std::max(1, n)).cwiseSqrt();
}

class ImportTracks : public ::testing::TestWithParam<bool> {};

TEST_P(ImportTracks, MatchesTheDigitiserWithinItsSigmas) {
  const Film& f = RenderedFilm();
  DigitiseOptions opt;
  opt.rest_pitch_deg = 16;
  const DigitiseResult digitised = Digitise(f.c, opt);
  // The digitiser's own centre noise on this film is ~0.1-0.2 px.
  const DigitiseResult imported = DigitiseTracks(f.c, NoisyTracks(f, GetParam(), 0.15), "tracks.csv", opt);
  ASSERT_GT(imported.record.samples.size(), 0.9 * digitised.record.samples.size());
  EXPECT_EQ(imported.qa.survey_found, digitised.qa.survey_found);
  const Agreement g = Compare(imported.record, digitised.record);
  ASSERT_GT(g.n, 150);
  for (int k = 0; k < 3; ++k) EXPECT_LT(g.rms[k], 1.5) << "channel " << k << "\n" << imported.qa.Summary();
  EXPECT_LT(g.max, 6.0) << imported.qa.Summary();
  // Honest: its errors against the truth are as large as its sigmas say.
  const Eigen::Vector3d z = ZStd(f, imported.record);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(z[k], 0.6) << "channel " << k << ": " << z.transpose();
    EXPECT_LT(z[k], 1.4) << "channel " << k << ": " << z.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(SurveyFromTheFilmOrTheTracks, ImportTracks, ::testing::Bool());

TEST(ImportTracksBadInput, ATargetTheCaseDoesNotNameIsRefusedWithItsLine) {
  const Film& f = RenderedFilm();
  const auto tracks = ParsePlainTracks("frame,target,u_px,v_px\n0,head,1,2\n1,helmet,1,2\n", "tracks.csv");
  try {
    DigitiseTracks(f.c, tracks, "tracks.csv", DigitiseOptions{});
    FAIL() << "accepted an unknown target";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("tracks.csv:3: target 'helmet' is not in case.yaml", 0), 0u)
        << e.what();
  }
  cases::Case no_ignition = f.c;
  no_ignition.ignition_frame.reset();
  EXPECT_THROW(DigitiseTracks(no_ignition, tracks, "tracks.csv", DigitiseOptions{}), InputError);
}

}  // namespace
}  // namespace ejectid::footage
