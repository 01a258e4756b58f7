#include "footage/render.h"

#include <fmt/format.h>
#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "common/atomic_write.h"
#include "common/input_error.h"
#include "common/units.h"
#include "footage/camera_model.h"
#include "footage/film_writer.h"
#include "footage/frame_writer_thread.h"
#include "footage/seat_drawing.h"

namespace ejectid::footage {
namespace {

// Taps (for cv::sepFilter2D) that move an image by `shift` px along one
// axis: Lanczos-4 interpolation, exact for content the lens has blurred.
// Camera shake moves the optical image before the sensor samples it; a
// bilinear warp of the sampled frame instead blurs it by an amount that
// depends on the sub-pixel phase and biases small targets by up to 0.05 px
// in the direction of the shake (OpenCV's warps also round the shift to
// 1/32 px).
cv::Mat1f ShiftKernel(double shift) {
  const int reach = 4 + static_cast<int>(std::ceil(std::abs(shift)));
  cv::Mat1f k(2 * reach + 1, 1);
  double sum = 0;
  for (int i = 0; i < k.rows; ++i) {
    const double x = reach - i - shift;  // content moves by +shift
    double w = 1;
    if (std::abs(x) >= 4) {
      w = 0;
    } else if (std::abs(x) > 1e-12) {
      const double px = kPi * x;
      w = 4 * std::sin(px) * std::sin(px / 4) / (px * px);
    }
    k(i) = static_cast<float>(w);
    sum += w;
  }
  return k / sum;
}

// Smooth value noise in [-1, 1] from a periodic random lattice.
class ValueNoise {
 public:
  explicit ValueNoise(unsigned seed) : lattice_(kSize * kSize) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (float& v : lattice_) v = u(rng);
  }
  float operator()(double x, double y) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const int ix = static_cast<int>(fx) & (kSize - 1), iy = static_cast<int>(fy) & (kSize - 1);
    const int jx = (ix + 1) & (kSize - 1), jy = (iy + 1) & (kSize - 1);
    double sx = x - fx, sy = y - fy;
    sx = sx * sx * (3 - 2 * sx);
    sy = sy * sy * (3 - 2 * sy);
    const double a = At(ix, iy) + sx * (At(jx, iy) - At(ix, iy));
    const double b = At(ix, jy) + sx * (At(jx, jy) - At(ix, jy));
    return static_cast<float>(a + sy * (b - a));
  }
  float Fractal(double x, double y, int octaves) const {
    float sum = 0, amp = 0.5f;
    for (int o = 0; o < octaves; ++o) {
      sum += amp * (*this)(x, y);
      x = 2.03 * x + 17.1;
      y = 2.03 * y + 5.3;
      amp *= 0.5f;
    }
    return sum;
  }

 private:
  static constexpr int kSize = 256;
  float At(int x, int y) const { return lattice_[y * kSize + x]; }
  std::vector<float> lattice_;
};

// Ideal normalised coordinates of every distorted pixel centre.
struct UndistortMap {
  cv::Mat1f nx, ny;
  void Build(const PinholeCamera& cam, int w, int h) {
    nx.create(h, w);
    ny.create(h, w);
    if (cam.dist.empty()) {
      for (int v = 0; v < h; ++v)
        for (int u = 0; u < w; ++u) {
          nx(v, u) = static_cast<float>((u - cam.cx) / cam.fx);
          ny(v, u) = static_cast<float>((v - cam.cy) / cam.fy);
        }
      return;
    }
    std::vector<cv::Point2f> pts;
    pts.reserve(static_cast<size_t>(w) * h);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) pts.emplace_back(static_cast<float>(u), static_cast<float>(v));
    const cv::Matx33d K(cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
    std::vector<double> dist = cam.dist;  // OpenCV takes 4 or 5: k1 (k2) alone mean p1 = p2 = 0
    if (dist.size() < 4) dist.resize(4, 0.0);
    std::vector<cv::Point2f> und;
    cv::undistortPoints(pts, und, K, dist, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-9));
    for (int v = 0, i = 0; v < h; ++v)
      for (int u = 0; u < w; ++u, ++i) {
        nx(v, u) = und[i].x;
        ny(v, u) = und[i].y;
      }
  }
  // Normalised coordinates at a sub-pixel offset (du, dv in [-0.5, 0.5]).
  Eigen::Vector2d At(int u, int v, double du, double dv) const {
    const int u1 = std::min(u + 1, nx.cols - 1), u0 = std::max(u - 1, 0);
    const int v1 = std::min(v + 1, nx.rows - 1), v0 = std::max(v - 1, 0);
    const double dxu = (nx(v, u1) - nx(v, u0)) / std::max(1, u1 - u0);
    const double dyu = (ny(v, u1) - ny(v, u0)) / std::max(1, u1 - u0);
    const double dxv = (nx(v1, u) - nx(v0, u)) / std::max(1, v1 - v0);
    const double dyv = (ny(v1, u) - ny(v0, u)) / std::max(1, v1 - v0);
    return {nx(v, u) + du * dxu + dv * dxv, ny(v, u) + du * dyu + dv * dyv};
  }
};

// A colour, BGR in DN; a grey style's are alike in all three.
using Colour = Eigen::Array3d;
Colour Grey(double v) { return Colour::Constant(v); }
Colour Bgr(double b, double g, double r) { return {b, g, r}; }

// What a style draws (RenderOptions::style): the frame's channels, the
// seat's side plane and shades, the survey's boards and posts, and each
// quadrant target's phase.
struct StyleLook {
  FilmStyle style = FilmStyle::kDefault;
  int channels = 1;  // 1 grey, 3 BGR
  double side_y = kSideY;
  Colour seat = Grey(kSeatShade), board = Grey(128), post = Grey(58);
  double board_half = 1.3;  // board half-side, target radii
  double fine_half = 1.4;   // half-side sampled finely in the background, target radii
  double post_half_m = 0.06;
  std::vector<bool> survey_inverted, seat_inverted;  // per case target: the other quadrant phase
};

// The range style's look: every second target of the case (by its order)
// in the other quadrant phase.
StyleLook LookOf(const RenderOptions& opt, const cases::Case& c) {
  StyleLook look;
  look.style = opt.style;
  look.survey_inverted.assign(c.survey.size(), false);
  look.seat_inverted.assign(c.targets.size(), false);
  if (opt.style == FilmStyle::kDefault) return look;
  look.channels = 3;
  look.side_y = kRangeSideY;
  look.seat = Bgr(170, 174, 177);
  look.board = Bgr(192, 226, 238);  // cream
  look.post = Bgr(66, 74, 84);
  look.board_half = 1.5;  // 1.05 m square for a 0.35 m target
  look.fine_half = 1.6;
  look.post_half_m = 0.05;
  for (size_t i = 1; i < c.survey.size(); i += 2) look.survey_inverted[i] = true;
  for (size_t i = 1; i < c.targets.size(); i += 2) look.seat_inverted[i] = true;
  return look;
}

struct SmokePuff {
  double t_born;
  Eigen::Vector3d p_W0, v_W0;
  double radius0, density;
  double noise_offset;
};

struct Renderer {
  const cases::Case& c;
  const RenderOptions& opt;
  StyleLook look;
  PinholeCamera cam;
  UndistortMap map;
  ValueNoise noise;
  cv::Mat background;  // CV_32F, look.channels
  std::vector<SmokePuff> puffs;
  std::vector<FilmEvent> events;

  Renderer(const cases::Case& c_in, const RenderOptions& o, unsigned seed)
      : c(c_in), opt(o), look(LookOf(o, c_in)), noise(seed * 7919u + 13u) {}

  Eigen::Vector3d RayW(const Eigen::Vector2d& n) const {
    return cam.R_KW.transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0);
  }

  Colour SkyOrGround(const Eigen::Vector3d& d_W) const {
    if (look.style == FilmStyle::kRange) return RangeSkyOrGround(d_W);
    const double ground_z = -c.flight.altitude_m;
    const Eigen::Vector3d d = d_W.normalized();
    if (d.z() < 0 && cam.p_WK.z() > ground_z) {
      const double s = (ground_z - cam.p_WK.z()) / d.z();
      const Eigen::Vector3d g = cam.p_WK + s * d;
      const double tex = 18 * noise.Fractal(g.x() * 0.35, g.y() * 0.35, 4) +
                         8 * noise.Fractal(g.x() * 3.1 + 40, g.y() * 3.1, 2);
      const double haze = std::min(1.0, s / 400.0);
      return Grey((1 - haze) * (92 + tex) + haze * 175);
    }
    const double elev = std::asin(std::clamp(d.z(), -1.0, 1.0));
    const double az = std::atan2(d.x(), -d.y());
    const double cloud = noise.Fractal(az * 6 + 100, elev * 9, 5);
    return Grey(188 - 40 * elev + 22 * std::max(0.0, cloud));
  }

  // The range style's: a concrete runway (slab joints every 7.5 m, a
  // dashed centre line) in grass, a tree line on the horizon, a blue sky
  // with white clouds.
  Colour RangeSkyOrGround(const Eigen::Vector3d& d_W) const {
    const double ground_z = -c.flight.altitude_m;
    const Eigen::Vector3d d = d_W.normalized();
    const double elev = std::asin(std::clamp(d.z(), -1.0, 1.0));
    const double az = std::atan2(d.x(), -d.y());
    if (d.z() < 0 && cam.p_WK.z() > ground_z) {
      const double s = (ground_z - cam.p_WK.z()) / d.z();
      const Eigen::Vector3d g = cam.p_WK + s * d;
      const double tex = noise.Fractal(g.x() * 0.5 + 300, g.y() * 0.5, 4) +
                         0.5 * noise.Fractal(g.x() * 4.3 + 90, g.y() * 4.3, 2);
      Colour ground;
      if (std::abs(g.y()) < 22) {
        ground = Bgr(136, 139, 141) + 16 * tex;
        const double jx = std::fmod(std::abs(g.x()), 7.5), jy = std::fmod(std::abs(g.y() + 3.75), 7.5);
        if (jx < 0.08 || jy < 0.08) ground *= 0.78;
        if (std::abs(g.y() + 7.5) < 0.3 && std::fmod(g.x() + 600, 12.0) < 7) ground = Bgr(214, 220, 224);
      } else {
        ground = Bgr(58, 112, 98) + Bgr(14, 30, 26) * tex;
      }
      const double haze = std::min(1.0, s / 900.0);
      return (1 - haze) * ground + haze * Bgr(206, 196, 184);
    }
    if (elev < 0.006 + 0.004 * noise(az * 300 + 20, 3.5)) return Bgr(46, 78, 62);  // trees
    const Colour sky = Bgr(226 - 70 * elev, 184 - 50 * elev, 142 - 45 * elev);
    const double cloud = std::clamp(3 * (noise.Fractal(az * 5 + 250, elev * 8 + 30, 5) - 0.05), 0.0, 1.0);
    return (1 - cloud) * sky + cloud * Bgr(238, 240, 242);
  }

  // Survey boards, poles and quadrant discs in the plane y = 0; false: none.
  bool SurveyPlane(const Eigen::Vector3d& d_W, Colour* out) const {
    if (std::abs(d_W.y()) < 1e-12) return false;
    const double s = -cam.p_WK.y() / d_W.y();
    if (s <= 0) return false;
    const double x = cam.p_WK.x() + s * d_W.x(), z = cam.p_WK.z() + s * d_W.z();
    const double ground_z = -c.flight.altitude_m;
    for (size_t i = 0; i < c.survey.size(); ++i) {
      const cases::SurveyTarget& t = c.survey[i];
      const double dx = x - t.x_m, dz = z - t.z_m;
      const double r = t.radius_m;
      if (dx * dx + dz * dz < r * r) {
        *out = Grey(QuadrantShade(dx, dz, look.survey_inverted[i]));
        return true;
      }
      if (std::abs(dx) < look.board_half * r && std::abs(dz) < look.board_half * r) {
        *out = look.board;
        return true;
      }
      if (std::abs(dx) < look.post_half_m && z < t.z_m && z > ground_z) {
        *out = look.post;
        return true;
      }
    }
    return false;
  }

  void BuildBackground() {
    const int w = opt.width_px, h = opt.height_px, nc = look.channels;
    background.create(h, w, CV_32FC(nc));
    // Survey boards in the image, where the plane needs fine sampling.
    std::vector<cv::Rect> boards;
    for (const cases::SurveyTarget& t : c.survey) {
      const Eigen::Vector2d p = cam.Project({t.x_m, 0, t.z_m});
      const Eigen::Vector2d q = cam.Project({t.x_m + look.fine_half * t.radius_m, 0, t.z_m});
      const int r = static_cast<int>((q - p).norm() * 1.5) + 4;
      boards.emplace_back(static_cast<int>(p.x()) - r, static_cast<int>(p.y()) - r, 2 * r, 2 * r);
      const Eigen::Vector2d g = cam.Project({t.x_m, 0, -c.flight.altitude_m});
      boards.emplace_back(static_cast<int>(g.x()) - 4, static_cast<int>(std::min(p.y(), g.y())), 8,
                          static_cast<int>(std::abs(g.y() - p.y())) + 2);
    }
    for (int v = 0; v < h; ++v) {
      float* row = background.ptr<float>(v);
      for (int u = 0; u < w; ++u) {
        bool fine = false;
        for (const cv::Rect& b : boards) fine = fine || b.contains({u, v});
        const int n = fine ? 6 : 2;
        Colour sum = Colour::Zero();
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            const Eigen::Vector3d d = RayW(map.At(u, v, (i + 0.5) / n - 0.5, (j + 0.5) / n - 0.5));
            Colour s;
            sum += SurveyPlane(d, &s) ? s : SkyOrGround(d);
          }
        for (int k = 0; k < nc; ++k) row[u * nc + k] = static_cast<float>(sum(k) / (n * n));
      }
    }
  }

  // White where a * b > 0 (the other phase: where a * b < 0).
  static double QuadrantShade(double a, double b, bool inverted) {
    return (a * b > 0) != inverted ? 236.0 : 22.0;
  }

  // Flame of a burning charge in the seat's mid plane (seat axes a = x_es,
  // b = z_es); brightness or NaN.
  double FlameBrightness(double t_s, double a, double b) const {
    for (const FilmEvent& e : events) {
      if (e.flame_length_m <= 0 || t_s < e.t_s || t_s > e.t_s + e.burn_s) continue;
      const Eigen::Vector2d dir(e.flame_dir_S.x(), e.flame_dir_S.z());
      const Eigen::Vector2d rel(a - e.p_S_source.x(), b - e.p_S_source.z());
      const double along = rel.dot(dir.normalized());
      const double across = std::abs(rel.x() * dir.normalized().y() - rel.y() * dir.normalized().x());
      if (along < 0 || along > e.flame_length_m) continue;
      const double half_width = 0.09 * (1 - along / e.flame_length_m) + 0.02;
      if (across < half_width) return 255 + 200 * (1 - along / e.flame_length_m);
    }
    return NAN;
  }

  // The pilot in the seat's mid plane; false: none there.
  bool Pilot(double a, double b, Colour* out) const {
    if (look.style == FilmStyle::kDefault) {
      const double pilot = PilotShade(a, b);
      if (std::isnan(pilot)) return false;
      *out = Grey(pilot);
      return true;
    }
    static const Colour kParts[] = {Bgr(222, 226, 228), Bgr(62, 104, 98), Bgr(34, 36, 40)};
    const int part = RangePilotPart(a, b);
    if (part < 0) return false;
    *out = kParts[part];
    return true;
  }

  // One sample of the seat (side plate, targets, pilot, flame); false: the
  // ray misses the seat.
  bool SeatSample(const Eigen::Matrix3d& G_side_inv, const Eigen::Matrix3d& G_mid_inv,
                  const Eigen::Vector2d& n, double t_s, Colour* out) const {
    const Eigen::Vector3d h(n.x(), n.y(), 1.0);
    Eigen::Vector3d ab = G_side_inv * h;
    if (ab.z() > 0) {
      const double a = ab.x() / ab.z(), b = ab.y() / ab.z();
      if (look.style == FilmStyle::kDefault ? InSeatSide(a, b) : InRangeSeatSide(a, b)) {
        for (size_t j = 0; j < c.targets.size(); ++j) {
          const cases::SeatTarget& t = c.targets[j];
          const double da = a - t.x_es_m, db = b - t.z_es_m;
          if (da * da + db * db < t.radius_m * t.radius_m) {
            *out = Grey(QuadrantShade(da, db, look.seat_inverted[j]));
            return true;
          }
        }
        *out = look.seat;
        return true;
      }
    }
    ab = G_mid_inv * h;
    if (ab.z() > 0) {
      const double a = ab.x() / ab.z(), b = ab.y() / ab.z();
      if (Pilot(a, b, out)) return true;
      const double flame = FlameBrightness(t_s, a, b);
      if (!std::isnan(flame)) {
        // The range's flame is orange-yellow; the grey style's white.
        *out = look.style == FilmStyle::kDefault ? Grey(flame) : Colour(flame * Bgr(0.55, 0.85, 1.0));
        return true;
      }
    }
    return false;
  }

  // Homography of a seat plane y_es = y (coordinates x_es, z_es) into
  // normalised camera coordinates, and its inverse.
  Eigen::Matrix3d SeatPlaneInv(const SeatPose& pose, double y_es) const {
    const Eigen::Matrix3d R_KS = cam.R_KW * pose.R_WS;
    Eigen::Matrix3d G;
    G.col(0) = R_KS.col(0);
    G.col(1) = R_KS.col(2);
    G.col(2) = cam.R_KW * (pose.p_WC - cam.p_WK) + y_es * R_KS.col(1);
    return G.inverse();
  }

  // Renders the seat over `img` for one exposure.
  // Returns the region drawn (empty if none).
  cv::Rect DrawSeat(cv::Mat& img, const std::vector<SeatPose>& poses) const {
    double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
    for (const SeatPose& p : poses) {
      for (double a : {-0.7, 1.1})
        for (double b : {-1.0, 1.4}) {
          const Eigen::Vector3d q = p.p_WC + p.R_WS * Eigen::Vector3d(a, look.side_y, b);
          if (cam.ToCamera(q).z() <= 0.1) return {};
          const Eigen::Vector2d px = cam.Project(q);
          u0 = std::min(u0, px.x());
          v0 = std::min(v0, px.y());
          u1 = std::max(u1, px.x());
          v1 = std::max(v1, px.y());
        }
    }
    const cv::Rect roi = cv::Rect(static_cast<int>(std::floor(u0)) - 2, static_cast<int>(std::floor(v0)) - 2,
                                  static_cast<int>(u1 - u0) + 5, static_cast<int>(v1 - v0) + 5) &
                         cv::Rect(0, 0, img.cols, img.rows);
    if (roi.area() <= 0) return {};
    std::vector<Eigen::Matrix3d> side, mid;
    for (const SeatPose& p : poses) {
      side.push_back(SeatPlaneInv(p, look.side_y));
      mid.push_back(SeatPlaneInv(p, 0.0));
    }
    constexpr int kSub = 4;
    const int n_samples = kSub * kSub * static_cast<int>(poses.size()), nc = look.channels;
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
      float* row = img.ptr<float>(v);
      for (int u = roi.x; u < roi.x + roi.width; ++u) {
        Colour sum = Colour::Zero();
        int hits = 0;
        for (int i = 0; i < kSub; ++i)
          for (int j = 0; j < kSub; ++j) {
            const Eigen::Vector2d n = map.At(u, v, (i + 0.5) / kSub - 0.5, (j + 0.5) / kSub - 0.5);
            for (size_t k = 0; k < poses.size(); ++k) {
              Colour s;
              if (SeatSample(side[k], mid[k], n, poses[k].t_s, &s)) {
                sum += s;
                ++hits;
              }
            }
          }
        if (hits == 0) continue;
        for (int ch = 0; ch < nc; ++ch) {
          float& px = row[u * nc + ch];
          px = static_cast<float>((sum(ch) + (n_samples - hits) * px) / n_samples);
        }
      }
    }
    return roi;
  }

  struct SmokeView {
    std::vector<std::pair<Eigen::Vector2d, double>> disc;  // centre px, radius px
    std::vector<double> dens, offs;
  };

  // Optical depth of puff i of `view` at (du, dv) px from its centre at
  // time t_s; 0 outside it.
  double PuffDepth(const SmokeView& view, size_t i, double du, double dv, double t_s) const {
    const double r = view.disc[i].second;
    const double q = (du * du + dv * dv) / (r * r);
    if (q >= 1) return 0;
    const double tex = 0.6 + 0.8 * noise.Fractal(du / r * 2.2 + view.offs[i], dv / r * 2.2 + t_s * 3, 3);
    return view.dens[i] * (1 - q) * (1 - q) * std::max(0.0, tex);
  }

  // Smoke optical depth at a pixel, at time t_s.
  double SmokeDepth(double u, double v, double t_s, const SmokeView& view) const {
    double tau = 0;
    for (size_t i = 0; i < view.disc.size(); ++i)
      tau += PuffDepth(view, i, u - view.disc[i].first.x(), v - view.disc[i].first.y(), t_s);
    return tau;
  }

  SmokeView SmokeAt(double t_s) const {
    SmokeView view;
    for (const SmokePuff& p : puffs) {
      const double age = t_s - p.t_born;
      if (age <= 0) continue;
      const double decay = std::exp(-age / 0.12);  // the puff slows in the air
      const Eigen::Vector3d p_W = p.p_W0 + p.v_W0 * 0.12 * (1 - decay) + Eigen::Vector3d(0.6, 0, 0.8) * age;
      const double radius = p.radius0 + 2.2 * std::sqrt(age);
      const double density = p.density * std::pow(p.radius0 / radius, 2.0) * std::exp(-age / 1.5);
      if (density < 0.02) continue;
      const Eigen::Vector3d p_K = cam.ToCamera(p_W);
      if (p_K.z() < 1) continue;
      const Eigen::Vector2d centre = cam.Project(p_W);
      const double r_px = radius * cam.fx / p_K.z();
      view.disc.emplace_back(centre, r_px);
      view.dens.push_back(density);
      view.offs.push_back(p.noise_offset);
    }
    return view;
  }

  void DrawSmoke(cv::Mat& img, double t_s, double flash) const {
    const SmokeView view = SmokeAt(t_s);
    if (view.disc.empty()) return;
    cv::Rect2d box;
    for (size_t i = 0; i < view.disc.size(); ++i) {
      const auto& [cen, r] = view.disc[i];
      const cv::Rect2d one(cen.x() - r, cen.y() - r, 2 * r, 2 * r);
      box = i == 0 ? one : (box | one);
    }
    const cv::Rect roi = cv::Rect(static_cast<int>(box.x), static_cast<int>(box.y),
                                  static_cast<int>(box.width) + 2, static_cast<int>(box.height) + 2) &
                         cv::Rect(0, 0, img.cols, img.rows);
    // The range's smoke is a little warmer than white.
    const Colour shade = look.style == FilmStyle::kDefault
                             ? Grey(std::min(255.0, 168 + 120 * flash))
                             : Colour(std::min(255.0, 176 + 120 * flash) * Bgr(0.95, 0.98, 1));
    const int nc = look.channels;
    struct Span {
      size_t puff;
      int u0, u1;  // a pixel span of the row holding all the puff covers, and a pixel more
    };
    std::vector<Span> row_puffs;
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
      // Only the puffs this row crosses add to its pixels' depth.
      row_puffs.clear();
      for (size_t i = 0; i < view.disc.size(); ++i) {
        const double dv = v - view.disc[i].first.y(), r = view.disc[i].second;
        if (dv * dv < r * r)
          row_puffs.push_back({i, static_cast<int>(std::floor(view.disc[i].first.x() - r)) - 1,
                               static_cast<int>(std::ceil(view.disc[i].first.x() + r)) + 1});
      }
      if (row_puffs.empty()) continue;
      float* row = img.ptr<float>(v);
      for (int u = roi.x; u < roi.x + roi.width; ++u) {
        double tau = 0;
        for (const Span& p : row_puffs)
          if (u >= p.u0 && u <= p.u1)
            tau += PuffDepth(view, p.puff, u - view.disc[p.puff].first.x(), v - view.disc[p.puff].first.y(),
                             t_s);
        if (tau <= 0) continue;
        const double alpha = 1 - std::exp(-tau);
        for (int ch = 0; ch < nc; ++ch) {
          float& px = row[u * nc + ch];
          px = static_cast<float>((1 - alpha) * px + alpha * shade(ch));
        }
      }
    }
  }

  // Transmission of smoke averaged over a target disc of radius r_px.
  double Transmission(const Eigen::Vector2d& centre, double r_px, double t_s) const {
    const SmokeView view = SmokeAt(t_s);
    if (view.disc.empty()) return 1;
    double sum = 0;
    int n = 0;
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j) {
        if (i * i + j * j > 5) continue;
        sum += std::exp(-SmokeDepth(centre.x() + 0.45 * i * r_px, centre.y() + 0.45 * j * r_px, t_s, view));
        ++n;
      }
    return sum / n;
  }

  // Flash brightness (fraction of white) averaged over [t0, t1]: each
  // charge lights the scene with an exponential decay.
  double FlashOver(double t0, double t1) const {
    constexpr double kTau = 0.004;
    double sum = 0;
    for (const FilmEvent& e : events) {
      const double a = std::max(t0, e.t_s), b = t1;
      if (b <= a) continue;
      sum += e.flash * kTau * (std::exp(-(a - e.t_s) / kTau) - std::exp(-(b - e.t_s) / kTau));
    }
    return sum / (t1 - t0);
  }

  void EmitSmoke(const std::function<SeatPose(double)>& pose_at, std::mt19937& rng) {
    std::normal_distribution<double> g(0, 1);
    for (const FilmEvent& e : events) {
      if (e.smoke <= 0) continue;
      const int n = std::max(1, static_cast<int>(e.burn_s / 0.006));
      for (int i = 0; i < n; ++i) {
        const double t = e.t_s + e.burn_s * i / n;
        const SeatPose p = pose_at(t), q = pose_at(t + 1e-3);
        const Eigen::Vector3d v_seat = (q.p_WC - p.p_WC) / 1e-3;
        SmokePuff puff;
        puff.t_born = t;
        puff.p_W0 =
            p.p_WC + p.R_WS * e.p_S_source + Eigen::Vector3d(0.15 * g(rng), 0.15 * g(rng), 0.15 * g(rng));
        const Eigen::Vector3d exhaust = p.R_WS * e.flame_dir_S * (e.flame_length_m > 0 ? 25.0 : 6.0);
        puff.v_W0 = 0.5 * v_seat + exhaust + Eigen::Vector3d(3 * g(rng), 0.5 * g(rng), 3 * g(rng));
        puff.radius0 = e.smoke_radius_m * (0.7 + 0.3 * std::abs(g(rng)));
        puff.density = e.smoke * (2.0 + 0.8 * g(rng)) / std::sqrt(n / 8.0 + 1);
        puff.noise_offset = 50 * std::abs(g(rng));
        puffs.push_back(puff);
      }
    }
  }
};

// Shot and read noise: sigma^2 = read^2 + gain * signal. Unit normal
// deviates are drawn once into a pool larger than the frame; each frame
// reads it at a random offset, so that neighbouring frames' noise is
// independent without drawing 1.3 M deviates per frame.
class SensorNoise {
 public:
  SensorNoise(const RenderOptions& o, unsigned seed) : pool_(o.height_px + kMargin, o.width_px + kMargin) {
    cv::RNG cvrng(seed * 1000003ull + 7);
    cvrng.fill(pool_, cv::RNG::NORMAL, 0.0, 1.0);
    for (int i = 0; i < 1024; ++i) {
      const double signal = i * 0.5;
      sigma_[i] =
          static_cast<float>(std::sqrt(o.read_noise_dn * o.read_noise_dn + o.shot_noise_gain * signal));
    }
  }
  void AddTo(const cv::Mat1f& img, cv::Mat1b& out, std::mt19937& rng) const {
    std::uniform_int_distribution<int> off(0, kMargin - 1);
    const int dx = off(rng), dy = off(rng);
    const bool flip = off(rng) % 2 == 1;  // the sign too, so offsets repeat rarely
    out.create(img.size());
    for (int v = 0; v < img.rows; ++v) {
      const float* in = img.ptr<float>(v);
      const float* n = pool_.ptr<float>(v + dy) + dx;
      uchar* o = out.ptr<uchar>(v);
      for (int u = 0; u < img.cols; ++u) {
        const float s = in[u];
        const int i = std::clamp(static_cast<int>(s * 2), 0, 1023);
        o[u] = cv::saturate_cast<uchar>(s + (flip ? -n[u] : n[u]) * sigma_[i]);
      }
    }
  }

 private:
  static constexpr int kMargin = 96;
  cv::Mat1f pool_;
  float sigma_[1024];
};

double Wrap180(double a) {
  a = std::fmod(a + 180.0, 360.0);
  if (a <= 0) a += 360.0;
  return a - 180.0;
}

void CheckOptions(const RenderOptions& o) {
  auto bad = [](const char* field, const std::string& why) {
    throw InputError(std::string("render options: ") + field, why);
  };
  if (o.width_px < 64 || o.height_px < 64 || o.width_px > 8192 || o.height_px > 8192)
    bad("frame size", "out of 64..8192 px");
  if (!(o.fps > 0 && o.fps <= 1e5)) bad("fps", "must be in (0, 1e5]");
  if (!(o.duration_s > 0 && o.duration_s <= 60)) bad("duration_s", "must be in (0, 60]");
  if (!(o.pre_roll_s >= 0)) bad("pre_roll_s", "must be >= 0");
  if (!(o.shutter > 0 && o.shutter <= 1)) bad("shutter", "must be in (0, 1]");
  if (o.jpeg_quality < 0 || o.jpeg_quality > 100) bad("jpeg_quality", "must be 0..100");
  if (o.camera.dist.size() > 5) bad("camera.dist", "must be at most k1 k2 p1 p2 k3: 5 values");
  if (!(o.duplicate_rate >= 0 && o.duplicate_rate < 0.2) || !(o.drop_rate >= 0 && o.drop_rate < 0.2))
    bad("duplicate_rate/drop_rate", "must be in [0, 0.2)");
}

}  // namespace

double PitchDeg(const Eigen::Matrix3d& R_WS) {
  const Eigen::Vector3d x_es = R_WS.col(0);
  return std::atan2(x_es.z(), x_es.x()) * 180.0 / kPi;
}

RenderOptions CleanRenderOptions(RenderOptions o) {
  o.motion_blur = false;
  o.read_noise_dn = 0;
  o.shot_noise_gain = 0;
  o.jpeg_quality = 0;
  o.shake_px = 0;
  o.duplicate_rate = 0;
  o.drop_rate = 0;
  return o;
}

RenderOptions RangeRenderOptions() {
  RenderOptions o;
  o.style = FilmStyle::kRange;
  o.camera.p_WK = {3.0, 62.0, -0.8};  // 1.8 m above the runway
  o.camera.p_W_look = {0.5, 0.0, 15.0};
  o.camera.focal_px = 2000;
  o.camera.principal_offset_px = {-5.0, 4.0};
  o.camera.dist = {-0.04, 0.016, 0, 0};  // k1, k2 (case.yaml takes at least 4)
  o.jpeg_quality = 85;
  o.optics_blur_px = 0.55;
  return o;
}

cases::Case DefaultCase(const cases::FlightCondition& flight, const RenderOptions& opt) {
  cases::Case c;
  c.fps = opt.fps;
  c.flight = flight;
  if (opt.style == FilmStyle::kRange) {
    c.id = fmt::format("synthetic-range-seed{}", opt.seed);
    c.film_file = "film.avi";
    // Plates on posts and masts on both sides of the run, none in line, at
    // heights from the ground to the top of the climb; none where the seat
    // flies (x from -5.5 to 1.6 m).
    auto mm = [](double v) { return std::round(v * 1000) / 1000; };
    const double g = -flight.altitude_m;
    const double place[6][2] = {{-8.3, mm(g + 1.7)}, {-6.9, 12.4}, {-10.2, 23.6},
                                {4.6, mm(g + 4.7)},  {9.8, 9.1},   {6.2, 27.8}};
    for (int k = 0; k < 6; ++k)
      c.survey.push_back(
          {fmt::format("P{}", k + 1), place[k][0], place[k][1], 0.35, std::nullopt, std::nullopt});
    c.targets = SeatTargetsRange();
    return c;
  }
  c.id = fmt::format("synthetic-seed{}", opt.seed);
  c.film_file = "film.mkv";
  // Poles on both sides of the run, targets from near the ground up to the
  // top of the climb, all in the plane y = 0.
  const double ground_z = -flight.altitude_m;
  int k = 1;
  for (double x : {-9.0, 9.5}) {
    for (double z : {ground_z + 2.0, 9.0, 19.0, 29.0}) {
      c.survey.push_back({fmt::format("P{}", k++), x, z, 0.35, std::nullopt, std::nullopt});
    }
  }
  c.targets = SeatTargetsK36();
  return c;
}

std::vector<FilmEvent> DefaultEvents() {
  std::vector<FilmEvent> events;
  FilmEvent catapult;
  catapult.name = "catapult";
  catapult.t_s = 0;
  catapult.burn_s = 0.15;
  catapult.flash = 0.5;
  catapult.p_S_source = {-0.05, 0.0, -0.3};
  catapult.smoke = 1.2;
  catapult.smoke_radius_m = 0.6;
  events.push_back(catapult);
  FilmEvent rocket;
  rocket.name = "rocket";
  rocket.t_s = 0.2;
  rocket.burn_s = 0.25;
  rocket.flash = 0.35;
  rocket.p_S_source = {0.15, 0.0, -0.12};
  rocket.smoke = 0.8;
  rocket.smoke_radius_m = 0.35;
  rocket.flame_length_m = 0.9;
  rocket.flame_dir_S = Eigen::Vector3d(0.2, 0, -1).normalized();
  events.push_back(rocket);
  FilmEvent headrest;
  headrest.name = "headrest";
  headrest.t_s = 1.0;
  headrest.burn_s = 0.02;
  headrest.flash = 0.15;
  headrest.p_S_source = {0.05, 0.15, 1.25};
  headrest.smoke = 1.5;
  headrest.smoke_radius_m = 0.25;
  headrest.flame_dir_S = Eigen::Vector3d(0, 0, 1);
  events.push_back(headrest);
  return events;
}

SeatPose AnalyticZeroZeroPose(double t_s) {
  SeatPose p;
  p.t_s = t_s;
  const double t = std::max(0.0, t_s);
  // Up the rails and the rocket's push, then a ballistic arc: z(t) rises
  // to ~31 m at 1.5 s; x drifts aft; pitch falls at ~150 deg/s once free.
  const double z = 24.0 * t * t / (1 + 2.2 * t) + 18.0 * t * (1 - std::exp(-t / 0.25)) - 2.2 * t * t;
  const double x = -1.6 * t * t - 0.25 * t;
  const double theta_deg = 16.0 - 150.0 * (t - 0.15 * (1 - std::exp(-t / 0.15)));
  p.p_WC = {x, 0.0, z};
  const double th = theta_deg * kPi / 180.0;
  // x_es = (cos, 0, sin), y_es = +y, z_es = x_es x y_es... right-handed.
  p.R_WS << std::cos(th), 0, -std::sin(th), 0, 1, 0, std::sin(th), 0, std::cos(th);
  return p;
}

namespace {

// The film's random draws (shake, frame faults, survey guesses, noise
// offsets) from one generator, in the one order that makes a seed's film.
struct FilmRandom {
  explicit FilmRandom(unsigned seed) : rng(seed) {}
  std::mt19937 rng;
  std::normal_distribution<double> gauss{0, 1};
  std::uniform_real_distribution<double> unif{0, 1};
};

// The camera of `opt` in `r`, its pixel map and the static background
// (sky, ground, survey) with the lens's blur.
void SetUpCamera(const RenderOptions& opt, Renderer* r) {
  r->cam.fx = r->cam.fy = opt.camera.focal_px;
  r->cam.cx = (opt.width_px - 1) / 2.0 + opt.camera.principal_offset_px.x();
  r->cam.cy = (opt.height_px - 1) / 2.0 + opt.camera.principal_offset_px.y();
  r->cam.dist = opt.camera.dist;
  r->cam.p_WK = opt.camera.p_WK;
  r->cam.R_KW = LookAt(opt.camera.p_WK, opt.camera.p_W_look);
  r->map.Build(r->cam, opt.width_px, opt.height_px);
  r->BuildBackground();
  if (opt.optics_blur_px > 0)
    cv::GaussianBlur(r->background, r->background, cv::Size(0, 0), opt.optics_blur_px);
}

// What the range writes in case.yaml: survey image guesses a few px off,
// the ignition frame and the intrinsics, where `opt` asks for them.
void DeclareCase(const RenderOptions& opt, const PinholeCamera& cam, FilmRandom& rnd, cases::Case* c) {
  for (cases::SurveyTarget& s : c->survey) {
    const Eigen::Vector2d px = cam.Project({s.x_m, 0, s.z_m});
    s.u_px = std::round((px.x() + opt.survey_guess_px * rnd.gauss(rnd.rng)) * 10) / 10;
    s.v_px = std::round((px.y() + opt.survey_guess_px * rnd.gauss(rnd.rng)) * 10) / 10;
  }
  if (opt.write_ignition_frame)
    c->ignition_frame = opt.pre_roll_s * opt.fps;
  else
    c->ignition_frame.reset();
  if (opt.write_intrinsics) {
    c->camera = cases::CameraIntrinsics{cam.fx, cam.fy, cam.cx, cam.cy, cam.dist};
  } else {
    c->camera.reset();
  }
}

// The seat's poses over one exposure: enough sub-exposure samples that
// blur steps stay below ~0.3 px.
std::vector<SeatPose> ExposurePoses(const std::function<SeatPose(double t_s)>& pose_at, const cases::Case& c,
                                    const PinholeCamera& cam, double t_mid, double half) {
  int n_t = 1;
  if (half > 0) {
    const SeatPose a = pose_at(t_mid - half), b = pose_at(t_mid + half);
    double motion = 0;
    for (const cases::SeatTarget& t : c.targets) {
      const Eigen::Vector3d p_S(t.x_es_m, t.y_es_m, t.z_es_m);
      motion =
          std::max(motion, (cam.Project(a.p_WC + a.R_WS * p_S) - cam.Project(b.p_WC + b.R_WS * p_S)).norm());
    }
    n_t = std::clamp(static_cast<int>(std::ceil(motion / 0.25)), 1, 16);
  }
  std::vector<SeatPose> poses;
  for (int k = 0; k < n_t; ++k) {
    const double t = n_t == 1 ? t_mid : t_mid - half + 2 * half * (k + 0.5) / n_t;
    SeatPose p = pose_at(t);
    p.t_s = t;
    poses.push_back(p);
  }
  return poses;
}

// The frame buffers an exposure is drawn in, kept from one exposure to the
// next: a full frame allocated afresh each time costs more in page faults
// than the drawing into it.
struct FrameBuffers {
  cv::Mat img, shaken;  // CV_32F, the style's channels
  cv::Mat1f mosaic;     // kRange: the sensor's Bayer samples
  cv::Mat1b raw;
  cv::Mat out;  // 8-bit, grey or BGR
  std::vector<uchar> jpeg;
};

// A colour sensor's samples: an RGGB Bayer mosaic of the BGR image.
void BayerMosaic(const cv::Mat& bgr, cv::Mat1f* mosaic) {
  mosaic->create(bgr.rows, bgr.cols);
  for (int v = 0; v < bgr.rows; ++v) {
    const float* in = bgr.ptr<float>(v);
    float* o = mosaic->ptr<float>(v);
    for (int u = 0; u < bgr.cols; ++u) {
      const int ch = v % 2 == 0 ? (u % 2 == 0 ? 2 : 1) : (u % 2 == 0 ? 1 : 0);  // R G / G B
      o[u] = in[3 * u + ch];
    }
  }
}

// One exposure as the sensor records it: seat (with the lens's blur),
// smoke, flash, shake, noise (kRange: on a Bayer mosaic, then demosaiced)
// and compression (kRange: MJPG's, in the recorder), into buf->out. *flash:
// the flash over it.
const cv::Mat& ExposeFrame(const RenderOptions& opt, Renderer& r, const std::vector<SeatPose>& poses,
                           double t_mid, const Eigen::Vector2d& shake, SensorNoise& noise, std::mt19937& rng,
                           double* flash, FrameBuffers* buf) {
  const double dt = 1.0 / opt.fps;
  cv::Mat& img = buf->img;
  r.background.copyTo(img);
  // Only the seat's region changes; the background already has the PSF.
  const cv::Rect drawn = r.DrawSeat(img, poses);
  if (drawn.area() > 0 && opt.optics_blur_px > 0) {
    const int m = static_cast<int>(std::ceil(3 * opt.optics_blur_px)) + 1;
    const cv::Rect roi = cv::Rect(drawn.x - m, drawn.y - m, drawn.width + 2 * m, drawn.height + 2 * m) &
                         cv::Rect(0, 0, img.cols, img.rows);
    cv::Mat diff = img(roi) - r.background(roi);
    cv::GaussianBlur(diff, diff, cv::Size(0, 0), opt.optics_blur_px);
    cv::add(r.background(roi), diff, img(roi));
  }
  const double exp_half = 0.5 * opt.shutter * dt;
  *flash = r.FlashOver(t_mid - exp_half, t_mid + exp_half);
  r.DrawSmoke(img, t_mid, *flash);
  if (*flash > 1e-4) img.convertTo(img, -1, 1 + 0.6 * *flash, 255.0 * *flash);
  const cv::Mat* sensed = &img;
  if (opt.shake_px > 0) {
    cv::sepFilter2D(img, buf->shaken, CV_32F, ShiftKernel(shake.x()), ShiftKernel(shake.y()),
                    cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    sensed = &buf->shaken;
  }
  if (r.look.channels == 3) {
    BayerMosaic(*sensed, &buf->mosaic);
    if (opt.read_noise_dn > 0 || opt.shot_noise_gain > 0)
      noise.AddTo(buf->mosaic, buf->raw, rng);
    else
      buf->mosaic.convertTo(buf->raw, CV_8U);
    cv::cvtColor(buf->raw, buf->out, cv::COLOR_BayerBG2BGR);  // OpenCV's name for RGGB
    return buf->out;
  }
  if (opt.read_noise_dn > 0 || opt.shot_noise_gain > 0) {
    noise.AddTo(*sensed, buf->raw, rng);
  } else {
    sensed->convertTo(buf->raw, CV_8U);
  }
  buf->out = buf->raw;
  if (opt.jpeg_quality > 0) {  // the grey style's film is lossless: the compression is done here
    cv::imencode(".jpg", buf->out, buf->jpeg, {cv::IMWRITE_JPEG_QUALITY, opt.jpeg_quality});
    cv::imdecode(buf->jpeg, cv::IMREAD_GRAYSCALE, &buf->out);
  }
  return buf->out;
}

// targets.csv's rows of one frame (after its frame number): each target's
// true pixel (with the frame's shake) and how much of it is in view.
std::vector<std::string> TargetTruthRows(const RenderOptions& opt, const Renderer& r, const cases::Case& c,
                                         const SeatPose& p, double t_mid, const Eigen::Vector2d& offset,
                                         double flash) {
  std::vector<std::string> rows;
  for (const cases::SeatTarget& t : c.targets) {
    const Eigen::Vector3d p_W = p.p_WC + p.R_WS * Eigen::Vector3d(t.x_es_m, t.y_es_m, t.z_es_m);
    const Eigen::Vector3d p_K = r.cam.ToCamera(p_W);
    const Eigen::Vector2d px = r.cam.Project(p_W) + offset;
    const double r_px = t.radius_m * r.cam.fx / p_K.z();
    double vis = r.Transmission(px, r_px, t_mid);
    if (px.x() < r_px || px.y() < r_px || px.x() > opt.width_px - 1 - r_px ||
        px.y() > opt.height_px - 1 - r_px)
      vis = 0;
    // The flash's glare hides a target as smoke does.
    vis *= std::max(0.0, 1 - 2.5 * flash);
    rows.push_back(fmt::format(",{},{:.4f},{:.4f},{:.3f}\n", t.name, px.x(), px.y(), vis));
  }
  for (const cases::SurveyTarget& s : c.survey) {
    const Eigen::Vector2d px = r.cam.Project({s.x_m, 0, s.z_m}) + offset;
    const double vis =
        r.Transmission(px, s.radius_m * r.cam.fx / r.cam.ToCamera({s.x_m, 0, s.z_m}).z(), t_mid) *
        std::max(0.0, 1 - 2.5 * flash);
    rows.push_back(fmt::format(",{},{:.4f},{:.4f},{:.3f}\n", s.name, px.x(), px.y(), vis));
  }
  return rows;
}

// film.json: what the renderer did (options, frame faults, events, camera).
nlohmann::json FilmJson(const RenderOptions& opt, const std::vector<FilmEvent>& events,
                        const PinholeCamera& cam, int frames, int n_exposures,
                        const nlohmann::json& duplicated, const nlohmann::json& dropped) {
  nlohmann::json film;
  if (opt.style == FilmStyle::kRange) film["style"] = "range";  // absent: the default style
  film["seed"] = opt.seed;
  film["fps"] = opt.fps;
  film["frames"] = frames;
  film["exposures"] = n_exposures;
  film["width_px"] = opt.width_px;
  film["height_px"] = opt.height_px;
  film["ignition_frame"] = opt.pre_roll_s * opt.fps;
  film["duplicated_frames"] = duplicated;
  film["dropped_exposures"] = dropped;
  film["shutter"] = opt.shutter;
  film["motion_blur"] = opt.motion_blur;
  film["optics_blur_px"] = opt.optics_blur_px;
  film["read_noise_dn"] = opt.read_noise_dn;
  film["shot_noise_gain"] = opt.shot_noise_gain;
  film["jpeg_quality"] = opt.jpeg_quality;
  film["shake_px"] = opt.shake_px;
  nlohmann::json smoke = nlohmann::json::array();
  for (const FilmEvent& e : events)
    smoke.push_back({{"name", e.name},
                     {"t_s", e.t_s},
                     {"burn_s", e.burn_s},
                     {"flash", e.flash},
                     {"smoke", e.smoke},
                     {"flame_length_m", e.flame_length_m}});
  film["events"] = smoke;
  nlohmann::json camera;
  camera["fx"] = cam.fx;
  camera["fy"] = cam.fy;
  camera["cx"] = cam.cx;
  camera["cy"] = cam.cy;
  camera["dist"] = cam.dist;
  camera["p_WK"] = {cam.p_WK.x(), cam.p_WK.y(), cam.p_WK.z()};
  std::vector<double> R(cam.R_KW.data(), cam.R_KW.data() + 9);
  camera["R_KW_colmajor"] = R;
  film["camera"] = camera;
  return film;
}

// The film's encoding: grey FFVHUFF through the lossless writer
// (kDefault), or colour through OpenCV's writer: MJPG at the JPEG quality
// (kRange), FFV1 when the style is rendered without compression.
struct FilmCodec {
  bool colour = false;
  int api = cv::CAP_FFMPEG;
  int fourcc = cv::VideoWriter::fourcc('F', 'F', 'V', '1');
  int quality = 0;  // MJPG's; 0: none set
};
FilmCodec CodecOf(const RenderOptions& opt) {
  FilmCodec codec;
  if (opt.style == FilmStyle::kDefault) return codec;
  codec.colour = true;
  if (opt.jpeg_quality > 0) {
    codec.api = cv::CAP_OPENCV_MJPEG;
    codec.fourcc = cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
    codec.quality = opt.jpeg_quality;
  }
  return codec;
}

// The recorder: frames go to the encoder on a thread of its own in the
// order written; the film takes its name only once complete.
class FilmRecorder {
 public:
  FilmRecorder(const std::filesystem::path& path, const RenderOptions& opt, const FilmCodec& codec)
      : path_(path), tmp_(path.parent_path() / ("tmp-" + path.filename().string())) {
    const cv::Size size(opt.width_px, opt.height_px);
    if (codec.colour) {
      colour_writer_.open(tmp_.string(), codec.api, codec.fourcc, opt.fps, size, true);
      if (!colour_writer_.isOpened()) throw std::runtime_error("cannot write film " + tmp_.string());
      if (codec.quality > 0) colour_writer_.set(cv::VIDEOWRITER_PROP_QUALITY, codec.quality);
      encoder_.emplace([this](const cv::Mat& frame) { colour_writer_.write(frame); }, 8);
    } else {
      grey_writer_.emplace(tmp_, opt.fps, size);
      encoder_.emplace([this](const cv::Mat& frame) { grey_writer_->Write(frame); }, 8);
    }
  }
  void Write(const cv::Mat& frame) { encoder_->Write(frame); }
  void Finish() {
    encoder_->Finish();
    if (grey_writer_)
      grey_writer_->Close();
    else
      colour_writer_.release();
    std::filesystem::rename(tmp_, path_);
  }

 private:
  std::filesystem::path path_, tmp_;
  std::optional<LosslessFilmWriter> grey_writer_;  // the grey style's; else colour_writer_
  cv::VideoWriter colour_writer_;
  std::optional<FrameWriterThread> encoder_;  // after the writers: stops before they close
};

// What each frame of the film truly shows, in the order the recorder
// writes the frames: a duplicated frame repeats the previous frame's rows.
class FrameTruth {
 public:
  FrameTruth() {
    traj_ << "frame,t_s,x_m,z_m,theta_deg\n";
    targets_ << "frame,target,u_px,v_px,visible_fraction\n";
    stamps_ << "frame,t_s\n";
  }
  int frames() const { return frame_; }
  const nlohmann::json& duplicated() const { return duplicated_; }
  const nlohmann::json& dropped() const { return dropped_; }
  std::string stamps() const { return stamps_.str(); }

  void Dropped(int exposure, double t_mid) {
    dropped_.push_back({{"exposure", exposure}, {"t_s", t_mid}, {"after_frame", frame_ - 1}});
  }
  void Duplicated() {
    duplicated_.push_back(frame_);
    traj_ << frame_ << last_traj_row_;
    for (const std::string& row : last_target_rows_) targets_ << frame_ << row;
    ++frame_;
  }
  // The seat at mid-exposure `p`, its pitch unwrapped over the film.
  void Exposed(double t_mid, const SeatPose& p, std::vector<std::string> target_rows) {
    double theta = PitchDeg(p.R_WS);
    if (!std::isnan(theta_prev_)) theta = theta_prev_ + Wrap180(theta - theta_prev_);
    theta_prev_ = theta;
    last_traj_row_ = fmt::format(",{:.7f},{:.6f},{:.6f},{:.5f}\n", t_mid, p.p_WC.x(), p.p_WC.z(), theta);
    traj_ << frame_ << last_traj_row_;
    last_target_rows_ = std::move(target_rows);
    for (const std::string& row : last_target_rows_) targets_ << frame_ << row;
    stamps_ << fmt::format("{},{:.7f}\n", frame_, t_mid);
    ++frame_;
  }
  void Write(const std::filesystem::path& truth_dir) const {
    WriteFileAtomically(truth_dir / "trajectory.csv", traj_.str());
    WriteFileAtomically(truth_dir / "targets.csv", targets_.str());
  }

 private:
  std::ostringstream traj_, targets_, stamps_;
  nlohmann::json duplicated_ = nlohmann::json::array(), dropped_ = nlohmann::json::array();
  int frame_ = 0;
  std::string last_traj_row_;
  std::vector<std::string> last_target_rows_;
  double theta_prev_ = NAN;
};

// Camera shake: per image axis an AR(1) process of RMS shake_px (over both
// axes) and correlation time shake_corr_frames.
class CameraShake {
 public:
  explicit CameraShake(const RenderOptions& opt)
      : rho_(opt.shake_corr_frames > 0 ? std::exp(-1.0 / opt.shake_corr_frames) : 0),
        shake_px_(opt.shake_px) {}
  const Eigen::Vector2d& Next(FilmRandom& rnd) {
    offset_ = rho_ * offset_ + std::sqrt(1 - rho_ * rho_) * shake_px_ / std::sqrt(2.0) *
                                   Eigen::Vector2d(rnd.gauss(rnd.rng), rnd.gauss(rnd.rng));
    return offset_;
  }

 private:
  double rho_, shake_px_;
  Eigen::Vector2d offset_ = Eigen::Vector2d::Zero();
};

enum class FrameFault { kNone, kDrop, kDuplicate };

// The recorder's faults: an exposure dropped, or the last frame written
// once more before it; only once the run is under way, never two in a row.
class FrameFaults {
 public:
  explicit FrameFaults(const RenderOptions& opt)
      : drop_rate_(opt.drop_rate), duplicate_rate_(opt.duplicate_rate) {}
  FrameFault Next(double draw, double t_mid, int frames_written) {
    FrameFault fault = FrameFault::kNone;
    if (t_mid > 0.02 && !last_fault_ && frames_written > 0) {
      if (draw < drop_rate_)
        fault = FrameFault::kDrop;
      else if (draw < drop_rate_ + duplicate_rate_)
        fault = FrameFault::kDuplicate;
    }
    last_fault_ = fault != FrameFault::kNone;
    return fault;
  }

 private:
  double drop_rate_, duplicate_rate_;
  bool last_fault_ = true;
};

int NumExposures(const RenderOptions& opt) {
  return static_cast<int>(std::ceil((opt.pre_roll_s + opt.duration_s) * opt.fps));
}

// Films every exposure: the camera's shake, the recorder's faults, the
// exposure itself and what it truly shows.
void FilmExposures(const RenderOptions& opt, Renderer& r, const cases::Case& c,
                   const std::function<SeatPose(double t_s)>& pose_at, FilmRandom& rnd, FilmRecorder* film,
                   FrameTruth* truth) {
  const double dt = 1.0 / opt.fps, ignition_exposure = opt.pre_roll_s * opt.fps;
  const double half = opt.motion_blur ? 0.5 * opt.shutter * dt : 0.0;
  CameraShake shake(opt);
  FrameFaults faults(opt);
  SensorNoise noise(opt, opt.seed);
  FrameBuffers buf;  // buf.out: the last frame written
  for (int e = 0; e < NumExposures(opt); ++e) {
    const double t_mid = (e - ignition_exposure) * dt;
    const Eigen::Vector2d offset = shake.Next(rnd);
    const FrameFault fault = faults.Next(rnd.unif(rnd.rng), t_mid, truth->frames());
    if (fault == FrameFault::kDrop) {
      truth->Dropped(e, t_mid);
      continue;
    }
    if (fault == FrameFault::kDuplicate) {
      film->Write(buf.out);
      truth->Duplicated();
    }
    double flash = 0;
    film->Write(ExposeFrame(opt, r, ExposurePoses(pose_at, c, r.cam, t_mid, half), t_mid, offset, noise,
                            rnd.rng, &flash, &buf));
    const SeatPose p = pose_at(t_mid);
    truth->Exposed(
        t_mid, p,
        TargetTruthRows(opt, r, c, p, t_mid, opt.shake_px > 0 ? offset : Eigen::Vector2d::Zero(), flash));
  }
}

}  // namespace

void RenderFilm(const cases::Case& c_in, const std::function<SeatPose(double t_s)>& pose_at,
                const std::vector<FilmEvent>& events, const RenderOptions& opt,
                const std::filesystem::path& case_dir, const std::filesystem::path& truth_dir) {
  CheckOptions(opt);
  if (c_in.survey.size() < 4) throw InputError("render: case", "fewer than 4 survey targets");
  if (c_in.targets.empty()) throw InputError("render: case", "no seat targets");
  std::filesystem::create_directories(case_dir);
  std::filesystem::create_directories(truth_dir);
  cases::Case c = c_in;
  c.fps = opt.fps;
  if (c.film_file.empty()) c.film_file = opt.style == FilmStyle::kDefault ? "film.mkv" : "film.avi";

  Renderer r(c, opt, opt.seed);
  r.events = events;
  SetUpCamera(opt, &r);
  FilmRandom rnd(opt.seed);
  r.EmitSmoke(pose_at, rnd.rng);
  DeclareCase(opt, r.cam, rnd, &c);

  FilmRecorder film(case_dir / c.film_file, opt, CodecOf(opt));
  FrameTruth truth;
  FilmExposures(opt, r, c, pose_at, rnd, &film, &truth);
  film.Finish();

  if (opt.write_timestamps) WriteFileAtomically(case_dir / "timestamps.csv", truth.stamps());
  cases::WriteCase(c, case_dir);
  truth.Write(truth_dir);
  WriteFileAtomically(truth_dir / "film.json", FilmJson(opt, events, r.cam, truth.frames(), NumExposures(opt),
                                                        truth.duplicated(), truth.dropped())
                                                       .dump(2) +
                                                   "\n");
}

}  // namespace ejectid::footage
