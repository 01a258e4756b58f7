#include "footage/survey_finder.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/input_error.h"
#include "common/units.h"
#include "footage/camera_model.h"

namespace ejectid::footage {
namespace {

struct Detection {
  Eigen::Vector2d px;
  double score = 0;
};

// A quadrant target of radius r px facing the camera, upright: white where
// u * v > 0 in image offsets (the plane's a * b > 0, seen from +y), or the
// other phase; blurred as a lens would.
cv::Mat1f QuadrantTemplate(double r, bool inverted, cv::Mat1f* mask) {
  const int half = static_cast<int>(std::ceil(1.1 * r)) + 1;
  cv::Mat1f t(2 * half + 1, 2 * half + 1, 128.0f);
  *mask = cv::Mat1f::zeros(t.size());
  for (int v = -half; v <= half; ++v)
    for (int u = -half; u <= half; ++u) {
      if (u * u + v * v > r * r) continue;
      const bool white = (u * v > 0) != inverted;
      t(v + half, u + half) = white ? 230.0f : 25.0f;
      (*mask)(v + half, u + half) = 1.0f;
    }
  cv::GaussianBlur(t, t, cv::Size(0, 0), 0.7);
  return t;
}

// Quadrant targets of about radius r px anywhere in the frame, in either
// phase: local maxima of the match score, strongest first.
std::vector<Detection> DetectQuadrants(const cv::Mat& gray, double r, const SurveyFinderOptions& opt) {
  cv::Mat1f image, best;
  gray.convertTo(image, CV_32F);
  for (const bool inverted : {false, true}) {
    cv::Mat1f mask, score;
    const cv::Mat1f t = QuadrantTemplate(r, inverted, &mask);
    cv::matchTemplate(image, t, score, cv::TM_CCOEFF_NORMED, mask);
    cv::patchNaNs(score, -1);
    best = best.empty() ? score : cv::max(best, score);
  }
  const int half = static_cast<int>(std::ceil(1.1 * r)) + 1;
  // Flat patches (sky, plates) correlate with anything once normalised.
  const cv::Size box(2 * half + 1, 2 * half + 1);
  cv::Mat1f mean, mean_sq;
  cv::boxFilter(image, mean, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  cv::boxFilter(image.mul(image), mean_sq, CV_32F, box, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  for (int v = 0; v < best.rows; ++v)
    for (int u = 0; u < best.cols; ++u) {
      const double m = mean(v + half, u + half), var = mean_sq(v + half, u + half) - m * m;
      if (!(var >= opt.min_contrast_dn * opt.min_contrast_dn)) best(v, u) = -1;
    }
  cv::Mat1f peaks;
  cv::dilate(best, peaks, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * half + 1, 2 * half + 1)));
  // The peak to a fraction of a pixel: a parabola through it and its neighbours.
  auto vertex = [](double m, double c, double p) {
    const double d = m - 2 * c + p;
    return d < 0 ? std::clamp(0.5 * (m - p) / d, -0.5, 0.5) : 0.0;
  };
  std::vector<Detection> out;
  for (int v = 1; v + 1 < best.rows; ++v)
    for (int u = 1; u + 1 < best.cols; ++u)
      if (best(v, u) >= opt.min_score && best(v, u) == peaks(v, u))
        out.push_back({{u + half + vertex(best(v, u - 1), best(v, u), best(v, u + 1)),
                        v + half + vertex(best(v - 1, u), best(v, u), best(v + 1, u))},
                       best(v, u)});
  std::sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
  if (static_cast<int>(out.size()) > opt.max_candidates) out.resize(opt.max_candidates);
  return out;
}

// For each prediction mapped by `map`, the nearest detection within the
// tolerance (-1: none); the number matched.
template <typename Map>
int Assign(const std::vector<Eigen::Vector2d>& predicted, const std::vector<Detection>& det, const Map& map,
           double tolerance_px, std::vector<int>* match) {
  match->assign(predicted.size(), -1);
  int n = 0;
  for (size_t i = 0; i < predicted.size(); ++i) {
    const Eigen::Vector2d p = map(predicted[i]);
    double best = tolerance_px;
    for (size_t k = 0; k < det.size(); ++k) {
      const double d = (det[k].px - p).norm();
      if (d < best) best = d, (*match)[i] = static_cast<int>(k);
    }
    n += (*match)[i] >= 0;
  }
  return n;
}

// The similarity of the image (rotation, scale, shift) that puts the most
// predictions on detections, from every pair of far-apart predictions and
// pair of detections.
std::vector<int> MatchBySimilarity(const std::vector<Eigen::Vector2d>& predicted,
                                   const std::vector<Detection>& det, const SurveyFinderOptions& opt) {
  using C = std::complex<double>;
  auto cx = [](const Eigen::Vector2d& p) { return C(p.x(), p.y()); };
  std::vector<std::pair<double, std::pair<int, int>>> pairs;
  for (size_t i = 0; i < predicted.size(); ++i)
    for (size_t j = i + 1; j < predicted.size(); ++j)
      pairs.push_back({-(predicted[i] - predicted[j]).norm(), {static_cast<int>(i), static_cast<int>(j)}});
  std::sort(pairs.begin(), pairs.end());
  if (pairs.size() > 6) pairs.resize(6);
  std::vector<int> best_match, match;
  int best_n = 0;
  for (const auto& [neg_len, ij] : pairs) {
    const C pi = cx(predicted[ij.first]), pj = cx(predicted[ij.second]);
    for (size_t a = 0; a < det.size(); ++a)
      for (size_t b = 0; b < det.size(); ++b) {
        if (a == b) continue;
        const C z = (cx(det[b].px) - cx(det[a].px)) / (pj - pi);
        if (std::abs(z) > opt.max_scale_ratio || std::abs(z) < 1 / opt.max_scale_ratio ||
            std::abs(std::arg(z)) > opt.max_rotation_deg * kDegToRad)
          continue;
        const C qa = cx(det[a].px);
        const int n = Assign(
            predicted, det,
            [&](const Eigen::Vector2d& p) {
              const C q = z * (cx(p) - pi) + qa;
              return Eigen::Vector2d(q.real(), q.imag());
            },
            opt.tolerance_px, &match);
        if (n > best_n) best_n = n, best_match = match;
      }
  }
  return best_match;
}

}  // namespace

void SurveyFinderOptions::Check() const {
  if (!(min_score > 0 && min_score < 1)) throw InputError("survey options", "min_score must be in (0, 1)");
  if (!(tolerance_px > 0)) throw InputError("survey options", "tolerance_px must be > 0");
  if (!(max_rotation_deg > 0 && max_rotation_deg <= 180))
    throw InputError("survey options", "max_rotation_deg in (0, 180]");
  if (!(max_scale_ratio >= 1)) throw InputError("survey options", "max_scale_ratio must be >= 1");
  if (max_candidates < 4) throw InputError("survey options", "max_candidates must be >= 4");
  if (!(min_contrast_dn >= 0)) throw InputError("survey options", "min_contrast_dn must be >= 0");
}

FoundSurvey FindSurvey(const cases::Case& c, const cv::Mat& gray, const Eigen::Vector3d& p_WK_rough,
                       double focal_px, const SurveyFinderOptions& opt) {
  opt.Check();
  if (std::abs(p_WK_rough.y()) < 1)
    throw InputError("--camera-at", "y must be off the survey's plane y = 0 (the camera stands at +y)");
  PinholeCamera cam;
  cam.fx = cam.fy = c.camera ? c.camera->fx : focal_px;
  cam.cx = c.camera ? c.camera->cx : (gray.cols - 1) / 2.0;
  cam.cy = c.camera ? c.camera->cy : (gray.rows - 1) / 2.0;
  if (c.camera) cam.dist = c.camera->dist;
  Eigen::Vector3d middle = Eigen::Vector3d::Zero();
  for (const cases::SurveyTarget& s : c.survey) middle += Eigen::Vector3d(s.x_m, 0, s.z_m) / c.survey.size();
  cam.p_WK = p_WK_rough;
  cam.R_KW = LookAt(p_WK_rough, middle);
  std::vector<Eigen::Vector2d> predicted;
  std::vector<double> radius;
  for (const cases::SurveyTarget& s : c.survey) {
    predicted.push_back(cam.Project({s.x_m, 0, s.z_m}));
    radius.push_back(s.radius_m * cam.fx / cam.ToCamera({s.x_m, 0, s.z_m}).z());
  }
  std::nth_element(radius.begin(), radius.begin() + radius.size() / 2, radius.end());
  const double r = std::max(3.0, radius[radius.size() / 2]);
  FoundSurvey found;
  found.c = c;
  const std::vector<Detection> det = DetectQuadrants(gray, r, opt);
  found.detections = static_cast<int>(det.size());
  std::vector<int> match = MatchBySimilarity(predicted, det, opt);
  // Through the plane's homography of the matched targets, once more.
  std::vector<cv::Point2f> world, px;
  for (size_t i = 0; i < match.size(); ++i)
    if (match[i] >= 0) {
      world.emplace_back(static_cast<float>(c.survey[i].x_m), static_cast<float>(c.survey[i].z_m));
      px.emplace_back(static_cast<float>(det[match[i]].px.x()), static_cast<float>(det[match[i]].px.y()));
    }
  if (world.size() < 4)
    throw InputError("survey",
                     fmt::format("only {} of {} survey targets matched ({} quadrant targets detected in the "
                                 "first frame); check --camera-at (m, world frame) and the focal length",
                                 world.size(), c.survey.size(), det.size()));
  const cv::Mat H = cv::findHomography(world, px, 0);
  if (H.empty()) throw InputError("survey", "the matched targets give no homography (collinear?)");
  std::vector<Eigen::Vector2d> plane;
  for (const cases::SurveyTarget& s : c.survey) plane.emplace_back(s.x_m, s.z_m);
  auto through_h = [&H](const Eigen::Vector2d& w) {
    const cv::Mat v = H * (cv::Mat_<double>(3, 1) << w.x(), w.y(), 1);
    return Eigen::Vector2d(v.at<double>(0) / v.at<double>(2), v.at<double>(1) / v.at<double>(2));
  };
  Assign(plane, det, through_h, opt.tolerance_px, &match);
  double ss = 0;
  int n = 0;
  for (size_t i = 0; i < c.survey.size(); ++i) {
    cases::SurveyTarget& s = found.c.survey[i];
    if (match[i] < 0) {
      found.not_found.push_back(s.name);
      s.u_px.reset();
      s.v_px.reset();
      continue;
    }
    const Eigen::Vector2d q = det[match[i]].px;
    s.u_px = std::round(q.x() * 10) / 10;
    s.v_px = std::round(q.y() * 10) / 10;
    ss += (q - through_h(plane[i])).squaredNorm();
    ++n;
  }
  if (n < 4)
    throw InputError("survey", fmt::format("only {} survey targets matched the plane's homography", n));
  found.rms_px = std::sqrt(ss / n);
  return found;
}

void DrawSurvey(const cv::Mat& gray, const FoundSurvey& found, const std::filesystem::path& png) {
  cv::Mat canvas;
  cv::cvtColor(gray, canvas, cv::COLOR_GRAY2BGR);
  for (const cases::SurveyTarget& s : found.c.survey) {
    if (!s.u_px || !s.v_px) continue;
    const cv::Point2d p(*s.u_px, *s.v_px);
    cv::drawMarker(canvas, p, cv::Scalar(0, 220, 0), cv::MARKER_CROSS, 21, 1);
    cv::putText(canvas, s.name, p + cv::Point2d(12, -12), cv::FONT_HERSHEY_PLAIN, 1.2, cv::Scalar(0, 220, 0));
  }
  std::string label = fmt::format("survey: {} of {} found ({} detections), {:.2f} px about the homography",
                                  found.c.survey.size() - found.not_found.size(), found.c.survey.size(),
                                  found.detections, found.rms_px);
  for (const std::string& n : found.not_found) label += ", " + n + " not found";
  cv::putText(canvas, label, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 220, 0), 2);
  cv::imwrite(png.string(), canvas);
}

}  // namespace ejectid::footage
