#pragma once
// The library of candidate effects: physics the nominal model leaves out,
// each nested in the model with parameters that are zero (or the declared
// value) in today's model, so that freeing them tests for the effect.

#include <string>
#include <vector>

namespace ejectid::identify {

struct EffectSpec {
  std::string id;                   // stable snake_case, as in report.json
  std::string physics;              // what it is, in a sentence
  std::vector<std::string> params;  // global parameter names it frees
  // Its parameters are peers (none is its primary one): any the film cannot
  // tell from zero may be held there, the first too (false: only those after
  // the first; the diagnosis' HoldUnresolved).
  bool peers = false;
  // A form of the nominal model that the paper leaves open (the side tables'
  // values at zero sideslip), not a concealed event: where the film cannot
  // tell it from an event seen at second order as it is, it is the one
  // named (the diagnosis' Outranks).
  bool open_form = false;
};

const std::vector<EffectSpec>& EffectLibrary();
const EffectSpec* FindEffect(const std::string& id);

// What a fitted effect means for the seat, in words a test engineer reads
// ("ignition came 3.0 +- 0.1 ms (1.5 frames) before the declared ignition
// frame"), from its parameters' fitted values and sigmas (in the order of
// EffectSpec::params, physical units) and the record's frame rate (the
// time stamps' own, for the time base). Empty for an unknown id.
std::string EffectMeaning(const std::string& id, const std::vector<double>& values,
                          const std::vector<double>& sigmas, double record_fps);

}  // namespace ejectid::identify
