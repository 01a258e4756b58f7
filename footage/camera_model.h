#pragma once
// The range camera shared by the renderer and the digitiser: OpenCV's
// pinhole with radial/tangential distortion (k1 k2 p1 p2 k3), pose R_KW,
// p_WK. Camera frame K: x right, y down, z along the optical axis.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace ejectid::footage {

struct PinholeCamera {
  double fx = 1000, fy = 1000, cx = 0, cy = 0;
  std::vector<double> dist;  // k1 k2 p1 p2 [k3]; empty: none
  Eigen::Matrix3d R_KW = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WK = Eigen::Vector3d::Zero();

  // Normalised ideal coordinates (x/z, y/z) -> distorted pixel.
  Eigen::Vector2d Distort(const Eigen::Vector2d& n) const {
    const double k1 = dist.size() > 0 ? dist[0] : 0, k2 = dist.size() > 1 ? dist[1] : 0;
    const double p1 = dist.size() > 2 ? dist[2] : 0, p2 = dist.size() > 3 ? dist[3] : 0;
    const double k3 = dist.size() > 4 ? dist[4] : 0;
    const double x = n.x(), y = n.y(), r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
    return {fx * xd + cx, fy * yd + cy};
  }
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& p_W) const { return R_KW * (p_W - p_WK); }
  // World point -> distorted pixel (OpenCV convention: pixel centres at
  // integer coordinates). The point must be in front of the camera.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d p_K = ToCamera(p_W);
    return Distort(p_K.head<2>() / p_K.z());
  }
  Eigen::Vector2d ProjectIdeal(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d p_K = ToCamera(p_W);
    return {fx * p_K.x() / p_K.z() + cx, fy * p_K.y() / p_K.z() + cy};
  }
};

// A camera at p_WK looking at p_W_look with the world's z up on the image.
inline Eigen::Matrix3d LookAt(const Eigen::Vector3d& p_WK, const Eigen::Vector3d& p_W_look) {
  const Eigen::Vector3d forward = (p_W_look - p_WK).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R_KW;
  R_KW.row(0) = right.transpose();
  R_KW.row(1) = down.transpose();
  R_KW.row(2) = forward.transpose();
  return R_KW;
}

}  // namespace ejectid::footage
