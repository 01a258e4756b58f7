#include "footage/digitise.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numeric>
#include <optional>
#include <sstream>

#include <Eigen/Dense>
#include <fmt/format.h>
#include <glog/logging.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "common/input_error.h"
#include "footage/camera_model.h"
#include "footage/film_reader.h"
#include "footage/seat_drawing.h"
#include "common/units.h"

namespace ejectid::footage {
namespace {


// How a quadrant target appears: image offset = A * (a, b) / radius for a
// point (a, b) of the target's plane.
struct QuadrantLook {
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  double background = kSeatShade;
  Eigen::Vector2d motion_px = Eigen::Vector2d::Zero();  // blur streak over the exposure
  // When set, the exact map (perspective) from image offset to (a, b) /
  // radius, homogeneous; A is then its affine part at the centre. Matters
  // for the large survey targets: the far side of a 0.35 m disc is ~0.2 %
  // smaller, which moves the rim's centre 0.02-0.05 px off the cross's.
  std::optional<Eigen::Matrix3d> image_to_plane;
};

// A synthetic template of the target as the camera should see it: follows
// the seat's rotation and scale, never the image, so it cannot drift. With
// d_du / d_dv, also its exact derivatives with respect to `offset` (the
// model fit's Jacobian, in the same pass).
cv::Mat1f MakeTemplate(const QuadrantLook& look, int half, const Eigen::Vector2d& offset = Eigen::Vector2d::Zero(),
                       cv::Mat1f* d_du = nullptr, cv::Mat1f* d_dv = nullptr) {
  const int n = 2 * half + 1;
  cv::Mat1f t(n, n);
  const bool derivs = d_du && d_dv;
  if (derivs) {
    d_du->create(n, n);
    d_dv->create(n, n);
  }
  const Eigen::Matrix2d A_inv = look.A.inverse();
  constexpr int kSub = 4;
  // Each sub-sample is a box of side 1/kSub px, shaded by how much of it
  // lies on each side of the cross and of the rim (distances in px from the
  // plane's gradients). Point samples would quantise every edge to 1/kSub
  // px, so the template would move in steps as its offset changes and the
  // model fit would stop anywhere within a step (up to +-0.1 px on the
  // survey's nearly axis-aligned crosses).
  const double grad_a = A_inv.row(0).norm(), grad_b = A_inv.row(1).norm();
  const double grad_r = 0.5 * (grad_a + grad_b);
  constexpr double kW = 1.0 / kSub;
  constexpr double kDark = 22.0, kSpan = 236.0 - 22.0;
  // Coverage of a ramp 1/kSub px wide, and its slope (per px of distance).
  auto cover = [](double dist_px, double* slope) {
    const double c = 0.5 + dist_px / kW;
    if (c <= 0 || c >= 1) {
      *slope = 0;
      return std::clamp(c, 0.0, 1.0);
    }
    *slope = 1 / kW;
    return c;
  };
  for (int v = 0; v < n; ++v)
    for (int u = 0; u < n; ++u) {
      double sum = 0;
      Eigen::Vector2d dsum = Eigen::Vector2d::Zero();  // d value / d ab, summed
      for (int i = 0; i < kSub; ++i)
        for (int j = 0; j < kSub; ++j) {
          const Eigen::Vector2d d(u - half - offset.x() + (i + 0.5) / kSub - 0.5,
                                  v - half - offset.y() + (j + 0.5) / kSub - 0.5);
          Eigen::Vector2d ab;
          Eigen::Matrix2d dab_dd = A_inv;
          if (look.image_to_plane) {
            const Eigen::Matrix3d& H = *look.image_to_plane;
            const Eigen::Vector3d h = H * Eigen::Vector3d(d.x(), d.y(), 1.0);
            ab = h.head<2>() / h.z();
            dab_dd = (H.topLeftCorner<2, 2>() - ab * H.block<1, 2>(2, 0)) / h.z();
          } else {
            ab = A_inv * d;
          }
          double sa = 0, sb = 0, sr = 0;
          const double ca = cover(ab.x() / grad_a, &sa), cb = cover(ab.y() / grad_b, &sb);
          const double rho = ab.norm();
          const double inside = cover((1 - rho) / grad_r, &sr);
          const double bright = ca * cb + (1 - ca) * (1 - cb);
          const double shade = kDark + kSpan * bright;
          sum += inside * shade + (1 - inside) * look.background;
          if (!derivs || (sa == 0 && sb == 0 && sr == 0)) continue;
          // d value / d ab, then / d offset = -(d ab / d d)^T d value / d ab.
          Eigen::Vector2d g = Eigen::Vector2d::Zero();
          if (sr != 0 && rho > 1e-12) g += (shade - look.background) * (-sr / grad_r) * ab / rho;
          g.x() += inside * kSpan * (2 * cb - 1) * sa / grad_a;
          g.y() += inside * kSpan * (2 * ca - 1) * sb / grad_b;
          dsum -= dab_dd.transpose() * g;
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
  const double len = look.motion_px.norm();
  cv::Mat1f kernel;
  if (len > 0.5) {
    const int k = 2 * static_cast<int>(std::ceil(len / 2)) + 1;
    kernel = cv::Mat1f::zeros(k, k);
    const int steps = 4 * k;
    for (int s = 0; s < steps; ++s) {
      const double f = (s + 0.5) / steps - 0.5;
      const int x = static_cast<int>(std::lround(k / 2 + f * look.motion_px.x()));
      const int y = static_cast<int>(std::lround(k / 2 + f * look.motion_px.y()));
      kernel(std::clamp(y, 0, k - 1), std::clamp(x, 0, k - 1)) += 1.0f / steps;
    }
  }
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

// Template match in a window around `guess`, then the saddle point to
// sub-pixel with cornerSubPix.
cv::Mat1f DiscMask(const QuadrantLook& look, int half, double radius_px) {
  cv::Mat1f mask = cv::Mat1f::zeros(2 * half + 1, 2 * half + 1);
  cv::circle(mask, cv::Point(half, half), static_cast<int>(std::lround(1.1 * radius_px + look.motion_px.norm() / 2)),
             1.0, -1);
  return mask;
}

// Sub-pixel centre by fitting the target's model (gain, offset and
// position of the blurred template) to the image on the disc: Gauss-Newton
// from the saddle point. Uses every pixel of the disc, so it neither
// pixel-locks nor follows noise the way a 3-point peak fit does.
bool RefineOnModel(const cv::Mat& gray, const QuadrantLook& look, int half, double radius_px, Eigen::Vector2d* px,
                   double* gain) {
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

Located LocateQuadrant(const cv::Mat& gray, const Eigen::Vector2d& guess, double search_px,
                       const QuadrantLook& look, double radius_px, double min_score, double max_ambiguity,
                       const cv::Mat1f* cached_template = nullptr, bool model_refine = false,
                       const std::vector<Eigen::Vector2d>& others = {}) {
  Located out;
  const int half = TemplateHalf(look, radius_px);
  const int R = static_cast<int>(std::ceil(search_px));
  const cv::Rect window(static_cast<int>(std::lround(guess.x())) - R - half,
                        static_cast<int>(std::lround(guess.y())) - R - half, 2 * (R + half) + 1,
                        2 * (R + half) + 1);
  if ((window & cv::Rect(0, 0, gray.cols, gray.rows)) != window) {
    out.reason = "out of frame";
    return out;
  }
  const cv::Mat1f templ = cached_template ? *cached_template : MakeTemplate(look, half);
  cv::Mat patch;
  gray(window).convertTo(patch, CV_32F);
  // Scored on the disc only: the plate's rim and what lies beyond it change
  // as the seat turns.
  const cv::Mat1f mask = DiscMask(look, half, radius_px);
  cv::Mat1f score;
  cv::matchTemplate(patch, templ, score, cv::TM_CCOEFF_NORMED, mask);
  cv::patchNaNs(score, -1);
  // The seat's other targets look the same: each is searched for only in
  // its own cell (the points nearer its prediction than any other's), so a
  // neighbour a few px away is neither taken nor counted as ambiguity.
  for (const Eigen::Vector2d& o : others) {
    const Eigen::Vector2d mid = 0.5 * (o + guess), dir = (o - guess).normalized();
    for (int v = 0; v < score.rows; ++v)
      for (int u = 0; u < score.cols; ++u) {
        const Eigen::Vector2d q(window.x + u + half, window.y + v + half);
        if ((q - mid).dot(dir) > 0) score(v, u) = -1;
      }
  }
  double best = 0;
  cv::Point at;
  cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
  out.score = best;
  // Second peak away from the first: another target, or a look-alike.
  cv::Mat1b away(score.size(), 255);
  cv::circle(away, at, static_cast<int>(std::ceil(1.2 * radius_px)) + 1, 0, -1);
  double second = 0;
  cv::minMaxLoc(score, nullptr, &second, nullptr, nullptr, away);
  out.second = second;
  if (!(best >= min_score)) {
    out.reason = fmt::format("low match score {:.2f} (smoke, flame or blur)", best);
    return out;
  }
  if (second > max_ambiguity * best) {
    out.reason = fmt::format("ambiguous match ({:.2f} vs {:.2f})", second, best);
    return out;
  }
  if (at.x == 0 || at.y == 0 || at.x == score.cols - 1 || at.y == score.rows - 1) {
    out.reason = "jump from prediction beyond the search window";
    return out;
  }
  // Contrast: least-squares amplitude of the template in the patch.
  const cv::Mat1f p = patch(cv::Rect(at.x, at.y, templ.cols, templ.rows));
  const double pm = cv::mean(p)[0], tm = cv::mean(templ)[0];
  const cv::Mat1f pc = p - pm, tc = templ - tm;
  out.amplitude = pc.dot(tc) / std::max(1e-9, tc.dot(tc));
  const Eigen::Vector2d peak(window.x + at.x + half, window.y + at.y + half);
  if (model_refine) {
    // Small targets (a few px across): cornerSubPix's window is then mostly
    // rim and often settles half a quadrant off, so the model fit starts
    // from the match peak, refined by a parabola through its neighbours.
    auto vertex = [](double m, double c0, double p) {
      const double d = m - 2 * c0 + p;
      return d < 0 ? std::clamp(0.5 * (m - p) / d, -0.5, 0.5) : 0.0;
    };
    out.px = peak + Eigen::Vector2d(vertex(score(at.y, at.x - 1), best, score(at.y, at.x + 1)),
                                    vertex(score(at.y - 1, at.x), best, score(at.y + 1, at.x)));
    if (!RefineOnModel(gray, look, half, radius_px, &out.px, &out.amplitude)) {
      out.reason = "target model does not fit";
      return out;
    }
    out.ok = true;
    return out;
  }
  std::vector<cv::Point2f> corner{cv::Point2f(static_cast<float>(peak.x()), static_cast<float>(peak.y()))};
  // Window inside the disc: the disc's rim pulls a larger window off the saddle.
  const int win = std::max(2, static_cast<int>(0.6 * radius_px));
  cv::cornerSubPix(gray, corner, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-4));
  out.px = {corner[0].x, corner[0].y};
  if ((out.px - peak).norm() > 0.8 * radius_px + 1) {
    out.reason = "saddle point not found near the match";
    return out;
  }
  out.ok = true;
  return out;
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
  const double a2 = h1.head<2>().squaredNorm() - h2.head<2>().squaredNorm(), b2 = h1.z() * h1.z() - h2.z() * h2.z();
  const double w = -(a1 * b1 + a2 * b2) / (a1 * a1 + a2 * a2);
  if (!(w > 0)) return false;
  *f = 1 / std::sqrt(w);
  return std::isfinite(*f);
}

Calibration Calibrate(const cases::Case& c, const cv::Mat& gray, DigitiseQa* qa) {
  const std::string where = (c.dir / "case.yaml").string();
  if (c.survey.size() < 4) throw InputError(where + ": survey", fmt::format("{} targets; at least 4 are needed", c.survey.size()));
  std::vector<cv::Point2f> world_guess, px_guess;
  for (const cases::SurveyTarget& s : c.survey)
    if (s.u_px && s.v_px) {
      world_guess.emplace_back(static_cast<float>(s.x_m), static_cast<float>(s.z_m));
      px_guess.emplace_back(static_cast<float>(*s.u_px), static_cast<float>(*s.v_px));
    }
  if (world_guess.size() < 4)
    throw InputError(where + ": survey", "u_px/v_px guesses are needed for at least 4 targets");
  {
    // Degenerate: collinear world points, or image guesses.
    cv::Mat w(world_guess), p(px_guess);
    std::vector<cv::Point2f> hull_w, hull_p;
    cv::convexHull(world_guess, hull_w);
    cv::convexHull(px_guess, hull_p);
    double span_w = 0;
    for (auto& a : world_guess)
      for (auto& b : world_guess) span_w = std::max(span_w, static_cast<double>(cv::norm(a - b)));
    if (cv::contourArea(hull_w) < 1e-3 * span_w * span_w || cv::contourArea(hull_p) < 25)
      throw InputError(where + ": survey", "degenerate survey: the targets are (nearly) collinear");
  }
  const cv::Mat H_guess = cv::findHomography(world_guess, px_guess, 0);
  if (H_guess.empty()) throw InputError(where + ": survey", "degenerate survey: no homography from the guesses");
  auto apply = [](const cv::Mat& H, double x, double z) {
    const cv::Mat v = H * (cv::Mat_<double>(3, 1) << x, z, 1);
    return Eigen::Vector2d(v.at<double>(0) / v.at<double>(2), v.at<double>(1) / v.at<double>(2));
  };
  Calibration cal;
  std::vector<cv::Point2f> world, px;
  std::vector<int> found_index;  // survey index of each point in world/px
  for (const cases::SurveyTarget& s : c.survey) {
    const Eigen::Vector2d g = s.u_px && s.v_px ? Eigen::Vector2d(*s.u_px, *s.v_px) : apply(H_guess, s.x_m, s.z_m);
    const Eigen::Vector2d gx = apply(H_guess, s.x_m + s.radius_m, s.z_m) - apply(H_guess, s.x_m, s.z_m);
    const Eigen::Vector2d gz = apply(H_guess, s.x_m, s.z_m + s.radius_m) - apply(H_guess, s.x_m, s.z_m);
    QuadrantLook look;
    look.A.col(0) = gx;
    look.A.col(1) = gz;
    look.background = 128;
    const double radius_px = std::sqrt(std::abs(look.A.determinant()));
    // Centre by the model fit, as the seat's targets: cornerSubPix's saddle
    // on a static target keeps a bias of up to 0.1 px that depends on its
    // sub-pixel phase, and the homography inherits it as a smooth error of
    // the seat's position of 1-2 mm over the whole film.
    const Located loc = LocateQuadrant(gray, g, std::max(6.0, 1.5 * radius_px), look, radius_px, 0.5, 0.97,
                                       nullptr, true);
    cal.survey_found.push_back(loc.ok);
    cal.survey_px.push_back(loc.ok ? loc.px : g);
    cal.survey_radius_px.push_back(radius_px);
    cal.survey_look.push_back(look);
    cal.survey_template.push_back(MakeTemplate(look, TemplateHalf(look, radius_px)));
    if (loc.ok) {
      found_index.push_back(static_cast<int>(cal.survey_px.size()) - 1);
      world.emplace_back(static_cast<float>(s.x_m), static_cast<float>(s.z_m));
      px.emplace_back(static_cast<float>(loc.px.x()), static_cast<float>(loc.px.y()));
    } else {
      qa->notes.push_back(fmt::format("survey target {} not found: {}", s.name, loc.reason));
    }
  }
  qa->survey_found = static_cast<int>(world.size());
  if (world.size() < 4)
    throw InputError(where + ": survey", fmt::format("only {} survey targets found in the first frame", world.size()));

  const double cx0 = (gray.cols - 1) / 2.0, cy0 = (gray.rows - 1) / 2.0;
  if (c.camera) {
    cal.K = cv::Matx33d(c.camera->fx, 0, c.camera->cx, 0, c.camera->fy, c.camera->cy, 0, 0, 1);
    cal.dist = c.camera->dist;
  }
  std::vector<cv::Point2f> und = c.camera ? Undistort(cal, px) : px;
  cv::Mat H = cv::findHomography(world, und, 0);
  if (H.empty()) throw InputError(where + ": survey", "degenerate survey: no homography");
  if (!c.camera) {
    double f = 0;
    qa->focal_estimated = true;
    if (!FocalFromHomography(H, cx0, cy0, &f) || f < 0.2 * gray.cols || f > 50 * gray.cols) {
      f = 1.2 * std::max(gray.cols, gray.rows);
      qa->notes.push_back("focal length not determined by the survey (camera square to the plane?); assumed 1.2 x frame size");
    }
    cal.K = cv::Matx33d(f, 0, cx0, 0, f, cy0, 0, 0, 1);
  }
  qa->focal_px = cal.K(0, 0);
  // Camera pose: homography decomposition as the start, then solvePnP.
  std::vector<cv::Point3f> obj;
  for (const auto& w : world) obj.emplace_back(w.x, 0.f, w.y);
  cv::Mat rvec, tvec;
  {
    const cv::Mat M = cv::Mat(cal.K).inv() * H;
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
    cv::Rodrigues(R, rvec);
    tvec = t * lambda;
  }
  // The pose refined by solvePnP from the current rvec/tvec, into cal.cam.
  auto solve_pose = [&]() {
    cv::solvePnP(obj, px, cal.K, cal.dist, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) cal.cam.R_KW(i, j) = R.at<double>(i, j);
    const Eigen::Vector3d t_K(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
    cal.cam.p_WK = -cal.cam.R_KW.transpose() * t_K;
  };
  solve_pose();
  cal.cam.fx = cal.K(0, 0);
  cal.cam.fy = cal.K(1, 1);
  cal.cam.cx = cal.K(0, 2);
  cal.cam.cy = cal.K(1, 2);
  cal.cam.dist = cal.dist;

  // Second pass: each survey target's look (scale, shear, rotation) from the
  // calibrated camera rather than from the typed-in guesses, which are a few
  // px off; a template of the wrong shape leaves a bias of up to 0.09 px in
  // the centre, and the homography would carry it into the seat's position.
  {
    bool moved = false;
    for (size_t i = 0; i < found_index.size(); ++i) {
      const int k = found_index[i];
      const cases::SurveyTarget& s = c.survey[k];
      const Eigen::Vector2d p0 = cal.cam.Project({s.x_m, 0, s.z_m});
      QuadrantLook look;
      look.A.col(0) = cal.cam.Project({s.x_m + s.radius_m, 0, s.z_m}) - p0;
      look.A.col(1) = cal.cam.Project({s.x_m, 0, s.z_m + s.radius_m}) - p0;
      look.background = 128;
      {
        std::vector<cv::Point2f> img_pts, plane_pts;
        for (int q = 0; q < 8; ++q) {
          const double a = std::cos(q * kPi / 4), b = std::sin(q * kPi / 4);
          const Eigen::Vector2d o = cal.cam.Project({s.x_m + a * s.radius_m, 0, s.z_m + b * s.radius_m}) - p0;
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
      }
      const double radius_px = std::sqrt(std::abs(look.A.determinant()));
      const Located loc = LocateQuadrant(gray, cal.survey_px[k], 2, look, radius_px, 0.5, 0.97, nullptr, true);
      if (!loc.ok || !(radius_px > 1)) continue;
      cal.survey_px[k] = loc.px;
      cal.survey_radius_px[k] = radius_px;
      cal.survey_look[k] = look;
      cal.survey_template[k] = MakeTemplate(look, TemplateHalf(look, radius_px));
      px[i] = cv::Point2f(static_cast<float>(loc.px.x()), static_cast<float>(loc.px.y()));
      moved = true;
    }
    if (moved) {
      und = c.camera ? Undistort(cal, px) : px;
      const cv::Mat H2 = cv::findHomography(world, und, 0);
      if (!H2.empty()) H = H2;
      solve_pose();
    }
  }

  // Residuals: image (px) of the pose, and in the plane (mm) through H.
  const cv::Mat H_inv = H.inv();
  double ss_px = 0, ss_mm = 0;
  for (size_t i = 0; i < world.size(); ++i) {
    const Eigen::Vector2d proj = cal.cam.Project({world[i].x, 0, world[i].y});
    const double e_px = (proj - Eigen::Vector2d(px[i].x, px[i].y)).norm();
    const Eigen::Vector2d back = apply(H_inv, und[i].x, und[i].y);
    const double e_mm = 1000 * (back - Eigen::Vector2d(world[i].x, world[i].y)).norm();
    ss_px += e_px * e_px;
    ss_mm += e_mm * e_mm;
    qa->calib_max_px = std::max(qa->calib_max_px, e_px);
    qa->calib_max_mm = std::max(qa->calib_max_mm, e_mm);
  }
  qa->calib_rms_px = std::sqrt(ss_px / world.size());
  qa->calib_rms_mm = std::sqrt(ss_mm / world.size());
  return cal;
}

// Weighted rigid fit of the seat: (x, z, theta_deg) of C from the targets
// seen, by Gauss-Newton on their undistorted image positions.
struct RigidFit {
  Eigen::Vector3d state;
  Eigen::Matrix3d cov_unit;  // covariance for unit pixel noise
  double rss = 0;            // sum of squared residuals, px^2
  int dof = 0;
  std::vector<double> residual_px;
  bool ok = false;
};

RigidFit FitSeat(const Calibration& cal, const std::vector<cases::SeatTarget>& targets, const std::vector<int>& used,
                 const std::vector<Eigen::Vector2d>& ideal_px, const Eigen::Vector3d& start) {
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
      const Eigen::Vector2d p = cal.cam.ProjectIdeal(p_WC + R_WS * Eigen::Vector3d(t.x_es_m, t.y_es_m, t.z_es_m));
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
};
SpatialFit FitSeatInSpace(const Calibration& cal, const std::vector<cases::SeatTarget>& targets, const std::vector<int>& used,
                          const std::vector<Eigen::Vector2d>& ideal_px, const Eigen::Vector3d& planar,
                          double planar_rss) {
  const int n = static_cast<int>(used.size());
  if (n < 4) return {};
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
  const SpatialFit planar_level{planar_rss, 2 * n - 3};
  try {
    if (!cv::solvePnP(object, image, cal.K, cv::noArray(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) return planar_level;
    std::vector<cv::Point2d> back;
    cv::projectPoints(object, rvec, tvec, cal.K, cv::noArray(), back);
    double rss = 0;
    for (int k = 0; k < n; ++k) rss += std::pow(back[k].x - image[k].x, 2) + std::pow(back[k].y - image[k].y, 2);
    // The planar pose is one the spatial fit can take: more than its rss
    // is an iteration that went astray.
    if (!std::isfinite(rss) || rss > planar_rss) return planar_level;
    return {rss, 2 * n - 6};
  } catch (const cv::Exception&) {
    return planar_level;  // a degenerate target set
  }
}

// Local map of a seat target from its plane to the image, from a pose.
QuadrantLook SeatTargetLook(const Calibration& cal, const cases::SeatTarget& t, const Eigen::Vector3d& s,
                            const Eigen::Vector3d& velocity_per_frame, double shutter) {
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
  return look;
}

Eigen::Vector2d SeatTargetPx(const Calibration& cal, const cases::SeatTarget& t, const Eigen::Vector3d& s) {
  return cal.cam.Project(Eigen::Vector3d(s.x(), 0, s.y()) + SeatRotation(s.z()) * Eigen::Vector3d(t.x_es_m, t.y_es_m, t.z_es_m));
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct FitStats {
  double rss = 0;
  int dof = 0;
  SpatialFit spatial;  // the same targets fitted in space
  Eigen::Matrix3d cov_unit = Eigen::Matrix3d::Zero();
  double m_per_px = 0;  // image scale at C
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
  if (fr.duplicate) label += "  DUPLICATE";
  else if (!fr.measured) label += "  NOT MEASURED: " + fr.reason;
  else if (fr.suspect) label += "  suspect: " + fr.reason;
  cv::putText(canvas, label, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.6,
              fr.measured && !fr.suspect ? green : red, 2);
}

// A reason without its numbers, to count frames by kind.
std::string ReasonKind(const std::string& reason) {
  std::string out;
  for (char ch : reason) {
    if (std::isdigit(static_cast<unsigned char>(ch)) || ch == '(') break;
    out += ch;
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == '.' || out.back() == ',')) out.pop_back();
  return out;
}

// The pose of a measured frame refitted to the targets in `subset` alone,
// from the pixels the pass measured them at.
std::optional<Eigen::Vector3d> PoseOnTargets(const Calibration& cal, const cases::Case& c, const FrameResult& f,
                                             const std::vector<int>& subset) {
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

// After the pass: ignition, dropped frames, times, pooled noise, status,
// and the digitised record.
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

void Finish(const cases::Case& c, const Calibration& cal, const std::vector<cases::FrameTimestamp>& stamps,
            const std::vector<FitStats>& stats, DigitiseResult* result) {
  DigitiseQa& qa = result->qa;
  std::vector<FrameResult>& frames = result->frames;
  const int n = static_cast<int>(frames.size());
  // Flash: frame brightness against the film's start.
  std::vector<double> early;
  for (const FrameResult& f : frames)
    if (f.read && !f.duplicate && early.size() < 8) early.push_back(f.brightness);
  const double base = Median(early);
  std::vector<double> dev;
  for (double b : early) dev.push_back(std::abs(b - base));
  const double flash_threshold = std::max(4.0, 8 * 1.4826 * Median(dev));
  int first_lit = -1;
  for (const FrameResult& f : frames)
    if (f.read && !f.duplicate && f.brightness - base > flash_threshold) {
      first_lit = f.frame;
      break;
    }
  if (first_lit >= 0) qa.flash_ignition_frame = first_lit - 0.5;
  std::string flash_note;  // for the QA and the record's comments
  if (c.ignition_frame) {
    qa.ignition_frame = *c.ignition_frame;
    // A range's declared ignition against the film's own flash: more than a
    // frame apart (the flash fixes it to +-0.5), the time base is suspect.
    if (qa.flash_ignition_frame && std::abs(*c.ignition_frame - *qa.flash_ignition_frame) > 1.0) {
      flash_note = fmt::format(
          "case.yaml puts ignition at frame {:.2f}, but the charge's flash is first seen in frame "
          "{} (ignition between frames {} and {}): {:.1f} frames ({:.1f} ms) apart, so the "
          "declared time base is suspect",
          *c.ignition_frame, first_lit, first_lit - 1, first_lit,
          *c.ignition_frame - *qa.flash_ignition_frame,
          1e3 * (*c.ignition_frame - *qa.flash_ignition_frame) / c.fps);
      qa.notes.push_back(flash_note);
    }
  } else {
    if (first_lit < 0)
      throw InputError((c.dir / "case.yaml").string() + ": film.ignition_frame",
                       "omitted, and no flash of the charge was found in the film");
    // The flash starts within the interval before the first lit frame.
    qa.ignition_frame = first_lit - 0.5;
    qa.ignition_from_flash = true;
  }
  // Dropped frames: a step of the seat about twice its neighbours'.
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (frames[i].measured) idx.push_back(i);
  std::vector<int> extra(n, 0);
  // The noise of one step of C, from the film's second differences (robust:
  // a second difference carries sqrt(3) step noises; the seat's own
  // acceleration adds ~0.5 mm a frame squared on the rails). Below the
  // 8 mm steps where the ratio test alone is safe, a step must also stand
  // 5 of these above its neighbours' (a drop early on the rails, where the
  // seat moves 4-8 mm a frame, shifts every later time by a frame).
  double step_noise = 0;
  {
    std::vector<double> dd;
    for (size_t k = 0; k + 2 < idx.size(); ++k) {
      const FrameResult& a = frames[idx[k]];
      const FrameResult& b = frames[idx[k + 1]];
      const FrameResult& c2 = frames[idx[k + 2]];
      if (b.exposure - a.exposure != 1 || c2.exposure - b.exposure != 1) continue;
      dd.push_back((c2.x_z_theta.head<2>() - 2 * b.x_z_theta.head<2>() + a.x_z_theta.head<2>()).norm());
    }
    if (dd.size() >= 20) step_noise = Median(dd) / std::sqrt(3.0);
  }
  // The step of C between two frames, from poses fitted to the same
  // targets: on a seat rolled out of the plane, the rigid fits to different
  // subsets of its targets jump by centimetres, and read as drops they shift
  // every later time. Frames that saw different targets are both refitted
  // to those they share (at least two). Until 2026-12-18 such steps were
  // skipped, and a drop next to a frame with a target lost went unseen: on
  // the film suite's seed 201, 2 of the late parachutes' 3 drops, and one
  // of 3 on 4 other films of that seed, each putting every later time a
  // frame late.
  auto step_of = [&](const FrameResult& a, const FrameResult& b) -> std::optional<double> {
    std::vector<int> common;
    bool same = true;
    for (size_t j = 0; j < a.targets.size() && j < b.targets.size(); ++j) {
      same = same && a.targets[j].measured == b.targets[j].measured;
      if (a.targets[j].measured && b.targets[j].measured) common.push_back(static_cast<int>(j));
    }
    if (same) return (b.x_z_theta.head<2>() - a.x_z_theta.head<2>()).norm();
    if (common.size() < 2) return std::nullopt;
    const std::optional<Eigen::Vector3d> pa = PoseOnTargets(cal, c, a, common), pb = PoseOnTargets(cal, c, b, common);
    if (!pa || !pb) return std::nullopt;
    return (pb->head<2>() - pa->head<2>()).norm();
  };
  // Each step once (a step is its own test's and eight neighbours'): between
  // consecutive measured frames one exposure apart.
  std::vector<std::optional<double>> steps(idx.size() > 0 ? idx.size() - 1 : 0);
  for (size_t k = 0; k < steps.size(); ++k)
    if (frames[idx[k + 1]].exposure - frames[idx[k]].exposure == 1) steps[k] = step_of(frames[idx[k]], frames[idx[k + 1]]);
  for (size_t k = 0; k < steps.size(); ++k) {
    if (!steps[k]) continue;
    const double step = *steps[k];
    std::vector<double> around;
    for (size_t m = (k >= 4 ? k - 4 : 0); m < steps.size() && m <= k + 4; ++m)
      if (m != k && steps[m]) around.push_back(*steps[m]);
    if (around.size() < 4) continue;
    const FrameResult& a = frames[idx[k]];
    const double med = Median(around);
    const bool clear = med > 0.008 || (step_noise > 0 && med > 0.002 && step - med > 5 * step_noise);
    if (clear && step > 1.55 * med && step < 2.6 * med) {
      qa.dropped_after_frames.push_back(a.frame);
      for (int i = idx[k + 1]; i < n; ++i) extra[i] += 1;
    }
  }
  for (int i = 0; i < n; ++i) frames[i].exposure += extra[i];
  // Pooled target noise, locally: residuals of the rigid fits nearby.
  double rss_all = 0, dof_all = 0;
  for (int i = 0; i < n; ++i) {
    rss_all += stats[i].rss;
    dof_all += stats[i].dof;
  }
  qa.sigma_px = dof_all > 0 ? std::sqrt(rss_all / dof_all) : 0.15;
  std::map<int, double> stamp;
  for (const cases::FrameTimestamp& t : stamps) stamp[t.frame] = t.t_s;
  const double ign_exposure = qa.ignition_frame;  // no frame faults before ignition are assumed
  digitised::Record& rec = result->record;
  rec.case_id = c.id;
  rec.comments.push_back(fmt::format("digitised by ejectid from {}", c.film_file));
  if (!flash_note.empty()) rec.comments.push_back(digitised::kFlashDisagreesComment + flash_note);
  rec.pose = PoseSourceOf(c, cal);
  double last_t = -1e300;
  for (int i = 0; i < n; ++i) {
    FrameResult& f = frames[i];
    if (!f.read) {
      qa.missing["unreadable frame"]++;
      continue;
    }
    if (f.duplicate) {
      qa.missing["duplicate of the previous frame"]++;
      continue;
    }
    if (!stamps.empty()) {
      auto it = stamp.find(f.frame);
      if (it == stamp.end()) {
        f.measured = false;
        f.reason = "no time code";
        qa.missing["no time code"]++;
        continue;
      }
      f.t_s = it->second;
    } else {
      f.t_s = (f.exposure - ign_exposure) / c.fps;
    }
    if (!f.measured) {
      qa.missing[ReasonKind(f.reason)]++;
      continue;
    }
    // The level of the planar fits' residuals nearby flags a frame that fits
    // much worse than its neighbours. The pose's sigma takes the level of
    // the fits in space: on a seat rolled out of the plane the planar level
    // also holds the outline's misfit (up to 70x the targets' noise on the
    // concealed seat-roll film, docs/accuracy/diagnosis.md), which the
    // fitter's observation model predicts (identify/apparent_pose.h) and
    // must not count as noise a second time.
    double rss = 0, dof = 0, spatial_rss = 0, spatial_dof = 0;
    for (int k = std::max(0, i - 40); k < std::min(n, i + 41); ++k) {
      rss += stats[k].rss;
      dof += stats[k].dof;
      spatial_rss += stats[k].spatial.rss;
      spatial_dof += stats[k].spatial.dof;
    }
    const double sigma_px = dof >= 20 ? std::sqrt(rss / dof) : qa.sigma_px;
    const double noise_px = spatial_dof >= 20 ? std::sqrt(spatial_rss / spatial_dof) : sigma_px;
    const double chi2 = stats[i].dof > 0 ? stats[i].rss / (sigma_px * sigma_px) / stats[i].dof : 0;
    if (chi2 > 6 && !f.suspect) {
      f.suspect = true;
      f.reason = fmt::format("poor rigid fit (chi2/dof {:.1f})", chi2);
    }
    if (f.brightness - base > flash_threshold && !f.suspect) {
      f.suspect = true;
      f.reason = "flash";
    }
    Eigen::Vector3d sd = stats[i].cov_unit.diagonal().cwiseSqrt() * noise_px;
    // Errors common to all seat targets, which the rigid fit's residuals
    // cannot show: the survey's reference positions and each frame's shake
    // estimate (a median of the survey targets), both about calib_rms_px.
    const double common_px = 1.25 * qa.calib_rms_px * std::sqrt(2.0 / std::max(1, qa.survey_found));
    const double common_m = common_px * stats[i].m_per_px;
    sd.head<2>() = (sd.head<2>().array().square() + common_m * common_m).sqrt();
    f.sigma = sd;
    if (!(f.t_s > last_t)) continue;
    last_t = f.t_s;
    digitised::Sample s;
    s.t_s = f.t_s;
    s.x_m = f.x_z_theta.x();
    s.z_m = f.x_z_theta.y();
    s.theta_deg = f.x_z_theta.z();
    s.sigma_x_m = std::max(sd.x(), 1e-5);
    s.sigma_z_m = std::max(sd.y(), 1e-5);
    s.sigma_theta_deg = std::max(sd.z(), 1e-4);
    s.status = f.suspect ? digitised::SampleStatus::kSuspect : digitised::SampleStatus::kOk;
    int seen = 0;
    for (const TargetDetection& d : f.targets) seen += d.measured;
    s.extra["frame"] = std::to_string(f.frame);
    s.extra["n_targets"] = std::to_string(seen);
    if (rec.pose)
      for (size_t j = 0; j < f.targets.size(); ++j)
        if (f.targets[j].measured) s.pose_targets |= 1u << j;
    rec.samples.push_back(s);
    ++qa.measured;
    qa.suspect += f.suspect;
  }
}

}  // namespace

std::string DigitiseQa::Summary() const {
  std::ostringstream s;
  s << fmt::format("calibration: {} survey targets, residual RMS {:.3f} px (max {:.3f}), {:.1f} mm (max {:.1f})\n",
                   survey_found, calib_rms_px, calib_max_px, calib_rms_mm, calib_max_mm);
  s << fmt::format("focal length: {:.1f} px ({})\n", focal_px, focal_estimated ? "estimated from the survey" : "from case.yaml");
  s << fmt::format("ignition frame: {:.2f} ({})\n", ignition_frame, ignition_from_flash ? "found from the flash" : "from case.yaml");
  s << fmt::format("frames: {} read of {} announced, {} unreadable; {} measured, {} of them suspect\n", frames_read,
                   frames_expected, frames_unreadable, measured, suspect);
  s << fmt::format("target noise (pooled): {:.3f} px\n", sigma_px);
  s << "duplicate frames: " << duplicate_frames.size();
  for (int f : duplicate_frames) s << " " << f;
  s << "\ndropped frames after: " << dropped_after_frames.size();
  for (int f : dropped_after_frames) s << " " << f;
  s << "\nnot measured:\n";
  for (const auto& [why, n] : missing) s << fmt::format("  {}: {} frames\n", why, n);
  for (const std::string& n : notes) s << "note: " << n << "\n";
  return s.str();
}

DigitiseResult Digitise(const cases::Case& c, const DigitiseOptions& opt, const ProgressCallback& progress) {
  DigitiseResult result;
  DigitiseQa& qa = result.qa;
  const std::string where = (c.dir / "case.yaml").string();
  if (c.targets.empty()) throw InputError(where + ": targets", "no seat targets");
  if (!(c.fps > 0)) throw InputError(where + ": film.fps", "must be > 0");
  FilmReader film(c.dir / c.film_file);
  qa.frames_expected = film.AnnouncedFrames();
  std::vector<cases::FrameTimestamp> stamps;
  if (std::filesystem::exists(c.dir / "timestamps.csv")) stamps = cases::ReadTimestamps(c.dir / "timestamps.csv");

  cv::Mat gray, prev_gray;
  int failures = 0;
  bool have_first = false;
  while (!have_first) {
    if (film.Next(&gray)) {
      have_first = true;
    } else if (film.AtEnd() || ++failures > opt.max_consecutive_read_failures) {
      throw InputError(film.path().string(), "no frame of the film can be read");
    }
  }
  const Calibration cal = Calibrate(c, gray, &qa);
  const int n_targets = static_cast<int>(c.targets.size());

  // The seat at rest at C0: find its pitch by scoring the targets' looks.
  Eigen::Vector3d state(0, 0, 0);
  {
    double best = -1e9;
    for (double th = -180; th < 180; th += 2) {
      const Eigen::Vector3d s(0, 0, th);
      double sum = 0;
      for (const cases::SeatTarget& t : c.targets) {
        const QuadrantLook look = SeatTargetLook(cal, t, s, Eigen::Vector3d::Zero(), 0);
        const Located l = LocateQuadrant(gray, SeatTargetPx(cal, t, s), 3, look,
                                         std::sqrt(std::abs(look.A.determinant())), -1, 2);
        sum += l.score;
      }
      if (sum > best) {
        best = sum;
        state.z() = th;
      }
    }
    if (best / n_targets < opt.min_score)
      throw InputError(film.path().string(), "the seat's targets were not found at C0 in the first frame");
  }

  cv::VideoWriter overlay;
  std::filesystem::path overlay_tmp = opt.overlay_file;
  overlay_tmp.replace_filename("tmp-" + opt.overlay_file.filename().string());
  const int snapshot_every = qa.frames_expected > 0 ? std::max(1, qa.frames_expected / opt.n_snapshots) : 100;
  if (!opt.frames_dir.empty()) std::filesystem::create_directories(opt.frames_dir);

  std::vector<double> amplitude_ref(n_targets, 0);
  std::vector<std::vector<double>> amplitude_rest(n_targets);
  std::vector<std::pair<int, Eigen::Vector3d>> history;  // (exposure-ish index, state)
  double sigma_px_run = 0.15;
  std::vector<FitStats> stats;  // per frame, parallel to result.frames
  int index = 0, dup_count = 0;
  bool first = true;
  failures = 0;
  while (true) {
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
          qa.notes.push_back(fmt::format("film unreadable from frame {} on: taken as its end", fr.frame - failures + 1));
          break;
        }
        continue;
      }
      failures = 0;
      prev_gray = gray;
      gray = next;
    }
    first = false;
    FrameResult fr;
    fr.frame = index++;
    fr.read = true;
    fr.targets.resize(n_targets);
    ++qa.frames_read;
    fr.brightness = cv::mean(gray(cv::Rect(0, 0, gray.cols, gray.rows / 2 * 2)))[0];
    if (!prev_gray.empty() && prev_gray.size() == gray.size() &&
        cv::norm(gray, prev_gray, cv::NORM_INF) == 0) {  // a repeat, byte for byte: a real sensor never gives this
      fr.duplicate = true;
      fr.reason = "duplicate of the previous frame";
      ++dup_count;
      qa.duplicate_frames.push_back(fr.frame);
      result.frames.push_back(fr);
      stats.resize(result.frames.size());
      if (progress) progress(index, qa.frames_expected);
      continue;
    }
    fr.exposure = fr.frame - dup_count;
    // Shake: the survey targets' common shift from their reference.
    {
      std::vector<double> du, dv;
      for (size_t k = 0; k < c.survey.size(); ++k) {
        if (!cal.survey_found[k]) continue;
        const Located l = LocateQuadrant(gray, cal.survey_px[k], 3, cal.survey_look[k], cal.survey_radius_px[k],
                                         opt.min_score, opt.max_ambiguity, &cal.survey_template[k], true);
        if (!l.ok) continue;
        du.push_back(l.px.x() - cal.survey_px[k].x());
        dv.push_back(l.px.y() - cal.survey_px[k].y());
      }
      if (du.size() >= 2) fr.shake_px = {Median(du), Median(dv)};
    }
    // Prediction: a quadratic through the recent fits.
    Eigen::Vector3d predicted = state, velocity = Eigen::Vector3d::Zero();
    double pred_err_px = 0.5;
    {
      std::vector<std::pair<int, Eigen::Vector3d>> recent;
      for (auto it = history.rbegin(); it != history.rend() && recent.size() < 8; ++it)
        if (fr.exposure - it->first <= 20) recent.push_back(*it);
      if (!recent.empty()) {
        const int m = static_cast<int>(recent.size());
        const int order = m >= 5 ? 2 : (m >= 2 ? 1 : 0);
        Eigen::MatrixXd A(m, order + 1);
        Eigen::MatrixXd Y(m, 3);
        for (int i = 0; i < m; ++i) {
          const double dt = recent[i].first - fr.exposure;
          for (int o = 0; o <= order; ++o) A(i, o) = std::pow(dt, o);
          Y.row(i) = recent[i].second.transpose();
        }
        const Eigen::MatrixXd coef = A.colPivHouseholderQr().solve(Y);
        predicted = coef.row(0).transpose();
        if (order >= 1) velocity = coef.row(1).transpose();
        const int gap = fr.exposure - recent.front().first;
        pred_err_px = 0.5 + 0.5 * gap;
      }
      state = predicted;
    }
    // Per-target detection.
    std::vector<int> used;
    std::vector<cv::Point2f> seen;
    std::vector<bool> low_contrast(n_targets, false);
    const double speed_px = (SeatTargetPx(cal, c.targets[0], predicted + velocity) - SeatTargetPx(cal, c.targets[0], predicted)).norm();
    const double search = std::clamp(opt.min_search_px + 3 * pred_err_px + speed_px, opt.min_search_px, opt.max_search_px);
    for (int j = 0; j < n_targets; ++j) fr.targets[j].predicted_px = SeatTargetPx(cal, c.targets[j], predicted) + fr.shake_px;
    for (int j = 0; j < n_targets; ++j) {
      TargetDetection& d = fr.targets[j];
      const QuadrantLook look = SeatTargetLook(cal, c.targets[j], predicted, velocity, opt.shutter);
      const double radius_px = std::sqrt(std::abs(look.A.determinant()));
      d.search_px = search;
      std::vector<Eigen::Vector2d> others;
      for (int k = 0; k < n_targets; ++k)
        if (k != j && (fr.targets[k].predicted_px - d.predicted_px).norm() < 2 * (search + radius_px) + 2)
          others.push_back(fr.targets[k].predicted_px);
      const Located l = LocateQuadrant(gray, d.predicted_px, search, look, radius_px, opt.min_score,
                                       opt.max_ambiguity, nullptr, true, others);
      d.score = l.score;
      if (!l.ok) {
        d.reason = l.reason;
        continue;
      }
      d.px = l.px;
      if (amplitude_ref[j] > 0) {
        d.contrast = l.amplitude / amplitude_ref[j];
        if (d.contrast < opt.reject_contrast) {
          d.reason = fmt::format("contrast {:.2f} of the target's own (smoke or flame)", d.contrast);
          continue;
        }
        low_contrast[j] = d.contrast < opt.suspect_contrast || d.contrast > 1.6;
        if (low_contrast[j]) d.reason = fmt::format("contrast {:.2f}", d.contrast);
      } else {
        d.contrast = 1;
        amplitude_rest[j].push_back(l.amplitude);
      }
      d.measured = true;
      used.push_back(j);
      seen.emplace_back(static_cast<float>(l.px.x() - fr.shake_px.x()), static_cast<float>(l.px.y() - fr.shake_px.y()));
    }
    // Rigid fit, dropping a target that does not fit the rigid seat.
    RigidFit fit;
    std::vector<Eigen::Vector2d> ideal;  // of the targets used
    while (true) {
      const std::vector<cv::Point2f> und = Undistort(cal, seen);
      ideal.clear();
      for (const auto& p : und) ideal.emplace_back(p.x, p.y);
      fit = FitSeat(cal, c.targets, used, ideal, predicted);
      if (!fit.ok || used.size() < 3) break;
      const auto worst = std::max_element(fit.residual_px.begin(), fit.residual_px.end());
      if (*worst < opt.outlier_sigma * sigma_px_run) break;
      const size_t k = static_cast<size_t>(worst - fit.residual_px.begin());
      TargetDetection& d = fr.targets[used[k]];
      d.measured = false;
      d.reason = fmt::format("{:.2f} px off the rigid seat (distance between targets)", *worst);
      used.erase(used.begin() + static_cast<long>(k));
      seen.erase(seen.begin() + static_cast<long>(k));
    }
    FitStats st;
    if (!fit.ok) {
      fr.reason = used.empty() ? "no target measured" : "fewer than 2 targets measured";
      for (const auto& d : fr.targets)
        if (!d.measured && !d.reason.empty()) {
          fr.reason += ": " + d.reason;
          break;
        }
    } else {
      fr.measured = true;
      fr.x_z_theta = fit.state;
      state = fit.state;
      history.emplace_back(fr.exposure, fit.state);
      if (fit.dof > 0) sigma_px_run = 0.95 * sigma_px_run + 0.05 * std::sqrt(fit.rss / fit.dof);
      for (int j = 0; j < n_targets; ++j) {
        if (!fr.targets[j].measured || low_contrast[j]) {
          fr.suspect = true;
          if (fr.reason.empty())
            fr.reason = c.targets[j].name + ": " + (fr.targets[j].reason.empty() ? "not measured" : fr.targets[j].reason);
        }
      }
      if (used.size() < 3) fr.suspect = true;
      st.rss = fit.rss;
      st.dof = fit.dof;
      st.cov_unit = fit.cov_unit;
      st.spatial = FitSeatInSpace(cal, c.targets, used, ideal, fit.state, fit.rss);
      st.m_per_px = cal.cam.ToCamera(Eigen::Vector3d(fit.state.x(), 0, fit.state.y())).z() / cal.cam.fx;
      for (int j = 0; j < n_targets; ++j)
        if (amplitude_ref[j] == 0 && amplitude_rest[j].size() >= 5) amplitude_ref[j] = Median(amplitude_rest[j]);
    }
    if (!opt.overlay_file.empty() || !opt.frames_dir.empty()) {
      cv::Mat canvas;
      cv::cvtColor(gray, canvas, cv::COLOR_GRAY2BGR);
      DrawOverlay(canvas, fr, cal, c);
      if (!opt.overlay_file.empty()) {
        if (!overlay.isOpened()) {
          overlay.open(overlay_tmp.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                       std::min(c.fps, 60.0), canvas.size(), true);
          if (!overlay.isOpened()) throw std::runtime_error("cannot write " + opt.overlay_file.string());
        }
        overlay.write(canvas);
      }
      if (!opt.frames_dir.empty() && fr.frame % snapshot_every == snapshot_every / 2)
        cv::imwrite((opt.frames_dir / fmt::format("frame_{:04d}.png", fr.frame)).string(), canvas);
    }
    result.frames.push_back(fr);
    stats.resize(result.frames.size());
    stats.back() = st;
    if (progress) progress(index, qa.frames_expected);
  }
  overlay.release();
  if (!opt.overlay_file.empty() && std::filesystem::exists(overlay_tmp))
    std::filesystem::rename(overlay_tmp, opt.overlay_file);  // whole, or not there
  stats.resize(result.frames.size());
  Finish(c, cal, stamps, stats, &result);
  return result;
}

}  // namespace ejectid::footage
