// `ejectid survey CASE_DIR --camera-at X,Y,Z --out DIR`: the survey's
// u_px/v_px found in the film's first frame from a rough camera position
// (m, world frame) -> DIR/case.yaml (the case with them filled in, its film
// named by a path from DIR) and DIR/survey.png to check them by eye.
#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "case/case_file.h"
#include "cli/commands.h"
#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/text.h"
#include "footage/film_reader.h"
#include "footage/survey_finder.h"

namespace ejectid::cli {
namespace {

struct SurveyArgs {
  std::string case_dir, out, camera_at;
  double focal_px = 0;
  bool force = false;
};

Eigen::Vector3d ParsePosition(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string f; std::getline(ss, f, ',');)
    v.push_back(ParseFiniteNumber(f, "coordinate", "--camera-at"));
  if (v.size() != 3) throw InputError("--camera-at", "expected X,Y,Z in m, got '" + text + "'");
  return {v[0], v[1], v[2]};
}

void RunSurvey(const SurveyArgs& a) {
  const cases::Case c = cases::ReadCase(a.case_dir);
  const Eigen::Vector3d p_WK = ParsePosition(a.camera_at);
  if (!c.camera && !(a.focal_px > 0))
    throw InputError("--focal", "needed when case.yaml has no camera block (a guess of fx in px)");
  footage::FilmReader film(c.dir / c.film_file);
  cv::Mat gray;
  if (!film.Next(&gray)) throw InputError(film.path().string(), "cannot read the first frame");
  const footage::FoundSurvey found =
      footage::FindSurvey(c, gray, p_WK, a.focal_px, footage::SurveyFinderOptions{});
  const std::filesystem::path out(a.out);
  PrepareOutputDir(out, a.force);
  cases::Case written = found.c;
  written.film_file = std::filesystem::relative(std::filesystem::absolute(c.dir / c.film_file),
                                                std::filesystem::absolute(out))
                          .string();
  cases::WriteCase(written, out);
  footage::DrawSurvey(gray, found, out / "survey.png");
  std::cout << fmt::format(
      "{} of {} survey targets found ({} quadrant targets detected), {:.2f} px RMS about the "
      "plane's homography\n",
      c.survey.size() - found.not_found.size(), c.survey.size(), found.detections, found.rms_px);
  for (const cases::SurveyTarget& s : found.c.survey)
    if (s.u_px && s.v_px)
      std::cout << fmt::format("  {}: u_px {:.1f}, v_px {:.1f}\n", s.name, *s.u_px, *s.v_px);
  for (const std::string& n : found.not_found) std::cout << "  " << n << ": not found\n";
}

}  // namespace

void RegisterSurvey(CLI::App& app) {
  auto args = std::make_shared<SurveyArgs>();
  CLI::App* sub =
      app.add_subcommand("survey", "Find the survey targets in the first frame and fill in u_px/v_px");
  sub->add_option("case_dir", args->case_dir, "Case folder (case.yaml and the film)")->required();
  sub->add_option("--camera-at", args->camera_at, "Rough camera position X,Y,Z in m (world frame, y > 0)")
      ->required();
  sub->add_option("--focal", args->focal_px, "Focal length guess, px, when case.yaml has no camera block")
      ->check(CLI::PositiveNumber);
  sub->add_option("--out", args->out, "Output folder: case.yaml with the survey's pixels, survey.png")
      ->required();
  sub->add_flag("--force", args->force, "Write into a non-empty output folder");
  sub->callback([args] { RunSurvey(*args); });
}

}  // namespace ejectid::cli
