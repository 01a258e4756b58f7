#pragma once
// Definition of Simulate<T>; included by simulator.cc (double) and by
// identify/ (its Jet), which instantiate it.

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "model/simulator.h"

namespace ejectid::model {
namespace internal {

enum class TimeEventKind {
  kStage1Out,
  kStage2Out,
  kHeadrest,
  kHeadrestPulseEnd,
  kSeparation,
  kChuteInflation,
  kRollPulseEnd,
  kExtraOn,
  kExtraOff,
  kKnot,  // a kink of the T_II profile: steps end there, nothing switches
  // A step boundary of the catapult's rise (AddRiseSteps): where its force
  // overcomes the rails' stops (a kink of the seat's acceleration) and the
  // short steps that resolve a fast rise; nothing switches.
  kRiseStep
};

template <typename T>
struct TimeEvent {
  T t;
  TimeEventKind kind;
  int index = -1;
  bool done = false;  // applied (or at or before t = 0, where the initial mode holds)
};

template <typename T>
RunFrame<T> MakeFrame(const ParamVector<T>& p, const Flight& flight) {
  using std::cos;
  using std::sin;
  RunFrame<T> f;
  const double gamma = (flight.pitch_deg - flight.alpha_deg) * kDegToRad;
  f.v_ap_W = Vec3<T>(T(flight.speed_mps * std::cos(gamma)), T(0), T(flight.speed_mps * std::sin(gamma)));
  f.R_WA =
      RotationPitchUp<T>(T(flight.pitch_deg * kDegToRad)) * RotationBank<T>(T(flight.bank_deg * kDegToRad));
  // eq. 6: the seat's pitch at rest is the aircraft's plus phi_es.
  f.R_WS0 = f.R_WA * RotationPitchUp<T>(p[kSeatAngle] * kDegToRad);
  f.e_rail_W = f.R_WS0.col(2);
  f.n_W = f.R_WS0.col(1);
  f.wind_W = Vec3<T>(-p[kWind], T(0), p[kEffVerticalWind]);
  const T phi = p[kNozzleAngle] * kDegToRad;
  f.thrust2_dir_S = Vec3<T>(sin(phi), T(0), cos(phi));
  f.hr_pulse_start = p[kHeadrestTime];
  f.roll_pulse_start = T(0);
  f.mass = MassModel<T>(p);
  f.d_es4 = p[kDes] * p[kDes] * p[kDes] * p[kDes];
  f.chute_drag_area = p[kSp] * p[kCxp] * (T(1) + p[kEffChuteDrag]);
  f.chute_spread = p[kEffChuteSpread] / p[kChuteFill];
  f.chute_shape = FillShapeCoefficients(p[kChuteShape]);
  f.thrust2 = MakeThrust2Profile(p);
  // Paper's h_p (from the launch centre of mass, y right, z down) to ours.
  const Vec3<T> c0(p[kCmX], T(0), p[kCmZ]);
  for (int k = 0; k < 2; ++k) {
    const double side = k == 0 ? -1.0 : 1.0;
    f.chute_C_S[k] = c0 + Vec3<T>(p[kChuteX], side * p[kChuteY], -p[kChuteZ]);
  }
  return f;
}

template <typename T>
struct Rk4Step {
  State<T> x1;
  State<T> k[4];
};

// The step h may be a double when T is a Jet (a step with no derivative).
template <typename D, typename T, typename H>
Rk4Step<T> StepRk4(const D& deriv, const T& t, const State<T>& x, const H& h) {
  // Each stage constructed from its value, not default-constructed and
  // assigned: a default Jet is zeroed first.
  const State<T> k0 = deriv(t, x);
  const State<T> k1 = deriv(t + 0.5 * h, State<T>(x + (0.5 * h) * k0));
  const State<T> k2 = deriv(t + 0.5 * h, State<T>(x + (0.5 * h) * k1));
  const State<T> k3 = deriv(t + h, State<T>(x + h * k2));
  return Rk4Step<T>{x + (h / 6.0) * (k0 + 2.0 * k1 + 2.0 * k2 + k3), {k0, k1, k2, k3}};
}

// Third-order continuous extension of classical RK4 at theta in [0, 1].
template <typename T, typename H>
State<T> DenseRk4(const State<T>& x0, const Rk4Step<T>& s, const H& h, const T& th) {
  const T th2 = th * th, th3 = th2 * th;
  const T b1 = th - 1.5 * th2 + (2.0 / 3.0) * th3;
  const T b23 = th2 - (2.0 / 3.0) * th3;
  const T b4 = -0.5 * th2 + (2.0 / 3.0) * th3;
  return x0 + h * (b1 * s.k[0] + b23 * (s.k[1] + s.k[2]) + b4 * s.k[3]);
}

template <typename T>
bool AllFinite(const State<T>& x) {
  for (int i = 0; i < kStateSize; ++i) {
    const double v = ValuePart(x(i));
    if (!std::isfinite(v) || std::abs(v) > 1e8) return false;
  }
  return true;
}

// State events, located in T: the rail travel s crossing a length, and the
// pilot reaching the ground.
enum class StateEvent { kNone, kUpperRollers, kChutes, kRailExit, kGround };

// The time events known at ignition; those at or before t = 0 count as done
// (the initial mode holds them).
template <typename T>
std::vector<TimeEvent<T>> InitialTimeEvents(const ParamVector<T>& p, const std::vector<ExtraLoad<T>>& extra) {
  std::vector<TimeEvent<T>> events;
  events.push_back({p[kTIDuration], TimeEventKind::kStage1Out});
  events.push_back({p[kTIDuration] + p[kTIIDuration], TimeEventKind::kStage2Out});
  events.push_back({p[kHeadrestTime], TimeEventKind::kHeadrest});
  events.push_back({p[kHeadrestTime] + kEffectPulse_s, TimeEventKind::kHeadrestPulseEnd});
  events.push_back({p[kSeparationTime], TimeEventKind::kSeparation});
  for (std::size_t i = 0; i < extra.size(); ++i) {
    events.push_back({extra[i].t_start_s, TimeEventKind::kExtraOn, static_cast<int>(i)});
    events.push_back(
        {extra[i].t_start_s + extra[i].duration_s, TimeEventKind::kExtraOff, static_cast<int>(i)});
  }
  for (std::size_t k = 1; k + 1 < kThrust2Knots.size(); ++k)
    events.push_back({p[kTIDuration] + Thrust2Knot(p, static_cast<int>(k)) * p[kTIIDuration], TimeEventKind::kKnot});
  for (TimeEvent<T>& e : events) e.done = ValuePart(e.t) <= 1e-12;
  return events;
}

// One run of Simulate<T>: its inputs, the integrator's state between steps
// (t, x, the mode, the pending time events) and the result being filled.
template <typename T>
class Simulation {
 public:
  Simulation(const SeatDefinition& def, const ParamVector<T>& p, const Flight& flight,
             const std::vector<ExtraLoad<T>>& extra, const std::vector<T>& sample_times,
             const SimOptions& options)
      : def_(def),
        p_(p),
        flight_(flight),
        extra_(extra),
        sample_times_(sample_times),
        options_(options),
        frame_(MakeFrame(p, flight)),
        time_events_(InitialTimeEvents(p, extra)),
        R_last_(frame_.R_WS0) {
    result_.samples.reserve(sample_times.size());
    mode_.extra.assign(extra.size(), 0);
    for (std::size_t i = 0; i < extra.size(); ++i)
      if (ValuePart(extra[i].t_start_s) <= 0 && ValuePart(extra[i].t_start_s + extra[i].duration_s) > 0)
        mode_.extra[i] = 1;
  }

  SimResult<T> Run() {
    if (!ParametersFinite()) return std::move(result_);
    AddRiseSteps();
    SampleBeforeIgnition();
    StepOutcome outcome = StepOutcome::kGoOn;
    while (outcome == StepOutcome::kGoOn && ValuePart(t_) < options_.t_end_s) outcome = Step();
    if (outcome == StepOutcome::kFailed) return std::move(result_);
    SampleAtEnd();
    return std::move(result_);
  }

 private:
  enum class StepOutcome { kGoOn, kLanded, kFailed };

  // One RK4 step, shortened to end on the next time or state event, with the
  // samples inside it and the events at its end. Only the steps cut by an
  // event carry a derivative in their length: the others are taken with a
  // double one, which halves the Jet products of the stage sums.
  StepOutcome Step() {
    T h = NextStepSize();
    Rk4Step<T> step = IsConstant(h) ? StepRk4(DerivativeFunction(), t_, x_, ValuePart(h))
                                    : StepRk4(DerivativeFunction(), t_, x_, h);
    const StateEvent hit = LocateStateEvent(&step, &h);
    SampleWithin(step, h);
    x_ = step.x1;
    t_ = t_ + h;
    if (!AllFinite(x_)) {
      Fail(SimStatus::kDiverged, "the simulation diverged (non-finite or runaway state)");
      return StepOutcome::kFailed;
    }
    ApplyStateEvent(hit);
    ApplyDueTimeEvents();
    if ((mode_.phase == Phase::kRails || mode_.phase == Phase::kRotation) && !mode_.stage1 &&
        ValuePart(x_(1)) <= 0) {
      Fail(SimStatus::kStuckOnRails, "the seat never left the rails (catapult burnt out)");
      return StepOutcome::kFailed;
    }
    if (hit == StateEvent::kGround || (mode_.phase == Phase::kDescent && options_.stop_at_ground &&
                                       flight_.altitude_m + ValuePart(x_(2)) <= 0)) {
      Record(kEventGround, t_);
      return StepOutcome::kLanded;
    }
    return StepOutcome::kGoOn;
  }

  // A catapult whose force rises from 0 (catapult_rise_s > 0) leaves the
  // seat held by the rails' stops until its push along them turns positive,
  // where the seat's acceleration has a kink. A step ends there, so that the
  // run is smooth in the parameters that move it (the rise's time and shape,
  // the masses, T_I). Found in double by bisection on the push at rest, then
  // one Newton step in T for its derivatives; none when the seat moves from
  // ignition or is still held at t_I.
  void AddRiseSteps() {
    if (!(ValuePart(p_[kCatapultRise]) > 0) || mode_.phase != Phase::kRails) return;
    auto push = [this](const T& t) {
      DerivativeOutputs<T> out;
      Derivative(t, x_, &out);
      return out.rail_push;
    };
    const double t_I = ValuePart(p_[kTIDuration]);
    double lo = 0, hi = std::min(t_I, 0.5 * options_.step_s);
    if (ValuePart(push(T(1e-9))) >= 0) return;  // moves from ignition
    while (ValuePart(push(T(hi))) < 0) {
      lo = hi;
      hi *= 2;
      if (hi >= t_I) return;  // still held when the catapult burns out
    }
    for (int i = 0; i < 60 && hi - lo > 1e-13; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ValuePart(push(T(mid))) < 0 ? lo : hi) = mid;
    }
    const double t_r = 0.5 * (lo + hi), dt = 1e-7 * std::max(t_r, 1e-6);
    const double slope = (ValuePart(push(T(t_r + dt))) - ValuePart(push(T(t_r - dt)))) / (2 * dt);
    if (!(slope > 0)) return;
    const T release = T(t_r) - push(T(t_r)) / slope;
    time_events_.push_back({release, TimeEventKind::kRiseStep});
    // A rise faster than the step is resolved by steps of tau / 2 over
    // 5 tau from the release, so that a short rise tends to the step it
    // approaches: RK4 over an unresolved rise would drop its first stage's
    // push (a jump at tau -> 0).
    const T& tau = p_[kCatapultRise];
    if (0.5 * ValuePart(tau) < options_.step_s)
      for (int k = 1; k <= 10; ++k)
        if (ValuePart(release) + 0.5 * k * ValuePart(tau) < t_I)
          time_events_.push_back({release + 0.5 * k * tau, TimeEventKind::kRiseStep});
  }

  bool ParametersFinite() {
    for (int i = 0; i < kNumParams; ++i)
      if (!std::isfinite(ValuePart(p_[i]))) {
        result_.status = SimStatus::kDiverged;
        result_.message = "parameter " + std::string(ParamInfos()[i].name) + " is not finite";
        return false;
      }
    return true;
  }

  // ---- Phase derivatives ----

  State<T> Derivative(const T& t, const State<T>& x, DerivativeOutputs<T>* out = nullptr) const {
    if (mode_.phase == Phase::kDescent) return DescentDerivative(p_, frame_, flight_, x, out);
    return SeatDerivative(def_, p_, frame_, flight_, extra_, mode_, t, x, out);
  }
  auto DerivativeFunction() const {
    return [this](const T& t, const State<T>& x) { return Derivative(t, x); };
  }

  // ---- Step size and event location ----

  // The nominal step, cut to end on the next pending time event.
  T NextStepSize() const {
    int next = -1;
    for (std::size_t i = 0; i < time_events_.size(); ++i) {
      if (time_events_[i].done) continue;
      if (next < 0 || ValuePart(time_events_[i].t) < ValuePart(time_events_[next].t))
        next = static_cast<int>(i);
    }
    T h = T(std::min(options_.step_s, options_.t_end_s - ValuePart(t_)));
    if (next >= 0 && ValuePart(time_events_[next].t) <= ValuePart(t_) + ValuePart(h) + 1e-12)
      h = time_events_[next].t - t_;
    return h;
  }

  // The witness g(x), which rises through 0 at the event, and dg/dt.
  T Witness(StateEvent ev, const State<T>& x) const {
    switch (ev) {
      case StateEvent::kUpperRollers:
        return x(0) - p_[kL1];
      case StateEvent::kChutes:
        return x(0) - p_[kLp];
      case StateEvent::kGround:
        return -(flight_.altitude_m + x(2));
      default:
        return x(0) - p_[kRailLength];
    }
  }
  T WitnessRate(StateEvent ev, const State<T>& x) const {
    return ev == StateEvent::kGround ? T(-x(5)) : x(1);
  }

  std::vector<StateEvent> PossibleStateEvents() const {
    std::vector<StateEvent> events;
    if (mode_.phase == Phase::kDescent) {
      if (options_.stop_at_ground) events.push_back(StateEvent::kGround);
      return events;
    }
    if (mode_.phase == Phase::kFree) return events;
    if (mode_.phase == Phase::kRails) events.push_back(StateEvent::kUpperRollers);
    if (!chutes_released_) events.push_back(StateEvent::kChutes);
    events.push_back(StateEvent::kRailExit);
    return events;
  }

  // The earliest witness changing sign over the step, and where, linearly,
  // as a fraction of the step.
  StateEvent EarliestCrossing(const State<T>& x1, double* fraction) const {
    StateEvent hit = StateEvent::kNone;
    for (StateEvent ev : PossibleStateEvents()) {
      const double g0 = ValuePart(Witness(ev, x_));
      const double g1 = ValuePart(Witness(ev, x1));
      if (g0 < 0 && g1 >= 0) {
        const double frac = g0 / (g0 - g1);
        // Coinciding crossings: rail exit handles the others with it.
        if (frac < *fraction - 1e-9 || (std::abs(frac - *fraction) <= 1e-9 && ev == StateEvent::kRailExit)) {
          *fraction = frac;
          hit = ev;
        }
      }
    }
    return hit;
  }

  // Shortens `step` (of length *h) to end on its earliest state event: Newton
  // on the witness g(t + h*), in T, so the event time carries its derivatives.
  StateEvent LocateStateEvent(Rk4Step<T>* step, T* h) const {
    double fraction = 2.0;
    const StateEvent hit = EarliestCrossing(step->x1, &fraction);
    if (hit == StateEvent::kNone) return hit;
    T h_star = *h * fraction;
    for (int it = 0; it < 4; ++it) {
      const Rk4Step<T> trial = StepRk4(DerivativeFunction(), t_, x_, h_star);
      h_star = h_star - Witness(hit, trial.x1) / WitnessRate(hit, trial.x1);
      if (ValuePart(h_star) < 0) h_star = T(0);
    }
    *step = StepRk4(DerivativeFunction(), t_, x_, h_star);
    *h = h_star;
    return hit;
  }

  // ---- State hand-over between phases, and the events that switch loads ----

  void ApplyStateEvent(StateEvent hit) {
    if (hit == StateEvent::kUpperRollers) {
      mode_.phase = Phase::kRotation;  // eps = 0, d eps/dt = 0 already
      Record(kEventUpperRollers, t_);
    } else if (hit == StateEvent::kChutes) {
      ReleaseChutes();
    } else if (hit == StateEvent::kRailExit) {
      if (mode_.phase == Phase::kRails) {
        mode_.phase = Phase::kRotation;  // l1 == l: both leave at once
        Record(kEventUpperRollers, t_);
      }
      HandOverToFreeFlight();
    }
  }

  // Rail exit: (s, ds/dt, eps, d eps/dt) become the free body's state.
  void HandOverToFreeFlight() {
    const Mat3<T> R = SeatRotation(frame_, mode_, x_);
    const T deps = x_(3);
    State<T> y = State<T>::Zero();
    y.template segment<3>(0) = frame_.v_ap_W * t_ + x_(0) * frame_.e_rail_W;
    y.template segment<3>(3) = frame_.v_ap_W + x_(1) * frame_.e_rail_W;
    y.template segment<4>(6) = RotationToQuaternion(R);
    y(11) = deps;  // w_S = (0, d eps/dt, 0)
    y(13) = x_(13);
    x_ = y;
    mode_.phase = Phase::kFree;
    Record(kEventRailExit, t_);
    if (!chutes_released_) ReleaseChutes();  // l_p == l
    mode_.roll_pulse = true;
    frame_.roll_pulse_start = t_;
    time_events_.push_back({t_ + kEffectPulse_s, TimeEventKind::kRollPulseEnd});
  }

  // Seat-man separation: the pilot's point mass takes the centre of mass's
  // position and velocity.
  void HandOverToDescent(const T& t_event) {
    DerivativeOutputs<T> out;
    Derivative(t_, x_, &out);
    const Vec3<T> w_W = out.R_WS * Vec3<T>(x_.template segment<3>(10));
    State<T> y = State<T>::Zero();
    y.template segment<3>(0) = out.p_WG;
    y.template segment<3>(3) = out.v_WC + w_W.cross(out.R_WS * out.mass.c_S);
    x_ = y;
    mode_.phase = Phase::kDescent;
    mode_.chutes = false;
    Record(kEventSeparation, t_event);
  }

  // The rods release the parachutes now; inflation starts after the delay.
  void ReleaseChutes() {
    chutes_released_ = true;
    Record(kEventChutes, t_);
    const T start = t_ + p_[kChuteDelay] + p_[kEffChuteDelay];
    if (ValuePart(start) <= ValuePart(t_)) {
      // Inflation began (t - start) ago: its air path so far keeps the
      // derivative with respect to the delay.
      mode_.chutes = true;
      x_(13) = (t_ - start) * Derivative(t_, x_)(13);
    } else {
      time_events_.push_back({start, TimeEventKind::kChuteInflation});
    }
  }

  // Every time event now due, in time order: also one that a step ending on
  // a state event passed by a hair (a load switched at the rail exit, found
  // there by Newton), which would otherwise never be applied.
  void ApplyDueTimeEvents() {
    while (true) {
      int due = -1;
      for (std::size_t i = 0; i < time_events_.size(); ++i)
        if (!time_events_[i].done && ValuePart(time_events_[i].t) <= ValuePart(t_) + 1e-12 &&
            (due < 0 || ValuePart(time_events_[i].t) < ValuePart(time_events_[due].t)))
          due = static_cast<int>(i);
      if (due < 0) return;
      time_events_[due].done = true;
      const TimeEvent<T> e = time_events_[due];
      ApplyTimeEvent(e);
    }
  }

  void ApplyTimeEvent(const TimeEvent<T>& e) {
    switch (e.kind) {
      case TimeEventKind::kStage1Out:
        mode_.stage1 = false;
        mode_.stage2 = true;
        Record(kEventStage1Out, e.t);
        break;
      case TimeEventKind::kStage2Out:
        mode_.stage2 = false;
        mode_.stage2_done = true;
        Record(kEventStage2Out, e.t);
        break;
      case TimeEventKind::kHeadrest:
        if (mode_.phase == Phase::kDescent) break;
        mode_.headrest_gone = true;
        mode_.hr_pulse = true;
        frame_.hr_pulse_start = e.t;
        Record(kEventHeadrest, e.t);
        break;
      case TimeEventKind::kHeadrestPulseEnd:
        mode_.hr_pulse = false;
        break;
      case TimeEventKind::kRollPulseEnd:
        mode_.roll_pulse = false;
        break;
      case TimeEventKind::kChuteInflation:
        mode_.chutes = true;
        break;
      case TimeEventKind::kExtraOn:
        mode_.extra[e.index] = 1;
        break;
      case TimeEventKind::kExtraOff:
        mode_.extra[e.index] = 0;
        break;
      case TimeEventKind::kKnot:
      case TimeEventKind::kRiseStep:
        break;
      case TimeEventKind::kSeparation:
        if (mode_.phase == Phase::kFree) HandOverToDescent(e.t);  // still on the rails: ignored
        break;
    }
  }

  // ---- Output sampling ----

  // Frames before ignition: the seat at rest in the moving aircraft.
  void SampleBeforeIgnition() {
    while (next_sample_ < sample_times_.size() && ValuePart(sample_times_[next_sample_]) < 0) {
      AddSample(sample_times_[next_sample_], x_);
      ++next_sample_;
    }
  }

  // The samples in [t, t + h), and at t + h on the run's last step, from the
  // step's continuous extension.
  void SampleWithin(const Rk4Step<T>& step, const T& h) {
    const T t1 = t_ + h;
    const bool last = ValuePart(t1) >= options_.t_end_s - 1e-12;
    while (next_sample_ < sample_times_.size()) {
      const double ts = ValuePart(sample_times_[next_sample_]);
      if (ts > ValuePart(t1) || (ts == ValuePart(t1) && !last)) break;
      const T th = ValuePart(h) > 0 ? (sample_times_[next_sample_] - t_) / h : T(0);
      AddSample(sample_times_[next_sample_],
                IsConstant(h) ? DenseRk4(x_, step, ValuePart(h), th) : DenseRk4(x_, step, h, th));
      ++next_sample_;
    }
  }

  // Samples at exactly the end time.
  void SampleAtEnd() {
    while (next_sample_ < sample_times_.size() &&
           std::abs(ValuePart(sample_times_[next_sample_]) - ValuePart(t_)) < 1e-12) {
      AddSample(sample_times_[next_sample_], x_);
      ++next_sample_;
    }
  }

  // The sampled pose and velocity come from the kinematics alone; the
  // derivative (for the loads) only when they are asked for. The sample is
  // filled where it is stored (a Jet default-constructed is zeroed first).
  void AddSample(const T& t, const State<T>& x) {
    Sample<T>& s = result_.samples.emplace_back();
    s.t_s = t;
    s.phase = mode_.phase;
    if (mode_.phase == Phase::kDescent) {
      s.p_WC = x.template segment<3>(0);  // the pilot
      s.p_WG = s.p_WC;
      s.v_WG = x.template segment<3>(3);
      // Phase IV does not model the pilot's attitude: the seat's last one stands in.
      s.R_WS = R_last_;
    } else {
      const SeatKinematics<T> k = SeatKinematicsAt(frame_, mode_, t, x);
      s.p_WC = k.p_WC;
      s.p_WG = k.p_WC + k.r_CG_W;
      s.R_WS = k.R_WS;
      s.v_WG = k.v_WC + (k.R_WS * k.w_S).cross(k.r_CG_W);
      R_last_ = k.R_WS;
    }
    s.theta_rad = UnwrappedPitch(s.R_WS);
    if (options_.loads) {
      DerivativeOutputs<T> out;
      if (mode_.phase == Phase::kDescent)
        DescentDerivative(p_, frame_, flight_, x, &out);
      else
        SeatDerivative(def_, p_, frame_, flight_, extra_, mode_, t, x, &out);
      AddLoads(t, out.specific_force_S, &s);
    }
  }

  // The spec's pitch, unwrapped: the seat may tumble past +-180 deg.
  T UnwrappedPitch(const Mat3<T>& R_WS) {
    using std::atan2;
    T theta = atan2(R_WS(2, 0), R_WS(0, 0));
    if (have_theta_) {
      const double jump = ValuePart(theta) - ValuePart(theta_prev_);
      theta -= 2.0 * M_PI * std::round(jump / (2.0 * M_PI));
    }
    theta_prev_ = theta;
    have_theta_ = true;
    return theta;
  }

  // Specific force in g and the distance of G from the nearer fin tip.
  void AddLoads(const T& t, const Vec3<T>& specific_force_S, Sample<T>* s) const {
    s->nx_g = specific_force_S(0) / kG0;
    s->nz_g = specific_force_S(2) / kG0;
    const Vec3<T> c0 = frame_.v_ap_W * t;
    const Vec3<T> left = c0 + frame_.R_WA * def_.aircraft.fin_tip_left_m.cast<T>();
    const Vec3<T> right = c0 + frame_.R_WA * def_.aircraft.fin_tip_right_m.cast<T>();
    const T dl = (s->p_WG - left).norm(), dr = (s->p_WG - right).norm();
    s->fin_distance_m = ValuePart(dl) < ValuePart(dr) ? dl : dr;
  }

  void Fail(SimStatus status, const std::string& what) {
    std::ostringstream msg;
    msg << what << " at t = " << ValuePart(t_) << " s in phase " << static_cast<int>(mode_.phase);
    result_.status = status;
    result_.message = msg.str();
  }
  void Record(const char* name, const T& when) { result_.events.push_back({name, when}); }

  const SeatDefinition& def_;
  const ParamVector<T>& p_;
  const Flight& flight_;
  const std::vector<ExtraLoad<T>>& extra_;
  const std::vector<T>& sample_times_;
  const SimOptions& options_;
  RunFrame<T> frame_;  // its pulse start times are set by the events
  Mode mode_;
  std::vector<TimeEvent<T>> time_events_;
  bool chutes_released_ = false;
  State<T> x_ = State<T>::Zero();
  T t_ = T(0);
  std::size_t next_sample_ = 0;  // into sample_times_
  T theta_prev_ = T(0);          // the last sample's pitch, for unwrapping
  bool have_theta_ = false;
  Mat3<T> R_last_;  // the last seat attitude sampled
  SimResult<T> result_;
};

}  // namespace internal

template <typename T>
SimResult<T> Simulate(const SeatDefinition& def, const ParamVector<T>& p, const Flight& flight,
                      const std::vector<ExtraLoad<T>>& extra, const std::vector<T>& sample_times,
                      const SimOptions& options) {
  return internal::Simulation<T>(def, p, flight, extra, sample_times, options).Run();
}

}  // namespace ejectid::model
