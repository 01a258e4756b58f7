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
  kStage1Out, kStage2Out, kHeadrest, kHeadrestPulseEnd, kSeparation,
  kChuteInflation, kRollPulseEnd, kExtraOn, kExtraOff,
  kKnot  // a kink of the T_II profile: steps end there, nothing switches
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
  f.v_ap_W = Vec3<T>(T(flight.speed_mps * std::cos(gamma)), T(0),
                     T(flight.speed_mps * std::sin(gamma)));
  f.R_WA = RotationPitchUp<T>(T(flight.pitch_deg * kDegToRad)) *
           RotationBank<T>(T(flight.bank_deg * kDegToRad));
  // eq. 6: the seat's pitch at rest is the aircraft's plus phi_es.
  f.R_WS0 = f.R_WA * RotationPitchUp<T>(p[kSeatAngle] * kDegToRad);
  f.e_rail_W = f.R_WS0.col(2);
  f.n_W = f.R_WS0.col(1);
  f.wind_W = Vec3<T>(-p[kWind], T(0), p[kEffVerticalWind]);
  f.hr_pulse_start = p[kHeadrestTime];
  f.roll_pulse_start = T(0);
  return f;
}

template <typename T>
struct Rk4Step {
  State<T> x1;
  State<T> k[4];
};

template <typename D, typename T>
Rk4Step<T> StepRk4(const D& deriv, const T& t, const State<T>& x, const T& h) {
  Rk4Step<T> s;
  s.k[0] = deriv(t, x);
  s.k[1] = deriv(t + 0.5 * h, State<T>(x + (0.5 * h) * s.k[0]));
  s.k[2] = deriv(t + 0.5 * h, State<T>(x + (0.5 * h) * s.k[1]));
  s.k[3] = deriv(t + h, State<T>(x + h * s.k[2]));
  s.x1 = x + (h / 6.0) * (s.k[0] + 2.0 * s.k[1] + 2.0 * s.k[2] + s.k[3]);
  return s;
}

// Third-order continuous extension of classical RK4 at theta in [0, 1].
template <typename T>
State<T> DenseRk4(const State<T>& x0, const Rk4Step<T>& s, const T& h, const T& th) {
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

}  // namespace internal

template <typename T>
SimResult<T> Simulate(const SeatDefinition& def, const ParamVector<T>& p, const Flight& flight,
                      const std::vector<ExtraLoad<T>>& extra, const std::vector<T>& sample_times,
                      const SimOptions& options) {
  using internal::TimeEvent;
  using internal::TimeEventKind;
  using std::atan2;
  SimResult<T> result;
  RunFrame<T> frame = internal::MakeFrame(p, flight);
  Mode mode;
  mode.extra.assign(extra.size(), 0);

  std::vector<TimeEvent<T>> time_events;
  time_events.push_back({p[kTIDuration], TimeEventKind::kStage1Out});
  time_events.push_back({p[kTIDuration] + p[kTIIDuration], TimeEventKind::kStage2Out});
  time_events.push_back({p[kHeadrestTime], TimeEventKind::kHeadrest});
  time_events.push_back({p[kHeadrestTime] + kEffectPulse_s, TimeEventKind::kHeadrestPulseEnd});
  time_events.push_back({p[kSeparationTime], TimeEventKind::kSeparation});
  for (std::size_t i = 0; i < extra.size(); ++i) {
    time_events.push_back({extra[i].t_start_s, TimeEventKind::kExtraOn, static_cast<int>(i)});
    time_events.push_back(
        {extra[i].t_start_s + extra[i].duration_s, TimeEventKind::kExtraOff, static_cast<int>(i)});
  }
  for (std::size_t k = 1; k + 1 < kThrust2Knots.size(); ++k)
    time_events.push_back({p[kTIDuration] + kThrust2Knots[k] * p[kTIIDuration], TimeEventKind::kKnot});
  for (std::size_t i = 0; i < extra.size(); ++i)
    if (ValuePart(extra[i].t_start_s) <= 0 && ValuePart(extra[i].t_start_s + extra[i].duration_s) > 0)
      mode.extra[i] = 1;
  for (TimeEvent<T>& e : time_events) e.done = ValuePart(e.t) <= 1e-12;
  bool chutes_released = false;
  for (int i = 0; i < kNumParams; ++i)
    if (!std::isfinite(ValuePart(p[i]))) {
      result.status = SimStatus::kDiverged;
      result.message = "parameter " + std::string(ParamInfos()[i].name) + " is not finite";
      return result;
    }

  auto deriv = [&](const T& t, const State<T>& x) -> State<T> {
    if (mode.phase == Phase::kDescent) return DescentDerivative(p, frame, flight, x);
    return SeatDerivative(def, p, frame, flight, extra, mode, t, x);
  };

  T theta_prev = T(0);
  bool have_theta = false;
  Mat3<T> R_last = frame.R_WS0;
  auto make_sample = [&](const T& t, const State<T>& x) {
    DerivativeOutputs<T> out;
    if (mode.phase == Phase::kDescent) {
      DescentDerivative(p, frame, flight, x, &out);
      out.R_WS = R_last;
    } else {
      SeatDerivative(def, p, frame, flight, extra, mode, t, x, &out);
      R_last = out.R_WS;
    }
    Sample<T> s;
    s.t_s = t;
    s.phase = mode.phase;
    s.p_WC = out.p_WC;
    s.p_WG = out.p_WG;
    s.R_WS = out.R_WS;
    s.v_WG = mode.phase == Phase::kDescent
                 ? out.v_WC
                 : Vec3<T>(out.v_WC + (out.R_WS * (mode.phase == Phase::kFree
                                                        ? Vec3<T>(x.template segment<3>(10))
                                                        : Vec3<T>(T(0), mode.phase == Phase::kRotation ? x(3) : T(0), T(0))))
                                          .cross(out.R_WS * out.mass.c_S));
    T theta = atan2(out.R_WS(2, 0), out.R_WS(0, 0));
    if (have_theta) {  // unwrap: the seat may tumble past +-180 deg
      const double jump = ValuePart(theta) - ValuePart(theta_prev);
      theta -= 2.0 * M_PI * std::round(jump / (2.0 * M_PI));
    }
    theta_prev = theta;
    have_theta = true;
    s.theta_rad = theta;
    if (options.loads) {
      s.nx_g = out.specific_force_S(0) / kG0;
      s.nz_g = out.specific_force_S(2) / kG0;
      const Vec3<T> c0 = frame.v_ap_W * t;
      const Vec3<T> left = c0 + frame.R_WA * def.aircraft.fin_tip_left_m.cast<T>();
      const Vec3<T> right = c0 + frame.R_WA * def.aircraft.fin_tip_right_m.cast<T>();
      const T dl = (out.p_WG - left).norm(), dr = (out.p_WG - right).norm();
      s.fin_distance_m = ValuePart(dl) < ValuePart(dr) ? dl : dr;
    }
    return s;
  };

  State<T> x = State<T>::Zero();
  T t = T(0);
  std::size_t next_sample = 0;
  // Frames before ignition: the seat at rest in the moving aircraft.
  while (next_sample < sample_times.size() && ValuePart(sample_times[next_sample]) < 0) {
    result.samples.push_back(make_sample(sample_times[next_sample], x));
    ++next_sample;
  }

  auto fail = [&](SimStatus status, const std::string& what) {
    std::ostringstream msg;
    msg << what << " at t = " << ValuePart(t) << " s in phase " << static_cast<int>(mode.phase);
    result.status = status;
    result.message = msg.str();
  };
  auto record = [&](const char* name, const T& when) { result.events.push_back({name, when}); };

  auto apply_time_event = [&](const TimeEvent<T>& e) {
    switch (e.kind) {
      case TimeEventKind::kStage1Out:
        mode.stage1 = false;
        mode.stage2 = true;
        record(kEventStage1Out, e.t);
        break;
      case TimeEventKind::kStage2Out:
        mode.stage2 = false;
        mode.stage2_done = true;
        record(kEventStage2Out, e.t);
        break;
      case TimeEventKind::kHeadrest:
        if (mode.phase == Phase::kDescent) break;
        mode.headrest_gone = true;
        mode.hr_pulse = true;
        frame.hr_pulse_start = e.t;
        record(kEventHeadrest, e.t);
        break;
      case TimeEventKind::kHeadrestPulseEnd:
        mode.hr_pulse = false;
        break;
      case TimeEventKind::kRollPulseEnd:
        mode.roll_pulse = false;
        break;
      case TimeEventKind::kChuteInflation:
        mode.chutes = true;
        break;
      case TimeEventKind::kExtraOn:
        mode.extra[e.index] = 1;
        break;
      case TimeEventKind::kExtraOff:
        mode.extra[e.index] = 0;
        break;
      case TimeEventKind::kKnot:
        break;
      case TimeEventKind::kSeparation: {
        if (mode.phase != Phase::kFree) break;  // still on the rails: ignored
        DerivativeOutputs<T> out;
        SeatDerivative(def, p, frame, flight, extra, mode, t, x, &out);
        const Vec3<T> w_W = out.R_WS * Vec3<T>(x.template segment<3>(10));
        State<T> y = State<T>::Zero();
        y.template segment<3>(0) = out.p_WG;
        y.template segment<3>(3) = out.v_WC + w_W.cross(out.R_WS * out.mass.c_S);
        x = y;
        mode.phase = Phase::kDescent;
        mode.chutes = false;
        record(kEventSeparation, e.t);
        break;
      }
    }
  };

  // State events: rail travel crossing a length, located in T.
  enum class StateEvent { kNone, kUpperRollers, kChutes, kRailExit };
  auto witness_length = [&](StateEvent ev) -> T {
    switch (ev) {
      case StateEvent::kUpperRollers: return p[kL1];
      case StateEvent::kChutes: return p[kLp];
      default: return p[kRailLength];
    }
  };

  // The rods release the parachutes now; inflation starts after the delay.
  auto release_chutes = [&]() {
    chutes_released = true;
    record(kEventChutes, t);
    const T start = t + p[kChuteDelay] + p[kEffChuteDelay];
    if (ValuePart(start) <= ValuePart(t)) {
      // Inflation began (t - start) ago: its air path so far keeps the
      // derivative with respect to the delay.
      mode.chutes = true;
      x(13) = (t - start) * SeatDerivative(def, p, frame, flight, extra, mode, t, x)(13);
    } else {
      time_events.push_back({start, TimeEventKind::kChuteInflation});
    }
  };

  const double h_nominal = options.step_s;
  int steps = 0;
  while (ValuePart(t) < options.t_end_s) {
    // Next time event.
    int next_te = -1;
    for (std::size_t i = 0; i < time_events.size(); ++i) {
      if (time_events[i].done) continue;
      if (next_te < 0 || ValuePart(time_events[i].t) < ValuePart(time_events[next_te].t))
        next_te = static_cast<int>(i);
    }
    T h = T(std::min(h_nominal, options.t_end_s - ValuePart(t)));
    if (next_te >= 0 && ValuePart(time_events[next_te].t) <= ValuePart(t) + ValuePart(h) + 1e-12) {
      h = time_events[next_te].t - t;
    }
    internal::Rk4Step<T> step = internal::StepRk4(deriv, t, x, h);

    // State events inside the step (phases I-II), earliest first.
    StateEvent hit = StateEvent::kNone;
    double hit_fraction = 2.0;
    if (mode.phase == Phase::kRails || mode.phase == Phase::kRotation) {
      std::vector<StateEvent> candidates;
      if (mode.phase == Phase::kRails) candidates.push_back(StateEvent::kUpperRollers);
      if (!chutes_released) candidates.push_back(StateEvent::kChutes);
      candidates.push_back(StateEvent::kRailExit);
      for (StateEvent ev : candidates) {
        const double g0 = ValuePart(x(0) - witness_length(ev));
        const double g1 = ValuePart(step.x1(0) - witness_length(ev));
        if (g0 < 0 && g1 >= 0) {
          const double frac = g0 / (g0 - g1);
          // Coinciding crossings: rail exit handles the others with it.
          if (frac < hit_fraction - 1e-9 ||
              (std::abs(frac - hit_fraction) <= 1e-9 && ev == StateEvent::kRailExit)) {
            hit_fraction = frac;
            hit = ev;
          }
        }
      }
    }
    if (hit != StateEvent::kNone) {
      // Newton on g(h*) = s(t + h*) - L with g' = ds/dt, in T.
      T h_star = h * hit_fraction;
      const T length = witness_length(hit);
      for (int it = 0; it < 4; ++it) {
        internal::Rk4Step<T> trial = internal::StepRk4(deriv, t, x, h_star);
        h_star = h_star - (trial.x1(0) - length) / trial.x1(1);
        if (ValuePart(h_star) < 0) h_star = T(0);
      }
      step = internal::StepRk4(deriv, t, x, h_star);
      h = h_star;
    }

    // Samples inside [t, t + h).
    const T t1 = t + h;
    const bool last = ValuePart(t1) >= options.t_end_s - 1e-12;
    while (next_sample < sample_times.size()) {
      const double ts = ValuePart(sample_times[next_sample]);
      if (ts > ValuePart(t1) || (ts == ValuePart(t1) && !last)) break;
      const T th = ValuePart(h) > 0 ? (sample_times[next_sample] - t) / h : T(0);
      result.samples.push_back(make_sample(sample_times[next_sample], internal::DenseRk4(x, step, h, th)));
      ++next_sample;
    }
    x = step.x1;
    t = t1;
    ++steps;
    if (!internal::AllFinite(x)) {
      fail(SimStatus::kDiverged, "the simulation diverged (non-finite or runaway state)");
      return result;
    }

    if (hit == StateEvent::kUpperRollers) {
      mode.phase = Phase::kRotation;  // eps = 0, d eps/dt = 0 already
      record(kEventUpperRollers, t);
    } else if (hit == StateEvent::kChutes) {
      release_chutes();
    } else if (hit == StateEvent::kRailExit) {
      if (mode.phase == Phase::kRails) {
        mode.phase = Phase::kRotation;  // l1 == l: both leave at once
        record(kEventUpperRollers, t);
      }
      const Mat3<T> R = SeatRotation(frame, mode, x);
      const T deps = x(3);
      State<T> y = State<T>::Zero();
      y.template segment<3>(0) = frame.v_ap_W * t + x(0) * frame.e_rail_W;
      y.template segment<3>(3) = frame.v_ap_W + x(1) * frame.e_rail_W;
      y.template segment<4>(6) = RotationToQuaternion(R);
      y(11) = deps;  // w_S = (0, d eps/dt, 0)
      y(13) = x(13);
      x = y;
      mode.phase = Phase::kFree;
      record(kEventRailExit, t);
      if (!chutes_released) release_chutes();  // l_p == l
      mode.roll_pulse = true;
      frame.roll_pulse_start = t;
      time_events.push_back({t + kEffectPulse_s, TimeEventKind::kRollPulseEnd});
    }
    // Every time event now due, in time order: also one that a step ending
    // on a state event passed by a hair (a load switched at the rail exit,
    // found there by Newton), which would otherwise never be applied.
    while (true) {
      int due = -1;
      for (std::size_t i = 0; i < time_events.size(); ++i)
        if (!time_events[i].done && ValuePart(time_events[i].t) <= ValuePart(t) + 1e-12 &&
            (due < 0 || ValuePart(time_events[i].t) < ValuePart(time_events[due].t)))
          due = static_cast<int>(i);
      if (due < 0) break;
      time_events[due].done = true;
      const TimeEvent<T> e = time_events[due];
      apply_time_event(e);
    }
    if ((mode.phase == Phase::kRails || mode.phase == Phase::kRotation) && !mode.stage1 &&
        ValuePart(x(1)) <= 0) {
      fail(SimStatus::kStuckOnRails, "the seat never left the rails (catapult burnt out)");
      return result;
    }
    if (mode.phase == Phase::kDescent && options.stop_at_ground &&
        flight.altitude_m + ValuePart(x(2)) <= 0) {
      record(kEventGround, t);
      break;
    }
  }
  // Samples at exactly the end time.
  while (next_sample < sample_times.size() &&
         std::abs(ValuePart(sample_times[next_sample]) - ValuePart(t)) < 1e-12) {
    result.samples.push_back(make_sample(sample_times[next_sample], x));
    ++next_sample;
  }
  return result;
}

}  // namespace ejectid::model
