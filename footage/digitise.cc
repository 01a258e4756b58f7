#include "footage/digitise.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <glog/logging.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <sstream>

#include "common/input_error.h"
#include "common/units.h"
#include "footage/camera_model.h"
#include "footage/film_reader.h"
#include "footage/frame_writer_thread.h"
#include "footage/seat_drawing.h"

namespace ejectid::footage {
namespace {

// How a quadrant target appears: image offset = A * (a, b) / radius for a
// point (a, b) of the target's plane.
struct QuadrantLook {
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  double background = kSeatShade;
  // Which quarters are white: false where a * b > 0 (the renderer's), true
  // for the other phase. Each range paints its own, so it is found at rest.
  bool inverted = false;
  Eigen::Vector2d motion_px = Eigen::Vector2d::Zero();  // blur streak over the exposure
  // When set, the exact map (perspective) from image offset to (a, b) /
  // radius, homogeneous; A is then its affine part at the centre. Matters
  // for the large survey targets: the far side of a 0.35 m disc is ~0.2 %
  // smaller, which moves the rim's centre 0.02-0.05 px off the cross's.
  std::optional<Eigen::Matrix3d> image_to_plane;
};

// The template's shading: each sub-sample is a box of side 1/kSub px, shaded
// by how much of it lies on each side of the cross and of the rim
// (distances in px from the plane's gradients). Point samples would quantise
// every edge to 1/kSub px, so the template would move in steps as its offset
// changes and the model fit would stop anywhere within a step (up to +-0.1
// px on the survey's nearly axis-aligned crosses).
class TemplateShading {
 public:
  static constexpr int kSub = 4;

  explicit TemplateShading(const QuadrantLook& look)
      : look_(look),
        A_inv_(look.A.inverse()),
        grad_a_(A_inv_.row(0).norm()),
        grad_b_(A_inv_.row(1).norm()),
        grad_r_(0.5 * (grad_a_ + grad_b_)) {}

  // The value of the sub-sample at `d` px from the target's centre; with
  // `dsum`, its derivative with respect to the template's offset added there.
  double Value(const Eigen::Vector2d& d, Eigen::Vector2d* dsum) const {
    Eigen::Vector2d ab;
    Eigen::Matrix2d dab_dd = A_inv_;
    if (look_.image_to_plane) {
      const Eigen::Matrix3d& H = *look_.image_to_plane;
      const Eigen::Vector3d h = H * Eigen::Vector3d(d.x(), d.y(), 1.0);
      ab = h.head<2>() / h.z();
      dab_dd = (H.topLeftCorner<2, 2>() - ab * H.block<1, 2>(2, 0)) / h.z();
    } else {
      ab = A_inv_ * d;
    }
    double sa = 0, sb = 0, sr = 0;
    const double ca = Cover(ab.x() / grad_a_, &sa), cb = Cover(ab.y() / grad_b_, &sb);
    const double rho = ab.norm();
    const double inside = Cover((1 - rho) / grad_r_, &sr);
    const double same = ca * cb + (1 - ca) * (1 - cb);
    const double bright = look_.inverted ? 1 - same : same;
    const double shade = kDark + kSpan * bright;
    if (dsum && !(sa == 0 && sb == 0 && sr == 0)) {
      // d value / d ab, then / d offset = -(d ab / d d)^T d value / d ab.
      Eigen::Vector2d g = Eigen::Vector2d::Zero();
      if (sr != 0 && rho > 1e-12) g += (shade - look_.background) * (-sr / grad_r_) * ab / rho;
      const double phase = look_.inverted ? -1 : 1;
      g.x() += phase * inside * kSpan * (2 * cb - 1) * sa / grad_a_;
      g.y() += phase * inside * kSpan * (2 * ca - 1) * sb / grad_b_;
      *dsum -= dab_dd.transpose() * g;
    }
    return inside * shade + (1 - inside) * look_.background;
  }

 private:
  static constexpr double kW = 1.0 / kSub;
  static constexpr double kDark = 22.0, kSpan = 236.0 - 22.0;

  // Coverage of a ramp 1/kSub px wide, and its slope (per px of distance).
  static double Cover(double dist_px, double* slope) {
    const double c = 0.5 + dist_px / kW;
    if (c <= 0 || c >= 1) {
      *slope = 0;
      return std::clamp(c, 0.0, 1.0);
    }
    *slope = 1 / kW;
    return c;
  }

  const QuadrantLook& look_;
  const Eigen::Matrix2d A_inv_;
  const double grad_a_, grad_b_, grad_r_;
};

// The motion blur's line kernel along look.motion_px; empty under half a px.
cv::Mat1f MotionKernel(const QuadrantLook& look) {
  const double len = look.motion_px.norm();
  cv::Mat1f kernel;
  if (len <= 0.5) return kernel;
  const int k = 2 * static_cast<int>(std::ceil(len / 2)) + 1;
  kernel = cv::Mat1f::zeros(k, k);
  const int steps = 4 * k;
  for (int s = 0; s < steps; ++s) {
    const double f = (s + 0.5) / steps - 0.5;
    const int x = static_cast<int>(std::lround(k / 2 + f * look.motion_px.x()));
    const int y = static_cast<int>(std::lround(k / 2 + f * look.motion_px.y()));
    kernel(std::clamp(y, 0, k - 1), std::clamp(x, 0, k - 1)) += 1.0f / steps;
  }
  return kernel;
}

// A synthetic template of the target as the camera should see it: follows
// the seat's rotation and scale, never the image, so it cannot drift. With
// d_du / d_dv, also its exact derivatives with respect to `offset` (the
// model fit's Jacobian, in the same pass).
cv::Mat1f MakeTemplate(const QuadrantLook& look, int half,
                       const Eigen::Vector2d& offset = Eigen::Vector2d::Zero(), cv::Mat1f* d_du = nullptr,
                       cv::Mat1f* d_dv = nullptr) {
  constexpr int kSub = TemplateShading::kSub;
  const int n = 2 * half + 1;
  cv::Mat1f t(n, n);
  const bool derivs = d_du && d_dv;
  if (derivs) {
    d_du->create(n, n);
    d_dv->create(n, n);
  }
  const TemplateShading shading(look);
  for (int v = 0; v < n; ++v)
    for (int u = 0; u < n; ++u) {
      double sum = 0;
      Eigen::Vector2d dsum = Eigen::Vector2d::Zero();  // d value / d offset, summed
      for (int i = 0; i < kSub; ++i)
        for (int j = 0; j < kSub; ++j) {
          const Eigen::Vector2d d(u - half - offset.x() + (i + 0.5) / kSub - 0.5,
                                  v - half - offset.y() + (j + 0.5) / kSub - 0.5);
          sum += shading.Value(d, derivs ? &dsum : nullptr);
        }
      t(v, u) = static_cast<float>(sum / (kSub * kSub));
      if (derivs) {
        (*d_du)(v, u) = static_cast<float>(dsum.x() / (kSub * kSub));
        (*d_dv)(v, u) = static_cast<float>(dsum.y() / (kSub * kSub));
      }
    }
  // Blur: linear, so the derivatives take the same filters.
  std::vector<cv::Mat1f*> images{&t};
  if (derivs) {
    images.push_back(d_du);
    images.push_back(d_dv);
  }
  const cv::Mat1f kernel = MotionKernel(look);
  for (cv::Mat1f* im : images) {
    if (!kernel.empty()) cv::filter2D(*im, *im, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    cv::GaussianBlur(*im, *im, cv::Size(0, 0), 0.7);
  }
  return t;
}

struct Located {
  bool ok = false;
  Eigen::Vector2d px;
  double score = 0, second = 0, amplitude = 0;
  std::string reason;
};

// Where a second peak near the first does not make a match ambiguous: the
// prediction picks the first when that lies within `near_px` of it and the
// second at least 2 near_px farther (its error is too small to have put the
// target there). 0: any second peak that close is ambiguous.
struct Resolve {
  double near_px = 0;
};

// Template match in a window around `guess`, then the saddle point to
// sub-pixel with cornerSubPix.
cv::Mat1f DiscMask(const QuadrantLook& look, int half, double radius_px) {
  cv::Mat1f mask = cv::Mat1f::zeros(2 * half + 1, 2 * half + 1);
  cv::circle(mask, cv::Point(half, half),
             static_cast<int>(std::lround(1.1 * radius_px + look.motion_px.norm() / 2)), 1.0, -1);
  return mask;
}

// Sub-pixel centre by fitting the target's model (gain, offset and
// position of the blurred template) to the image on the disc: Gauss-Newton
// from the saddle point. Uses every pixel of the disc, so it neither
// pixel-locks nor follows noise the way a 3-point peak fit does.
bool RefineOnModel(const cv::Mat& gray, const QuadrantLook& look, int half, double radius_px,
                   Eigen::Vector2d* px, double* gain) {
  const cv::Mat1f mask = DiscMask(look, half, radius_px);
  Eigen::Vector2d c = *px;
  for (int it = 0; it < 6; ++it) {
    const cv::Point c0(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y())));
    const cv::Rect r(c0.x - half, c0.y - half, 2 * half + 1, 2 * half + 1);
    if ((r & cv::Rect(0, 0, gray.cols, gray.rows)) != r) return false;
    cv::Mat1f patch;
    gray(r).convertTo(patch, CV_32F);
    const Eigen::Vector2d offset = c - Eigen::Vector2d(c0.x, c0.y);
    cv::Mat1f tu, tv;  // d template / d offset
    const cv::Mat1f t0 = MakeTemplate(look, half, offset, &tu, &tv);
    // Linearised model: patch = a * (t0 + du * dT/du + dv * dT/dv) + b.
    Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
    double sw = 0, st = 0, sp = 0, stt = 0, stp = 0;
    for (int v = 0; v < t0.rows; ++v)
      for (int u = 0; u < t0.cols; ++u) {
        if (mask(v, u) == 0) continue;
        sw += 1;
        st += t0(v, u);
        sp += patch(v, u);
        stt += t0(v, u) * t0(v, u);
        stp += t0(v, u) * patch(v, u);
      }
    const double a = (sw * stp - st * sp) / std::max(1e-9, sw * stt - st * st);
    const double b = (sp - a * st) / sw;
    if (!(a > 0.1)) return false;
    *gain = a;
    for (int v = 0; v < t0.rows; ++v)
      for (int u = 0; u < t0.cols; ++u) {
        if (mask(v, u) == 0) continue;
        const Eigen::Vector4d J(t0(v, u), 1.0, a * tu(v, u), a * tv(v, u));
        const double res = patch(v, u) - (a * t0(v, u) + b);
        JtJ += J * J.transpose();
        Jtr += J * res;
      }
    const Eigen::Vector4d step = JtJ.ldlt().solve(Jtr);
    if (!step.allFinite()) return false;
    c += step.tail<2>().cwiseMax(-1.0).cwiseMin(1.0);
    if (step.tail<2>().norm() < 1e-3) break;
  }
  if ((c - *px).norm() > 0.6 * radius_px + 0.5) return false;
  *px = c;
  return true;
}

int TemplateHalf(const QuadrantLook& look, double radius_px) {
  // Mostly the disc: what surrounds a target is not known.
  return static_cast<int>(std::ceil(1.15 * radius_px + look.motion_px.norm() / 2)) + 1;
}

// The template's normalised match over a search window around a guess, in
// window pixels (a score at (u, v) is the template centred at window.tl() +
// (u, v) + (half, half)).
struct MatchScores {
  cv::Rect window;
  cv::Mat patch;  // the window, float
  cv::Mat1f score;
  int half = 0;
  Eigen::Vector2d ImagePx(const cv::Point& at) const {
    return Eigen::Vector2d(window.x + at.x + half, window.y + at.y + half);
  }
};

// Scored on the disc only: the plate's rim and what lies beyond it change as
// the seat turns. The seat's other targets look the same: each is searched
// for only in its own cell (the points nearer its prediction than any
// other's), so a neighbour a few px away is neither taken nor counted as
// ambiguity.
void ScoreWindow(const cv::Mat& gray, const Eigen::Vector2d& guess, const QuadrantLook& look,
                 double radius_px, const cv::Mat1f& templ, const std::vector<Eigen::Vector2d>& others,
                 MatchScores& m) {
  gray(m.window).convertTo(m.patch, CV_32F);
  const cv::Mat1f mask = DiscMask(look, m.half, radius_px);
  cv::matchTemplate(m.patch, templ, m.score, cv::TM_CCOEFF_NORMED, mask);
  cv::patchNaNs(m.score, -1);
  for (const Eigen::Vector2d& o : others) {
    const Eigen::Vector2d mid = 0.5 * (o + guess), dir = (o - guess).normalized();
    for (int v = 0; v < m.score.rows; ++v)
      for (int u = 0; u < m.score.cols; ++u) {
        const Eigen::Vector2d q(m.window.x + u + m.half, m.window.y + v + m.half);
        if ((q - mid).dot(dir) > 0) m.score(v, u) = -1;
      }
  }
}

// The best match, or why it is not taken: too low, a second peak away from
// it (another target, or a look-alike) nearly as good and not resolved by
// `resolve`, or at the window's edge.
bool TakeBestMatch(const MatchScores& m, const Eigen::Vector2d& guess, double radius_px, double min_score,
                   double max_ambiguity, Resolve resolve, cv::Point* at, Located& out) {
  double best = 0;
  cv::minMaxLoc(m.score, nullptr, &best, nullptr, at);
  out.score = best;
  cv::Mat1b away(m.score.size(), 255);
  cv::circle(away, *at, static_cast<int>(std::ceil(1.2 * radius_px)) + 1, 0, -1);
  double second = 0;
  cv::Point second_at;
  cv::minMaxLoc(m.score, nullptr, &second, nullptr, &second_at, away);
  out.second = second;
  if (!(best >= min_score)) {
    out.reason = fmt::format("low match score {:.2f} (smoke, flame or blur)", best);
    return false;
  }
  if (second > max_ambiguity * best) {
    const double d1 = (m.ImagePx(*at) - guess).norm(), d2 = (m.ImagePx(second_at) - guess).norm();
    if (!(resolve.near_px > 0 && d1 <= resolve.near_px && d2 >= d1 + 2 * resolve.near_px)) {
      out.reason = fmt::format("ambiguous match ({:.2f} vs {:.2f}; {:.1f} and {:.1f} px from the prediction)",
                               second, best, d2, d1);
      return false;
    }
  }
  if (at->x == 0 || at->y == 0 || at->x == m.score.cols - 1 || at->y == m.score.rows - 1) {
    out.reason = "jump from prediction beyond the search window";
    return false;
  }
  return true;
}

// Small targets (a few px across): cornerSubPix's window is then mostly rim
// and often settles half a quadrant off, so the model fit starts from the
// match peak, refined by a parabola through its neighbours.
bool RefinePeakOnModel(const cv::Mat& gray, const QuadrantLook& look, double radius_px, const MatchScores& m,
                       const cv::Point& at, Located& out) {
  auto vertex = [](double minus, double c0, double plus) {
    const double d = minus - 2 * c0 + plus;
    return d < 0 ? std::clamp(0.5 * (minus - plus) / d, -0.5, 0.5) : 0.0;
  };
  const double best = out.score;
  out.px = m.ImagePx(at) + Eigen::Vector2d(vertex(m.score(at.y, at.x - 1), best, m.score(at.y, at.x + 1)),
                                           vertex(m.score(at.y - 1, at.x), best, m.score(at.y + 1, at.x)));
  if (!RefineOnModel(gray, look, m.half, radius_px, &out.px, &out.amplitude)) {
    out.reason = "target model does not fit";
    return false;
  }
  return true;
}

// The saddle point near the peak; the window inside the disc, whose rim
// pulls a larger window off the saddle.
bool RefinePeakOnSaddle(const cv::Mat& gray, double radius_px, const Eigen::Vector2d& peak, Located& out) {
  std::vector<cv::Point2f> corner{cv::Point2f(static_cast<float>(peak.x()), static_cast<float>(peak.y()))};
  const int win = std::max(2, static_cast<int>(0.6 * radius_px));
  cv::cornerSubPix(gray, corner, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-4));
  out.px = {corner[0].x, corner[0].y};
  if ((out.px - peak).norm() > 0.8 * radius_px + 1) {
    out.reason = "saddle point not found near the match";
    return false;
  }
  return true;
}

Located LocateQuadrant(const cv::Mat& gray, const Eigen::Vector2d& guess, double search_px,
                       const QuadrantLook& look, double radius_px, double min_score, double max_ambiguity,
                       const cv::Mat1f* cached_template = nullptr, bool model_refine = false,
                       const std::vector<Eigen::Vector2d>& others = {}, Resolve resolve = {}) {
  Located out;
  MatchScores m;
  m.half = TemplateHalf(look, radius_px);
  const int R = static_cast<int>(std::ceil(search_px));
  m.window = cv::Rect(static_cast<int>(std::lround(guess.x())) - R - m.half,
                      static_cast<int>(std::lround(guess.y())) - R - m.half, 2 * (R + m.half) + 1,
                      2 * (R + m.half) + 1);
  if ((m.window & cv::Rect(0, 0, gray.cols, gray.rows)) != m.window) {
    out.reason = "out of frame";
    return out;
  }
  const cv::Mat1f templ = cached_template ? *cached_template : MakeTemplate(look, m.half);
  ScoreWindow(gray, guess, look, radius_px, templ, others, m);
  cv::Point at;
  if (!TakeBestMatch(m, guess, radius_px, min_score, max_ambiguity, resolve, &at, out)) return out;
  // Contrast: least-squares amplitude of the template in the patch.
  const cv::Mat1f p = m.patch(cv::Rect(at.x, at.y, templ.cols, templ.rows));
  const double pm = cv::mean(p)[0], tm = cv::mean(templ)[0];
  const cv::Mat1f pc = p - pm, tc = templ - tm;
  out.amplitude = pc.dot(tc) / std::max(1e-9, tc.dot(tc));
  out.ok = model_refine ? RefinePeakOnModel(gray, look, radius_px, m, at, out)
                        : RefinePeakOnSaddle(gray, radius_px, m.ImagePx(at), out);
  return out;
}

// LocateQuadrant in the look's phase and in the other; *look keeps the
// phase that was found (or, neither found, scored higher).
Located LocateInEitherPhase(const cv::Mat& gray, const Eigen::Vector2d& guess, double search_px,
                            QuadrantLook* look, double radius_px, double min_score, double max_ambiguity) {
  const Located as_given =
      LocateQuadrant(gray, guess, search_px, *look, radius_px, min_score, max_ambiguity, nullptr, true);
  QuadrantLook other = *look;
  other.inverted = !look->inverted;
  const Located flipped =
      LocateQuadrant(gray, guess, search_px, other, radius_px, min_score, max_ambiguity, nullptr, true);
  const bool take_flipped = flipped.ok != as_given.ok ? flipped.ok : flipped.score > as_given.score;
  if (!take_flipped) return as_given;
  *look = other;
  return flipped;
}

Eigen::Matrix3d SeatRotation(double theta_deg) {
  const double th = theta_deg * kDegToRad;
  Eigen::Matrix3d R;
  R << std::cos(th), 0, -std::sin(th), 0, 1, 0, std::sin(th), 0, std::cos(th);
  return R;
}

struct Calibration {
  PinholeCamera cam;  // pose and intrinsics; dist as in the case
  cv::Matx33d K;
  std::vector<double> dist;
  std::vector<Eigen::Vector2d> survey_px;  // reference image positions (distorted)
  std::vector<bool> survey_found;
  std::vector<double> survey_radius_px;
  std::vector<QuadrantLook> survey_look;
  std::vector<cv::Mat1f> survey_template;
};

std::vector<cv::Point2f> Undistort(const Calibration& cal, const std::vector<cv::Point2f>& px) {
  if (cal.dist.empty() || px.empty()) return px;
  std::vector<cv::Point2f> out;
  cv::undistortPoints(px, out, cal.K, cal.dist, cv::noArray(), cal.K);
  return out;
}

// Focal length from the homography of the plane, principal point at the
// image centre, square pixels (Zhang's constraints on h1, h2).
bool FocalFromHomography(const cv::Mat& H, double cx, double cy, double* f) {
  Eigen::Matrix3d Hs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Hs(i, j) = H.at<double>(i, j);
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 2) = -cx;
  T(1, 2) = -cy;
  const Eigen::Matrix3d G = T * Hs;
  const Eigen::Vector3d h1 = G.col(0), h2 = G.col(1);
  // a * w + b = 0 with w = 1 / f^2.
  const double a1 = h1.x() * h2.x() + h1.y() * h2.y(), b1 = h1.z() * h2.z();
  const double a2 = h1.head<2>().squaredNorm() - h2.head<2>().squaredNorm(),
               b2 = h1.z() * h1.z() - h2.z() * h2.z();
  const double w = -(a1 * b1 + a2 * b2) / (a1 * a1 + a2 * a2);
  if (!(w > 0)) return false;
  *f = 1 / std::sqrt(w);
  return std::isfinite(*f);
}

// The homography from the survey's world coordinates to the image guesses
// typed into case.yaml; throws InputError on a survey that cannot give one.
cv::Mat GuessHomography(const cases::Case& c, const std::string& where) {
  if (c.survey.size() < 4)
    throw InputError(where + ": survey", fmt::format("{} targets; at least 4 are needed", c.survey.size()));
  std::vector<cv::Point2f> world_guess, px_guess;
  for (const cases::SurveyTarget& s : c.survey)
    if (s.u_px && s.v_px) {
      world_guess.emplace_back(static_cast<float>(s.x_m), static_cast<float>(s.z_m));
      px_guess.emplace_back(static_cast<float>(*s.u_px), static_cast<float>(*s.v_px));
    }
  if (world_guess.size() < 4)
    throw InputError(where + ": survey", "u_px/v_px guesses are needed for at least 4 targets");
  std::vector<cv::Point2f> hull_w, hull_p;
  cv::convexHull(world_guess, hull_w);
  cv::convexHull(px_guess, hull_p);
  double span_w = 0;
  for (auto& a : world_guess)
    for (auto& b : world_guess) span_w = std::max(span_w, static_cast<double>(cv::norm(a - b)));
  if (cv::contourArea(hull_w) < 1e-3 * span_w * span_w || cv::contourArea(hull_p) < 25)
    throw InputError(where + ": survey", "degenerate survey: the targets are (nearly) collinear");
  const cv::Mat H_guess = cv::findHomography(world_guess, px_guess, 0);
  if (H_guess.empty())
    throw InputError(where + ": survey", "degenerate survey: no homography from the guesses");
  return H_guess;
}

Eigen::Vector2d ApplyHomography(const cv::Mat& H, double x, double z) {
  const cv::Mat v = H * (cv::Mat_<double>(3, 1) << x, z, 1);
  return {v.at<double>(0) / v.at<double>(2), v.at<double>(1) / v.at<double>(2)};
}

// The survey targets found in the image, in world/px order.
struct SurveyPoints {
  std::vector<cv::Point2f> world, px;
  std::vector<int> index;  // survey index of each point
};

// First pass: each survey target near its guess, with a template shaped by
// the guesses' homography, in whichever quadrant phase matches best.
SurveyPoints LocateSurvey(const cases::Case& c, const cv::Mat& gray, const cv::Mat& H_guess, Calibration* cal,
                          DigitiseQa* qa) {
  SurveyPoints pts;
  for (const cases::SurveyTarget& s : c.survey) {
    const Eigen::Vector2d g0 = ApplyHomography(H_guess, s.x_m, s.z_m);
    const Eigen::Vector2d g = s.u_px && s.v_px ? Eigen::Vector2d(*s.u_px, *s.v_px) : g0;
    QuadrantLook look;
    look.A.col(0) = ApplyHomography(H_guess, s.x_m + s.radius_m, s.z_m) - g0;
    look.A.col(1) = ApplyHomography(H_guess, s.x_m, s.z_m + s.radius_m) - g0;
    look.background = 128;
    const double radius_px = std::sqrt(std::abs(look.A.determinant()));
    // Centre by the model fit, as the seat's targets: cornerSubPix's saddle
    // on a static target keeps a bias of up to 0.1 px that depends on its
    // sub-pixel phase, and the homography inherits it as a smooth error of
    // the seat's position of 1-2 mm over the whole film.
    const double search = std::max(6.0, 1.5 * radius_px);
    const Located loc = LocateInEitherPhase(gray, g, search, &look, radius_px, 0.5, 0.97);
    cal->survey_found.push_back(loc.ok);
    cal->survey_px.push_back(loc.ok ? loc.px : g);
    cal->survey_radius_px.push_back(radius_px);
    cal->survey_look.push_back(look);
    cal->survey_template.push_back(MakeTemplate(look, TemplateHalf(look, radius_px)));
    SurveyTargetQa sq;
    sq.name = s.name;
    sq.found = loc.ok;
    sq.px = loc.ok ? loc.px : g;
    sq.guess_px = g;
    sq.search_px = search;
    sq.score = loc.score;
    sq.inverted = look.inverted;
    sq.reason = loc.reason;
    qa->survey.push_back(sq);
    if (loc.ok) {
      pts.index.push_back(static_cast<int>(cal->survey_px.size()) - 1);
      pts.world.emplace_back(static_cast<float>(s.x_m), static_cast<float>(s.z_m));
      pts.px.emplace_back(static_cast<float>(loc.px.x()), static_cast<float>(loc.px.y()));
    } else {
      qa->notes.push_back(fmt::format("survey target {} not found: {}", s.name, loc.reason));
    }
  }
  qa->survey_found = static_cast<int>(pts.world.size());
  return pts;
}

// Focal length from the case, or from the survey's homography with the
// principal point at the image centre.
cv::Matx33d Intrinsics(const cases::Case& c, const cv::Mat& H, const cv::Size& image, DigitiseQa* qa) {
  if (c.camera) return cv::Matx33d(c.camera->fx, 0, c.camera->cx, 0, c.camera->fy, c.camera->cy, 0, 0, 1);
  const double cx0 = (image.width - 1) / 2.0, cy0 = (image.height - 1) / 2.0;
  double f = 0;
  qa->focal_estimated = true;
  if (!FocalFromHomography(H, cx0, cy0, &f) || f < 0.2 * image.width || f > 50 * image.width) {
    f = 1.2 * std::max(image.width, image.height);
    qa->notes.push_back(
        "focal length not determined by the survey (camera square to the plane?); assumed 1.2 x frame size");
  }
  return cv::Matx33d(f, 0, cx0, 0, f, cy0, 0, 0, 1);
}

// The camera's pose from the plane's homography: the start for solvePnP.
void PoseFromHomography(const cv::Matx33d& K, const cv::Mat& H, cv::Mat* rvec, cv::Mat* tvec) {
  const cv::Mat M = cv::Mat(K).inv() * H;
  cv::Mat r1 = M.col(0), r3 = M.col(1), t = M.col(2);
  double lambda = 2.0 / (cv::norm(r1) + cv::norm(r3));
  if (t.at<double>(2) * lambda < 0) lambda = -lambda;
  cv::Mat R(3, 3, CV_64F);
  cv::Mat c0 = r1 * lambda, c2 = r3 * lambda;
  cv::Mat c1 = c2.cross(c0);
  c0.copyTo(R.col(0));
  c1.copyTo(R.col(1));
  c2.copyTo(R.col(2));
  cv::Mat w, u, vt;
  cv::SVDecomp(R, w, u, vt);
  R = u * vt;
  cv::Rodrigues(R, *rvec);
  *tvec = t * lambda;
}

// The pose refined by solvePnP from rvec/tvec, into cal->cam.
void SolvePose(const SurveyPoints& pts, Calibration* cal, cv::Mat* rvec, cv::Mat* tvec) {
  std::vector<cv::Point3f> obj;
  for (const auto& w : pts.world) obj.emplace_back(w.x, 0.f, w.y);
  cv::solvePnP(obj, pts.px, cal->K, cal->dist, *rvec, *tvec, true, cv::SOLVEPNP_ITERATIVE);
  cv::Mat R;
  cv::Rodrigues(*rvec, R);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) cal->cam.R_KW(i, j) = R.at<double>(i, j);
  const Eigen::Vector3d t_K(tvec->at<double>(0), tvec->at<double>(1), tvec->at<double>(2));
  cal->cam.p_WK = -cal->cam.R_KW.transpose() * t_K;
}

// A survey target's look from the calibrated camera, with the exact
// perspective map of its disc.
QuadrantLook SurveyLook(const PinholeCamera& cam, const cases::SurveyTarget& s, const QuadrantLook& first) {
  const Eigen::Vector2d p0 = cam.Project({s.x_m, 0, s.z_m});
  QuadrantLook look;
  look.A.col(0) = cam.Project({s.x_m + s.radius_m, 0, s.z_m}) - p0;
  look.A.col(1) = cam.Project({s.x_m, 0, s.z_m + s.radius_m}) - p0;
  look.background = first.background;
  look.inverted = first.inverted;
  std::vector<cv::Point2f> img_pts, plane_pts;
  for (int q = 0; q < 8; ++q) {
    const double a = std::cos(q * kPi / 4), b = std::sin(q * kPi / 4);
    const Eigen::Vector2d o = cam.Project({s.x_m + a * s.radius_m, 0, s.z_m + b * s.radius_m}) - p0;
    img_pts.emplace_back(static_cast<float>(o.x()), static_cast<float>(o.y()));
    plane_pts.emplace_back(static_cast<float>(a), static_cast<float>(b));
  }
  img_pts.emplace_back(0.f, 0.f);
  plane_pts.emplace_back(0.f, 0.f);
  const cv::Mat G = cv::findHomography(img_pts, plane_pts, 0);
  if (!G.empty()) {
    Eigen::Matrix3d g;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) g(i, j) = G.at<double>(i, j);
    look.image_to_plane = g;
  }
  return look;
}

// Second pass: each survey target's look (scale, shear, rotation) from the
// calibrated camera rather than from the typed-in guesses, which are a few
// px off; a template of the wrong shape leaves a bias of up to 0.09 px in
// the centre, and the homography would carry it into the seat's position.
// True when any target moved.
bool RefineSurveyLooks(const cases::Case& c, const cv::Mat& gray, SurveyPoints* pts, Calibration* cal) {
  bool moved = false;
  for (size_t i = 0; i < pts->index.size(); ++i) {
    const int k = pts->index[i];
    const QuadrantLook look = SurveyLook(cal->cam, c.survey[k], cal->survey_look[k]);
    const double radius_px = std::sqrt(std::abs(look.A.determinant()));
    const Located loc = LocateQuadrant(gray, cal->survey_px[k], 2, look, radius_px, 0.5, 0.97, nullptr, true);
    if (!loc.ok || !(radius_px > 1)) continue;
    cal->survey_px[k] = loc.px;
    cal->survey_radius_px[k] = radius_px;
    cal->survey_look[k] = look;
    cal->survey_template[k] = MakeTemplate(look, TemplateHalf(look, radius_px));
    pts->px[i] = cv::Point2f(static_cast<float>(loc.px.x()), static_cast<float>(loc.px.y()));
    moved = true;
  }
  return moved;
}

// Residuals: image (px) of the pose, and in the plane (mm) through H.
void SurveyResiduals(const SurveyPoints& pts, const std::vector<cv::Point2f>& und, const cv::Mat& H,
                     const Calibration& cal, DigitiseQa* qa) {
  const cv::Mat H_inv = H.inv();
  double ss_px = 0, ss_mm = 0;
  for (size_t i = 0; i < pts.world.size(); ++i) {
    const Eigen::Vector2d proj = cal.cam.Project({pts.world[i].x, 0, pts.world[i].y});
    const double e_px = (proj - Eigen::Vector2d(pts.px[i].x, pts.px[i].y)).norm();
    const Eigen::Vector2d back = ApplyHomography(H_inv, und[i].x, und[i].y);
    const double e_mm = 1000 * (back - Eigen::Vector2d(pts.world[i].x, pts.world[i].y)).norm();
    ss_px += e_px * e_px;
    ss_mm += e_mm * e_mm;
    qa->calib_max_px = std::max(qa->calib_max_px, e_px);
    qa->calib_max_mm = std::max(qa->calib_max_mm, e_mm);
    SurveyTargetQa& sq = qa->survey[pts.index[i]];
    sq.px = {pts.px[i].x, pts.px[i].y};
    sq.residual_px = e_px;
    sq.residual_mm = e_mm;
  }
  qa->calib_rms_px = std::sqrt(ss_px / pts.world.size());
  qa->calib_rms_mm = std::sqrt(ss_mm / pts.world.size());
}

// The camera from the survey points: intrinsics (the case's, or the focal
// length from the plane), pose, and the calibration's residuals; with
// `gray`, each target's look refined from the calibrated camera first.
void CameraFromSurvey(const cases::Case& c, const cv::Size& image, const cv::Mat* gray, SurveyPoints* pts,
                      Calibration* cal, DigitiseQa* qa) {
  const std::string where = (c.dir / "case.yaml").string();
  if (c.camera) {
    cal->K = Intrinsics(c, cv::Mat(), image, qa);
    cal->dist = c.camera->dist;
  }
  std::vector<cv::Point2f> und = c.camera ? Undistort(*cal, pts->px) : pts->px;
  cv::Mat H = cv::findHomography(pts->world, und, 0);
  if (H.empty()) throw InputError(where + ": survey", "degenerate survey: no homography");
  if (!c.camera) cal->K = Intrinsics(c, H, image, qa);
  qa->focal_px = cal->K(0, 0);
  cv::Mat rvec, tvec;
  PoseFromHomography(cal->K, H, &rvec, &tvec);
  SolvePose(*pts, cal, &rvec, &tvec);
  cal->cam.fx = cal->K(0, 0);
  cal->cam.fy = cal->K(1, 1);
  cal->cam.cx = cal->K(0, 2);
  cal->cam.cy = cal->K(1, 2);
  cal->cam.dist = cal->dist;
  if (gray && RefineSurveyLooks(c, *gray, pts, cal)) {
    und = c.camera ? Undistort(*cal, pts->px) : pts->px;
    const cv::Mat H2 = cv::findHomography(pts->world, und, 0);
    if (!H2.empty()) H = H2;
    SolvePose(*pts, cal, &rvec, &tvec);
  }
  SurveyResiduals(*pts, und, H, *cal, qa);
}

// The camera from the survey in the first frame. Throws InputError on a
// survey the case cannot calibrate from, DigitiseFailed when the film does
// not show it.
Calibration Calibrate(const cases::Case& c, const cv::Mat& gray, DigitiseQa* qa) {
  const cv::Mat H_guess = GuessHomography(c, (c.dir / "case.yaml").string());
  Calibration cal;
  SurveyPoints pts = LocateSurvey(c, gray, H_guess, &cal, qa);
  if (pts.world.size() < 4)
    throw DigitiseFailed(DigitiseStage::kCalibration,
                         fmt::format("only {} of {} survey targets found in the first frame near their "
                                     "u_px/v_px guesses; check the guesses (the QA lists each target's "
                                     "search window and score) and the survey's x_m/z_m",
                                     pts.world.size(), c.survey.size()));
  CameraFromSurvey(c, gray.size(), &gray, &pts, &cal, qa);
  return cal;
}

// The camera from survey pixels measured elsewhere (nullopt: not measured).
Calibration CalibrateOnPixels(const cases::Case& c, const std::vector<std::optional<Eigen::Vector2d>>& px,
                              const cv::Size& image, DigitiseQa* qa) {
  Calibration cal;
  SurveyPoints pts;
  for (size_t k = 0; k < c.survey.size(); ++k) {
    const cases::SurveyTarget& s = c.survey[k];
    SurveyTargetQa sq;
    sq.name = s.name;
    sq.found = px[k].has_value();
    if (!sq.found) sq.reason = "not in the tracks";
    cal.survey_found.push_back(sq.found);
    cal.survey_px.push_back(px[k].value_or(Eigen::Vector2d::Zero()));
    if (sq.found) {
      sq.px = sq.guess_px = *px[k];
      pts.index.push_back(static_cast<int>(k));
      pts.world.emplace_back(static_cast<float>(s.x_m), static_cast<float>(s.z_m));
      pts.px.emplace_back(static_cast<float>(px[k]->x()), static_cast<float>(px[k]->y()));
    }
    qa->survey.push_back(sq);
  }
  qa->survey_found = static_cast<int>(pts.world.size());
  if (pts.world.size() < 4)
    throw DigitiseFailed(
        DigitiseStage::kCalibration,
        fmt::format("only {} survey targets have pixels; at least 4 are needed", pts.world.size()));
  CameraFromSurvey(c, image, nullptr, &pts, &cal, qa);
  return cal;
}

// Seat targets of one size share a noise level: a target's centre scatters
// more as its image shrinks (on the oracle's range-c film the 0.08 m targets,
// ~2.7 px in radius, scatter three times as far as the 0.17 m ones). Targets
// whose radii lie within 10 % of the group's smallest form a group; the
// groups are numbered from the smallest radius up.
struct SizeGroups {
  std::vector<int> of_target;  // each case target's group
  int n = 0;
};
SizeGroups SizeGroupsOf(const std::vector<cases::SeatTarget>& targets) {
  std::vector<int> order(targets.size());
  for (size_t j = 0; j < order.size(); ++j) order[j] = static_cast<int>(j);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return targets[a].radius_m < targets[b].radius_m; });
  SizeGroups g;
  g.of_target.assign(targets.size(), 0);
  double first = 0;
  for (int j : order) {
    if (g.n == 0 || targets[j].radius_m > 1.1 * first) {
      ++g.n;
      first = targets[j].radius_m;
    }
    g.of_target[j] = g.n - 1;
  }
  return g;
}

// What one least-squares fit's residuals r = M e say about each size group's
// noise, M = I - J (J'J)^-1 J' the residual maker: rss(g) = r' P_g r, and
// trace(g, h) = tr(P_g M P_h M), so that E[rss] = trace * (each group's
// variance) for independent errors of variance sigma_h^2 on group h's
// coordinates. Summed over frames, trace * var = rss gives the groups'
// variances without bias (MINQUE for an unweighted fit); with one group
// trace is the fit's degrees of freedom and var = rss / dof.
struct NoiseTerms {
  Eigen::VectorXd rss;
  Eigen::MatrixXd trace;
  bool empty() const { return rss.size() == 0; }
  void Add(const NoiseTerms& o) {
    if (o.empty()) return;
    if (empty()) {
      *this = o;
      return;
    }
    rss += o.rss;
    trace += o.trace;
  }
};
NoiseTerms NoiseTermsOf(const Eigen::VectorXd& r, const Eigen::MatrixXd& J, const std::vector<int>& used,
                        const SizeGroups& groups) {
  const Eigen::Index m = r.size();
  const Eigen::MatrixXd M =
      Eigen::MatrixXd::Identity(m, m) - J * (J.transpose() * J).ldlt().solve(J.transpose());
  NoiseTerms t;
  t.rss = Eigen::VectorXd::Zero(groups.n);
  t.trace = Eigen::MatrixXd::Zero(groups.n, groups.n);
  for (Eigen::Index i = 0; i < m; ++i) {
    const int gi = groups.of_target[used[i / 2]];
    t.rss(gi) += r(i) * r(i);
    for (Eigen::Index k = 0; k < m; ++k) t.trace(gi, groups.of_target[used[k / 2]]) += M(i, k) * M(i, k);
  }
  return t;
}

// Each size group's noise (px) from terms summed over frames; nullopt where
// they cannot tell the groups' levels apart: fewer than 20 residual degrees
// of freedom in all, fewer than 10 on a group, or a level not positive.
std::optional<Eigen::VectorXd> GroupLevels(const NoiseTerms& t) {
  if (t.empty() || t.trace.sum() < 20) return std::nullopt;
  for (Eigen::Index g = 0; g < t.rss.size(); ++g)
    if (t.trace.row(g).sum() < 10) return std::nullopt;
  const Eigen::VectorXd var = t.trace.fullPivLu().solve(t.rss);
  if (!var.allFinite() || (var.array() <= 0).any()) return std::nullopt;
  return var.cwiseSqrt();
}

// Levels (px) in the ratio of `shape_px` scaled to the terms: the one
// factor k on the variances with E[sum rss] = k sum trace * shape^2. Where
// a fit cannot tell the groups' levels apart itself (the fit in space of
// four targets keeps two of their eight coordinates), the planar fits' ratio
// of the groups' levels with its own overall level. nullopt under 20
// residual degrees of freedom. With one group: sqrt(rss / dof).
std::optional<Eigen::VectorXd> ScaledLevels(const NoiseTerms& t, const Eigen::VectorXd& shape_px) {
  if (t.empty() || t.trace.sum() < 20) return std::nullopt;
  const Eigen::VectorXd var = shape_px.array().square();
  const double expected = (t.trace * var).sum();
  if (!(expected > 0)) return std::nullopt;
  return (var * (t.rss.sum() / expected)).cwiseSqrt();
}

// Rigid fit of the seat: (x, z, theta_deg) of C from the targets seen, by
// Gauss-Newton on their undistorted image positions, each target weighted
// alike. Its covariance is kept per size group: cov_group[g] = C J' P_g J C
// (C = (J'J)^-1) is what group g's noise of 1 px puts on the pose, so with
// a level sigma_g per group the pose's covariance is sum sigma_g^2
// cov_group[g] (with one level for all, sigma^2 cov_unit).
struct RigidFit {
  Eigen::Vector3d state;
  Eigen::Matrix3d cov_unit;  // covariance for unit pixel noise
  std::vector<Eigen::Matrix3d> cov_group;
  NoiseTerms noise;  // the residuals by size group
  double rss = 0;    // sum of squared residuals, px^2
  int dof = 0;
  std::vector<double> residual_px;
  bool ok = false;
};

// `noise_scale`: per used target, its noise against its size's level (see
// Tracker::FitDroppingOutliers); empty: 1 for all. The levels themselves
// come from the residuals unscaled.
RigidFit FitSeat(const Calibration& cal, const std::vector<cases::SeatTarget>& targets,
                 const std::vector<int>& used, const std::vector<Eigen::Vector2d>& ideal_px,
                 const Eigen::Vector3d& start, const std::vector<double>& noise_scale = {}) {
  RigidFit fit;
  fit.state = start;
  const int n = static_cast<int>(used.size());
  if (n < 2) return fit;
  auto residuals = [&](const Eigen::Vector3d& s) {
    Eigen::VectorXd r(2 * n);
    const Eigen::Matrix3d R_WS = SeatRotation(s.z());
    const Eigen::Vector3d p_WC(s.x(), 0, s.y());
    for (int k = 0; k < n; ++k) {
      const cases::SeatTarget& t = targets[used[k]];
      const Eigen::Vector2d p =
          cal.cam.ProjectIdeal(p_WC + R_WS * Eigen::Vector3d(t.x_es_m, t.y_es_m, t.z_es_m));
      r.segment<2>(2 * k) = p - ideal_px[k];
    }
    return r;
  };
  Eigen::MatrixXd J(2 * n, 3);
  for (int it = 0; it < 10; ++it) {
    const Eigen::VectorXd r0 = residuals(fit.state);
    const double h[3] = {1e-6, 1e-6, 1e-5};
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d s = fit.state;
      s(j) += h[j];
      J.col(j) = (residuals(s) - r0) / h[j];
    }
    const Eigen::Vector3d step = (J.transpose() * J).ldlt().solve(-J.transpose() * r0);
    fit.state += step;
    if (step.head<2>().norm() < 1e-7 && std::abs(step.z()) < 1e-6) break;
  }
  const Eigen::VectorXd r = residuals(fit.state);
  fit.rss = r.squaredNorm();
  fit.dof = 2 * n - 3;
  fit.cov_unit = (J.transpose() * J).inverse();
  for (int k = 0; k < n; ++k) fit.residual_px.push_back(r.segment<2>(2 * k).norm());
  fit.ok = fit.state.allFinite() && fit.cov_unit.allFinite();
  if (!fit.ok) return fit;
  const SizeGroups groups = SizeGroupsOf(targets);
  fit.noise = NoiseTermsOf(r, J, used, groups);
  fit.cov_group.assign(groups.n, Eigen::Matrix3d::Zero());
  for (int k = 0; k < n; ++k) {
    const Eigen::Matrix<double, 3, 2> G = fit.cov_unit * J.middleRows<2>(2 * k).transpose();
    const double scale = noise_scale.empty() ? 1.0 : noise_scale[k];
    fit.cov_group[groups.of_target[used[k]]] += scale * scale * G * G.transpose();
  }
  return fit;
}

// The residual level of a rigid fit of the same targets in space: six
// degrees of freedom (OpenCV's iterative solvePnP, from the planar fit's
// pose), so it follows a seat turned out of the film's plane, which the
// planar fit cannot: a rolled seat's outline in the plane is no longer
// rigid, and the planar fit's residuals hold that misfit as well as the
// targets' noise. dof = 2n - 6: none with fewer than four targets. Where
// solvePnP fails, the planar fit's own level (its rss and 2n - 3 dof).
struct SpatialFit {
  double rss = 0;  // px^2
  int dof = 0;
  NoiseTerms noise;  // the residuals by size group
};
SpatialFit FitSeatInSpace(const Calibration& cal, const std::vector<cases::SeatTarget>& targets,
                          const std::vector<int>& used, const std::vector<Eigen::Vector2d>& ideal_px,
                          const Eigen::Vector3d& planar, const RigidFit& planar_fit) {
  const int n = static_cast<int>(used.size());
  if (n < 4) return {};
  const double planar_rss = planar_fit.rss;
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (int k = 0; k < n; ++k) {
    const cases::SeatTarget& t = targets[used[k]];
    object.emplace_back(t.x_es_m, t.y_es_m, t.z_es_m);
    image.emplace_back(ideal_px[k].x(), ideal_px[k].y());
  }
  // The planar pose as the start: seat axes and C in the camera's frame.
  const Eigen::Matrix3d R_KS = cal.cam.R_KW * SeatRotation(planar.z());
  const Eigen::Vector3d p_KC = cal.cam.ToCamera(Eigen::Vector3d(planar.x(), 0, planar.y()));
  cv::Matx33d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = R_KS(i, j);
  cv::Vec3d rvec, tvec(p_KC.x(), p_KC.y(), p_KC.z());
  cv::Rodrigues(R, rvec);
  const SpatialFit planar_level{planar_rss, 2 * n - 3, planar_fit.noise};
  try {
    if (!cv::solvePnP(object, image, cal.K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE))
      return planar_level;
    std::vector<cv::Point2d> back;
    cv::Mat jac;  // 2n x (rvec, tvec, focal, centre, ...)
    cv::projectPoints(object, rvec, tvec, cal.K, cv::noArray(), back, jac);
    double rss = 0;
    Eigen::VectorXd r(2 * n);
    Eigen::MatrixXd J(2 * n, 6);
    for (int k = 0; k < n; ++k) {
      r(2 * k) = back[k].x - image[k].x;
      r(2 * k + 1) = back[k].y - image[k].y;
      rss += r(2 * k) * r(2 * k) + r(2 * k + 1) * r(2 * k + 1);
    }
    for (int i = 0; i < 2 * n; ++i)
      for (int j = 0; j < 6; ++j) J(i, j) = jac.at<double>(i, j);
    // The planar pose is one the spatial fit can take: more than its rss
    // is an iteration that went astray.
    if (!std::isfinite(rss) || rss > planar_rss || !J.allFinite()) return planar_level;
    return {rss, 2 * n - 6, NoiseTermsOf(r, J, used, SizeGroupsOf(targets))};
  } catch (const cv::Exception&) {
    return planar_level;  // a degenerate target set
  }
}

// Local map of a seat target from its plane to the image, from a pose.
QuadrantLook SeatTargetLook(const Calibration& cal, const cases::SeatTarget& t, const Eigen::Vector3d& s,
                            const Eigen::Vector3d& velocity_per_frame, double shutter, bool inverted) {
  const Eigen::Matrix3d R_WS = SeatRotation(s.z());
  const Eigen::Vector3d p_WC(s.x(), 0, s.y());
  const Eigen::Vector3d p_S(t.x_es_m, t.y_es_m, t.z_es_m);
  const Eigen::Vector2d c = cal.cam.Project(p_WC + R_WS * p_S);
  QuadrantLook look;
  look.A.col(0) = cal.cam.Project(p_WC + R_WS * (p_S + Eigen::Vector3d(t.radius_m, 0, 0))) - c;
  look.A.col(1) = cal.cam.Project(p_WC + R_WS * (p_S + Eigen::Vector3d(0, 0, t.radius_m))) - c;
  const Eigen::Vector3d s1 = s + velocity_per_frame * shutter;
  const Eigen::Vector2d c1 = cal.cam.Project(Eigen::Vector3d(s1.x(), 0, s1.y()) + SeatRotation(s1.z()) * p_S);
  look.motion_px = c1 - c;
  look.inverted = inverted;
  return look;
}

Eigen::Vector2d SeatTargetPx(const Calibration& cal, const cases::SeatTarget& t, const Eigen::Vector3d& s) {
  return cal.cam.Project(Eigen::Vector3d(s.x(), 0, s.y()) +
                         SeatRotation(s.z()) * Eigen::Vector3d(t.x_es_m, t.y_es_m, t.z_es_m));
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct FitStats {
  double rss = 0;
  int dof = 0;
  SpatialFit spatial;                      // the same targets fitted in space
  std::vector<Eigen::Matrix3d> cov_group;  // RigidFit::cov_group
  NoiseTerms noise;                        // the planar fit's residuals by size group
  double m_per_px = 0;                     // image scale at C
  std::optional<double> given_sigma_px;    // the targets' noise as their tracker stated it
};

void DrawOverlay(cv::Mat& canvas, const FrameResult& fr, const Calibration& cal, const cases::Case& c) {
  const cv::Scalar green(0, 220, 0), red(0, 0, 255), yellow(0, 220, 255);
  for (size_t j = 0; j < fr.targets.size(); ++j) {
    const TargetDetection& d = fr.targets[j];
    const cv::Point2d p(d.predicted_px.x(), d.predicted_px.y());
    const double r = d.search_px;
    cv::rectangle(canvas, cv::Point2d(p.x - r, p.y - r), cv::Point2d(p.x + r, p.y + r), yellow, 1);
    if (d.measured) {
      cv::drawMarker(canvas, cv::Point2d(d.px.x(), d.px.y()), green, cv::MARKER_CROSS, 9, 1);
    } else {
      cv::drawMarker(canvas, p, red, cv::MARKER_TILTED_CROSS, 9, 2);
      cv::putText(canvas, c.targets[j].name, cv::Point2d(p.x + r + 2, p.y), cv::FONT_HERSHEY_PLAIN, 0.8, red);
    }
  }
  if (fr.measured) {
    const Eigen::Matrix3d R_WS = SeatRotation(fr.x_z_theta.z());
    const Eigen::Vector3d p_WC(fr.x_z_theta.x(), 0, fr.x_z_theta.y());
    auto px = [&](const Eigen::Vector3d& p_S) {
      const Eigen::Vector2d q = cal.cam.Project(p_WC + R_WS * p_S) + fr.shake_px;
      return cv::Point2d(q.x(), q.y());
    };
    cv::line(canvas, px({0, 0, 0}), px({0.6, 0, 0}), red, 1);
    cv::line(canvas, px({0, 0, 0}), px({0, 0, 0.6}), cv::Scalar(255, 80, 0), 1);
    cv::circle(canvas, px({0, 0, 0}), 3, cv::Scalar(255, 0, 255), 1);
  }
  std::string label = fmt::format("frame {}", fr.frame);
  if (fr.duplicate)
    label += "  DUPLICATE";
  else if (!fr.measured)
    label += "  NOT MEASURED: " + fr.reason;
  else if (fr.suspect)
    label += "  suspect: " + fr.reason;
  cv::putText(canvas, label, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6,
              fr.measured && !fr.suspect ? green : red, 2);
}

// A reason with its numbers as N and without its parenthesis, to count
// frames by kind.
std::string ReasonKind(const std::string& reason) {
  std::string out;
  for (size_t i = 0; i < reason.size() && reason[i] != '('; ++i) {
    const char ch = reason[i];
    if (!std::isdigit(static_cast<unsigned char>(ch))) {
      out += ch;
      continue;
    }
    out += 'N';
    while (i + 1 < reason.size() &&
           (std::isdigit(static_cast<unsigned char>(reason[i + 1])) || reason[i + 1] == '.'))
      ++i;
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == '.' || out.back() == ',' || out.back() == ':'))
    out.pop_back();
  return out;
}

// The pose of a measured frame refitted to the targets in `subset` alone,
// from the pixels the pass measured them at.
std::optional<Eigen::Vector3d> PoseOnTargets(const Calibration& cal, const cases::Case& c,
                                             const FrameResult& f, const std::vector<int>& subset) {
  std::vector<cv::Point2f> seen;
  for (int j : subset)
    seen.emplace_back(static_cast<float>(f.targets[j].px.x() - f.shake_px.x()),
                      static_cast<float>(f.targets[j].px.y() - f.shake_px.y()));
  std::vector<Eigen::Vector2d> ideal;
  for (const cv::Point2f& p : Undistort(cal, seen)) ideal.emplace_back(p.x, p.y);
  const RigidFit fit = FitSeat(cal, c.targets, subset, ideal, f.x_z_theta);
  if (!fit.ok) return std::nullopt;
  return fit.state;
}

// What the record's pose is (digitised::PoseSource): FitSeat's rigid fit in
// the plane to these targets' ideal pixels, through this camera. Names are labels
// there: anything the comment cannot carry becomes '_'.
std::optional<digitised::PoseSource> PoseSourceOf(const cases::Case& c, const Calibration& cal) {
  digitised::PoseSource pose;
  pose.camera_W = {cal.cam.p_WK.x(), cal.cam.p_WK.y(), cal.cam.p_WK.z()};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) pose.R_KW[3 * i + j] = cal.cam.R_KW(i, j);
  pose.fx_px = cal.cam.fx;
  pose.fy_px = cal.cam.fy;
  for (const cases::SeatTarget& t : c.targets) {
    std::string name = t.name;
    for (char& ch : name)
      if (ch == '+' || ch == ';' || std::isspace(static_cast<unsigned char>(ch))) ch = '_';
    for (const digitised::PoseTarget& other : pose.targets)
      if (other.name == name) name += "_" + std::to_string(pose.targets.size());
    if (name.empty()) name = "target_" + std::to_string(pose.targets.size());
    pose.targets.push_back({name, {t.x_es_m, t.y_es_m, t.z_es_m}});
  }
  if (!digitised::PoseProblem(pose).empty()) return std::nullopt;  // the reader would refuse it
  return pose;
}

// The charge's flash against the film's start, and the ignition frame it
// gives or that the case declares.
struct Ignition {
  double base = 0;             // brightness before ignition
  double flash_threshold = 0;  // above base: lit by a flash
  std::string flash_note;      // a declared ignition the flash contradicts
};

Ignition FindIgnition(const cases::Case& c, const std::vector<FrameResult>& frames, DigitiseQa* qa) {
  Ignition ign;
  std::vector<double> early;
  for (const FrameResult& f : frames)
    if (f.read && !f.duplicate && early.size() < 8) early.push_back(f.brightness);
  ign.base = Median(early);
  std::vector<double> dev;
  for (double b : early) dev.push_back(std::abs(b - ign.base));
  ign.flash_threshold = std::max(4.0, 8 * 1.4826 * Median(dev));
  int first_lit = -1;
  for (const FrameResult& f : frames)
    if (f.read && !f.duplicate && f.brightness - ign.base > ign.flash_threshold) {
      first_lit = f.frame;
      break;
    }
  if (first_lit >= 0) qa->flash_ignition_frame = first_lit - 0.5;
  if (c.ignition_frame) {
    qa->ignition_frame = *c.ignition_frame;
    // A range's declared ignition against the film's own flash: more than a
    // frame apart (the flash fixes it to +-0.5), the time base is suspect.
    if (qa->flash_ignition_frame && std::abs(*c.ignition_frame - *qa->flash_ignition_frame) > 1.0) {
      ign.flash_note = fmt::format(
          "case.yaml puts ignition at frame {:.2f}, but the charge's flash is first seen in frame "
          "{} (ignition between frames {} and {}): {:.1f} frames ({:.1f} ms) apart, so the "
          "declared time base is suspect",
          *c.ignition_frame, first_lit, first_lit - 1, first_lit,
          *c.ignition_frame - *qa->flash_ignition_frame,
          1e3 * (*c.ignition_frame - *qa->flash_ignition_frame) / c.fps);
      qa->notes.push_back(ign.flash_note);
    }
  } else {
    if (first_lit < 0)
      throw InputError((c.dir / "case.yaml").string() + ": film.ignition_frame",
                       "omitted, and no flash of the charge was found in the film");
    // The flash starts within the interval before the first lit frame.
    qa->ignition_frame = first_lit - 0.5;
    qa->ignition_from_flash = true;
  }
  return ign;
}

// The noise of one step of C, from the film's second differences (robust:
// a second difference carries sqrt(3) step noises; the seat's own
// acceleration adds ~0.5 mm a frame squared on the rails); 0 with too few.
double StepNoise(const std::vector<FrameResult>& frames, const std::vector<int>& idx) {
  std::vector<double> dd;
  for (size_t k = 0; k + 2 < idx.size(); ++k) {
    const FrameResult& a = frames[idx[k]];
    const FrameResult& b = frames[idx[k + 1]];
    const FrameResult& c2 = frames[idx[k + 2]];
    if (b.exposure - a.exposure != 1 || c2.exposure - b.exposure != 1) continue;
    dd.push_back((c2.x_z_theta.head<2>() - 2 * b.x_z_theta.head<2>() + a.x_z_theta.head<2>()).norm());
  }
  return dd.size() >= 20 ? Median(dd) / std::sqrt(3.0) : 0;
}

// The step of C between two frames, from poses fitted to the same targets:
// on a seat rolled out of the plane, the rigid fits to different subsets of
// its targets jump by centimetres, and read as drops they would shift every
// later time. Frames that saw different targets are both refitted to those
// they share (at least two). Regression test:
// DigitiseDrops.ADropBesideAFrameThatLostATargetIsFound.
std::optional<double> StepOfC(const cases::Case& c, const Calibration& cal, const FrameResult& a,
                              const FrameResult& b) {
  std::vector<int> common;
  bool same = true;
  for (size_t j = 0; j < a.targets.size() && j < b.targets.size(); ++j) {
    same = same && a.targets[j].measured == b.targets[j].measured;
    if (a.targets[j].measured && b.targets[j].measured) common.push_back(static_cast<int>(j));
  }
  if (same) return (b.x_z_theta.head<2>() - a.x_z_theta.head<2>()).norm();
  if (common.size() < 2) return std::nullopt;
  const std::optional<Eigen::Vector3d> pa = PoseOnTargets(cal, c, a, common),
                                       pb = PoseOnTargets(cal, c, b, common);
  if (!pa || !pb) return std::nullopt;
  return (pb->head<2>() - pa->head<2>()).norm();
}

// Dropped frames: a step of the seat about twice its neighbours', standing
// 5 step noises above them (without a noise estimate, on steps over 8 mm
// only); a drop early on the rails, where the seat moves 4-8 mm a frame,
// shifts every later time by a frame. Each later frame's exposure counter
// is moved on by the drops before it.
void FindDroppedFrames(const cases::Case& c, const Calibration& cal, std::vector<FrameResult>* frames,
                       DigitiseQa* qa) {
  const int n = static_cast<int>(frames->size());
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if ((*frames)[i].measured) idx.push_back(i);
  const double step_noise = StepNoise(*frames, idx);
  // Each step once (a step is its own test's and eight neighbours'): between
  // consecutive measured frames one exposure apart.
  std::vector<std::optional<double>> steps(idx.size() > 0 ? idx.size() - 1 : 0);
  for (size_t k = 0; k < steps.size(); ++k)
    if ((*frames)[idx[k + 1]].exposure - (*frames)[idx[k]].exposure == 1)
      steps[k] = StepOfC(c, cal, (*frames)[idx[k]], (*frames)[idx[k + 1]]);
  std::vector<int> extra(n, 0);
  for (size_t k = 0; k < steps.size(); ++k) {
    if (!steps[k]) continue;
    const double step = *steps[k];
    std::vector<double> around;
    for (size_t m = (k >= 4 ? k - 4 : 0); m < steps.size() && m <= k + 4; ++m)
      if (m != k && steps[m]) around.push_back(*steps[m]);
    if (around.size() < 4) continue;
    const double med = Median(around);
    // With the noise known, a drop's extra step must stand clear of it
    // whatever the step's length: a two-target seat far off has C noisy by
    // a third of a step.
    const bool clear = step_noise > 0 ? med > 0.002 && step - med > 5 * step_noise : med > 0.008;
    if (!clear || step <= 1.55 * med || step >= 2.6 * med) continue;
    // A drop moves every later frame on by one exposure, so the seat's path
    // over the two steps before and after the long one, frames k-1 to k+1
    // and k to k+2, spans three steps each. One frame measured off (a long
    // step, then a short one) lies in only one of these spans: the other
    // spans two steps. Each span there is must be nearer three steps.
    // (On the oracle's 100-frame range-b film at 768 x 960 px, a frame 7 mm
    // off, 4 step noises, read as a drop and put every later time a frame
    // late.) Regression test: OracleFilm.ShortRangeBFilmMeetsTheAims.
    bool spans_three = true;
    auto consecutive = [&](size_t a) {
      return (*frames)[idx[a + 1]].exposure - (*frames)[idx[a]].exposure == 1;
    };
    if (k >= 1 && consecutive(k - 1))
      if (auto span = StepOfC(c, cal, (*frames)[idx[k - 1]], (*frames)[idx[k + 1]]))
        spans_three = spans_three && *span > 2.5 * med;
    if (k + 2 < idx.size() && consecutive(k + 1))
      if (auto span = StepOfC(c, cal, (*frames)[idx[k]], (*frames)[idx[k + 2]]))
        spans_three = spans_three && *span > 2.5 * med;
    if (spans_three) {
      qa->dropped_after_frames.push_back((*frames)[idx[k]].frame);
      for (int i = idx[k + 1]; i < n; ++i) extra[i] += 1;
    }
  }
  for (int i = 0; i < n; ++i) (*frames)[i].exposure += extra[i];
}

// One frame's standard deviations of x, z, theta. The targets' noise is a
// level per size group (SizeGroupsOf) from the fits within +-40 frames,
// where they set the groups apart (GroupLevels), else one pooled level.
// The level of the planar fits' residuals flags a frame that fits much
// worse than its neighbours (*chi2 per dof). The pose's sigma takes the
// level of the fits in space: on a seat rolled out of the plane the planar
// level also holds the outline's misfit (up to 70x the targets' noise on
// the concealed seat-roll film), which the fitter's observation model
// predicts (identify/apparent_pose.h) and must not count as noise a second
// time. `film_px`: the whole film's levels per group, where the window's
// fits are too few.
Eigen::Vector3d FrameSigma(const std::vector<FitStats>& stats, int i, const DigitiseQa& qa,
                           const Eigen::VectorXd& film_px, double* chi2) {
  const int n = static_cast<int>(stats.size());
  NoiseTerms planar, spatial;
  for (int k = std::max(0, i - 40); k < std::min(n, i + 41); ++k) {
    planar.Add(stats[k].noise);
    spatial.Add(stats[k].spatial.noise);
  }
  const Eigen::Index groups = film_px.size();
  Eigen::VectorXd planar_px = film_px;
  if (auto own = GroupLevels(planar))
    planar_px = *own;
  else if (auto scaled = ScaledLevels(planar, film_px))
    planar_px = *scaled;
  Eigen::VectorXd noise_px = planar_px;
  if (stats[i].given_sigma_px)
    noise_px = Eigen::VectorXd::Constant(groups, *stats[i].given_sigma_px);
  else if (auto scaled = ScaledLevels(spatial, planar_px))
    noise_px = *scaled;
  *chi2 = 0;
  if (stats[i].dof > 0 && !stats[i].noise.empty())
    *chi2 = (stats[i].noise.rss.array() / planar_px.array().square()).sum() / stats[i].dof;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (Eigen::Index g = 0; g < groups && g < static_cast<Eigen::Index>(stats[i].cov_group.size()); ++g)
    cov += noise_px(g) * noise_px(g) * stats[i].cov_group[g];
  Eigen::Vector3d sd = cov.diagonal().cwiseSqrt();
  // Errors common to all seat targets, which the rigid fit's residuals
  // cannot show: the survey's reference positions and each frame's shake
  // estimate (a median of the survey targets), both about calib_rms_px.
  const double common_px = 1.25 * qa.calib_rms_px * std::sqrt(2.0 / std::max(1, qa.survey_found));
  const double common_m = common_px * stats[i].m_per_px;
  sd.head<2>() = (sd.head<2>().array().square() + common_m * common_m).sqrt();
  return sd;
}

// Each frame's time: its time code, or its exposure from ignition; false
// (the frame counted as missing) where the time codes leave it out.
bool FrameTime(const cases::Case& c, const std::map<int, double>& stamp, double ignition_frame,
               FrameResult* f, DigitiseQa* qa) {
  if (stamp.empty()) {
    f->t_s = (f->exposure - ignition_frame) / c.fps;
    return true;
  }
  auto it = stamp.find(f->frame);
  if (it == stamp.end()) {
    f->measured = false;
    f->reason = "no time code";
    qa->missing["no time code"]++;
    return false;
  }
  f->t_s = it->second;
  return true;
}

digitised::Sample SampleOf(const FrameResult& f, bool with_pose_targets) {
  digitised::Sample s;
  s.t_s = f.t_s;
  s.x_m = f.x_z_theta.x();
  s.z_m = f.x_z_theta.y();
  s.theta_deg = f.x_z_theta.z();
  s.sigma_x_m = std::max(f.sigma.x(), 1e-5);
  s.sigma_z_m = std::max(f.sigma.y(), 1e-5);
  s.sigma_theta_deg = std::max(f.sigma.z(), 1e-4);
  s.status = f.suspect ? digitised::SampleStatus::kSuspect : digitised::SampleStatus::kOk;
  int seen = 0;
  for (const TargetDetection& d : f.targets) seen += d.measured;
  s.extra["frame"] = std::to_string(f.frame);
  s.extra["n_targets"] = std::to_string(seen);
  if (with_pose_targets)
    for (size_t j = 0; j < f.targets.size(); ++j)
      if (f.targets[j].measured) s.pose_targets |= 1u << j;
  return s;
}

// After the pass: ignition, dropped frames, times, pooled noise, status,
// and the digitised record.
// `find_drops`: look for dropped frames (film read here; another tool's
// frame numbers are taken as they are).
void Finish(const cases::Case& c, const Calibration& cal, const std::vector<cases::FrameTimestamp>& stamps,
            const std::vector<FitStats>& stats, bool find_drops, DigitiseResult* result) {
  DigitiseQa& qa = result->qa;
  std::vector<FrameResult>& frames = result->frames;
  const Ignition ign = FindIgnition(c, frames, &qa);
  if (find_drops) FindDroppedFrames(c, cal, &frames, &qa);
  // Pooled target noise: residuals of every rigid fit.
  double rss_all = 0, dof_all = 0;
  for (const FitStats& st : stats) {
    rss_all += st.rss;
    dof_all += st.dof;
  }
  qa.sigma_px = dof_all > 0 ? std::sqrt(rss_all / dof_all) : 0.15;
  // The same per size group, from the fits in space where there are enough.
  const SizeGroups groups = SizeGroupsOf(c.targets);
  NoiseTerms planar_all, spatial_all;
  for (const FitStats& st : stats) {
    planar_all.Add(st.noise);
    spatial_all.Add(st.spatial.noise);
  }
  const Eigen::VectorXd film_px =
      GroupLevels(planar_all).value_or(Eigen::VectorXd::Constant(groups.n, qa.sigma_px));
  const Eigen::VectorXd film_noise_px = ScaledLevels(spatial_all, film_px).value_or(film_px);
  qa.size_noise.clear();
  for (int g = 0; g < groups.n; ++g) {
    SizeNoiseQa q;
    q.noise_px = film_noise_px(g);
    for (size_t j = 0; j < c.targets.size(); ++j)
      if (groups.of_target[j] == g) {
        q.targets.push_back(c.targets[j].name);
        q.radius_m = q.radius_m > 0 ? q.radius_m : c.targets[j].radius_m;
      }
    qa.size_noise.push_back(q);
  }
  std::map<int, double> stamp;
  for (const cases::FrameTimestamp& t : stamps) stamp[t.frame] = t.t_s;
  digitised::Record& rec = result->record;
  rec.case_id = c.id;
  rec.comments.push_back(fmt::format("digitised by ejectid from {}", c.film_file));
  if (!ign.flash_note.empty()) rec.comments.push_back(digitised::kFlashDisagreesComment + ign.flash_note);
  rec.pose = PoseSourceOf(c, cal);
  double last_t = -1e300;
  for (int i = 0; i < static_cast<int>(frames.size()); ++i) {
    FrameResult& f = frames[i];
    if (!f.read || f.duplicate) {
      qa.missing[f.read ? "duplicate of the previous frame" : "unreadable frame"]++;
      continue;
    }
    // No frame faults before ignition are assumed: its exposure is its frame.
    if (!FrameTime(c, stamp, qa.ignition_frame, &f, &qa)) continue;
    if (!f.measured) {
      qa.missing[ReasonKind(f.reason)]++;
      continue;
    }
    double chi2 = 0;
    f.sigma = FrameSigma(stats, i, qa, film_px, &chi2);
    if (chi2 > 6 && !f.suspect) {
      f.suspect = true;
      f.reason = fmt::format("poor rigid fit (chi2/dof {:.1f})", chi2);
    }
    if (f.brightness - ign.base > ign.flash_threshold && !f.suspect) {
      f.suspect = true;
      f.reason = "flash";
    }
    if (!(f.t_s > last_t)) continue;
    last_t = f.t_s;
    rec.samples.push_back(SampleOf(f, rec.pose.has_value()));
    ++qa.measured;
    qa.suspect += f.suspect;
  }
}

// The seat at rest in the first frame: C at C0 (the world's origin) and
// the pitch searched near the expected one (over the whole circle without
// one), each target in whichever quadrant phase scores higher. Returns the
// pitch found and sets each target's phase.
double FindSeatAtRest(const cases::Case& c, const Calibration& cal, const cv::Mat& gray,
                      const DigitiseOptions& opt, std::vector<bool>* inverted, DigitiseQa* qa) {
  const int n = static_cast<int>(c.targets.size());
  qa->rest_pitch_expected_deg = opt.rest_pitch_deg;
  const double lo = opt.rest_pitch_deg ? *opt.rest_pitch_deg - opt.rest_pitch_window_deg : -180;
  const double hi = opt.rest_pitch_deg ? *opt.rest_pitch_deg + opt.rest_pitch_window_deg + 1e-9 : 180 - 1e-9;
  qa->rest_pitch_lo_deg = lo;
  qa->rest_pitch_hi_deg = std::min(hi, 180.0);
  double best = -1e9, best_th = lo;
  std::vector<RestTargetQa> best_targets;
  for (double th = lo; th < hi; th += opt.rest_pitch_step_deg) {
    const Eigen::Vector3d s(0, 0, th);
    double sum = 0;
    std::vector<RestTargetQa> seen;
    for (const cases::SeatTarget& t : c.targets) {
      RestTargetQa r{t.name, SeatTargetPx(cal, t, s), -2, false};
      for (const bool inv : {false, true}) {
        const QuadrantLook look = SeatTargetLook(cal, t, s, Eigen::Vector3d::Zero(), 0, inv);
        const Located l =
            LocateQuadrant(gray, r.predicted_px, 3, look, std::sqrt(std::abs(look.A.determinant())), -1, 2);
        if (l.score > r.score) r.score = l.score, r.inverted = inv;
      }
      sum += r.score;
      seen.push_back(r);
    }
    if (sum > best) best = sum, best_th = th, best_targets = seen;
  }
  qa->rest_pitch_deg = best_th;
  qa->rest_score = best / n;
  qa->rest_targets = best_targets;
  inverted->clear();
  for (const RestTargetQa& r : best_targets) inverted->push_back(r.inverted);
  const int matched =
      static_cast<int>(std::count_if(best_targets.begin(), best_targets.end(),
                                     [&](const RestTargetQa& r) { return r.score >= opt.rest_min_score; }));
  if (qa->rest_score < opt.min_score || matched < std::min(2, n)) {
    std::string each;
    for (const RestTargetQa& r : best_targets)
      each += fmt::format("{}{} {:.2f} at ({:.0f}, {:.0f}) px", each.empty() ? "" : ", ", r.name, r.score,
                          r.predicted_px.x(), r.predicted_px.y());
    throw DigitiseFailed(
        DigitiseStage::kSeatAtRest,
        fmt::format(
            "the seat's targets were not found with C at C0 and the pitch in [{:.0f}, {:.0f}] deg "
            "(best {:.0f} deg, match scores {}; a mean of {:.2f} and two of {:.2f} needed); check the "
            "targets' x_es_m/y_es_m/z_es_m "
            "and radius_m, the seat's phi_es and flight.pitch_deg, and that the first frame shows the "
            "seat at rest (first_frame.png)",
            lo, qa->rest_pitch_hi_deg, best_th, each, opt.min_score, opt.rest_min_score));
  }
  return best_th;
}

// The seat tracked frame by frame from its pose at rest: each frame's
// shake, a prediction from the recent fits, each target searched for near
// its predicted position, and the rigid fit of those found.
class Tracker {
 public:
  Tracker(const cases::Case& c, const Calibration& cal, const DigitiseOptions& opt, double rest_pitch_deg,
          std::vector<bool> inverted)
      : c_(c),
        cal_(cal),
        opt_(opt),
        n_(static_cast<int>(c.targets.size())),
        inverted_(std::move(inverted)),
        state_(0, 0, rest_pitch_deg),
        amplitude_ref_(n_, 0),
        amplitude_rest_(n_) {}

  // Measures frame `fr` (read, not a duplicate) in `gray`; its fit's statistics.
  FitStats Track(const cv::Mat& gray, FrameResult* fr) {
    fr->shake_px = Shake(gray);
    const Prediction pred = Predict(fr->exposure);
    state_ = pred.state;
    Detections det = Detect(gray, pred, fr);
    std::vector<Eigen::Vector2d> ideal;
    const RigidFit fit = FitDroppingOutliers(pred.state, fr, &det, &ideal);
    return Accept(fit, det, ideal, fr);
  }

 private:
  struct Prediction {
    Eigen::Vector3d state = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
    double err_px = 0.5;  // expected error of the prediction
  };
  struct Detections {
    std::vector<int> used;           // targets measured
    std::vector<cv::Point2f> seen;   // their pixels, shake removed
    std::vector<bool> low_contrast;  // per target
  };

  // The survey targets' common shift from their reference.
  Eigen::Vector2d Shake(const cv::Mat& gray) const {
    std::vector<double> du, dv;
    for (size_t k = 0; k < c_.survey.size(); ++k) {
      if (!cal_.survey_found[k]) continue;
      const Located l =
          LocateQuadrant(gray, cal_.survey_px[k], 3, cal_.survey_look[k], cal_.survey_radius_px[k],
                         opt_.min_score, opt_.max_ambiguity, &cal_.survey_template[k], true);
      if (!l.ok) continue;
      du.push_back(l.px.x() - cal_.survey_px[k].x());
      dv.push_back(l.px.y() - cal_.survey_px[k].y());
    }
    if (du.size() < 2) return Eigen::Vector2d::Zero();
    return {Median(du), Median(dv)};
  }

  // A quadratic through the recent fits (the last state with none).
  Prediction Predict(int exposure) const {
    Prediction p;
    p.state = state_;
    std::vector<std::pair<int, Eigen::Vector3d>> recent;
    for (auto it = history_.rbegin(); it != history_.rend() && recent.size() < 8; ++it)
      if (exposure - it->first <= 20) recent.push_back(*it);
    if (recent.empty()) return p;
    const int m = static_cast<int>(recent.size());
    const int order = m >= 5 ? 2 : (m >= 2 ? 1 : 0);
    Eigen::MatrixXd A(m, order + 1);
    Eigen::MatrixXd Y(m, 3);
    for (int i = 0; i < m; ++i) {
      const double dt = recent[i].first - exposure;
      for (int o = 0; o <= order; ++o) A(i, o) = std::pow(dt, o);
      Y.row(i) = recent[i].second.transpose();
    }
    const Eigen::MatrixXd coef = A.colPivHouseholderQr().solve(Y);
    p.state = coef.row(0).transpose();
    if (order >= 1) p.velocity = coef.row(1).transpose();
    p.err_px = 0.5 + 0.5 * (exposure - recent.front().first);
    return p;
  }

  // Each target near its prediction, with its contrast against its own at rest.
  Detections Detect(const cv::Mat& gray, const Prediction& pred, FrameResult* fr) {
    Detections det;
    det.low_contrast.assign(n_, false);
    const double speed_px = (SeatTargetPx(cal_, c_.targets[0], pred.state + pred.velocity) -
                             SeatTargetPx(cal_, c_.targets[0], pred.state))
                                .norm();
    const double search =
        std::clamp(opt_.min_search_px + 3 * pred.err_px + speed_px, opt_.min_search_px, opt_.max_search_px);
    for (int j = 0; j < n_; ++j)
      fr->targets[j].predicted_px = SeatTargetPx(cal_, c_.targets[j], pred.state) + fr->shake_px;
    for (int j = 0; j < n_; ++j) {
      TargetDetection& d = fr->targets[j];
      const QuadrantLook look =
          SeatTargetLook(cal_, c_.targets[j], pred.state, pred.velocity, opt_.shutter, inverted_[j]);
      const double radius_px = std::sqrt(std::abs(look.A.determinant()));
      d.search_px = search;
      std::vector<Eigen::Vector2d> others;
      for (int k = 0; k < n_; ++k)
        if (k != j && (fr->targets[k].predicted_px - d.predicted_px).norm() < 2 * (search + radius_px) + 2)
          others.push_back(fr->targets[k].predicted_px);
      const Located l = LocateQuadrant(gray, d.predicted_px, search, look, radius_px, opt_.min_score,
                                       opt_.max_ambiguity, nullptr, true, others, {opt_.resolve_near_px});
      d.score = l.score;
      if (!l.ok) {
        d.reason = l.reason;
        continue;
      }
      d.px = l.px;
      if (amplitude_ref_[j] > 0) {
        d.contrast = l.amplitude / amplitude_ref_[j];
        if (d.contrast < opt_.reject_contrast) {
          d.reason = fmt::format("contrast {:.2f} of the target's own (smoke or flame)", d.contrast);
          continue;
        }
        det.low_contrast[j] = d.contrast < opt_.suspect_contrast || d.contrast > 1.6;
        if (det.low_contrast[j]) d.reason = fmt::format("contrast {:.2f}", d.contrast);
      } else {
        d.contrast = 1;
        amplitude_rest_[j].push_back(l.amplitude);
      }
      d.measured = true;
      det.used.push_back(j);
      det.seen.emplace_back(static_cast<float>(l.px.x() - fr->shake_px.x()),
                            static_cast<float>(l.px.y() - fr->shake_px.y()));
    }
    return det;
  }

  // The rigid fit, dropping a target that does not fit the rigid seat.
  RigidFit FitDroppingOutliers(const Eigen::Vector3d& start, FrameResult* fr, Detections* det,
                               std::vector<Eigen::Vector2d>* ideal) const {
    while (true) {
      const std::vector<cv::Point2f> und = Undistort(cal_, det->seen);
      ideal->clear();
      for (const auto& p : und) ideal->emplace_back(p.x, p.y);
      // Two targets fix the pose with one residual, along the line between
      // them, which cannot show what smoke does across it: its uneven veil
      // moves a dimmed target's centre (on the range style's 0.3 s film up to
      // 0.16 px under the catapult's smoke: docs/accuracy/digitise.md). So
      // there a target dimmed to contrast c (of its own at rest) below
      // suspect_contrast counts in the pose's covariance with its size's
      // level over c. With more targets the residuals show it in the levels.
      std::vector<double> scale;
      if (det->used.size() == 2)
        for (int j : det->used) {
          const double contrast = fr->targets[j].contrast;
          scale.push_back(contrast < opt_.suspect_contrast ? 1 / contrast : 1.0);  // >= reject_contrast
        }
      const RigidFit fit = FitSeat(cal_, c_.targets, det->used, *ideal, start, scale);
      if (!fit.ok || det->used.size() < 3) return fit;
      const auto worst = std::max_element(fit.residual_px.begin(), fit.residual_px.end());
      if (*worst < opt_.outlier_sigma * sigma_px_run_) return fit;
      const size_t k = static_cast<size_t>(worst - fit.residual_px.begin());
      TargetDetection& d = fr->targets[det->used[k]];
      d.measured = false;
      d.reason = fmt::format("{:.2f} px off the rigid seat (distance between targets)", *worst);
      det->used.erase(det->used.begin() + static_cast<long>(k));
      det->seen.erase(det->seen.begin() + static_cast<long>(k));
    }
  }

  // The frame's pose, status and reasons from the fit; the tracker's state.
  FitStats Accept(const RigidFit& fit, const Detections& det, const std::vector<Eigen::Vector2d>& ideal,
                  FrameResult* fr) {
    FitStats st;
    if (!fit.ok) {
      fr->reason = det.used.empty() ? "no target measured" : "fewer than 2 targets measured";
      for (const auto& d : fr->targets)
        if (!d.measured && !d.reason.empty()) {
          fr->reason += ": " + d.reason;
          break;
        }
      return st;
    }
    fr->measured = true;
    fr->x_z_theta = fit.state;
    state_ = fit.state;
    history_.emplace_back(fr->exposure, fit.state);
    if (fit.dof > 0) sigma_px_run_ = 0.95 * sigma_px_run_ + 0.05 * std::sqrt(fit.rss / fit.dof);
    for (int j = 0; j < n_; ++j) {
      if (!fr->targets[j].measured || det.low_contrast[j]) {
        fr->suspect = true;
        if (fr->reason.empty())
          fr->reason = c_.targets[j].name + ": " +
                       (fr->targets[j].reason.empty() ? "not measured" : fr->targets[j].reason);
      }
    }
    // Two targets fix the pose but cannot show one of them is off.
    if (det.used.size() < std::min<size_t>(3, n_)) {
      fr->suspect = true;
      if (fr->reason.empty()) fr->reason = "fewer than 3 targets measured";
    }
    st.rss = fit.rss;
    st.dof = fit.dof;
    st.spatial = FitSeatInSpace(cal_, c_.targets, det.used, ideal, fit.state, fit);
    st.cov_group = fit.cov_group;
    st.noise = fit.noise;
    st.m_per_px = cal_.cam.ToCamera(Eigen::Vector3d(fit.state.x(), 0, fit.state.y())).z() / cal_.cam.fx;
    for (int j = 0; j < n_; ++j)
      if (amplitude_ref_[j] == 0 && amplitude_rest_[j].size() >= 5)
        amplitude_ref_[j] = Median(amplitude_rest_[j]);
    return st;
  }

  const cases::Case& c_;
  const Calibration& cal_;
  const DigitiseOptions& opt_;
  const int n_;
  const std::vector<bool> inverted_;   // each target's quadrant phase
  Eigen::Vector3d state_;              // the last fit, or the prediction
  std::vector<double> amplitude_ref_;  // each target's contrast at rest; 0: not yet known
  std::vector<std::vector<double>> amplitude_rest_;
  std::vector<std::pair<int, Eigen::Vector3d>> history_;  // (exposure, fitted state)
  double sigma_px_run_ = 0.15;
};

// The first frame with the survey found (green: used, with its residual;
// red: not found, with its search window) and the seat's targets where they
// were looked for at rest (yellow circles).
void WriteFirstFrame(const cv::Mat& gray, const DigitiseQa& qa, const std::filesystem::path& file) {
  if (file.empty() || gray.empty()) return;
  cv::Mat canvas;
  cv::cvtColor(gray, canvas, cv::COLOR_GRAY2BGR);
  const cv::Scalar green(0, 220, 0), red(0, 0, 255), yellow(0, 220, 255);
  for (const SurveyTargetQa& s : qa.survey) {
    const cv::Point2d g(s.guess_px.x(), s.guess_px.y());
    if (s.found) {
      cv::drawMarker(canvas, cv::Point2d(s.px.x(), s.px.y()), green, cv::MARKER_CROSS, 15, 1);
      const std::string label =
          std::isnan(s.residual_px) ? s.name : fmt::format("{} {:.2f} px", s.name, s.residual_px);
      cv::putText(canvas, label, cv::Point2d(s.px.x() + 10, s.px.y() - 10), cv::FONT_HERSHEY_PLAIN, 1.0,
                  green);
    } else {
      cv::rectangle(canvas, g - cv::Point2d(s.search_px, s.search_px),
                    g + cv::Point2d(s.search_px, s.search_px), red, 1);
      cv::putText(canvas, s.name + " not found", cv::Point2d(g.x + s.search_px + 3, g.y),
                  cv::FONT_HERSHEY_PLAIN, 1.0, red);
    }
  }
  for (const RestTargetQa& r : qa.rest_targets) {
    cv::circle(canvas, cv::Point2d(r.predicted_px.x(), r.predicted_px.y()), 6, yellow, 1);
    cv::putText(canvas, fmt::format("{} {:.2f}", r.name, r.score),
                cv::Point2d(r.predicted_px.x() + 8, r.predicted_px.y()), cv::FONT_HERSHEY_PLAIN, 0.9, yellow);
  }
  std::string label = fmt::format("first frame: {} survey targets found", qa.survey_found);
  if (!qa.rest_targets.empty()) label += fmt::format(", seat at rest: pitch {:.0f} deg", qa.rest_pitch_deg);
  if (qa.failed_stage) label += std::string(" - FAILED: ") + StageName(*qa.failed_stage);
  cv::putText(canvas, label, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6, qa.failed_stage ? red : green,
              2);
  cv::imwrite(file.string(), canvas);
}

// The film with the detections drawn, and a few of its frames as PNG. The
// frames are drawn on the caller's thread and MJPG-encoded in order on a
// thread of its own (frame_writer_thread.h).
class OverlayWriter {
 public:
  OverlayWriter(const DigitiseOptions& opt, int frames_expected, double fps)
      : opt_(opt),
        fps_(fps),
        snapshot_every_(frames_expected > 0 ? std::max(1, frames_expected / opt.n_snapshots) : 100) {
    tmp_ = opt.overlay_file;
    tmp_.replace_filename("tmp-" + opt.overlay_file.filename().string());
    if (!opt.frames_dir.empty()) std::filesystem::create_directories(opt.frames_dir);
  }
  void Add(const cv::Mat& gray, const FrameResult& fr, const Calibration& cal, const cases::Case& c) {
    if (opt_.overlay_file.empty() && opt_.frames_dir.empty()) return;
    cv::Mat canvas;
    cv::cvtColor(gray, canvas, cv::COLOR_GRAY2BGR);
    DrawOverlay(canvas, fr, cal, c);
    if (!opt_.frames_dir.empty() && fr.frame % snapshot_every_ == snapshot_every_ / 2)
      cv::imwrite((opt_.frames_dir / fmt::format("frame_{:04d}.png", fr.frame)).string(), canvas);
    if (opt_.overlay_file.empty()) return;
    if (!video_.isOpened()) {
      video_.open(tmp_.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                  std::min(fps_, 60.0), canvas.size(), true);
      if (!video_.isOpened()) throw std::runtime_error("cannot write " + opt_.overlay_file.string());
      encoder_.emplace([this](const cv::Mat& frame) { video_.write(frame); }, 4);
    }
    encoder_->Take(std::move(canvas));
  }
  // The overlay film whole, or not there.
  void Close() {
    if (encoder_) encoder_->Finish();
    video_.release();
    if (!opt_.overlay_file.empty() && std::filesystem::exists(tmp_))
      std::filesystem::rename(tmp_, opt_.overlay_file);
  }

 private:
  const DigitiseOptions& opt_;
  double fps_;
  int snapshot_every_;
  std::filesystem::path tmp_;
  cv::VideoWriter video_;
  std::optional<FrameWriterThread> encoder_;  // after video_: stops before it closes
};

// The film's first readable frame; InputError when none can be read.
cv::Mat FirstFrame(FilmReader* film, int max_failures) {
  cv::Mat gray;
  int failures = 0;
  while (!film->Next(&gray))
    if (film->AtEnd() || ++failures > max_failures)
      throw InputError(film->path().string(), "no frame of the film can be read");
  return gray;
}

// The tracking stage's outcome in the QA: no frame measured, or the seat
// lost before the film's end.
void NoteTrackingLoss(const DigitiseResult& r, const DigitiseOptions& opt, DigitiseQa* qa) {
  if (!r.record.samples.empty() && qa->sigma_px > opt.max_noise_px) {
    qa->failed_stage = DigitiseStage::kTracking;
    qa->failure = fmt::format(
        "the targets found do not fit the seat's layout: the rigid fits' residuals pool to {:.2f} px (more "
        "than "
        "{:.1f}); check the targets' x_es_m/y_es_m/z_es_m and radius_m in case.yaml against the seat, and "
        "first_frame.png",
        qa->sigma_px, opt.max_noise_px);
    return;
  }
  int last_measured = -1, first_measured = -1;
  for (const FrameResult& f : r.frames)
    if (f.measured) {
      last_measured = f.frame;
      if (first_measured < 0) first_measured = f.frame;
    }
  std::map<std::string, int> why;
  for (const FrameResult& f : r.frames)
    if (f.read && !f.duplicate && !f.measured && f.frame > last_measured) why[ReasonKind(f.reason)]++;
  if (why.empty()) return;
  const auto top =
      std::max_element(why.begin(), why.end(), [](auto& a, auto& b) { return a.second < b.second; });
  const int lost =
      static_cast<int>(std::count_if(r.frames.begin(), r.frames.end(), [&](const FrameResult& f) {
        return f.read && !f.duplicate && f.frame > last_measured;
      }));
  if (r.record.samples.empty()) {
    qa->failed_stage = DigitiseStage::kTracking;
    qa->failure = fmt::format(
        "no frame of the film could be measured (most often: '{}', {} frames); check the overlay and "
        "first_frame.png: the seat's targets at rest, their radius_m and the search they were given",
        top->first, top->second);
  } else if (lost >= 10) {
    qa->notes.push_back(
        fmt::format("seat lost after frame {}: {} frames to the film's end not measured (most often: "
                    "'{}'); frames.csv gives each frame's reason",
                    last_measured, lost, top->first));
  }
}

}  // namespace

const char* StageName(DigitiseStage stage) {
  switch (stage) {
    case DigitiseStage::kCalibration:
      return "calibration";
    case DigitiseStage::kSeatAtRest:
      return "seat at rest";
    case DigitiseStage::kTracking:
      return "tracking";
  }
  return "digitising";
}

std::string DigitiseQa::Summary() const {
  std::ostringstream s;
  if (failed_stage) s << "FAILED at " << StageName(*failed_stage) << ": " << failure << "\n";
  s << fmt::format(
      "calibration: {} survey targets, residual RMS {:.3f} px (max {:.3f}), {:.1f} mm (max {:.1f})\n",
      survey_found, calib_rms_px, calib_max_px, calib_rms_mm, calib_max_mm);
  for (const SurveyTargetQa& t : survey) {
    if (t.found)
      s << fmt::format("  {}: at ({:.2f}, {:.2f}) px, score {:.2f}, residual {:.3f} px, {:.1f} mm{}\n",
                       t.name, t.px.x(), t.px.y(), t.score, t.residual_px, t.residual_mm,
                       t.inverted ? ", other quadrant phase" : "");
    else
      s << fmt::format("  {}: NOT FOUND within {:.0f} px of ({:.1f}, {:.1f}): {}\n", t.name, t.search_px,
                       t.guess_px.x(), t.guess_px.y(), t.reason);
  }
  s << fmt::format("focal length: {:.1f} px ({})\n", focal_px,
                   focal_estimated ? "estimated from the survey" : "from case.yaml");
  if (!rest_targets.empty()) {
    s << fmt::format(
        "seat at rest: C at C0, pitch {:.1f} deg (searched {:.1f} to {:.1f}{}), mean score {:.2f}\n",
        rest_pitch_deg, rest_pitch_lo_deg, rest_pitch_hi_deg,
        rest_pitch_expected_deg ? fmt::format(" around {:.1f}", *rest_pitch_expected_deg) : "", rest_score);
    for (const RestTargetQa& t : rest_targets)
      s << fmt::format("  {}: looked for at ({:.1f}, {:.1f}) px, score {:.2f}{}\n", t.name,
                       t.predicted_px.x(), t.predicted_px.y(), t.score,
                       t.inverted ? ", other quadrant phase" : "");
  }
  s << fmt::format("ignition frame: {:.2f} ({})\n", ignition_frame,
                   ignition_from_flash ? "found from the flash" : "from case.yaml");
  s << fmt::format("frames: {} read of {} announced, {} unreadable; {} measured, {} of them suspect\n",
                   frames_read, frames_expected, frames_unreadable, measured, suspect);
  s << fmt::format("target noise (pooled): {:.3f} px\n", sigma_px);
  if (size_noise.size() > 1)
    for (const SizeNoiseQa& q : size_noise)
      s << fmt::format("  targets of radius {:.3f} m ({}): {:.3f} px\n", q.radius_m,
                       fmt::join(q.targets, ", "), q.noise_px);
  s << "duplicate frames: " << duplicate_frames.size();
  for (int f : duplicate_frames) s << " " << f;
  s << "\ndropped frames after: " << dropped_after_frames.size();
  for (int f : dropped_after_frames) s << " " << f;
  s << "\nnot measured:\n";
  for (const auto& [why, n] : missing) s << fmt::format("  {}: {} frames\n", why, n);
  for (const std::string& n : notes) s << "note: " << n << "\n";
  return s.str();
}

namespace {

// Fails with the QA found so far, after writing the first frame.
[[noreturn]] void FailWith(DigitiseFailed e, DigitiseResult&& result, const cv::Mat& first,
                           const DigitiseOptions& opt) {
  result.qa.failed_stage = e.stage();
  result.qa.failure = e.reason();
  WriteFirstFrame(first, result.qa, opt.first_frame_file);
  e.partial = std::make_shared<const DigitiseResult>(std::move(result));
  throw e;
}

}  // namespace

DigitiseResult Digitise(const cases::Case& c, const DigitiseOptions& opt, const ProgressCallback& progress) {
  DigitiseResult result;
  DigitiseQa& qa = result.qa;
  const std::string where = (c.dir / "case.yaml").string();
  if (c.targets.empty()) throw InputError(where + ": targets", "no seat targets");
  if (!(c.fps > 0)) throw InputError(where + ": film.fps", "must be > 0");
  FilmReader film(c.dir / c.film_file, /*read_ahead=*/4);  // decodes while a frame is tracked
  qa.frames_expected = film.AnnouncedFrames();
  std::vector<cases::FrameTimestamp> stamps;
  if (std::filesystem::exists(c.dir / "timestamps.csv"))
    stamps = cases::ReadTimestamps(c.dir / "timestamps.csv");

  cv::Mat gray = FirstFrame(&film, opt.max_consecutive_read_failures);
  Calibration cal;
  std::vector<bool> inverted;
  double rest_pitch = 0;
  try {
    cal = Calibrate(c, gray, &qa);
    rest_pitch = FindSeatAtRest(c, cal, gray, opt, &inverted, &qa);
  } catch (const DigitiseFailed& e) {
    FailWith(e, std::move(result), gray, opt);
  }
  WriteFirstFrame(gray, qa, opt.first_frame_file);

  Tracker tracker(c, cal, opt, rest_pitch, inverted);
  OverlayWriter overlay(opt, qa.frames_expected, c.fps);
  std::vector<FitStats> stats;  // per frame, parallel to result.frames
  cv::Mat prev_gray;
  int index = 0, dup_count = 0, failures = 0;
  for (bool first = true;; first = false) {
    if (!first) {
      cv::Mat next;
      if (!film.Next(&next)) {
        if (film.AtEnd()) break;
        FrameResult fr;
        fr.frame = index++;
        fr.reason = "unreadable frame";
        ++qa.frames_unreadable;
        result.frames.push_back(fr);
        stats.resize(result.frames.size());
        if (++failures > opt.max_consecutive_read_failures) {
          qa.notes.push_back(
              fmt::format("film unreadable from frame {} on: taken as its end", fr.frame - failures + 1));
          break;
        }
        continue;
      }
      failures = 0;
      prev_gray = gray;
      gray = next;
    }
    FrameResult fr;
    fr.frame = index++;
    fr.read = true;
    fr.targets.resize(c.targets.size());
    ++qa.frames_read;
    fr.brightness = cv::mean(gray(cv::Rect(0, 0, gray.cols, gray.rows / 2 * 2)))[0];
    FitStats st;
    // A repeat, byte for byte: a real sensor never gives this.
    if (!prev_gray.empty() && prev_gray.size() == gray.size() &&
        cv::norm(gray, prev_gray, cv::NORM_INF) == 0) {
      fr.duplicate = true;
      fr.reason = "duplicate of the previous frame";
      ++dup_count;
      qa.duplicate_frames.push_back(fr.frame);
    } else {
      fr.exposure = fr.frame - dup_count;
      st = tracker.Track(gray, &fr);
      overlay.Add(gray, fr, cal, c);
    }
    result.frames.push_back(fr);
    stats.push_back(st);
    if (progress) progress(index, qa.frames_expected);
  }
  overlay.Close();
  stats.resize(result.frames.size());
  Finish(c, cal, stamps, stats, true, &result);
  NoteTrackingLoss(result, opt, &qa);
  return result;
}

namespace {

// The tracks by frame and target index; InputError for a name the case lacks.
struct TrackTable {
  std::map<int, std::map<int, const TrackPoint*>> seat;    // frame -> seat target -> point
  std::map<int, std::map<int, const TrackPoint*>> survey;  // frame -> survey target -> point
};

TrackTable TableOf(const cases::Case& c, const std::vector<TrackPoint>& tracks, const std::string& name) {
  std::map<std::string, int> seat, survey;
  for (size_t j = 0; j < c.targets.size(); ++j) seat[c.targets[j].name] = static_cast<int>(j);
  for (size_t k = 0; k < c.survey.size(); ++k) survey[c.survey[k].name] = static_cast<int>(k);
  TrackTable t;
  for (const TrackPoint& p : tracks) {
    if (seat.count(p.target)) {
      t.seat[p.frame][seat[p.target]] = &p;
    } else if (survey.count(p.target)) {
      t.survey[p.frame][survey[p.target]] = &p;
    } else {
      std::string known;
      for (const auto& [n, j] : seat) known += (known.empty() ? "" : ", ") + n;
      for (const auto& [n, k] : survey) known += ", " + n;
      throw InputError(
          name + ":" + std::to_string(p.line),
          "target '" + p.target + "' is not in case.yaml (its targets and survey: " + known + ")");
    }
  }
  if (t.seat.empty()) throw InputError(name, "no seat target is tracked in any frame");
  return t;
}

// Each survey target's median pixel over the frames that track it.
std::vector<std::optional<Eigen::Vector2d>> SurveyMedians(const cases::Case& c, const TrackTable& t) {
  std::vector<std::vector<double>> u(c.survey.size()), v(c.survey.size());
  for (const auto& [frame, points] : t.survey)
    for (const auto& [k, p] : points) {
      u[k].push_back(p->u_px);
      v[k].push_back(p->v_px);
    }
  std::vector<std::optional<Eigen::Vector2d>> out(c.survey.size());
  for (size_t k = 0; k < c.survey.size(); ++k)
    if (!u[k].empty()) out[k] = Eigen::Vector2d(Median(u[k]), Median(v[k]));
  return out;
}

// The camera for imported tracks: from the tracked survey, the film, or
// the case's image guesses, in that order.
Calibration CalibrateForTracks(const cases::Case& c, const TrackTable& t, DigitiseQa* qa) {
  std::vector<std::optional<Eigen::Vector2d>> px = SurveyMedians(c, t);
  const int tracked =
      static_cast<int>(std::count_if(px.begin(), px.end(), [](auto& p) { return p.has_value(); }));
  const std::filesystem::path film = c.dir / c.film_file;
  const bool have_film = std::filesystem::is_regular_file(film) || std::filesystem::is_directory(film);
  cv::Mat gray;
  if (have_film) {
    FilmReader reader(film);
    gray = FirstFrame(&reader, 8);
  }
  if (tracked < 2)
    qa->notes.push_back("fewer than 2 survey targets tracked: camera shake, if any, is left in the pose");
  if (tracked < 4 && have_film) {
    qa->notes.push_back(
        fmt::format("{} survey targets tracked: the survey is found in the film's first frame", tracked));
    return Calibrate(c, gray, qa);
  }
  if (!have_film && !c.camera)
    throw InputError(
        (c.dir / "case.yaml").string() + ": camera",
        "needed to import tracks when the case folder has no film (its size and the principal point)");
  const cv::Size image =
      have_film ? gray.size()
                : cv::Size(static_cast<int>(2 * c.camera->cx + 1), static_cast<int>(2 * c.camera->cy + 1));
  if (tracked < 4) {
    qa->notes.push_back(
        fmt::format("{} survey targets tracked: case.yaml's u_px/v_px are taken as measured", tracked));
    for (size_t k = 0; k < c.survey.size(); ++k)
      px[k] = c.survey[k].u_px && c.survey[k].v_px
                  ? std::optional<Eigen::Vector2d>({*c.survey[k].u_px, *c.survey[k].v_px})
                  : std::nullopt;
  }
  return CalibrateOnPixels(c, px, image, qa);
}

// One frame of tracks: the shake from its survey points, the rigid fit of
// its seat targets, and the fit's statistics.
FitStats FitTrackedFrame(const cases::Case& c, const Calibration& cal, const TrackTable& t, int frame,
                         Eigen::Vector3d* state, FrameResult* fr) {
  FitStats st;
  if (auto it = t.survey.find(frame); it != t.survey.end()) {
    std::vector<double> du, dv;
    for (const auto& [k, p] : it->second) {
      du.push_back(p->u_px - cal.survey_px[k].x());
      dv.push_back(p->v_px - cal.survey_px[k].y());
    }
    if (du.size() >= 2) fr->shake_px = {Median(du), Median(dv)};
  }
  std::vector<int> used;
  std::vector<cv::Point2f> seen;
  double ss_sigma = 0;
  bool all_sigma = true;
  if (auto it = t.seat.find(frame); it != t.seat.end())
    for (const auto& [j, p] : it->second) {
      TargetDetection& d = fr->targets[j];
      d.measured = true;
      d.px = {p->u_px, p->v_px};
      used.push_back(j);
      seen.emplace_back(static_cast<float>(p->u_px - fr->shake_px.x()),
                        static_cast<float>(p->v_px - fr->shake_px.y()));
      all_sigma = all_sigma && p->sigma_px.has_value();
      ss_sigma += p->sigma_px.value_or(0) * p->sigma_px.value_or(0);
    }
  for (int j = 0; j < static_cast<int>(c.targets.size()); ++j)
    if (!fr->targets[j].measured) fr->targets[j].reason = "not in the tracks";
  std::vector<Eigen::Vector2d> ideal;
  for (const cv::Point2f& p : Undistort(cal, seen)) ideal.emplace_back(p.x, p.y);
  const RigidFit fit = FitSeat(cal, c.targets, used, ideal, *state);
  if (!fit.ok) {
    fr->reason = used.empty() ? "no seat target in the tracks" : "fewer than 2 seat targets in the tracks";
    return st;
  }
  fr->measured = true;
  fr->x_z_theta = *state = fit.state;
  fr->suspect = used.size() < std::min<size_t>(3, c.targets.size());
  if (fr->suspect) fr->reason = "fewer than 3 targets tracked";
  st.rss = fit.rss;
  st.dof = fit.dof;
  st.spatial = FitSeatInSpace(cal, c.targets, used, ideal, fit.state, fit);
  st.cov_group = fit.cov_group;
  st.noise = fit.noise;
  st.m_per_px = cal.cam.ToCamera(Eigen::Vector3d(fit.state.x(), 0, fit.state.y())).z() / cal.cam.fx;
  if (all_sigma && !used.empty()) st.given_sigma_px = std::sqrt(ss_sigma / used.size());
  return st;
}

}  // namespace

DigitiseResult DigitiseTracks(const cases::Case& c, const std::vector<TrackPoint>& tracks,
                              const std::string& tracks_name, const DigitiseOptions& opt) {
  const std::string where = (c.dir / "case.yaml").string();
  if (c.targets.empty()) throw InputError(where + ": targets", "no seat targets");
  if (!(c.fps > 0)) throw InputError(where + ": film.fps", "must be > 0");
  if (!c.ignition_frame)
    throw InputError(where + ": film.ignition_frame",
                     "needed to import tracks (without the film there is no flash to find it)");
  const TrackTable table = TableOf(c, tracks, tracks_name);
  DigitiseResult result;
  DigitiseQa& qa = result.qa;
  const Calibration cal = CalibrateForTracks(c, table, &qa);
  std::vector<cases::FrameTimestamp> stamps;
  if (std::filesystem::exists(c.dir / "timestamps.csv"))
    stamps = cases::ReadTimestamps(c.dir / "timestamps.csv");
  const int first =
      std::min(table.seat.begin()->first, table.survey.empty() ? INT_MAX : table.survey.begin()->first);
  const int last =
      std::max(table.seat.rbegin()->first, table.survey.empty() ? -1 : table.survey.rbegin()->first);
  Eigen::Vector3d state(0, 0, opt.rest_pitch_deg.value_or(0));
  std::vector<FitStats> stats;
  for (int frame = first; frame <= last; ++frame) {
    FrameResult fr;
    fr.frame = fr.exposure = frame;
    fr.read = true;
    fr.targets.resize(c.targets.size());
    ++qa.frames_read;
    stats.push_back(FitTrackedFrame(c, cal, table, frame, &state, &fr));
    result.frames.push_back(fr);
  }
  qa.frames_expected = qa.frames_read;
  Finish(c, cal, stamps, stats, false, &result);
  NoteTrackingLoss(result, opt, &qa);
  return result;
}

}  // namespace ejectid::footage
