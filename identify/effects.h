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
