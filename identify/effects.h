#pragma once
// The library of candidate effects: physics the nominal model leaves out,
// each nested in the model with parameters that are zero (or the declared
// value) in today's model, so that freeing them tests for the effect.

#include <string>
#include <vector>

namespace ejectid::identify {

struct EffectSpec {
  std::string id;        // stable snake_case, as in report.json
  std::string physics;   // what it is, in a sentence
  std::vector<std::string> params;  // global parameter names it frees
};

const std::vector<EffectSpec>& EffectLibrary();
const EffectSpec* FindEffect(const std::string& id);

}  // namespace ejectid::identify
