#pragma once
// `ejectid survey`: the survey's image positions found in a film's first
// frame without typed-in guesses. Quadrant targets are detected over the
// whole frame (either phase), and matched to the survey's world points as
// a rough camera would see them: standing at a given position, looking at
// the survey's middle with the world's z up on the image. The match is the
// similarity of the image that puts most predicted targets on detections,
// then the plane's homography through the matched ones.

#include <Eigen/Core>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "case/case_file.h"

namespace ejectid::footage {

struct SurveyFinderOptions {
  double min_score = 0.75;       // normalised cross-correlation of a detection
  double tolerance_px = 12;      // a prediction this near a detection matches it
  double max_rotation_deg = 30;  // of the image against the rough camera's
  double max_scale_ratio = 2;    // of the image against the rough camera's, either way
  int max_candidates = 150;      // the strongest detections kept
  double min_contrast_dn = 20;   // grey-level sd over a detection's disc: a flat sky's NCC means nothing
  void Check() const;            // throws InputError on a value out of range
};

struct FoundSurvey {
  cases::Case c;                       // the case with u_px/v_px of the targets found
  std::vector<std::string> not_found;  // survey targets with no detection
  int detections = 0;                  // quadrant targets detected in the frame
  double rms_px = 0;                   // of the matched detections about the homography
};

// Throws InputError when fewer than 4 survey targets match (naming how many
// were detected and matched), or for a camera position on the survey's plane.
// `focal_px`: the case's fx when it has a camera block, else this guess.
FoundSurvey FindSurvey(const cases::Case& c, const cv::Mat& gray, const Eigen::Vector3d& p_WK_rough,
                       double focal_px, const SurveyFinderOptions& opt);

// The frame with each survey target found (green, named) and a line
// saying how many were found and which were not.
void DrawSurvey(const cv::Mat& gray, const FoundSurvey& found, const std::filesystem::path& png);

}  // namespace ejectid::footage
