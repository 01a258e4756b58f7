// The joint (several-film) fit's machinery: the global index with a block of
// nuisances per film, a joint evaluation that is the films' own stacked,
// each film at its own flight condition and headwind, its autodiff Jacobian
// against central differences, and the covariance's independent records.

#include "identify/fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <optional>
#include <random>

#include "footage/camera_model.h"
#include "identify/apparent_pose.h"
#include "identify/covariance.h"
#include "identify/identify.h"
#include "identify/jet.h"
#include "model/simulator.h"

namespace ejectid::identify {
namespace {

const model::SeatDefinition& Seat() {
  static const model::SeatDefinition seat = model::BuiltinSeatDefinition("k36dm");
  return seat;
}

// A digitised record of the nominal run at `flight` with headwind `wind`:
// 500 fps from -0.02 s to `duration`, film times = model times - `offset`
// (so film_time_offset_s = offset recovers the model's), Gaussian noise of
// the stated sigmas (correlation `rho` from frame to frame: AR(1)).
// `truth` when given is the run's parameters instead of the nominal's.
digitised::Record RecordOf(const model::Flight& flight, double wind, double offset, double duration,
                           unsigned seed, const model::ParamVector<double>* truth = nullptr,
                           double rho = 0.0) {
  std::vector<double> t;
  for (int i = -10; i / 500.0 <= duration; ++i) t.push_back(i / 500.0);
  model::SimOptions opt;
  opt.t_end_s = t.back() + 1e-3;
  const model::ParamVector<double> p = truth ? *truth : model::NominalParams(Seat(), wind);
  const auto sim = model::Simulate<double>(Seat(), p, flight, {}, t, opt);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  std::array<double, 3> u{n01(rng), n01(rng), n01(rng)};  // unit variance, stationary from the start
  digitised::Record rec;
  for (std::size_t k = 0; k < sim.samples.size(); ++k) {
    if (k > 0)
      for (double& uc : u) uc = rho * uc + std::sqrt(1 - rho * rho) * n01(rng);
    digitised::Sample s;
    s.t_s = t[k] - offset;
    s.x_m = sim.samples[k].p_WC(0) + 0.005 * u[0];
    s.z_m = sim.samples[k].p_WC(2) + 0.005 * u[1];
    s.theta_deg = sim.samples[k].theta_rad * 180 / M_PI + 0.3 * u[2];
    s.sigma_x_m = s.sigma_z_m = 0.005;
    s.sigma_theta_deg = 0.3;
    rec.samples.push_back(s);
  }
  return rec;
}

model::Flight ZeroZero() {
  model::Flight f;
  f.altitude_m = 2.6;
  return f;
}
model::Flight Fast() { return model::LevelFlight(Seat().aircraft, 100.0, 200.0, 0.0); }

// Two films: 0-0 in still air, and 100 m/s with a declared 6 m/s headwind.
std::vector<Film> TwoFilms(double duration) {
  std::vector<Film> films(2);
  films[0].case_id = "slow";
  films[0].flight = ZeroZero();
  films[0].record = RecordOf(ZeroZero(), 0.0, 0.004, duration, 1);
  films[1].case_id = "fast";
  films[1].index = 1;
  films[1].flight = Fast();
  films[1].wind_mps = 6.0;
  films[1].record = RecordOf(Fast(), 6.0, -0.006, duration, 2);
  Values v;
  v.model = model::NominalParams(Seat(), 0.0);
  v.other_films.assign(1, kNominalFilm);
  for (Film& f : films) {
    f.seat = &Seat();
    SelectSamples(&f, v);
  }
  return films;
}

Values TwoFilmValues() {
  Values v;
  v.model = model::NominalParams(Seat(), 0.0);
  v.other_films.assign(1, kNominalFilm);
  v.film[kFilmTimeOffset] = 0.003;
  v.other_films[0][kFilmTimeOffset] = -0.005;
  v.other_films[0][kFilmXOffset] = 0.02;
  return v;
}

// One 0-0 film of `duration` s (noise seed `seed`), its samples chosen at
// the nominal values, which *nominal* receives.
std::vector<Film> OneFilm(double duration, unsigned seed, Values* nominal) {
  std::vector<Film> films(1);
  films[0].flight = ZeroZero();
  films[0].record = RecordOf(ZeroZero(), 0.0, 0.0, duration, seed);
  films[0].seat = &Seat();
  nominal->model = model::NominalParams(Seat(), 0.0);
  SelectSamples(&films[0], *nominal);
  return films;
}

// Every column of the autodiff Jacobian against central differences of the
// residuals (steps 1e-3 of each parameter's scale).
void ExpectJacobianMatchesCentralDifferences(const std::vector<Film>& films, const Values& v,
                                             const std::vector<int>& dirs, int n_loads = 0) {
  const int n = static_cast<int>(films.size());
  const Evaluation e = Evaluate(films, v, dirs);
  ASSERT_TRUE(e.sim_ok) << e.sim_message;
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    const std::string name = InfoOf(dirs[k], n_loads, n).name;
    const double h = 1e-3 * InfoOf(dirs[k], n_loads, n).scale;
    Values vp = v, vm = v;
    vp[dirs[k]] += h;
    vm[dirs[k]] -= h;
    const Eigen::VectorXd fd = (Evaluate(films, vp, {}).r - Evaluate(films, vm, {}).r) / (2 * h);
    const double scale = e.J.col(k).cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0) << name;
    const double err = (e.J.col(k) - fd).cwiseAbs().maxCoeff() / scale;
    EXPECT_LT(err, 1e-6) << name;  // measured: below 1e-6 (time offset), 1e-8 for the rest
    std::printf("[ jacobian ] %-24s max |autodiff - central| / max |d| = %.2e\n", name.c_str(), err);
  }
}

TEST(FitLayout, OneBlockOfNuisancesPerFilm) {
  // One film: today's names and indices.
  EXPECT_EQ(InfoOf(FilmIndex(kFilmTimeOffset), 0).name, "film_time_offset_s");
  EXPECT_EQ(GlobalFromName("film_theta_bias_deg", 0), model::kNumParams + kFilmThetaBias);
  EXPECT_EQ(NumGlobal(2), model::kNumParams + kNumFilmParams + 6);
  EXPECT_EQ(GlobalFromName("film_time_offset_s[0]", 0), -1);
  // Three films: film 0's block where it was, then films 1 and 2, then loads.
  EXPECT_EQ(FilmIndex(kFilmTimeOffset, 0), FilmIndex(kFilmTimeOffset));
  EXPECT_EQ(InfoOf(FilmIndex(kFilmXOffset, 2), 0, 3).name, "film_x_offset_m[2]");
  EXPECT_EQ(GlobalFromName("film_z_offset_m[1]", 0, 3), FilmIndex(kFilmZOffset, 1));
  EXPECT_EQ(GlobalFromName("film_z_offset_m", 0, 3), -1);
  EXPECT_EQ(FilmOf(FilmIndex(kFilmThetaBias, 2), 3), 2);
  EXPECT_EQ(FilmOf(model::kTI, 3), -1);
  EXPECT_EQ(FilmOf(NumGlobal(0, 3), 3), -1);  // the first load
  EXPECT_EQ(InfoOf(NumGlobal(0, 3), 1, 3).name, "load0_force_x");
  Values v;
  v.other_films.assign(2, kNominalFilm);
  v.loads = {7, 8, 9};
  v[FilmIndex(kFilmXOffset, 2)] = 0.5;
  EXPECT_EQ(v.other_films[1][kFilmXOffset], 0.5);
  EXPECT_EQ(v[NumGlobal(0, 3) + 2], 9);
  EXPECT_EQ(v[FilmIndex(kFilmTimeScale, 0)], 1.0);
}

TEST(JointEvaluation, IsEachFilmsOwnStacked) {
  const std::vector<Film> films = TwoFilms(0.4);
  const Values v = TwoFilmValues();
  const std::vector<int> dirs = {model::kTI, FilmIndex(kFilmTimeOffset, 0), FilmIndex(kFilmXOffset, 1),
                                 FilmIndex(kFilmTimeOffset, 1)};
  const Evaluation joint = Evaluate(films, v, dirs);
  ASSERT_TRUE(joint.sim_ok) << joint.sim_message;
  const Evaluation e0 = Evaluate(films[0], v, dirs), e1 = Evaluate(films[1], v, dirs);
  const int m0 = static_cast<int>(e0.r.size()), m1 = static_cast<int>(e1.r.size());
  ASSERT_EQ(joint.film_rows, (std::vector<int>{0, m0, m0 + m1}));
  EXPECT_EQ(joint.r.head(m0), e0.r);
  EXPECT_EQ(joint.r.tail(m1), e1.r);
  EXPECT_EQ(joint.J.topRows(m0), e0.J);
  EXPECT_EQ(joint.J.bottomRows(m1), e1.J);
  // A film's rows do not move with another film's nuisances, and do with its own.
  EXPECT_EQ(e0.J.col(2).norm(), 0.0);
  EXPECT_EQ(e0.J.col(3).norm(), 0.0);
  EXPECT_GT(e0.J.col(1).norm(), 0.0);
  EXPECT_EQ(e1.J.col(1).norm(), 0.0);
  EXPECT_GT(e1.J.col(2).norm(), 0.0);
  EXPECT_GT(e1.J.col(3).norm(), 0.0);
  // The shared catapult moves both.
  EXPECT_GT(e0.J.col(0).norm(), 0.0);
  EXPECT_GT(e1.J.col(0).norm(), 0.0);
  // The fast film's residuals are small at the truth (its own offset and
  // headwind): the flight condition and the wind are the film's own.
  Values truth = v;
  truth.film[kFilmTimeOffset] = 0.004;
  truth.other_films[0] = kNominalFilm;
  truth.other_films[0][kFilmTimeOffset] = -0.006;
  const Evaluation at_truth = Evaluate(films, truth, {});
  const double rms1 = std::sqrt(at_truth.r.tail(m1).squaredNorm() / m1);
  EXPECT_LT(rms1, 1.2);  // whitened: 1 is the noise
  Film still_air = films[1];
  still_air.wind_mps = 0.0;
  const Evaluation wrong_wind = Evaluate(still_air, truth, {});
  EXPECT_GT(std::sqrt(wrong_wind.r.squaredNorm() / m1), 2 * rms1);
}

TEST(JointEvaluation, JacobianMatchesCentralDifferences) {
  const std::vector<Film> films = TwoFilms(0.5);
  const Values v = TwoFilmValues();
  const std::vector<int> dirs = {model::kTI,
                                 model::kTIDuration,
                                 model::kCAScale,
                                 FilmIndex(kFilmTimeOffset, 0),
                                 FilmIndex(kFilmThetaBias, 0),
                                 FilmIndex(kFilmTimeOffset, 1),
                                 FilmIndex(kFilmTimeScale, 1),
                                 FilmIndex(kFilmZOffset, 1),
                                 FilmIndex(kFilmFrameTilt, 0),
                                 FilmIndex(kFilmZScale, 1)};
  ExpectJacobianMatchesCentralDifferences(films, v, dirs);
}

// A pass takes the narrowest Jet that holds its directions (4, 6 or 8):
// three directions (one Jet<4> pass) against central differences, and the
// same columns of a 14-direction Jacobian (two Jet<8> passes), which differ
// from them by rounding alone.
TEST(JointEvaluation, EveryPassWidthGivesTheSameJacobian) {
  std::vector<Film> films = TwoFilms(0.5);
  films.resize(1);
  Values v = TwoFilmValues();
  v.other_films.clear();
  const std::vector<int> few = {model::kTI, model::kCAScale, FilmIndex(kFilmTimeOffset, 0)};
  ExpectJacobianMatchesCentralDifferences(films, v, few);
  std::vector<int> many = few;
  for (int p : {model::kTIDuration, model::kTII0, model::kTII1, model::kTII2, model::kTII3, model::kTII4,
                model::kDampCD, model::kCmX, model::kCmZ, model::kIy})
    many.push_back(p);
  many.push_back(FilmIndex(kFilmXOffset, 0));
  ASSERT_EQ(many.size(), 14u);
  const Eigen::MatrixXd J_few = Evaluate(films, v, few).J;
  const Eigen::MatrixXd J_many = Evaluate(films, v, many).J;
  for (int k = 0; k < static_cast<int>(few.size()); ++k)
    EXPECT_LE((J_few.col(k) - J_many.col(k)).cwiseAbs().maxCoeff(),
              1e-12 * J_few.col(k).cwiseAbs().maxCoeff())
        << InfoOf(few[k], 0, 1).name;
}

// The fallback's localised loads (diagnose.cc: raised cosines 40 ms wide,
// 20 ms apart): their amplitudes' columns, for pulses that straddle the
// upper rollers leaving and the rail exit (0.10-0.13 s) and one in flight,
// with a model parameter and the time offset beside them.
TEST(FallbackLoads, JacobianMatchesCentralDifferencesAcrossEvents) {
  std::vector<Film> films = TwoFilms(0.5);
  films.resize(1);
  films[0].loads = {{0.08, 0.04}, {0.10, 0.04}, {0.12, 0.04}, {0.30, 0.04}};
  Values v = TwoFilmValues();
  v.other_films.clear();
  v.loads = {40, -20, 15, -30, 10, 8, 25, 30, -12, 5, -5, 3};
  std::vector<int> dirs = {model::kTI, FilmIndex(kFilmTimeOffset, 0)};
  for (int i = 0; i < 12; ++i) dirs.push_back(model::kNumParams + kNumFilmParams + i);
  ExpectJacobianMatchesCentralDifferences(films, v, dirs, 4);
}

// The K-36DM case's four seat targets, seen from the range's tower camera.
digitised::PoseSource FourTargets() {
  digitised::PoseSource pose;
  pose.camera_W = {1.0, 30.0, 8.0};
  const Eigen::Matrix3d R_KW =
      footage::LookAt(Eigen::Vector3d(1.0, 30.0, 8.0), Eigen::Vector3d(1.5, 0.0, 14.2));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) pose.R_KW[3 * i + j] = R_KW(i, j);
  pose.fx_px = pose.fy_px = 1060;
  pose.targets = {{"base_front", {0.40, 0.30, 0.07}},
                  {"base_rear", {-0.04, 0.30, 0.07}},
                  {"back", {-0.03, 0.30, 0.62}},
                  {"head", {-0.03, 0.30, 1.15}}};
  return pose;
}

Eigen::Matrix3d Attitude(double pitch_deg, double roll_deg, double yaw_deg) {
  // Pitch nose up + about -y (the seat's convention: x_es towards +z), then
  // roll about x_es and yaw about z_es in seat axes.
  const double d = M_PI / 180;
  return (Eigen::AngleAxisd(-pitch_deg * d, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

// What the digitiser itself does, written out independently: the targets'
// pixels through a pinhole at the tower, then the (x, z, theta) of C whose
// in-plane seat (targets at y = y_es) projects closest to them, by
// Gauss-Newton on the pixel residuals with numerical derivatives.
Eigen::Vector3d DigitiserPose(const digitised::PoseSource& pose, std::uint32_t mask,
                              const Eigen::Vector3d& p_WC, const Eigen::Matrix3d& R_WS) {
  footage::PinholeCamera cam;
  cam.fx = pose.fx_px;
  cam.fy = pose.fy_px;
  cam.p_WK = Eigen::Vector3d(pose.camera_W[0], pose.camera_W[1], pose.camera_W[2]);
  cam.R_KW = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>(pose.R_KW.data());
  std::vector<Eigen::Vector3d> p_S;
  for (std::size_t k = 0; k < pose.targets.size(); ++k)
    if (mask == 0 || (mask & (1u << k)))
      p_S.emplace_back(pose.targets[k].p_S[0], pose.targets[k].p_S[1], pose.targets[k].p_S[2]);
  std::vector<Eigen::Vector2d> seen;
  for (const auto& p : p_S) seen.push_back(cam.ProjectIdeal(p_WC + R_WS * p));
  auto residuals = [&](const Eigen::Vector3d& s) {
    Eigen::VectorXd r(2 * p_S.size());
    const Eigen::Matrix3d R = Attitude(s.z() * 180 / M_PI, 0, 0);
    for (std::size_t k = 0; k < p_S.size(); ++k)
      r.segment<2>(2 * k) = cam.ProjectIdeal(Eigen::Vector3d(s.x(), 0, s.y()) + R * p_S[k]) - seen[k];
    return r;
  };
  Eigen::Vector3d s(p_WC.x(), p_WC.z(), std::atan2(R_WS(2, 0), R_WS(0, 0)));
  for (int it = 0; it < 20; ++it) {
    const Eigen::VectorXd r0 = residuals(s);
    Eigen::MatrixXd J(r0.size(), 3);
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d sp = s, sm = s;
      sp(j) += 1e-7;
      sm(j) -= 1e-7;
      J.col(j) = (residuals(sp) - residuals(sm)) / 2e-7;
    }
    s += (J.transpose() * J).ldlt().solve(-J.transpose() * r0);
  }
  return s;
}

TEST(ApparentPose, IsTheModelsOwnForASeatThatOnlyPitches) {
  const digitised::PoseSource pose = FourTargets();
  for (double pitch : {16.0, -40.0, 170.0, -250.0}) {
    // Off the plane by 1e-9 m, above the 1e-12 below which the model's own
    // pose is returned without iterating, so that the iterations run.
    const Eigen::Vector3d p_WC(-1.2, 1e-9, 17.5);
    for (std::uint32_t mask : {0u, 0b1011u, 0b0110u}) {
      const PlanarPose<double> seen =
          ApparentPose<double>(pose, mask, p_WC, Attitude(pitch, 0, 0), pitch * M_PI / 180);
      EXPECT_NEAR(seen.x_m, p_WC.x(), 1e-9);
      EXPECT_NEAR(seen.z_m, p_WC.z(), 1e-9);
      EXPECT_NEAR(seen.theta_rad, pitch * M_PI / 180, 1e-9) << pitch;  // unwrapped to the model's turn
    }
  }
}

// Rolled and yawed, the seat's C appears centimetres from where it is; the
// observation model says where, as the digitiser's criterion (pixels,
// solved here to convergence from C, with numerical derivatives) does, to
// a small fraction of a film's noise (0.7 mm, 0.05 deg).
TEST(ApparentPose, ARolledSeatIsSeenWhereTheDigitisersFitPutsIt) {
  const digitised::PoseSource pose = FourTargets();
  double worst_m = 0, worst_deg = 0, least_shift_m = 1e9;
  for (const Eigen::Vector3d& p_WC :
       {Eigen::Vector3d(0.3, 0.0, 2.0), Eigen::Vector3d(-2.0, 0.4, 24.0), Eigen::Vector3d(4.0, -0.3, 12.0)})
    for (double roll : {-8.0, 6.0, 15.0})
      for (std::uint32_t mask : {0u, 0b1101u}) {
        const Eigen::Matrix3d R = Attitude(-30, roll, 0.3 * roll);
        const PlanarPose<double> seen = ApparentPose<double>(pose, mask, p_WC, R, 0.0);
        const Eigen::Vector3d fit = DigitiserPose(pose, mask, p_WC, R);
        worst_m = std::max({worst_m, std::abs(seen.x_m - fit.x()), std::abs(seen.z_m - fit.y())});
        worst_deg = std::max(worst_deg, std::abs(seen.theta_rad - fit.z()) * 180 / M_PI);
        least_shift_m = std::min(least_shift_m, std::hypot(seen.x_m - p_WC.x(), seen.z_m - p_WC.z()));
      }
  std::printf("[ apparent ] against the pixel fit: %.2e m, %.2e deg; C's own shift >= %.3f m\n", worst_m,
              worst_deg, least_shift_m);
  EXPECT_GT(least_shift_m, 0.02);  // what the model without it would miss
  EXPECT_LT(worst_m, 1e-5);
  EXPECT_LT(worst_deg, 1e-3);
}

// The observation model's derivatives, through the simulator, across the
// roll pulse and the other events: autodiff against central differences.
TEST(ApparentPose, JacobianMatchesCentralDifferencesAcrossEvents) {
  std::vector<Film> films(1);
  Film& f = films[0];
  f.case_id = "rolled";
  f.flight = ZeroZero();
  f.seat = &Seat();
  f.record = RecordOf(ZeroZero(), 0.0, 0.0, 0.6, 3);
  f.record.pose = FourTargets();
  for (std::size_t k = 0; k < f.record.samples.size(); k += 3) f.record.samples[k].pose_targets = 0b0111;
  Values v;
  v.model = model::NominalParams(Seat(), 0.0);
  v.model[model::kEffRollImpulse] = 25.0;
  v.film[kFilmTimeOffset] = 0.002;
  SelectSamples(&f, v);
  const std::vector<int> dirs = {model::kEffRollImpulse, model::kTI, model::kCmX,
                                 FilmIndex(kFilmTimeOffset, 0), FilmIndex(kFilmFrameTilt, 0)};
  // Unrolled, the roll's first derivative moves what the film sees, not the
  // model's C and pitch (those move at second order).
  Values unrolled = v;
  unrolled.model[model::kEffRollImpulse] = 0.0;
  Film plain = f;
  plain.record.pose.reset();
  const double seen = Evaluate(f, unrolled, {model::kEffRollImpulse}).J.norm();
  const double own = Evaluate(plain, unrolled, {model::kEffRollImpulse}).J.norm();
  std::printf("[ apparent ] d residuals / d roll impulse at 0: %.3g seen, %.3g of C and pitch\n", seen, own);
  EXPECT_GT(seen, 100 * own);
  ExpectJacobianMatchesCentralDifferences(films, v, dirs);
}

// A pose the plane fit cannot solve (here each sample's mask leaves one
// target, three unknowns from two pixels) fails the run from there, with
// finite residuals and a message, as a run that went non-finite does: NaN
// residuals are what Ceres reports as a broken cost function.
TEST(ApparentPose, APoseThePlaneFitCannotSolveIsAFailedRunNotNaNResiduals) {
  Film f;
  f.case_id = "one target";
  f.flight = ZeroZero();
  f.seat = &Seat();
  f.record = RecordOf(ZeroZero(), 0.0, 0.0, 0.6, 3);
  f.record.pose = FourTargets();
  for (std::size_t k = 0; k < f.record.samples.size(); ++k) f.record.samples[k].pose_targets = 0b0001;
  Values v;
  v.model = model::NominalParams(Seat(), 0.0);
  v.model[model::kEffRollImpulse] = 25.0;  // off the plane: the iterations run
  SelectSamples(&f, v);
  const Evaluation e = Evaluate(f, v, {model::kTI});
  EXPECT_FALSE(e.sim_ok);
  EXPECT_NE(e.sim_message.find("apparent pose"), std::string::npos) << e.sim_message;
  EXPECT_TRUE(e.r.allFinite());
  EXPECT_TRUE(e.J.allFinite());
  // Before the roll the seat is in the plane and seen as it is.
  v.model[model::kEffRollImpulse] = 0.0;
  EXPECT_TRUE(Evaluate(f, v, {model::kTI}).sim_ok);
}

// The Jet passes (up to 8 directions each) give the same Jacobian, to the bit,
// whether they run one after another or side by side; 10 directions per
// film here, so two passes for each.
TEST(JointEvaluation, JacobianIsTheSameOnOneCoreAndOnSeveral) {
  const std::vector<Film> films = TwoFilms(0.5);
  const Values v = TwoFilmValues();
  const std::vector<int> dirs = {model::kTI,
                                 model::kTIDuration,
                                 model::kCAScale,
                                 model::kDampCD,
                                 FilmIndex(kFilmTimeOffset, 0),
                                 FilmIndex(kFilmThetaBias, 0),
                                 FilmIndex(kFilmXOffset, 0),
                                 FilmIndex(kFilmZOffset, 0),
                                 FilmIndex(kFilmFrameTilt, 0),
                                 FilmIndex(kFilmZScale, 0),
                                 FilmIndex(kFilmTimeOffset, 1),
                                 FilmIndex(kFilmZOffset, 1)};
  const int threads = JacobianThreads();
  SetJacobianThreads(1);
  const Evaluation one = Evaluate(films, v, dirs);
  SetJacobianThreads(3);
  const Evaluation three = Evaluate(films, v, dirs);
  SetJacobianThreads(threads);
  ASSERT_TRUE(one.sim_ok && three.sim_ok);
  ASSERT_EQ(one.J.rows(), three.J.rows());
  EXPECT_EQ((one.J - three.J).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(one.J.col(9).cwiseAbs().maxCoeff(), 0.0);  // a column of the second pass is filled
}

TEST(JointFit, RecoversEachFilmsTimeOffsetOnShortRecords) {
  std::vector<Film> films = TwoFilms(0.4);
  Values start;
  start.model = model::NominalParams(Seat(), 0.0);
  start.other_films.assign(1, kNominalFilm);
  const std::vector<int> free = {model::kTI, FilmIndex(kFilmTimeOffset, 0), FilmIndex(kFilmTimeOffset, 1)};
  FitOptions opt;
  const FitResult fit = Fit(films, start, free, opt);
  ASSERT_TRUE(fit.eval.sim_ok);
  EXPECT_EQ(fit.noise_scales.size(), 2u);
  EXPECT_EQ(fit.eval.film_rows.back(), static_cast<int>(fit.eval.r.size()));
  // The truth: 4 ms and -6 ms, the nominal T_I; within 3 sigma.
  std::vector<std::string> names;
  std::vector<double> scales;
  for (int g : free) {
    names.push_back(InfoOf(g, 0, 2).name);
    scales.push_back(InfoOf(g, 0, 2).scale);
  }
  const Uncertainty u = ComputeUncertainty(fit.eval.J, fit.eval.r, names, scales, fit.eval.film_rows);
  const double truth[] = {start.model[model::kTI], 0.004, -0.006};
  for (int k = 0; k < 3; ++k) {
    const double sigma = std::sqrt(u.cov(k, k));
    std::printf("[ joint ] %-22s %.6g +- %.2g (truth %.6g)\n", names[k].c_str(), fit.values[free[k]], sigma,
                truth[k]);
    EXPECT_LE(std::abs(fit.values[free[k]] - truth[k]), 3 * sigma) << names[k];
    EXPECT_LT(sigma, k == 0 ? 0.005 * truth[0] : 2e-4) << names[k];  // a fraction of a frame
  }
  // A film's share of the fit is its rows.
  const FitResult s1 = FilmSlice(fit, 1);
  EXPECT_EQ(s1.eval.r, fit.eval.r.tail(s1.eval.r.size()));
  EXPECT_EQ(s1.noise_scale, fit.noise_scales[1]);
}

// A fit stopped by its iteration limit is carried on to convergence, from
// where it stopped and with the noise it found; a converged one is left as
// it is.
// The catapult and the rocket's profile far off on a 1 s film: the slow
// valley where T_I, t_I and the knots trade off.
std::vector<Film> SlowValley(Values* start, std::vector<int>* free) {
  std::vector<Film> films = OneFilm(1.0, 3, start);
  start->model[model::kTI] *= 1.3;
  start->model[model::kTIDuration] *= 0.7;
  *free = {model::kTI,
           model::kTIDuration,
           model::kDampCD,
           model::kCAScale,
           FilmIndex(kFilmXOffset, 0),
           FilmIndex(kFilmZOffset, 0),
           FilmIndex(kFilmThetaBias, 0)};
  for (int k = 0; k < 5; ++k) {
    start->model[model::kTII0 + k] *= k % 2 ? 0.6 : 1.4;
    free->push_back(model::kTII0 + k);
  }
  return films;
}

TEST(CarryOn, AFitOutOfIterationsIsFinishedWithTheNoiseItFound) {
  Values start;
  std::vector<int> free;
  std::vector<Film> films = SlowValley(&start, &free);
  FitOptions opt;
  opt.max_iterations = 3;
  const FitResult stopped = Fit(films, start, free, opt);
  std::printf("[ carry on ] stopped: %s, %d iterations, cost %.6g\n", stopped.message.c_str(),
              stopped.iterations, stopped.cost);
  ASSERT_TRUE(stopped.eval.sim_ok);
  ASSERT_FALSE(stopped.converged);
  ASSERT_GE(stopped.iterations, opt.max_iterations);  // summed over its noise passes
  const FitResult done = CarryOn(films, stopped, free, opt, 200);
  std::printf("[ carry on ] done: %s, %d iterations, cost %.6g\n", done.message.c_str(), done.iterations,
              done.cost);
  EXPECT_TRUE(done.converged) << done.message;
  EXPECT_LT(done.cost, stopped.cost);
  EXPECT_GT(done.iterations, stopped.iterations);
  EXPECT_EQ(done.noise_scale, stopped.noise_scale);
  // The nominal T_I is the truth: within 2 % once finished.
  const double truth = model::NominalParams(Seat(), 0.0)[model::kTI];
  EXPECT_NEAR(done.values[model::kTI], truth, 0.02 * truth);
  // Already converged: nothing to carry on.
  const FitResult again = CarryOn(films, done, free, opt, 200);
  EXPECT_EQ(again.iterations, done.iterations);
  EXPECT_EQ(again.cost, done.cost);
}

// A series' noise (EstimateNoise at 5 samples, 10 ms at 500 fps): white
// unit noise is scale 1 with no correlation; AR(1) noise of correlation
// 0.5 from sample to sample is its whole scale with correlations 0.5, 0.25,
// ... at lags 1-4 (each 1 - variogram(h) / variogram(5), so a little
// under: 0.48, 0.23, ...).
TEST(EstimateNoise, IsTheWholeNoiseAndItsCorrelationOverTheLagsBelowTheOneMeasured) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  std::vector<double> white, ar;
  double u = n01(rng);
  for (int i = 0; i < 20000; ++i) {
    white.push_back(n01(rng));
    u = 0.5 * u + std::sqrt(0.75) * n01(rng);
    ar.push_back(u);
  }
  const NoiseEstimate w = EstimateNoise(white, 5), a = EstimateNoise(ar, 5);
  EXPECT_NEAR(w.scale, 1.0, 0.03);
  EXPECT_NEAR(a.scale, 1.0, 0.03);
  ASSERT_EQ(w.correlation.size(), 4u);
  ASSERT_EQ(a.correlation.size(), 4u);
  for (int h = 1; h <= 4; ++h) {
    EXPECT_LT(w.correlation[h - 1], 0.05) << h;
    EXPECT_NEAR(a.correlation[h - 1], std::pow(0.5, h), 0.06) << h;
  }
  // Lag 1: no lags below it, the scale of neighbouring differences, which
  // sees only half the AR(1) noise's variance.
  EXPECT_TRUE(EstimateNoise(ar, 1).correlation.empty());
  EXPECT_NEAR(EstimateNoise(ar, 1).scale, std::sqrt(0.5), 0.03);
  // Too short to tell.
  EXPECT_EQ(EstimateNoise(std::vector<double>(10, 1.0), 5).scale, 0.0);
}

// A 1.4 s 0-0 record at 500 fps (noise AR(1) `rho` from frame to frame),
// its stated sigmas `stated(t)` times the truth's, fitted with T_I and t_I
// free and the noise re-estimated; `films` keeps the film as the fit left it.
FitResult FitWithStatedSigmas(std::vector<Film>* films, unsigned seed, double rho,
                              const std::function<double(double)>& stated) {
  films->assign(1, Film{});
  Film& film = (*films)[0];
  film.flight = ZeroZero();
  film.record = RecordOf(ZeroZero(), 0.0, 0.0, 1.4, seed, nullptr, rho);
  for (digitised::Sample& s : film.record.samples) {
    const double k = stated(s.t_s);
    s.sigma_x_m *= k;
    s.sigma_z_m *= k;
    s.sigma_theta_deg *= k;
  }
  film.seat = &Seat();
  Values start;
  start.model = model::NominalParams(Seat(), 0.0);
  SelectSamples(&film, start);
  return Fit(*films, start, {model::kTI, model::kTIDuration}, FitOptions());
}

// The noise a fit re-estimates is the film's whole per-frame noise when the
// error is correlated over a few frames (AR(1), 0.5 from frame to frame at
// 500 fps; the digitiser's error on the oracle's films is so correlated):
// differences of neighbouring frames would see half its variance (a scale
// of 0.35), differences 10 ms apart see it all. The records' sigmas are
// stated twice the truth, so the scale found is the noise's, 0.5, and the
// correlation at lag 1 the noise's, 0.5; white noise, the same scale and
// none.
TEST(NoiseScale, IsTheWholeNoiseWhenTheErrorIsCorrelatedOverAFewFrames) {
  std::vector<Film> films;
  const FitResult fit = FitWithStatedSigmas(&films, 1, 0.5, [](double) { return 2.0; });
  ASSERT_TRUE(fit.eval.sim_ok);
  for (int c = 0; c < 3; ++c) {
    std::printf("[ noise    ] AR(1) 0.5, channel %d: scale %.3f (truth 0.5), lag-1 correlation %.2f\n", c,
                fit.noise_scale[c], fit.noise_correlation[c].empty() ? 0.0 : fit.noise_correlation[c][0]);
    EXPECT_NEAR(fit.noise_scale[c], 0.5, 0.05) << c;
    ASSERT_EQ(fit.noise_correlation[c].size(), 4u) << c;
    EXPECT_NEAR(fit.noise_correlation[c][0], 0.5, 0.12) << c;
  }
  // White noise: the same scale, and no correlation.
  const FitResult white = FitWithStatedSigmas(&films, 1, 0.0, [](double) { return 2.0; });
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(white.noise_scale[c], 0.5, 0.05) << c;
    ASSERT_EQ(white.noise_correlation[c].size(), 4u) << c;
    EXPECT_LT(white.noise_correlation[c][0], 0.15) << c;
  }
}

// A film's noise along it (EstimateNoiseShape at 5 samples, 500 fps, 1.5
// s: seven blocks of 0.2 s). Stated sigmas that follow the noise, white or
// AR(1) 0.5, are left as they are: the test's level is kNoiseShapeP a
// channel, and its spread is the theory's, which is wider than the blocks'
// own (0.13 / 0.16 of a log scale for AR(1) 0.5, 0.12 / 0.13 white).
TEST(NoiseShape, StatedSigmasThatFollowTheNoiseAreLeftAsTheyAre) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  std::vector<double> t;
  for (int i = 0; i < 750; ++i) t.push_back(i / 500.0);
  int varies_white = 0, varies_ar = 0;
  const int records = 400;
  for (int k = 0; k < records; ++k) {
    std::vector<double> white, ar;
    double u = n01(rng);
    for (std::size_t i = 0; i < t.size(); ++i) {
      white.push_back(n01(rng));
      u = 0.5 * u + std::sqrt(0.75) * n01(rng);
      ar.push_back(u);
    }
    const NoiseShape w = EstimateNoiseShape(t, white, 5, EstimateNoise(white, 5).correlation);
    const NoiseShape a = EstimateNoiseShape(t, ar, 5, EstimateNoise(ar, 5).correlation);
    ASSERT_EQ(w.factor.size(), 7u);
    varies_white += w.varies;
    varies_ar += a.varies;
  }
  std::printf("[ noise along ] stated sigmas right: %d (white) and %d (AR(1) 0.5) of %d taken as varying\n",
              varies_white, varies_ar, records);
  // Under 0.001 expected of each; 4 would be 1 %.
  EXPECT_LE(varies_white, 4);
  EXPECT_LE(varies_ar, 4);
}

// Where the stated sigmas do not follow the noise (the noise falls to a
// quarter of what they say after 0.8 s, as on a seat whose digitiser counts
// its planar fit's misfit as noise), the blocks' factors are the noise's,
// and a missed impulse (a ramp of 20 sigma per 10 ms from 0.5 s, which
// first differences would take for noise) leaves no trace.
TEST(NoiseShape, IsTheNoiseAlongTheFilmWhereTheStatedSigmasAreOffAndNotAMissedImpulse) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  std::vector<double> t, v, ramp;
  double u = n01(rng);
  for (int i = 0; i < 750; ++i) {
    t.push_back(i / 500.0);
    u = 0.5 * u + std::sqrt(0.75) * n01(rng);
    v.push_back((t.back() < 0.8 ? 1.0 : 0.25) * u);
    ramp.push_back(u + (t.back() > 0.5 ? 2000.0 * (t.back() - 0.5) : 0.0));
  }
  const NoiseShape shape = EstimateNoiseShape(t, v, 5, EstimateNoise(v, 5).correlation);
  ASSERT_TRUE(shape.varies);
  ASSERT_EQ(shape.factor.size(), 7u);
  std::printf("[ noise along ] statistic %.0f (critical %.1f); factors", shape.statistic, shape.critical);
  for (double f : shape.factor) std::printf(" %.2f", f);
  std::printf("\n");
  // Blocks wholly before and after 0.8 s (0-0.2-0.4-0.6-0.8 | 1.0-1.2-1.5 s):
  // a ratio of 4 between them, within 20 %.
  const double before = std::cbrt(shape.factor[0] * shape.factor[1] * shape.factor[2]);
  const double after = std::sqrt(shape.factor[5] * shape.factor[6]);
  EXPECT_NEAR(before / after, 4.0, 0.8);
  const NoiseShape missed = EstimateNoiseShape(t, ramp, 5, EstimateNoise(ramp, 5).correlation);
  EXPECT_FALSE(missed.varies) << missed.statistic << " of " << missed.critical;
  // Too short to measure along: under three blocks.
  EXPECT_FALSE(EstimateNoiseShape({t.begin(), t.begin() + 200}, {v.begin(), v.begin() + 200}, 5, {}).varies);
}

// A fit whose record's stated sigmas are right until 0.7 s and four times
// the noise after: the fit takes the noise along the film, so its whitened
// residuals are the noise's in both parts (their RMS 1 within 15 %), where
// one film-wide scale would leave them at ~1.6 and ~0.4.
TEST(NoiseScale, FollowsTheNoiseAlongTheFilmWhereTheStatedSigmasDoNot) {
  std::vector<Film> films;
  const FitResult fit = FitWithStatedSigmas(&films, 3, 0.5, [](double t) { return t > 0.7 ? 4.0 : 1.0; });
  ASSERT_TRUE(fit.eval.sim_ok);
  ASSERT_FALSE(fit.noise_profile.Empty());
  for (int c = 0; c < 3; ++c) {
    double ss[2] = {0, 0};
    int n[2] = {0, 0};
    for (std::size_t k = 0; k < films[0].used.size(); ++k) {
      const double t = films[0].record.samples[films[0].used[k]].t_s;
      if (std::abs(t - 0.7) < 0.2) continue;  // the blocks across the change
      const int part = t > 0.7;
      ss[part] += fit.eval.r(3 * k + c) * fit.eval.r(3 * k + c);
      ++n[part];
    }
    const double before = std::sqrt(ss[0] / n[0]), after = std::sqrt(ss[1] / n[1]);
    std::printf("[ noise along ] channel %d: whitened RMS %.2f before 0.5 s, %.2f after 0.9 s\n", c, before, after);
    EXPECT_NEAR(before, 1.0, 0.15) << c;
    EXPECT_NEAR(after, 1.0, 0.15) << c;
  }
}

// A step catapult (the seat's rise 0) fitted with its rise free, from the
// prior's 5 ms and from the seat's 0 (below the fit's bound; Ceres starts
// it on the bound):
// each ends with the rise on the bound, a step but for RK4's first stage,
// and the rest fitted to the noise. (The fit stopping short at 0 that the
// bound is for does not happen on this film; OracleFilm.AStepCatapult-
// IsFittedToTheFilmsNoise holds it on the record where it did.)
TEST(CatapultRise, AStepIsFittedOnTheRisesBoundWithTheRestFitted) {
  EXPECT_EQ(InfoOf(model::kCatapultRise, 0).lower, kCatapultRiseFitLower_s);
  Values start;
  std::vector<Film> films = OneFilm(0.6, 5, &start);
  start.model[model::kCatapultRise] = 0.005;
  start.model[model::kTI] *= 1.03;
  const std::vector<int> free = {model::kTI, model::kTIDuration, model::kCatapultRise,
                                 model::kCatapultExitPush};
  const double truth = model::NominalParams(Seat(), 0.0)[model::kTI];
  for (const double rise0 : {0.005, 0.0}) {
    start.model[model::kCatapultRise] = rise0;
    const FitResult fit = Fit(films, start, free, FitOptions());
    const int n = static_cast<int>(fit.eval.r.size());
    std::vector<std::string> names;
    std::vector<double> scales;
    for (int g : free) {
      names.push_back(InfoOf(g, 0).name);
      scales.push_back(InfoOf(g, 0).scale);
    }
    const double sigma = std::sqrt(ComputeUncertainty(fit.eval.J, fit.eval.r, names, scales).cov(0, 0));
    std::printf("[ rise     ] from %g s: %s, %d iterations: rise %.2g s, T_I %.1f +- %.0f N (truth %.0f), chi2/n "
                "%.3f\n",
                rise0, fit.message.c_str(), fit.iterations, fit.values[model::kCatapultRise],
                fit.values[model::kTI], sigma, truth, 2 * fit.cost / n);
    EXPECT_TRUE(fit.converged) << fit.message;
    EXPECT_NEAR(fit.values[model::kCatapultRise], kCatapultRiseFitLower_s, 1e-9);
    EXPECT_LT(2 * fit.cost / n, 1.2);  // at the noise
    EXPECT_LE(std::abs(fit.values[model::kTI] - truth), 3 * sigma);
  }
}

// The stall rule: the last kStallSteps successful steps together lowered
// the cost by less than the rule's amount.
TEST(Stalled, WhenTheLastStepsTogetherLowerTheCostByLessThanTheRule) {
  std::vector<double> costs;
  for (std::size_t k = 0; k <= kStallSteps; ++k) costs.push_back(1100.0 - 2e-4 * k);
  EXPECT_FALSE(Stalled(costs, 1e-3));  // 2e-3 together: beyond a rule of 1e-3 ...
  EXPECT_TRUE(Stalled(costs, 3e-3));   // ... within one of 3e-3
  EXPECT_FALSE(Stalled(costs, 0.0));   // 0: no stall rule
  costs.pop_back();                    // fewer steps than the rule counts
  EXPECT_FALSE(Stalled(costs, 1.0));
  // Only the last steps count: a fast start does not hide a stall.
  costs = {2000.0, 1500.0};
  for (std::size_t k = 0; k <= kStallSteps; ++k) costs.push_back(1100.0 - 1e-5 * k);
  EXPECT_TRUE(Stalled(costs, 1e-3));
}

// A film whose pitch damping is three times the strongest C_D allows:
// the fit presses C_D on its upper bound.
std::vector<Film> DampingBeyondItsBound(Values* start, std::vector<int>* free) {
  std::vector<Film> films = OneFilm(1.5, 3, start);
  model::ParamVector<double> truth = start->model;
  truth[model::kDampCD] = 30;
  films[0].record = RecordOf(ZeroZero(), 0.0, 0.0, 1.5, 3, &truth);
  *free = {model::kTI,
           model::kDampCD,
           model::kCAScale,
           model::kCNScale,
           FilmIndex(kFilmXOffset, 0),
           FilmIndex(kFilmZOffset, 0),
           FilmIndex(kFilmThetaBias, 0)};
  return films;
}

// Held there once the first solve runs out of iterations, the fit
// converges, at a cost no higher than the same fit without the hold.
TEST(Solve, AParameterPressedOnItsBoundIsHeldThereAndTheFitConverges) {
  Values start;
  std::vector<int> free;
  std::vector<Film> films = DampingBeyondItsBound(&start, &free);
  FitOptions held, plain;
  plain.hold_pressed_bounds = false;
  std::vector<Film> films_plain = films;
  const FitResult with = Fit(films, start, free, held);
  const FitResult without = Fit(films_plain, start, free, plain);
  std::printf("[ held ] %s, %d iterations, cost %.8g, C_D %g\n", with.message.c_str(), with.iterations,
              with.cost, with.values[model::kDampCD]);
  std::printf("[ held ] without: %s, %d iterations, cost %.8g, C_D %g\n", without.message.c_str(),
              without.iterations, without.cost, without.values[model::kDampCD]);
  EXPECT_EQ(with.values[model::kDampCD], 10.0);
  EXPECT_TRUE(with.converged) << with.message;
  EXPECT_FALSE(without.converged) << without.message;
  EXPECT_LE(with.cost, without.cost);
}

// The same crawl along the bound, the hold off: a stall rule coarse enough
// for it ends the fit as converged, stalled, before its iteration limit,
// where the fit without the rule runs to the limit.
TEST(Stalled, ACrawlEndsConvergedAsStalledBeforeTheLimit) {
  Values start;
  std::vector<int> free;
  std::vector<Film> films = DampingBeyondItsBound(&start, &free);
  FitOptions rule, none;
  rule.hold_pressed_bounds = none.hold_pressed_bounds = false;
  rule.stall_cost = 10.0;
  none.stall_cost = 0;
  std::vector<Film> films_none = films;
  const FitResult with = Fit(films, start, free, rule);
  const FitResult without = Fit(films_none, start, free, none);
  std::printf("[ stalled ] with a rule of %g: %s, %d iterations, cost %.8g\n", rule.stall_cost,
              with.message.c_str(), with.iterations, with.cost);
  std::printf("[ stalled ] without: %s, %d iterations, cost %.8g\n", without.message.c_str(),
              without.iterations, without.cost);
  ASSERT_FALSE(without.converged) << without.message;
  EXPECT_TRUE(with.converged) << with.message;
  EXPECT_EQ(with.message.rfind("Stalled", 0), 0u) << with.message;
  EXPECT_LT(with.iterations, without.iterations);
}

// A run that goes non-finite is a failed run: finite residuals the
// optimiser backs off from, not NaN it would take for a cost (a Latin
// hypercube start far from any seat picked such a start as its best).
TEST(Evaluate, ARunThatGoesNonFiniteIsAFailedRun) {
  Values v;
  const std::vector<Film> films = OneFilm(1.5, 3, &v);
  ASSERT_TRUE(Evaluate(films, v, {}).sim_ok);
  // Where a Latin hypercube start of `identify --free-forms --multistart 2`
  // went: a seat of 1.3 kg m^2 in pitch with its centre of mass 0.29 m aft.
  const std::vector<std::pair<int, double>> start = {{model::kPilotMass, 52.738973643184835},
                                                     {model::kSeatMass, 193.49443415723601},
                                                     {model::kIx, 82.78995546408007},
                                                     {model::kIy, 1.3075185493285844},
                                                     {model::kIz, 14.656113851532792},
                                                     {model::kCmX, -0.2936821570480256},
                                                     {model::kCmZ, 0.1410364906788527},
                                                     {model::kChuteFill, 73.18060488847783},
                                                     {model::kChuteShape, -0.07220809609306489},
                                                     {model::kDampCD, 2.6262198922478626},
                                                     {model::kTI, 31414.05149622284},
                                                     {model::kTIDuration, 0.10087584331778209},
                                                     {model::kCatapultRise, 0.010519575430021886},
                                                     {model::kCatapultExitPush, 1.0462347938045207},
                                                     {model::kTII0, 45676.250313195924},
                                                     {model::kTII0 + 1, 36719.36053775383},
                                                     {model::kTII0 + 2, 24201.319171265455},
                                                     {model::kTII0 + 3, 12109.33062003007},
                                                     {model::kTII0 + 4, 24338.286899915667},
                                                     {model::kCAScale, 1.8437108860729525},
                                                     {model::kCmScale, 2.245666698938434},
                                                     {model::kCmOffset, 0.2430568223618445}};
  for (const auto& [p, value] : start) v.model[p] = value;
  const Evaluation e = Evaluate(films, v, {model::kTI});
  EXPECT_FALSE(e.sim_ok);
  EXPECT_FALSE(e.sim_message.empty());
  EXPECT_TRUE(e.r.allFinite());
  EXPECT_TRUE(e.J.allFinite());
}

// Multistart's contract: never worse than the nominal start alone, its
// residuals finite, every start counted (one the solver cannot evaluate
// is counted and skipped; no start here is one: the guard that keeps a
// non-finite run from being taken for a cost is the test above's).
TEST(Multistart, EndsNoWorseThanTheNominalStartAndCountsEveryStart) {
  Values start;
  std::vector<Film> films = OneFilm(1.5, 4, &start);
  std::vector<int> free = {model::kIy, model::kCmX, model::kCmZ, model::kTI, model::kTIDuration};
  for (int k = 0; k < 5; ++k) free.push_back(model::kTII0 + k);
  FitOptions opt;
  opt.max_iterations = 20;
  const FitResult one = Fit(films, start, free, opt);
  opt.multistart = 8;
  const FitResult many = Fit(films, start, free, opt);
  std::printf("[ multistart ] one start: cost %.6g; 9 starts: cost %.6g, %d agreed\n", one.cost, many.cost,
              many.starts_agreed);
  ASSERT_TRUE(many.eval.sim_ok) << many.message;
  EXPECT_TRUE(many.eval.r.allFinite());
  EXPECT_LE(many.cost, one.cost * (1 + 1e-6));
  EXPECT_EQ(many.starts, 9);
}

TEST(Covariance, IndependentRecordsEachKeepTheirOwnAutocorrelation) {
  // Coloured residuals (AR(1), 0.8) on a random Jacobian.
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  const int m = 3 * 300, p = 3;
  Eigen::MatrixXd J(m, p);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < p; ++j) J(i, j) = n01(rng) + (j == 0 ? std::sin(i * 0.01) : 0.0);
  Eigen::VectorXd r(m);
  double ar[3] = {0, 0, 0};
  for (int i = 0; i < m; ++i) r(i) = ar[i % 3] = 0.8 * ar[i % 3] + 0.6 * n01(rng);
  const std::vector<std::string> names = {"a", "b", "c"};
  const std::vector<double> scales = {1, 1, 1};
  const Uncertainty one = ComputeUncertainty(J, r, names, scales);
  const Uncertainty seg = ComputeUncertainty(J, r, names, scales, {0, m});
  EXPECT_EQ(one.cov, seg.cov);
  // The same record twice, as two independent records: half the variance,
  // exactly, for the white and the coloured covariance alike.
  Eigen::MatrixXd J2(2 * m, p);
  J2 << J, J;
  Eigen::VectorXd r2(2 * m);
  r2 << r, r;
  const Uncertainty two = ComputeUncertainty(J2, r2, names, scales, {0, m, 2 * m});
  EXPECT_NEAR((two.cov_raw - 0.5 * one.cov_raw).norm() / one.cov_raw.norm(), 0, 1e-10);
  EXPECT_NEAR((two.cov - 0.5 * one.cov).norm() / one.cov.norm(), 0, 1e-10);
  EXPECT_GT(one.cov(0, 0), 1.5 * one.cov_raw(0, 0));  // the colour counts
}

TEST(Covariance, APriorDeterminesWhatTheFilmCannot) {
  // Column c has no effect on the data: alone it is undetermined; with a
  // prior of sd 2e-4 it is determined, its sigma the prior's, and the others
  // keep theirs.
  std::mt19937 rng(5);
  std::normal_distribution<double> n01;
  const int m = 3 * 200, p = 3;
  Eigen::MatrixXd J(m, p);
  for (int i = 0; i < m; ++i) {
    J(i, 0) = n01(rng);
    J(i, 1) = n01(rng);
    J(i, 2) = 0;
  }
  Eigen::VectorXd r(m);
  for (int i = 0; i < m; ++i) r(i) = n01(rng);
  const std::vector<std::string> names = {"a", "b", "c"};
  const std::vector<double> scales = {1, 1, 1e-5};
  const Uncertainty none = ComputeUncertainty(J, r, names, scales);
  EXPECT_EQ(none.determined[2], 0);
  EXPECT_EQ(none.cut, (std::vector<char>{0, 0, 1})) << "c's direction is cut: no sigma";
  Eigen::MatrixXd prior = Eigen::MatrixXd::Zero(1, p);
  prior(0, 2) = 1 / 2e-4;
  const Uncertainty with = ComputeUncertainty(J, r, names, scales, {}, prior);
  EXPECT_EQ(with.determined[2], 1);
  EXPECT_EQ(with.cut, (std::vector<char>{0, 0, 0}));
  EXPECT_NEAR(std::sqrt(with.cov(2, 2)), 2e-4, 1e-9);
  EXPECT_NEAR(with.cov(0, 0), none.cov(0, 0), 1e-12);
}

TEST(Covariance, AWeakDirectionIsUndeterminedOnlyWhereItsSigmaExceedsTheScale) {
  // Column b is 1e4 times weaker than column a, so it forms a near-null
  // direction of the scaled Jacobian whatever its scale. Its sigma is
  // 1 / |b| ~ 0.04 in its own units: determined when its scale (what the
  // parameter needs to be known to) is 1, undetermined when it is 0.01.
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  const int m = 3 * 200, p = 2;
  Eigen::MatrixXd J(m, p);
  Eigen::VectorXd r(m);
  for (int i = 0; i < m; ++i) {
    J(i, 0) = 1e4 * n01(rng);
    J(i, 1) = n01(rng);
    r(i) = n01(rng);
  }
  const std::vector<std::string> names = {"a", "b"};
  const Uncertainty coarse = ComputeUncertainty(J, r, names, {1, 1});
  const double sigma_b = std::sqrt(coarse.cov(1, 1));
  EXPECT_GT(sigma_b, 0.02);
  EXPECT_LT(sigma_b, 0.08);
  EXPECT_EQ(coarse.determined[0], 1);
  EXPECT_EQ(coarse.determined[1], 1);
  EXPECT_TRUE(coarse.undetermined.empty());
  const Uncertainty fine = ComputeUncertainty(J, r, names, {1, 0.01});
  EXPECT_NEAR(std::sqrt(fine.cov(1, 1)), sigma_b, 1e-6 * sigma_b);  // the scale does not move the sigma
  EXPECT_EQ(fine.determined[1], 0);
  ASSERT_EQ(fine.undetermined.size(), 1u);
  EXPECT_EQ(fine.undetermined[0].names, std::vector<std::string>{"b"});
}

TEST(Covariance, ASlowlyVaryingErrorWidensWhatTheModelWouldFollow) {
  // Three offsets (one per channel) on white noise of unit sd. A stated
  // error of sd 0.5 common to a whole channel (correlation time far longer
  // than the record) adds its variance, 0.25, to that channel's offset; the
  // same sd with no correlation adds only 0.25 / n, as more white noise.
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  const int n = 400, m = 3 * n, p = 3;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, p);
  Eigen::VectorXd r(m);
  for (int i = 0; i < m; ++i) {
    J(i, i % 3) = 1;
    r(i) = n01(rng);
  }
  const std::vector<std::string> names = {"dx", "dz", "dth"};
  const std::vector<double> scales = {1, 1, 1};
  const Uncertainty none = ComputeUncertainty(J, r, names, scales);
  CorrelatedError sys;
  sys.sd = Eigen::VectorXd::Constant(m, 0.5);
  for (int i = 0; i < m; ++i) sys.t_s.push_back(0.002 * (i / 3));
  sys.tau_s = 1e6;
  const Uncertainty common = ComputeUncertainty(J, r, names, scales, {}, {}, &sys);
  sys.tau_s = 1e-9;
  const Uncertainty white = ComputeUncertainty(J, r, names, scales, {}, {}, &sys);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(common.cov(k, k) - none.cov(k, k), 0.25, 1e-3);
    EXPECT_NEAR(white.cov(k, k) - none.cov(k, k), 0.25 / n, 1e-6);
    EXPECT_EQ(common.cov_raw(k, k), none.cov_raw(k, k));  // the white-noise covariance is untouched
  }
}

// A prior against the film: the film's own value and sigma recovered from
// the posterior's (precisions add) and their distance from the prior's mean.
// A case worked by hand: the film alone says 3 sqrt(2) +- 1 and the prior
// 0 +- 1; with equal precisions the posterior is their mean, 3/sqrt(2) +-
// 1/sqrt(2), and the film is 3 sqrt(2) / sqrt(1 + 1) = 3 sigma from the
// prior. A prior the fit sits on (the film agreeing) is 0 sigma away.
TEST(CheckPriors, SaysHowFarTheFilmPutsAParameterFromItsPrior) {
  IdentifyOutcome out;
  out.nominal.free = {model::kTI, model::kCAScale};
  out.nominal.values.model[model::kTI] = 3 / std::sqrt(2.0);
  out.nominal.values.model[model::kCAScale] = 1.0;
  out.nominal.priors = {{model::kTI, 0.0, 1.0}, {model::kCAScale, 1.0, 0.05}};
  out.uncertainty.cov = Eigen::Vector2d(0.5, 0.01 * 0.01).asDiagonal();
  const std::vector<PriorCheck> c = CheckPriors(out);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].name, "T_I_N");
  EXPECT_NEAR(c[0].sigma, 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(c[0].conflict_sigma, 3.0, 1e-12);
  EXPECT_NEAR(c[1].conflict_sigma, 0.0, 1e-12);
  // A prior on a parameter that is not free is not checked.
  out.nominal.free = {model::kCAScale};
  out.uncertainty.cov = Eigen::MatrixXd::Constant(1, 1, 0.01 * 0.01);
  EXPECT_EQ(CheckPriors(out).size(), 1u);
}

// A free parameter the fit left on a bound is said in the verdict, with the
// bound and its unit; one inside its range is not.
TEST(VerdictAtBounds, NamesEachFreeParameterOnABound) {
  FitResult fit;
  fit.values.model = model::NominalParams(Seat(), 0.0);
  fit.free = {model::kDampCD, model::kTI, model::kCAScale, model::kTII0};
  EXPECT_EQ(VerdictAtBounds(fit, 1), "");
  fit.values.model[model::kDampCD] = 10.0;
  fit.values.model[model::kCAScale] = 0.2;
  fit.values.model[model::kTII0] = 80000.0 - 1e-4;  // within the optimiser's round-off of it
  EXPECT_EQ(VerdictAtBounds(fit, 1),
            " C_D at its upper bound 10: the model is compensating for something."
            " CA_scale at its lower bound 0.2: the model is compensating for something."
            " T_II_0_N at its upper bound 80000 N: the model is compensating for something.");
  // Not free: not the fit's doing, not said.
  fit.free = {model::kTI};
  EXPECT_EQ(VerdictAtBounds(fit, 1), "");
}

// A parameter on a bound whose 95 % interval is wider than its range (C_D on
// a 0-0 film, whose eq. 37 moment is a few N m) is said as one the film does
// not place, not as strain; with a sigma that places it, it is strain.
TEST(VerdictAtBounds, AParameterTheFilmDoesNotPlaceIsNotStrain) {
  FitResult fit;
  fit.values.model = model::NominalParams(Seat(), 0.0);
  fit.free = {model::kDampCD, model::kCAScale};
  fit.values.model[model::kDampCD] = 10.0;
  fit.values.model[model::kCAScale] = 0.2;
  Uncertainty u;
  u.cov = Eigen::Vector2d(14.0 * 14.0, 0.05 * 0.05).asDiagonal();
  u.cut = {0, 0};
  EXPECT_EQ(VerdictAtBounds(fit, 1, &u),
            " C_D ended at its upper bound 10, but this film does not place it within its range 0 to 10 "
            "(sigma 14)."
            " CA_scale at its lower bound 0.2: the model is compensating for something.");
  u.cov(0, 0) = 0.5 * 0.5;
  EXPECT_EQ(VerdictAtBounds(fit, 1, &u).find("C_D at its upper bound 10: the model is compensating"), 0u + 1);
  // A cut direction has no sigma: said as strain, as without `u`.
  u.cov(0, 0) = 14.0 * 14.0;
  u.cut = {1, 0};
  EXPECT_EQ(VerdictAtBounds(fit, 1, &u), VerdictAtBounds(fit, 1));
}

// The open forms are said as the physics they stand for; a step catapult and
// one that vents at rail exit sit on their terms' lower bounds, and those
// bounds are forms, not a model compensating.
TEST(VerdictAtBounds, FormsAtTheirNaturalBoundsAreSaidAsPhysics) {
  FitResult fit;
  fit.values.model = model::NominalParams(Seat(), 0.0);
  fit.free = {model::kCatapultRise, model::kCatapultExitPush, model::kChuteShape};
  fit.values.model[model::kCatapultRise] = 0.0;
  fit.values.model[model::kCatapultExitPush] = 0.0;
  fit.values.model[model::kChuteShape] = -1.1;
  EXPECT_EQ(VerdictAtBounds(fit, 1), "");
  EXPECT_EQ(
      FormsFitted(fit),
      " Open forms as fitted: the catapult's force rose as a step; it stopped pushing at rail exit; the "
      "parachutes inflated along an earlier curve than the model's smoothstep.");
  fit.values.model[model::kCatapultRise] = 0.0052;
  fit.values.model[model::kCatapultExitPush] = 0.84;
  fit.values.model[model::kChuteShape] = 0.0;
  EXPECT_EQ(
      FormsFitted(fit),
      " Open forms as fitted: the catapult's force rose with a 5.2 ms time constant; after rail exit it "
      "pushed at 84 % until t_I (a stroke that ends before t_I).");
  // The rise's shape, freed: at either end of its range a form, not strain.
  fit.free.push_back(model::kCatapultRiseShape);
  fit.values.model[model::kCatapultRiseShape] = 1.0;
  EXPECT_EQ(VerdictAtBounds(fit, 1), "");
  EXPECT_NE(FormsFitted(fit).find(
                "the catapult's force rose S-shaped, as a linear ramp over 10.4 ms would (third-order, 5.2 ms)"),
            std::string::npos)
      << FormsFitted(fit);
  fit.values.model[model::kCatapultRiseShape] = 0.5;
  EXPECT_NE(FormsFitted(fit).find("a 5.2 ms time constant, 50 % of the way from first-order to S-shaped"),
            std::string::npos)
      << FormsFitted(fit);
  fit.values.model[model::kCatapultRiseShape] = 0.0;
  fit.free.pop_back();
  // At its upper bound the push is strain again.
  fit.values.model[model::kCatapultExitPush] = 1.5;
  EXPECT_NE(VerdictAtBounds(fit, 1).find("catapult_exit_push at its upper bound"), std::string::npos);
  // The push alone names the catapult itself.
  fit.free = {model::kCatapultExitPush};
  fit.values.model[model::kCatapultExitPush] = 0.0;
  EXPECT_EQ(FormsFitted(fit), " Open forms as fitted: the catapult stopped pushing at rail exit.");
  fit.free = {model::kTI};
  EXPECT_EQ(FormsFitted(fit), "");
  // T_II's knots moved: said in ms of the burn (0.4 s), those within 2 ms left out.
  fit.free = {model::kTIIKnot1Shift, model::kTIIKnot2Shift, model::kTIIKnot3Shift};
  fit.values.model[model::kTIIDuration] = 0.4;
  fit.values.model[model::kTIIKnot1Shift] = -0.02;
  fit.values.model[model::kTIIKnot2Shift] = 0.004;
  fit.values.model[model::kTIIKnot3Shift] = 0.03;
  EXPECT_EQ(FormsFitted(fit),
            " Open forms as fitted: T_II's profile kinked at other times than its table's (knot 1 -8 ms, "
            "knot 3 +12 ms).");
  // Its bow towards the spline through them: a form at either end of its range.
  fit.free = {model::kTIISmooth};
  fit.values.model[model::kTIISmooth] = 1.0;
  EXPECT_EQ(VerdictAtBounds(fit, 1), "");
  EXPECT_EQ(FormsFitted(fit),
            " Open forms as fitted: T_II ran along the smooth curve through its knots (a cubic spline), not "
            "straight between.");
  fit.values.model[model::kTIISmooth] = 0.4;
  EXPECT_EQ(FormsFitted(fit),
            " Open forms as fitted: T_II ran 40 % of the way from straight between its knots to the cubic spline "
            "through them.");
  fit.values.model[model::kTIISmooth] = 0.0;
  EXPECT_EQ(VerdictAtBounds(fit, 1), "");
  EXPECT_EQ(FormsFitted(fit), "");
}

// The priors a nominal fit carries: the parachutes' shape and filling
// distance as the nominal model's nuisance priors (means from the seat),
// a seat value's tolerance (`sd`) on a freed parameter, and --prior over
// both.
TEST(NominalPriors, NuisanceSeatToleranceAndCommandLine) {
  IdentifyRequest req;
  req.case_id = "priors";
  req.seat = Seat();
  req.seat.sd[model::kPilotMass] = 2.0;
  req.seat.sd[model::kSeatMass] = 3.0;  // not freed: no prior
  req.flight = ZeroZero();
  req.declared_wind_mps = 0.0;
  req.record = RecordOf(ZeroZero(), 0.0, 0.0, 0.5, 7);
  req.diagnose = false;
  req.free_chute_law = true;
  EXPECT_EQ(DefaultFree(false).size() + 2, DefaultFree(false, true).size());
  req.free = DefaultFree(false, true);
  req.free.push_back("m_pilot_kg");
  req.priors.push_back({"chute_fill_m", 25.0, 4.0});
  const IdentifyOutcome out = Identify(req);
  auto prior_of = [&](int g) -> std::optional<std::pair<double, double>> {
    for (const Prior& p : out.nominal.priors)
      if (p.global == g) return std::make_pair(p.mean, p.sd);
    return std::nullopt;
  };
  ASSERT_TRUE(prior_of(model::kChuteShape));
  EXPECT_EQ(*prior_of(model::kChuteShape), std::make_pair(0.0, kChuteShapePriorSd));
  ASSERT_TRUE(prior_of(model::kPilotMass));
  EXPECT_EQ(*prior_of(model::kPilotMass), std::make_pair(78.0, 2.0));
  ASSERT_TRUE(prior_of(model::kChuteFill));
  EXPECT_EQ(*prior_of(model::kChuteFill), std::make_pair(25.0, 4.0));
  EXPECT_FALSE(prior_of(model::kSeatMass));
  int n_fill = 0;
  for (const Prior& q : out.nominal.priors) n_fill += q.global == model::kChuteFill;
  EXPECT_EQ(n_fill, 1);
}

// --free-forms: the default set, every open form's terms and each seat value
// with a tolerance, under their priors; the catapult's rise (a step in the
// seat) starts at its prior's mean, where it has a derivative.
TEST(NominalPriors, FreeFormsAddsTheFormTermsAndTheTolerancedSeatValues) {
  IdentifyRequest req;
  req.case_id = "forms";
  req.seat = Seat();
  req.seat.sd[model::kIy] = 1.0;
  req.flight = ZeroZero();
  req.declared_wind_mps = 0.0;
  req.record = RecordOf(ZeroZero(), 0.0, 0.0, 0.5, 7);
  req.diagnose = false;
  req.free_forms = true;
  EXPECT_EQ(DefaultFree(false).size() + FormTerms().size(), DefaultFree(false, false, true).size());
  const IdentifyOutcome out = Identify(req);
  auto is_free = [&](int g) {
    return std::find(out.nominal.free.begin(), out.nominal.free.end(), g) != out.nominal.free.end();
  };
  for (int g : {model::kChuteShape, model::kChuteFill, model::kCatapultRise, model::kCatapultExitPush,
                model::kCmOffset, model::kCmScale, model::kIy, model::kTI})
    EXPECT_TRUE(is_free(g)) << model::ParamInfos()[g].name;
  EXPECT_FALSE(is_free(model::kIx));
  auto prior_of = [&](int g) -> std::optional<std::pair<double, double>> {
    for (const Prior& p : out.nominal.priors)
      if (p.global == g) return std::make_pair(p.mean, p.sd);
    return std::nullopt;
  };
  ASSERT_TRUE(prior_of(model::kCatapultRise));
  EXPECT_EQ(*prior_of(model::kCatapultRise),
            std::make_pair(kCatapultRisePriorMean_s, kCatapultRisePriorSd_s));
  ASSERT_TRUE(prior_of(model::kCatapultExitPush));
  EXPECT_EQ(*prior_of(model::kCatapultExitPush), std::make_pair(1.0, kCatapultExitPushPriorSd));
  ASSERT_TRUE(prior_of(model::kCmOffset));
  EXPECT_EQ(*prior_of(model::kCmOffset), std::make_pair(0.0, kCmOffsetFormsPriorSd));
  ASSERT_TRUE(prior_of(model::kCmScale));
  EXPECT_EQ(*prior_of(model::kCmScale), std::make_pair(1.0, kCmScaleFormsPriorSd));
  ASSERT_TRUE(prior_of(model::kIy));
  EXPECT_EQ(*prior_of(model::kIy), std::make_pair(req.seat.values[model::kIy], 1.0));
  // The record is the paper's step catapult: the fit takes the rise from its 5 ms start to near 0.
  EXPECT_LT(out.nominal.values.model[model::kCatapultRise], 0.002);
}

}  // namespace
}  // namespace ejectid::identify
