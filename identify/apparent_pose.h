#pragma once
// The observation model of a record whose digitiser says how it measured
// (digitised::PoseSource): what its rigid fit in the film's plane reports
// of a seat whose attitude is 3-D.
//
// The digitiser takes every target to lie in its own plane y = y_es and
// fits (x, z, theta) of C to the targets' ideal pixels, equal weights. A
// target the roll or yaw has taken out of that plane is seen where the
// camera's ray through it meets the plane, and the seat's outline in the
// plane is no longer rigid; the fit reports the pose that best matches
// those pixels. Here: Gauss-Newton on the same pixel residuals the
// digitiser minimises, from the model's own C and pitch.
// For a seat that only pitches this is the model's own C and pitch, to
// rounding; rolled by phi, C appears shifted by ~y_es * phi (and more
// through the rays far from the camera's axis): first order in the roll,
// where the pitch alone shows it only at second order.
//
// Templated on the scalar, so the fit's autodiff passes through it (the
// iterations are unrolled, so the derivatives converge with the values).

#include <cmath>
#include <cstdint>

#include "digitised/digitised_csv.h"
#include "model/dynamics.h"
#include "model/simulator.h"

namespace ejectid::identify {

template <typename T>
struct PlanarPose {
  T x_m, z_m, theta_rad;
};

// Gauss-Newton steps: each takes ~7/8 of what is left (a rolled seat's
// outline in the plane is not rigid, so they converge linearly); seven
// leave ~4e-7 m and ~5e-5 deg of a 15 deg roll's centimetres and ~0.6 deg
// (ApparentPose.ARolledSeatIsSeenWhereTheDigitisersFitPutsIt), a thousandth
// of a film's noise.
inline constexpr int kApparentPoseIterations = 7;

// True when x and every derivative of it are below 1e-12 (m, rad; per unit
// of a parameter): the symmetric seat's lateral terms, which cancel to 0 in
// value but leave ~1e-13 in derivatives (the parachute pair's moments).
inline bool NearlyZero(double x) { return std::abs(x) <= 1e-12; }
template <typename J>
bool NearlyZero(const J& x) {
  return std::abs(x.a) <= 1e-12 && x.v.template lpNorm<Eigen::Infinity>() <= 1e-12;
}

// `mask`: bit k for pose.targets[k] (digitised::Sample::pose_targets); 0:
// all. `theta_near_rad`: the model's own pitch, unwrapped (the fit may
// tumble past +-180 deg): the start of the iterations, and the answer for a
// seat in the plane.
template <typename T>
PlanarPose<T> ApparentPose(const digitised::PoseSource& pose, std::uint32_t mask, const model::Vec3<T>& p_WC,
                           const model::Mat3<T>& R_WS, const T& theta_near_rad) {
  using std::atan2;
  using std::cos;
  using std::sin;
  // A seat in the plane (no roll, yaw or sideways motion, in value and in
  // every derivative: nothing lateral is free) is seen as it is; the fit's
  // nominal model and most candidates skip the iterations (which double the
  // cost of a Jacobian, fit_benchmark). What is skipped is ~1e-13 m.
  if (NearlyZero(p_WC(1)) && NearlyZero(R_WS(0, 1)) && NearlyZero(R_WS(1, 0)) && NearlyZero(R_WS(1, 2)) &&
      NearlyZero(R_WS(2, 1)))
    return {p_WC(0), p_WC(2), theta_near_rad};
  const Eigen::Vector3d O(pose.camera_W[0], pose.camera_W[1], pose.camera_W[2]);
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R_KW(pose.R_KW.data());
  // The targets used: seat axes (b) and 3-D position (p).
  Eigen::Vector3d b[32];
  model::Vec3<T> p[32];
  int n = 0;
  for (std::size_t k = 0; k < pose.targets.size() && k < 32; ++k) {
    if (mask != 0 && !(mask & (1u << k))) continue;
    b[n] = Eigen::Vector3d(pose.targets[k].p_S[0], pose.targets[k].p_S[1], pose.targets[k].p_S[2]);
    p[n] = p_WC + R_WS * b[n].cast<T>();
    ++n;
  }
  // From the model's own pose (C and the pitch).
  T x = p_WC(0), z = p_WC(2), th = theta_near_rad;
  // Ideal pixels of a world point, and their derivative along a world direction.
  auto camera = [&](const model::Vec3<T>& w) -> model::Vec3<T> { return R_KW.cast<T>() * (w - O.cast<T>()); };
  auto pixel = [&](const model::Vec3<T>& u) -> Eigen::Matrix<T, 2, 1> {
    return Eigen::Matrix<T, 2, 1>(pose.fx_px * u(0) / u(2), pose.fy_px * u(1) / u(2));
  };
  Eigen::Matrix<T, 2, 1> seen[32];
  for (int k = 0; k < n; ++k) seen[k] = pixel(camera(p[k]));
  for (int it = 0; it < kApparentPoseIterations; ++it) {
    const T c = cos(th), s = sin(th);
    Eigen::Matrix<T, 3, 3> JtJ = Eigen::Matrix<T, 3, 3>::Zero();
    Eigen::Matrix<T, 3, 1> Jtr = Eigen::Matrix<T, 3, 1>::Zero();
    for (int k = 0; k < n; ++k) {
      const model::Vec3<T> w(x + c * b[k].x() - s * b[k].z(), T(b[k].y()), z + s * b[k].x() + c * b[k].z());
      const model::Vec3<T> u = camera(w);
      const Eigen::Matrix<T, 2, 1> r = pixel(u) - seen[k];
      // d pixel / d u, then d u / d (x, z, theta) = R_KW * d w.
      Eigen::Matrix<T, 2, 3> D;
      D << pose.fx_px / u(2), T(0), -pose.fx_px * u(0) / (u(2) * u(2)),  //
          T(0), pose.fy_px / u(2), -pose.fy_px * u(1) / (u(2) * u(2));
      Eigen::Matrix<T, 3, 3> dw;
      dw << T(1), T(0), -s * b[k].x() - c * b[k].z(),  //
          T(0), T(0), T(0),                            //
          T(0), T(1), c * b[k].x() - s * b[k].z();
      const Eigen::Matrix<T, 2, 3> J = D * (R_KW.cast<T>() * dw);
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * r;
    }
    const Eigen::Matrix<T, 3, 1> step = -(JtJ.inverse() * Jtr);
    x += step(0);
    z += step(1);
    th += step(2);
  }
  return {x, z, th};
}

}  // namespace ejectid::identify
