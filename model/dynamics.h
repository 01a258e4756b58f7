#pragma once
// The seat-pilot system's equations of motion, one derivative function per
// phase, templated on the scalar (double or ceres::Jet). Paper: Kowaleczko
// et al., sections 3.1-3.3; phase II re-derived (the typeset eqs. 14/16 are
// garbled), see the README's "Model" section.
//
// The state tracks point C (the lower rollers), not the centre of mass G,
// because C is what the film measures and it stays continuous when mass is
// burnt or jettisoned (the remaining body keeps its velocity field).

#include <array>
#include <cmath>
#include <vector>

#include "Eigen/Dense"
#include "model/flight.h"
#include "model/params.h"
#include "model/seat_definition.h"
#include "model/table.h"

namespace ejectid::model {

enum class Phase : int { kRails = 1, kRotation = 2, kFree = 3, kDescent = 4 };

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

// State layout. Phases I-II: [0] s (rail travel of C), [1] ds/dt, [2] eps
// (rotation about the lower rollers, nose down +, about +y_es), [3] d eps/dt.
// Phase III: [0..2] p_WC, [3..5] v_WC, [6..9] q_WS (w, x, y, z), [10..12]
// w_S (angular velocity, seat axes). Phase IV: [0..2] p_WP, [3..5] v_WP of
// the pilot. [13]: air path of the stabilising parachutes (I-III) or of the
// main canopy (IV) since inflation began.
inline constexpr int kStateSize = 14;

// On the derivatives, the hot loop: every call inside them is inlined,
// ceres::Jet's arithmetic too (GCC declines those on its own, and they are
// most of a Jacobian's time). Each phase of the seat has its own derivative,
// and the loads that act rarely (effect pulses, extra loads) and the outputs
// for the samples' loads are their own functions, flattened inside but not
// inlined into the derivative (EJECTID_FLATTEN_APART): the hot function
// holds only what a step of its phase runs.
#if defined(__GNUC__)
#define EJECTID_FLATTEN __attribute__((flatten))
#define EJECTID_FLATTEN_APART __attribute__((flatten, noinline))
#else
#define EJECTID_FLATTEN
#define EJECTID_FLATTEN_APART
#endif
template <typename T>
using State = Eigen::Matrix<T, kStateSize, 1>;

// A force and moment pulse on the seat (raised cosine in time, unit area
// when `impulse` is set, else peak 1): the renderer's hidden effects and
// the diagnosis' localised fallback are built from these.
template <typename T>
struct ExtraLoad {
  Vec3<T> point_C = Vec3<T>::Zero();  // application point, seat axes from C
  Vec3<T> force = Vec3<T>::Zero();    // N (or N s if impulse), seat axes
  Vec3<T> moment = Vec3<T>::Zero();   // N m (or N m s), seat axes
  T t_start_s = T(0);
  T duration_s = T(0.02);
  bool impulse = true;  // force/moment are impulses spread over the pulse
};

// What is switched on during a step: set at step start by the integrator's
// events, never by comparing t inside a step (an RK stage at the end of a
// step must not see the next regime).
struct Mode {
  Phase phase = Phase::kRails;
  bool stage1 = true;   // catapult burning
  bool stage2 = false;  // rocket burning
  bool stage2_done = false;
  bool headrest_gone = false;
  bool chutes = false;      // stabilising parachutes inflating / inflated
  bool hr_pulse = false;    // headrest-charge effect pulse active
  bool roll_pulse = false;  // roll effect pulse active
  std::vector<char> extra;  // per ExtraLoad: active
};

inline constexpr double kEffectPulse_s = 0.02;  // headrest/roll effect pulses

template <typename T>
Mat3<T> RotationPitchUp(const T& theta) {  // about -y: x_es towards +z
  using std::cos;
  using std::sin;
  Mat3<T> r;
  r << cos(theta), T(0), -sin(theta), T(0), T(1), T(0), sin(theta), T(0), cos(theta);
  return r;
}
template <typename T>
Mat3<T> RotationBank(const T& phi) {  // about +x: right wing down for phi > 0
  using std::cos;
  using std::sin;
  Mat3<T> r;
  r << T(1), T(0), T(0), T(0), cos(phi), -sin(phi), T(0), sin(phi), cos(phi);
  return r;
}
template <typename T>
Mat3<T> RotationAboutAxis(const Vec3<T>& n, const T& angle) {  // Rodrigues
  using std::cos;
  using std::sin;
  Mat3<T> k;
  k << T(0), -n(2), n(1), n(2), T(0), -n(0), -n(1), n(0), T(0);
  return Mat3<T>::Identity() + sin(angle) * k + (T(1) - cos(angle)) * k * k;
}
// Of q, normalised: the products scaled by 1 / |q|^2, no square root.
template <typename T>
Mat3<T> QuaternionToRotation(const T& w, const T& x, const T& y, const T& z) {
  const T ww = w * w, xx = x * x, yy = y * y, zz = z * z;
  const T wx = w * x, wy = w * y, wz = w * z, xy = x * y, xz = x * z, yz = y * z;
  const T s = 1.0 / (ww + xx + yy + zz), s2 = 2.0 * s;
  Mat3<T> r;
  r << (ww + xx - yy - zz) * s, (xy - wz) * s2, (xz + wy) * s2, (xy + wz) * s2, (ww - xx + yy - zz) * s,
      (yz - wx) * s2, (xz - wy) * s2, (yz + wx) * s2, (ww - xx - yy + zz) * s;
  return r;
}
template <typename T>
Eigen::Matrix<T, 4, 1> RotationToQuaternion(const Mat3<T>& r) {
  using std::sqrt;
  // Shepperd's method, branch chosen on values.
  const double tr = ValuePart(r(0, 0)) + ValuePart(r(1, 1)) + ValuePart(r(2, 2));
  Eigen::Matrix<T, 4, 1> q;
  if (tr > 0) {
    const T s = sqrt(T(1) + r(0, 0) + r(1, 1) + r(2, 2)) * 2.0;
    q << 0.25 * s, (r(2, 1) - r(1, 2)) / s, (r(0, 2) - r(2, 0)) / s, (r(1, 0) - r(0, 1)) / s;
  } else if (ValuePart(r(0, 0)) > ValuePart(r(1, 1)) && ValuePart(r(0, 0)) > ValuePart(r(2, 2))) {
    const T s = sqrt(T(1) + r(0, 0) - r(1, 1) - r(2, 2)) * 2.0;
    q << (r(2, 1) - r(1, 2)) / s, 0.25 * s, (r(0, 1) + r(1, 0)) / s, (r(0, 2) + r(2, 0)) / s;
  } else if (ValuePart(r(1, 1)) > ValuePart(r(2, 2))) {
    const T s = sqrt(T(1) + r(1, 1) - r(0, 0) - r(2, 2)) * 2.0;
    q << (r(0, 2) - r(2, 0)) / s, (r(0, 1) + r(1, 0)) / s, 0.25 * s, (r(1, 2) + r(2, 1)) / s;
  } else {
    const T s = sqrt(T(1) + r(2, 2) - r(0, 0) - r(1, 1)) * 2.0;
    q << (r(1, 0) - r(0, 1)) / s, (r(0, 2) + r(2, 0)) / s, (r(1, 2) + r(2, 1)) / s, 0.25 * s;
  }
  return q;
}

template <typename T>
T Clamp01(const T& u) {
  if (ValuePart(u) <= 0) return T(0);
  if (ValuePart(u) >= 1) return T(1);
  return u;
}
// C1 ramp from 0 to 1 over u in [0, 1].
template <typename T>
T SmoothStep(const T& u) {
  const T c = Clamp01(u);
  return c * c * (T(3) - T(2) * c);
}
// SmoothStep's integral from 0 to u.
template <typename T>
T SmoothStepIntegral(const T& u) {
  if (ValuePart(u) <= 0) return T(0);
  if (ValuePart(u) >= 1) return u - 0.5;
  return u * u * u * (T(1) - 0.5 * u);
}
// SmoothStep averaged over [u - d, u]: a fill curve whose onsets are spread
// uniformly over d (the library's chute_spread). At d = 0 it is SmoothStep
// itself; below |d| = 1e-4 the Taylor series in d (exact while the window
// stays on one piece of the cubic) replaces the difference quotient, whose
// cancellation would cost digits and which is 0/0 at d = 0.
template <typename T>
T SpreadSmoothStep(const T& u, const T& d) {
  if (std::abs(ValuePart(d)) >= 1e-4) return (SmoothStepIntegral(u) - SmoothStepIntegral(T(u - d))) / d;
  const T f = SmoothStep(u);
  if (ValuePart(u) <= 0 || ValuePart(u) >= 1) return f;
  const T f1 = 6.0 * u * (T(1) - u), f2 = T(6) - 12.0 * u;
  return f - 0.5 * d * f1 + d * d / 6.0 * f2 + 0.5 * d * d * d;
}
// The fill curve's shape, chute_shape = s: f(u; s) = SmoothStep(u) + C(u; s)
// on u in [0, 1] (0 before, 1 after), with
//   C(u; s) = s D(u) + s^2 E(u) + s^3 G(u),  D = -u^2 (1-u)^2,
//   E = (u + u^2)/2 - SmoothStep(u),  G = (u^2 - u)/2 - D,
// so that f is the smoothstep at s = 0 (C is then exactly 0), linear in u at
// s = -1 and u^2 at s = +1; polynomial in s (smooth for the Jets), D gives it
// a non-zero derivative at s = 0, and f rises monotonically from 0 to 1 for
// every s in the parameter's bounds [-1.5, 1] (docs/model.md). C as a
// polynomial in u: a1 u + a2 u^2 + a3 u^3 + a4 u^4.
template <typename T>
std::array<T, 4> FillShapeCoefficients(const T& s) {
  const T s2 = s * s, s3 = s2 * s;
  return {T(0.5 * s2 - 0.5 * s3), T(-s - 2.5 * s2 + 1.5 * s3), T(2.0 * s + 2.0 * s2 - 2.0 * s3), T(s3 - s)};
}
// C(u; s) of the shaped fill, from its coefficients a. Unlike Clamp01, u
// exactly at 0 keeps its derivative: C's slope there (a1) is not 0 off the
// smoothstep, and the air path starts at exactly 0 with the inflation
// delay's derivative in it.
template <typename T>
T FillShapeCorrection(const T& u, const std::array<T, 4>& a) {
  const T c = ValuePart(u) < 0 ? T(0) : ValuePart(u) > 1 ? T(1) : u;
  return c * (a[0] + c * (a[1] + c * (a[2] + c * a[3])));
}
// C's integral from 0 to u (constant beyond 1, where C is 0).
template <typename T>
T FillShapeCorrectionIntegral(const T& u, const std::array<T, 4>& a) {
  const T c = Clamp01(u);
  return c * c * (a[0] / 2.0 + c * (a[1] / 3.0 + c * (a[2] / 4.0 + c * a[3] / 5.0)));
}
// The shaped fill curve averaged over [u - d, u] (the spread of
// SpreadSmoothStep): SpreadSmoothStep plus C averaged the same way, with the
// same Taylor series below |d| = 1e-4 (exact for the quartic C while the
// window stays inside [0, 1]). At s = 0 it is SpreadSmoothStep to the bit.
// The shape enters through its coefficients (FillShapeCoefficients), which
// a run computes once.
template <typename T>
T SpreadShapedFill(const T& u, const T& d, const std::array<T, 4>& a) {
  const T base = SpreadSmoothStep(u, d);
  if (std::abs(ValuePart(d)) >= 1e-4)
    return base + (FillShapeCorrectionIntegral(u, a) - FillShapeCorrectionIntegral(T(u - d), a)) / d;
  if (ValuePart(u) <= 0 || ValuePart(u) >= 1) return base + FillShapeCorrection(u, a);
  const T c0 = FillShapeCorrection(u, a);
  const T c1 = a[0] + u * (2.0 * a[1] + u * (3.0 * a[2] + u * 4.0 * a[3]));
  const T c2 = 2.0 * a[1] + u * (6.0 * a[2] + u * 12.0 * a[3]);
  const T c3 = 6.0 * a[2] + u * 24.0 * a[3];
  const T c4 = 24.0 * a[3];
  return base + (c0 - 0.5 * d * c1 + d * d / 6.0 * c2 - d * d * d / 24.0 * c3 + d * d * d * d / 120.0 * c4);
}
template <typename T>
T SpreadShapedFill(const T& u, const T& d, const T& s) {
  return SpreadShapedFill(u, d, FillShapeCoefficients(s));
}
// Raised cosine over u in [0, 1] with unit area.
template <typename T>
T PulseShape(const T& u) {
  using std::cos;
  const T c = Clamp01(u);
  return T(1) - cos(2.0 * M_PI * c);
}

template <typename T>
Mat3<T> PointInertia(const Vec3<T>& r) {  // S(r) = |r|^2 I - r r^T
  return r.squaredNorm() * Mat3<T>::Identity() - r * r.transpose();
}

// Mass properties of the seat-pilot body at time t: the charges lose mass
// linearly over their burns, the headrest leaves at t_hr (Table 1).
template <typename T>
struct MassProperties {
  T mass;
  Vec3<T> c_S;  // centre of mass from C, seat axes
  Mat3<T> J_S;  // inertia about the centre of mass, seat axes
};

// The body's mass, first moment and inertia about C at ignition, and the
// parts it loses: computed once per parameter set, so that a derivative
// only scales the parts by how much of each is gone. Every mass of Table 1
// lies in the seat's x-z plane and I_xy = I_yz = 0, so the inertia has four
// entries (xx, yy, zz, xz): a quarter of the 3x3 arithmetic, which in a
// Jet is most of the cost.
template <typename T>
class MassModel {
 public:
  MassModel() = default;
  explicit MassModel(const ParamVector<T>& p)
      : t_I_(p[kTIDuration]),
        t_II_(p[kTIIDuration]),
        stage1_(PointMass(p[kStage1Mass], p[kStage1X], p[kStage1Z])),
        stage2_(PointMass(p[kStage2Mass], p[kStage2X], p[kStage2Z])),
        headrest_(PointMass(p[kHeadrestMass], p[kHeadrestX], p[kHeadrestZ])) {
    // The launch body, and a pilot heavier (or lighter) than declared: the
    // difference sits at the pilot's own centre of mass, with his radius of
    // gyration, so it moves the centre of mass and grows the inertia as well
    // as the mass.
    full_ = PointMass(p[kPilotMass] + p[kSeatMass], p[kCmX] + p[kEffCmX], p[kCmZ]);
    full_.Add(PointMass(p[kEffMass], p[kPilotX], p[kPilotZ]), T(1));
    // Table 1's inertia is in the paper's axes (z down): I_xz changes sign in ours.
    const T dm_k2 = p[kEffMass] * p[kPilotGyration] * p[kPilotGyration];
    full_.i_xx += p[kIx] + dm_k2;
    full_.i_yy += p[kIy] + dm_k2;
    full_.i_zz += p[kIz] + dm_k2;
    full_.i_xz += p[kIxz];
    // What is left once a part is gone, for every combination (bit 0: the
    // catapult charge, 1: the rocket charge, 2: the headrest).
    const Body* parts[3] = {&stage1_, &stage2_, &headrest_};
    for (int gone = 0; gone < 8; ++gone) {
      left_[gone] = full_;
      for (int k = 0; k < 3; ++k)
        if (gone & (1 << k)) left_[gone].Add(*parts[k], T(-1));
      still_[gone] = Properties(left_[gone]);
    }
  }

  // The charges lose mass linearly over their burns; the headrest leaves
  // whole. With no charge burning, the properties do not change with t.
  MassProperties<T> At(const Mode& mode, const T& t) const {
    const int gone = (mode.stage1 ? 0 : 1) | (mode.stage2_done ? 2 : 0) | (mode.headrest_gone ? 4 : 0);
    const bool stage2_burning = mode.stage2 && !mode.stage2_done;
    if (!mode.stage1 && !stage2_burning) return still_[gone];
    Body b = left_[gone];
    if (mode.stage1) b.Add(stage1_, T(-Clamp01(T(t / t_I_))));
    if (stage2_burning) b.Add(stage2_, T(-Clamp01(T((t - t_I_) / t_II_))));
    return Properties(b);
  }

 private:
  struct Body {  // masses in the x-z plane: mass, first moment, inertia about C
    T mass = T(0), m_x = T(0), m_z = T(0);
    T i_xx = T(0), i_yy = T(0), i_zz = T(0), i_xz = T(0);
    void Add(const Body& part, const T& fraction) {
      mass += fraction * part.mass;
      m_x += fraction * part.m_x;
      m_z += fraction * part.m_z;
      i_xx += fraction * part.i_xx;
      i_yy += fraction * part.i_yy;
      i_zz += fraction * part.i_zz;
      i_xz += fraction * part.i_xz;
    }
  };
  static MassProperties<T> Properties(const Body& b) {
    MassProperties<T> out;
    out.mass = b.mass;
    const T cx = b.m_x / b.mass, cz = b.m_z / b.mass;
    out.c_S = Vec3<T>(cx, T(0), cz);
    // About G: J = I_C - m S(c), S(c) = |c|^2 I - c c^T.
    const T xz = b.i_xz + b.mass * cx * cz;
    out.J_S << b.i_xx - b.mass * cz * cz, T(0), xz, T(0), b.i_yy - b.mass * (cx * cx + cz * cz), T(0), xz,
        T(0), b.i_zz - b.mass * cx * cx;
    return out;
  }
  // A point mass at (x, 0, z) from C: m S(r), S(r) = |r|^2 I - r r^T.
  static Body PointMass(const T& m, const T& x, const T& z) {
    Body b;
    b.mass = m;
    b.m_x = m * x;
    b.m_z = m * z;
    b.i_xx = m * z * z;
    b.i_yy = m * (x * x + z * z);
    b.i_zz = m * x * x;
    b.i_xz = -m * x * z;
    return b;
  }

  T t_I_ = T(1), t_II_ = T(1);  // burn times of the two stages
  Body stage1_, stage2_, headrest_, full_;
  Body left_[8];                // full_ less the parts gone, by bit
  MassProperties<T> still_[8];  // of left_, while no charge burns
};

// J^-1 b and J w for an inertia J of that plane-symmetric form.
template <typename T>
Vec3<T> PlaneInertiaSolve(const Mat3<T>& J, const Vec3<T>& b) {
  const T det = J(0, 0) * J(2, 2) - J(0, 2) * J(0, 2);
  return Vec3<T>((J(2, 2) * b(0) - J(0, 2) * b(2)) / det, b(1) / J(1, 1),
                 (J(0, 0) * b(2) - J(0, 2) * b(0)) / det);
}
template <typename T>
Vec3<T> PlaneInertiaTimes(const Mat3<T>& J, const Vec3<T>& w) {
  return Vec3<T>(J(0, 0) * w(0) + J(0, 2) * w(2), J(1, 1) * w(1), J(0, 2) * w(0) + J(2, 2) * w(2));
}

// The 3-vector products a seat derivative takes several times. For a Jet
// each is one function, flattened inside and called from every site, so
// that the derivative, whose code runs straight through once a call, has
// less of it to fetch; in double they are inlined.
template <typename T>
struct VectorProducts {
  EJECTID_FLATTEN_APART static Vec3<T> Times(const Mat3<T>& m, const Vec3<T>& v) { return m * v; }
  EJECTID_FLATTEN_APART static Vec3<T> TransposeTimes(const Mat3<T>& m, const Vec3<T>& v) {
    return m.transpose() * v;
  }
  EJECTID_FLATTEN_APART static Vec3<T> Cross(const Vec3<T>& a, const Vec3<T>& b) { return a.cross(b); }
};
template <>
struct VectorProducts<double> {
  static Vec3<double> Times(const Mat3<double>& m, const Vec3<double>& v) { return m * v; }
  static Vec3<double> TransposeTimes(const Mat3<double>& m, const Vec3<double>& v) {
    return m.transpose() * v;
  }
  static Vec3<double> Cross(const Vec3<double>& a, const Vec3<double>& b) { return a.cross(b); }
};
template <typename T>
Vec3<T> Times(const Mat3<T>& m, const Vec3<T>& v) {
  return VectorProducts<T>::Times(m, v);
}
template <typename T>
Vec3<T> TransposeTimes(const Mat3<T>& m, const Vec3<T>& v) {
  return VectorProducts<T>::TransposeTimes(m, v);
}
template <typename T>
Vec3<T> Cross(const Vec3<T>& a, const Vec3<T>& b) {
  return VectorProducts<T>::Cross(a, b);
}

// a x c for a c in the seat's x-z plane (c_y = 0, as every centre of mass
// of the mass model is): Eigen's cross less the products with c_y.
template <typename T>
Vec3<T> CrossPlane(const Vec3<T>& a, const Vec3<T>& c) {
  return Vec3<T>(a(1) * c(2), a(2) * c(0) - a(0) * c(2), -(a(1) * c(0)));
}

template <typename T>
MassProperties<T> MassAt(const ParamVector<T>& p, const Mode& mode, const T& t) {
  return MassModel<T>(p).At(mode, t);
}

// T_II's profile for a run: its knots' times (Thrust2Knot, as fractions of
// the burn) and the natural cubic spline's second derivatives at them (0 at
// both ends) times T_II_smooth, the share of the spline's bow it takes.
template <typename T>
struct Thrust2Profile {
  std::array<T, kThrust2Knots.size()> knot, curvature;
};

// Fixed quantities of a run: frames, flight-derived vectors and the mass
// model, in T.
template <typename T>
struct RunFrame {
  Vec3<T> v_ap_W;         // aircraft (and C0) velocity
  Mat3<T> R_WA;           // aircraft axes in W
  Mat3<T> R_WS0;          // seat axes at launch
  Vec3<T> e_rail_W;       // rail direction (z_es at launch)
  Vec3<T> n_W;            // rotation axis of phase II (y_es at launch)
  Vec3<T> wind_W;         // air velocity
  Vec3<T> thrust2_dir_S;  // T_II's direction, eq. 34: at phi_II to the seat back
  T hr_pulse_start, roll_pulse_start;
  MassModel<T> mass;
  // Products of the parameters alone that a derivative would otherwise
  // recompute at every call.
  T d_es4;                           // d_es^4, of the pitch damping (eq. 37)
  T chute_drag_area;                 // S_p C_xp (1 + the chute drag effect), fully inflated
  T chute_spread;                    // the fill's onset spread in units of the fill path
  std::array<T, 4> chute_shape;      // FillShapeCoefficients(chute_shape)
  std::array<Vec3<T>, 2> chute_C_S;  // the two chutes' points from C, seat axes (left, right)
  Thrust2Profile<T> thrust2;          // MakeThrust2Profile(p)
};

template <typename T>
Thrust2Profile<T> MakeThrust2Profile(const ParamVector<T>& p) {
  constexpr int n = static_cast<int>(kThrust2Knots.size());
  Thrust2Profile<T> f;
  f.curvature.fill(T(0));
  std::array<T, n>& x = f.knot;
  std::array<T, n> h;
  for (int k = 0; k < n; ++k) x[k] = Thrust2Knot(p, k);
  for (int k = 0; k + 1 < n; ++k) h[k] = x[k + 1] - x[k];
  // Interior rows k = 1 ... n - 2: h[k-1] m[k-1] + 2 (h[k-1] + h[k]) m[k] +
  // h[k] m[k+1] = 6 (slope k - slope k-1); Thomas' algorithm.
  std::array<T, n> c, d;
  for (int k = 1; k + 1 < n; ++k) {
    const T rhs = 6.0 * ((p[kTII0 + k + 1] - p[kTII0 + k]) / h[k] - (p[kTII0 + k] - p[kTII0 + k - 1]) / h[k - 1]);
    const T diag = 2.0 * (h[k - 1] + h[k]) - (k > 1 ? h[k - 1] * c[k - 1] : T(0));
    c[k] = h[k] / diag;
    d[k] = (rhs - (k > 1 ? h[k - 1] * d[k - 1] : T(0))) / diag;
  }
  std::array<T, n>& m = f.curvature;
  for (int k = n - 2; k >= 1; --k) m[k] = d[k] - (k + 2 < n ? c[k] * m[k + 1] : T(0));
  for (T& v : m) v *= p[kTIISmooth];
  return f;
}

// Second-stage force magnitude: straight through the knots, bowed towards
// their natural cubic spline (`profile`, MakeThrust2Profile: once a run).
template <typename T>
T Thrust2(const ParamVector<T>& p, const T& t, const Thrust2Profile<T>& profile) {
  const T tau = Clamp01((t - p[kTIDuration]) / p[kTIIDuration]);
  const double u = ValuePart(tau);
  int k = 0;
  while (k + 2 < static_cast<int>(kThrust2Knots.size()) && u > ValuePart(profile.knot[k + 1])) ++k;
  const T a = p[kTII0 + k], b = p[kTII0 + k + 1];
  const T h = profile.knot[k + 1] - profile.knot[k];
  const T w = (tau - profile.knot[k]) / h;
  const T v = 1.0 - w;
  // The spline's bow over the straight line: ((v^3 - v) m_k + (w^3 - w) m_k+1) h^2 / 6.
  const T bow =
      ((v * v * v - v) * profile.curvature[k] + (w * w * w - w) * profile.curvature[k + 1]) * h * h / 6.0;
  return (a + (b - a) * w + bow) * (T(1) + p[kEffThrust2Scale]);
}
template <typename T>
T Thrust2(const ParamVector<T>& p, const T& t) {
  return Thrust2(p, t, MakeThrust2Profile(p));
}

// What acts on the body but gravity and the constraints, in seat axes: the
// force and its moment about G (one rotation to world axes per derivative,
// not one per load).
template <typename T>
struct Loads {
  Vec3<T> force_S = Vec3<T>::Zero();
  Vec3<T> moment_G_S = Vec3<T>::Zero();

  void AddForce(const Vec3<T>& f_S, const Vec3<T>& r_GP_S) {  // acting at r_GP_S from G
    force_S += f_S;
    moment_G_S += Cross(r_GP_S, f_S);
  }
  void AddCouple(const Vec3<T>& m_S) { moment_G_S += m_S; }
};

// Outputs alongside a derivative: for loads and checks.
template <typename T>
struct DerivativeOutputs {
  Vec3<T> a_G_W;             // acceleration of the centre of mass
  Vec3<T> specific_force_S;  // (a_G - g) in seat axes, m/s^2
  Mat3<T> R_WS;
  Vec3<T> p_WC, v_WC, p_WG;
  MassProperties<T> mass;
  // Phase I: the push along the rails per unit mass (m/s^2), before the
  // rails' stops hold a seat it does not yet move; 0 in other phases.
  T rail_push = T(0);
};

template <Phase P, typename T>
Mat3<T> SeatRotationIn(const RunFrame<T>& frame, const State<T>& x) {
  if constexpr (P == Phase::kRails) return frame.R_WS0;
  if constexpr (P == Phase::kRotation) return RotationAboutAxis<T>(frame.n_W, x(2)) * frame.R_WS0;
  if constexpr (P == Phase::kFree) return QuaternionToRotation(x(6), x(7), x(8), x(9));
}
template <typename T>
Mat3<T> SeatRotation(const RunFrame<T>& frame, const Mode& mode, const State<T>& x) {
  if (mode.phase == Phase::kRails) return SeatRotationIn<Phase::kRails>(frame, x);
  if (mode.phase == Phase::kRotation) return SeatRotationIn<Phase::kRotation>(frame, x);
  return SeatRotationIn<Phase::kFree>(frame, x);
}

// Where the body is and how it moves in phases I-III: the state's
// kinematics, no loads.
template <typename T>
struct SeatKinematics {
  MassProperties<T> mass;
  Mat3<T> R_WS;
  Vec3<T> p_WC, v_WC;
  Vec3<T> w_S;     // angular velocity, seat axes
  Vec3<T> r_CG_W;  // from C to the centre of mass, world axes
};

// P is mode.phase, known at compile time.
template <Phase P, typename T>
SeatKinematics<T> SeatKinematicsIn(const RunFrame<T>& frame, const Mode& mode, const T& t,
                                   const State<T>& x) {
  // Each member built in place: a Jet default-constructed is zeroed first.
  constexpr bool free = P == Phase::kFree;
  // C on the rails: p_C = C0(t) + s e_r, the aircraft flying straight.
  SeatKinematics<T> k{
      frame.mass.At(mode, t),
      SeatRotationIn<P>(frame, x),
      free ? Vec3<T>(x.template segment<3>(0)) : Vec3<T>(frame.v_ap_W * t + x(0) * frame.e_rail_W),
      free ? Vec3<T>(x.template segment<3>(3)) : Vec3<T>(frame.v_ap_W + x(1) * frame.e_rail_W),
      free ? Vec3<T>(x.template segment<3>(10)) : Vec3<T>(T(0), P == Phase::kRotation ? x(3) : T(0), T(0)),
      Vec3<T>::Zero()};
  k.r_CG_W = k.R_WS.col(0) * k.mass.c_S(0) + k.R_WS.col(2) * k.mass.c_S(2);  // c_y = 0
  return k;
}
template <typename T>
SeatKinematics<T> SeatKinematicsAt(const RunFrame<T>& frame, const Mode& mode, const T& t,
                                   const State<T>& x) {
  if (mode.phase == Phase::kRails) return SeatKinematicsIn<Phase::kRails>(frame, mode, t, x);
  if (mode.phase == Phase::kRotation) return SeatKinematicsIn<Phase::kRotation>(frame, mode, t, x);
  return SeatKinematicsIn<Phase::kFree>(frame, mode, t, x);
}

// The effect pulses of the headrest charge and of the roll, while one is on.
template <typename T>
EJECTID_FLATTEN_APART void AddEffectPulses(const ParamVector<T>& p, const RunFrame<T>& frame,
                                           const Mode& mode, const T& t, Loads<T>* loads) {
  if (mode.hr_pulse) {
    const T shape = PulseShape((t - frame.hr_pulse_start) / kEffectPulse_s) / kEffectPulse_s;
    loads->AddCouple(Vec3<T>(T(0), -p[kEffHeadrestImpulse] * shape, T(0)));
    loads->force_S(2) += p[kEffHeadrestForce] * shape;  // at G
  }
  if (mode.roll_pulse) {
    const T shape = PulseShape((t - frame.roll_pulse_start) / kEffectPulse_s) / kEffectPulse_s;
    loads->AddCouple(Vec3<T>(p[kEffRollImpulse] * shape, T(0), p[kEffRollYaw] * shape));
  }
}

// The extra loads that are on, for a centre of mass c_S.
template <typename T>
EJECTID_FLATTEN_APART void AddExtraLoads(const std::vector<ExtraLoad<T>>& extra, const Mode& mode, const T& t,
                                         const Vec3<T>& c_S, Loads<T>* loads) {
  for (std::size_t i = 0; i < extra.size(); ++i) {
    if (!mode.extra[i]) continue;
    const ExtraLoad<T>& e = extra[i];
    const T u = (t - e.t_start_s) / e.duration_s;
    const T shape = e.impulse ? PulseShape(u) / e.duration_s : T(1);
    loads->AddForce(e.force * shape, Vec3<T>(e.point_C - c_S));
    loads->AddCouple(e.moment * shape);
  }
}

// Everything acting on the seat but gravity and the rails, given its
// kinematics and the air velocity of G in seat axes (v_air2 its square).
template <Phase P, typename T>
Loads<T> SeatLoads(const SeatDefinition& def, const ParamVector<T>& p, const RunFrame<T>& frame,
                   const Flight& flight, const std::vector<ExtraLoad<T>>& extra, const Mode& mode, const T& t,
                   const SeatKinematics<T>& k, const Vec3<T>& v_air_S, const T& v_air2, const T& chute_path) {
  using std::abs;
  using std::atan2;
  using std::sqrt;
  Loads<T> loads;
  const MassProperties<T>& mp = k.mass;
  const Vec3<T>& w_S = k.w_S;
  const T rho = AirDensity(flight, T(flight.altitude_m) + k.p_WC(2) + k.r_CG_W(2));

  // Catapult (T_I) at C along the rails; roller friction while on them.
  // Its open forms: the rise (the cartridge's pressure builds over
  // milliseconds) and the share still pushing once the rails are left (the
  // telescoping tube may vent at rail exit or end its stroke before t_I).
  // The rise blends a first-order lag, 1 - exp(-t / tau), with an S-shaped
  // third-order one of the same lost impulse T_I tau, 1 - exp(-x) (1 + x +
  // x^2 / 2) at x = 3 t / tau, whose lost impulse is centred where a linear
  // ramp over 2 tau has it (2 tau / 3; the first-order lag's at tau), and
  // which, unlike the ramp, has no kink for the integrator to step across.
  if (mode.stage1) {
    using std::exp;
    T thrust = p[kTI];
    if (ValuePart(p[kCatapultRise]) > 0) {
      const T& tau = p[kCatapultRise];
      const T e1 = exp(T(-t / tau));  // exp(-x) = e1^3
      const T first_order = T(1) - e1;
      const T x = 3.0 * t / tau;
      const T third_order = T(1) - e1 * e1 * e1 * (T(1) + x + 0.5 * x * x);
      thrust *= first_order + p[kCatapultRiseShape] * (third_order - first_order);
    }
    if constexpr (P != Phase::kFree) thrust *= T(1) - p[kEffRailFriction];
    if constexpr (P == Phase::kFree) thrust *= p[kCatapultExitPush];
    loads.AddForce(TransposeTimes(k.R_WS, Vec3<T>(thrust * frame.e_rail_W)), Vec3<T>(-mp.c_S));
  }
  // Rocket (T_II), eq. 34: at phi_II to the seat back, through G unless the
  // effect moves its line of action forward.
  if (mode.stage2) {
    loads.AddForce(Thrust2(p, t, frame.thrust2) * frame.thrust2_dir_S,
                   Vec3<T>(p[kEffThrust2Offset], T(0), T(0)));
  }

  // Seat aerodynamics, eqs. 29, 36, 39, with the paper's coefficients in
  // its axes (y right, z down): F_S = (-C_A, -C_y, +C_N) q S.
  const T& v2 = v_air2;
  if (ValuePart(v2) > 1e-10) {
    const T qbar = 0.5 * rho * v2;
    const T alpha = atan2(-v_air_S(2), v_air_S(0));
    const T beta = atan2(-v_air_S(1), sqrt(v_air_S(0) * v_air_S(0) + v_air_S(2) * v_air_S(2)));
    const T ca = p[kCAScale] * def.aero.ca(alpha) + p[kCAOffset];
    const T cn = p[kCNScale] * def.aero.cn(alpha) + p[kCNOffset];
    const T cm = p[kCmScale] * def.aero.cm(alpha) + p[kCmOffset];
    // The side tables plus the effect's moments at zero sideslip (a seat
    // and pilot not symmetric about their plane).
    const T cy = def.aero.cy(beta), cl = def.aero.cl(beta) + p[kEffSideCl],
            cnn = def.aero.cn_yaw(beta) + p[kEffSideCn];
    const T qs = qbar * p[kSes], qsd = qs * p[kDes];
    loads.force_S += Vec3<T>(-ca * qs, -cy * qs, cn * qs);  // at G
    loads.AddCouple(Vec3<T>(cl * qsd, -cm * qsd, -cnn * qsd));
  }
  // Pitch damping of a flat plate, eq. 37, with Q|Q| so that it opposes the
  // rotation either way (the paper's Q^2 loses the sign).
  if constexpr (P != Phase::kRails) {
    const T q_frd = -w_S(1);
    const T m_damp = -p[kDampCD] * rho * q_frd * abs(q_frd) / 64.0 * p[kWes] * frame.d_es4;
    loads.AddCouple(Vec3<T>(T(0), -m_damp, T(0)));
  }
  // Stabilising parachutes, eqs. 30-33 and 38, each at its own point,
  // inflating over an air path (physics notes: deployment, not a switch).
  if (mode.chutes) {
    const T fill = SpreadShapedFill(T(chute_path / p[kChuteFill]), frame.chute_spread, frame.chute_shape);
    const T drag_area = frame.chute_drag_area * fill;
    const T drag_per_speed = -0.5 * rho * drag_area;  // times speed and v_air
    for (const Vec3<T>& h_C_S : frame.chute_C_S) {
      const Vec3<T> r_GP_S = h_C_S - mp.c_S;
      const Vec3<T> v_air = v_air_S + Cross(w_S, r_GP_S);
      const T speed = sqrt(v_air.squaredNorm() + 1e-12);
      loads.AddForce(Vec3<T>(drag_per_speed * speed * v_air), r_GP_S);
    }
  }
  // Library effects that act as pulses or steady moments.
  if (mode.hr_pulse || mode.roll_pulse) AddEffectPulses(p, frame, mode, t, &loads);
  if constexpr (P == Phase::kFree)  // also at 0: its derivative there ranks the effect
    loads.AddCouple(Vec3<T>(T(0), -p[kEffPitchMoment], T(0)));
  if (!extra.empty()) AddExtraLoads(extra, mode, t, mp.c_S, &loads);
  return loads;
}

// The outputs alongside a seat derivative, from its kinematics and a_G.
template <typename T>
EJECTID_FLATTEN_APART void SeatOutputs(const SeatKinematics<T>& k, const Vec3<T>& a_G,
                                       DerivativeOutputs<T>* out) {
  out->a_G_W = a_G;
  const Vec3<T> g_W(T(0), T(0), T(-kG0));
  out->specific_force_S = k.R_WS.transpose() * (a_G - g_W);
  out->R_WS = k.R_WS;
  out->p_WC = k.p_WC;
  out->v_WC = k.v_WC;
  out->p_WG = k.p_WC + k.r_CG_W;
  out->mass = k.mass;
}

// dx/dt in phase P of I-III (mode.phase).
template <Phase P, typename T>
EJECTID_FLATTEN_APART State<T> SeatDerivativeIn(const SeatDefinition& def, const ParamVector<T>& p,
                                                const RunFrame<T>& frame, const Flight& flight,
                                                const std::vector<ExtraLoad<T>>& extra, const Mode& mode,
                                                const T& t, const State<T>& x, DerivativeOutputs<T>* out) {
  const SeatKinematics<T> k = SeatKinematicsIn<P>(frame, mode, t, x);
  const MassProperties<T>& mp = k.mass;
  const Mat3<T>& R_WS = k.R_WS;
  const Vec3<T>& v_WC = k.v_WC;
  const Vec3<T>& w_S = k.w_S;
  const Vec3<T>& r_CG_W = k.r_CG_W;
  const Vec3<T> v_air_S =
      TransposeTimes(R_WS, Vec3<T>(v_WC - frame.wind_W)) + CrossPlane(w_S, mp.c_S);  // of G
  const T v_air2 = v_air_S.squaredNorm();
  const Loads<T> loads = SeatLoads<P>(def, p, frame, flight, extra, mode, t, k, v_air_S, v_air2, x(13));
  const Vec3<T> force_W = Times(R_WS, loads.force_S);
  State<T> dx = State<T>::Zero();
  Vec3<T> a_G;
  if constexpr (P == Phase::kFree) {
    // eq. 22 for G, eq. 23 about G; C follows rigidly.
    a_G = force_W / mp.mass;
    a_G(2) -= kG0;
    const Vec3<T> dw_S =
        PlaneInertiaSolve(mp.J_S, Vec3<T>(loads.moment_G_S - Cross(w_S, PlaneInertiaTimes(mp.J_S, w_S))));
    const Vec3<T> a_GC_S = CrossPlane(dw_S, mp.c_S) + Cross(w_S, CrossPlane(w_S, mp.c_S));  // a_G - a_C
    dx.template segment<3>(0) = v_WC;
    dx.template segment<3>(3) = a_G - Times(R_WS, a_GC_S);
    // q' = q (x) (0, w) / 2
    const T qw = x(6), qx = x(7), qy = x(8), qz = x(9);
    dx(6) = 0.5 * (-qx * w_S(0) - qy * w_S(1) - qz * w_S(2));
    dx(7) = 0.5 * (qw * w_S(0) + qy * w_S(2) - qz * w_S(1));
    dx(8) = 0.5 * (qw * w_S(1) + qz * w_S(0) - qx * w_S(2));
    dx(9) = 0.5 * (qw * w_S(2) + qx * w_S(1) - qy * w_S(0));
    dx.template segment<3>(10) = dw_S;
  } else {
    const T s = x(0), ds = x(1), deps = w_S(1);
    Vec3<T> f_W = force_W;  // and gravity
    f_W(2) += mp.mass * -kG0;
    const Vec3<T>& e = frame.e_rail_W;
    // Generalised forces: Q_s = F . e_r; Q_eps = n . (moments about C).
    const T q_s = f_W.dot(e);
    T dds, ddeps = T(0);
    if constexpr (P == Phase::kRails) {
      dds = q_s / mp.mass;  // eq. 7
      if (out) out->rail_push = dds;
      // The rails' stops hold a seat that is not yet pushed out (until the
      // catapult's rising force overcomes them: a step ends there,
      // Simulation::AddRiseSteps).
      if (ValuePart(s) <= 0 && ValuePart(ds) <= 0 && ValuePart(dds) < 0) dds = T(0);
    } else {
      // Lagrange, two coordinates (s, eps): with rho = R c, d = n x rho,
      //   m s'' + m (e.d) eps''            = Q_s + m eps'^2 (e.rho)
      //   m (e.d) s'' + (I_y + m R^2) eps'' = Q_eps
      const Vec3<T> d = Cross(frame.n_W, r_CG_W);
      // About C, gravity's included: M_C = M_G + r_CG x F.
      const T q_eps = frame.n_W.dot(Vec3<T>(Times(R_WS, loads.moment_G_S) + Cross(r_CG_W, f_W)));
      const T m11 = mp.mass, m12 = mp.mass * e.dot(d);
      const T m22 = mp.J_S(1, 1) + mp.mass * r_CG_W.squaredNorm();
      const T b1 = q_s + mp.mass * deps * deps * e.dot(r_CG_W), b2 = q_eps;
      const T det = m11 * m22 - m12 * m12;
      dds = (b1 * m22 - m12 * b2) / det;
      ddeps = (m11 * b2 - m12 * b1) / det;
    }
    dx(0) = ds;
    dx(1) = dds;
    dx(2) = deps;
    dx(3) = ddeps;
    const Vec3<T> n = frame.n_W, a_C = dds * e;
    const Vec3<T> deps_n = deps * n;
    a_G = a_C + Cross(Vec3<T>(ddeps * n), r_CG_W) + Cross(deps_n, Cross(deps_n, r_CG_W));
  }
  if (mode.chutes) {
    // Air path of the parachutes: that of G, a documented simplification.
    using std::sqrt;
    dx(13) = sqrt(v_air2 + 1e-12);
  }
  if (out) SeatOutputs(k, a_G, out);
  return dx;
}

// dx/dt in phases I-III.
template <typename T>
State<T> SeatDerivative(const SeatDefinition& def, const ParamVector<T>& p, const RunFrame<T>& frame,
                        const Flight& flight, const std::vector<ExtraLoad<T>>& extra, const Mode& mode,
                        const T& t, const State<T>& x, DerivativeOutputs<T>* out = nullptr) {
  if (mode.phase == Phase::kFree)
    return SeatDerivativeIn<Phase::kFree>(def, p, frame, flight, extra, mode, t, x, out);
  if (mode.phase == Phase::kRotation)
    return SeatDerivativeIn<Phase::kRotation>(def, p, frame, flight, extra, mode, t, x, out);
  return SeatDerivativeIn<Phase::kRails>(def, p, frame, flight, extra, mode, t, x, out);
}

// Phase IV: the pilot (with the rescue container) as a point mass under the
// main canopy, which opens over an air path. Valid for the descent's
// trajectory only: no canopy oscillation, no pilot attitude.
template <typename T>
EJECTID_FLATTEN State<T> DescentDerivative(const ParamVector<T>& p, const RunFrame<T>& frame,
                                           const Flight& flight, const State<T>& x,
                                           DerivativeOutputs<T>* out = nullptr) {
  using std::sqrt;
  const Vec3<T> g_W(T(0), T(0), T(-kG0));
  const T m = p[kPilotMass] + p[kContainerMass] + p[kEffMass];
  const Vec3<T> v = x.template segment<3>(3);
  const Vec3<T> v_air = v - frame.wind_W;
  const T speed = sqrt(v_air.squaredNorm() + 1e-12);
  const T rho = AirDensity(flight, T(flight.altitude_m) + x(2));
  const T cds = p[kPilotCdS] + p[kMainCdS] * SmoothStep(x(13) / p[kMainFill]);
  const Vec3<T> f = -0.5 * rho * cds * speed * v_air;
  State<T> dx = State<T>::Zero();
  dx.template segment<3>(0) = v;
  dx.template segment<3>(3) = f / m + g_W;
  dx(13) = speed;
  if (out) {
    out->a_G_W = dx.template segment<3>(3);
    out->specific_force_S = f / m;  // pilot axes not modelled: world axes
    out->R_WS = Mat3<T>::Identity();
    out->p_WC = x.template segment<3>(0);
    out->v_WC = v;
    out->p_WG = out->p_WC;
    out->mass.mass = m;
  }
  return dx;
}

}  // namespace ejectid::model
