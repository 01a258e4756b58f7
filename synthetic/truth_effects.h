#pragma once
// Concealed effects for synthetic films (`ejectid render --effect ID=VALUE`):
// physics the nominal model leaves out, switched on in the *true* run that
// the renderer films and hidden from the fitter. Each is written in a form
// of its own (true parameters other than the library's eff_* term, forces
// at physical points, wind, the film's time base), not the diagnosis
// library's term replayed, so that a correct diagnosis is evidence and not
// the fitter recognising its own code. docs/concealed-effects.md has the
// table, the physics and the measured visibility.

#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "model/flight.h"
#include "model/run.h"
#include "model/seat_definition.h"

namespace ejectid::synthetic {

// What the range does not know: the true run and the true film time base.
struct Truth {
  const model::SeatDefinition* seat = nullptr;
  model::ParamVector<double> p{};  // true parameters (p[kWind]: the true headwind)
  model::Flight flight;
  std::vector<model::ExtraLoad<double>> extra;  // true loads the model has no term for
  double declared_wind_mps = 0;                 // what case.yaml says
  double true_fps = 500;                        // the camera's real frame rate
  double declared_fps = 500;                    // what case.yaml says
  double ignition_offset_frames = 0;            // declared ignition frame minus the true one

  struct Applied {
    std::string id, unit, description, expected_library_id;
    double value = 0;
    std::vector<std::string> details;  // what changed, in words and numbers
  };
  std::vector<Applied> applied;
};

struct TruthEffect {
  std::string id;
  double default_value = 0;
  double min_value = 0, max_value = 0;  // accepted values (inclusive)
  std::string unit;
  std::string description;          // plain words: what happened on the range
  std::string expected_library_id;  // what the diagnosis should name; "fallback": none in the library
  // Changes the truth through the effect's own physics; appends to details.
  std::function<void(double value, Truth* truth, std::vector<std::string>* details)> apply;
  // For an effect the fallback must describe: when its load acts (s from
  // ignition, the middle of the blow); NaN otherwise. A fallback centred
  // more than kFallbackTimeTolerance_s away describes something else.
  double when_s = std::numeric_limits<double>::quiet_NaN();
};
inline constexpr double kFallbackTimeTolerance_s = 0.1;

// The table, in a fixed order; `none` first.
const std::vector<TruthEffect>& TruthEffects();
// nullptr when unknown.
const TruthEffect* FindTruthEffect(const std::string& id);
// How the concealed-effect suites name a set of library effects kept (ids
// and "fallback"): sorted, joined by "+", or "none" when empty.
std::string JoinEffectIds(const std::set<std::string>& ids);
// How the suites name a fallback found for the concealed `truth_ids`:
// "fallback", or "fallback at T s" when one of them says when its load acts
// (when_s) and the fallback is centred more than kFallbackTimeTolerance_s
// from it, so that a fallback describing something else is not counted right.
std::string FallbackLabel(const std::vector<std::string>& truth_ids, double t_centre_s);
// "none, headrest_charge, ..." for error messages.
std::string KnownTruthEffectIds();

// The truth of a nominal run: the seat's default parameters, the flight, the
// declared wind as the true one, the declared frame rate as the true one.
Truth NominalTruth(const model::SeatDefinition& seat, const model::Flight& flight, double declared_wind_mps,
                   double fps);

// Parses "ID=VALUE" or "ID" (the default value), checks the value against
// the effect's range and applies it to `truth`, recording it in
// truth->applied. Throws InputError("--effect", ...) naming the problem
// (unknown id with the known ones listed, a malformed or out-of-range value).
void ApplyTruthEffectSpec(const std::string& spec, Truth* truth);
void ApplyTruthEffect(const TruthEffect& effect, double value, Truth* truth);

// Time of a simulator event in the true run (CommandFailed-free: returns
// NaN when the run does not reach it before t_end_s).
double TrueEventTime(const Truth& truth, const std::string& event, double t_end_s);

// The true run sampled densely (model::RunDense with the truth's loads).
model::DenseRun RunTruth(const Truth& truth, double t_end_s, double dt_s, double step_s = 5e-4);

// Declared time of a film frame whose true mid-exposure time is t_true_s,
// under the truth's time base: what a reader of case.yaml computes.
double DeclaredTime(const Truth& truth, double t_true_s);

}  // namespace ejectid::synthetic
