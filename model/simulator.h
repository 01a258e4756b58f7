#pragma once
// One integrator for all four phases: fixed-step classical RK4 whose steps
// end exactly on the time events (burn-outs, headrest, separation, pulses)
// and on state events located as zero crossings (upper rollers leave at
// s = l1, parachutes at s = l_p, rail exit at s = l) by Newton iterations
// computed in T, so derivatives of event times with respect to the
// parameters flow through. Samples at T-valued times come from the RK4
// stages' third-order continuous extension.

#include <string>
#include <vector>

#include "model/dynamics.h"

namespace ejectid::model {

// The RK4 step every caller uses unless it has a reason not to. Against a
// 0.05 ms reference it keeps the sampled position within 1 mm and the pitch
// within 0.01 deg with a margin of more than 300 (simulator_test's
// EveryCallersStepHoldsTheAccuracyBudget measures it); events are located,
// not snapped, so they do not depend on it.
inline constexpr double kDefaultStep_s = 2e-3;

struct SimOptions {
  double step_s = kDefaultStep_s;  // RK4 step, s
  double t_end_s = 2.0;            // the run stops here at the latest
  bool stop_at_ground = true;      // in phase IV, when the pilot lands
  bool loads = false;              // fill n_x, n_z, fin distance at samples
};

template <typename T>
struct Sample {
  T t_s;
  Phase phase;
  Vec3<T> p_WC;  // point C (phase IV: the pilot)
  Mat3<T> R_WS;
  T theta_rad;   // spec's pitch, not wrapped
  Vec3<T> v_WG;  // centre of mass velocity
  Vec3<T> p_WG;
  T nx_g = T(0), nz_g = T(0);  // specific force along x_es, z_es, in g
  T fin_distance_m = T(0);
};

template <typename T>
struct Event {
  std::string name;
  T t_s;
};
// A run's events in the order they happened.
using EventTimes = std::vector<Event<double>>;

enum class SimStatus { kOk, kDiverged, kStuckOnRails };

template <typename T>
struct SimResult {
  std::vector<Sample<T>> samples;  // one per requested time that was reached
  std::vector<Event<T>> events;
  SimStatus status = SimStatus::kOk;
  std::string message;  // with the time and phase on failure
};

// Simulates a run from ignition. `sample_times` must be non-decreasing by
// value; times before 0 give the seat at rest in the moving aircraft, times
// past the end of the run are not sampled (result.samples is shorter).
template <typename T>
SimResult<T> Simulate(const SeatDefinition& def, const ParamVector<T>& p, const Flight& flight,
                      const std::vector<ExtraLoad<T>>& extra, const std::vector<T>& sample_times,
                      const SimOptions& options);

// Convenience in double: the default parameters of a seat definition with
// a headwind.
ParamVector<double> NominalParams(const SeatDefinition& def, double wind_mps);

// Event names, as written to events.csv.
inline constexpr const char* kEventUpperRollers = "upper_rollers_leave";
inline constexpr const char* kEventChutes = "parachutes_deploy";
inline constexpr const char* kEventRailExit = "rail_exit";
inline constexpr const char* kEventStage1Out = "stage1_burnout";
inline constexpr const char* kEventStage2Out = "stage2_burnout";
inline constexpr const char* kEventHeadrest = "headrest_jettison";
inline constexpr const char* kEventSeparation = "seat_man_separation";
inline constexpr const char* kEventGround = "ground";

}  // namespace ejectid::model
