// ejectid effects: the library of candidate effects the diagnosis tests.

#include <fmt/format.h>

#include <iostream>

#include "cli/commands.h"
#include "identify/effects.h"
#include "identify/fit.h"
#include "identify/identify.h"
#include "model/params.h"

namespace ejectid::cli {

void RegisterEffects(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "effects", "List the candidate effects (id, physics, parameters) and the fit's parameters");
  sub->callback([] {
    std::cout << "Candidate effects (each is zero, or the declared value, in the nominal model):\n";
    for (const auto& e : identify::EffectLibrary()) {
      std::cout << fmt::format("\n{}\n  {}\n  parameters:", e.id, e.physics);
      for (const auto& p : e.params) {
        const int g = identify::GlobalFromName(p, 0);
        std::cout << fmt::format(" {} [{}]", p, identify::InfoOf(g, 0).unit);
      }
      std::cout << "\n";
    }
    auto form = [](int g) {
      const auto info = identify::InfoOf(g, 0);
      std::cout << fmt::format("  {:<28} {:<7} [{}, {}]  {}\n", info.name, info.unit, info.lower, info.upper,
                               model::ParamInfos()[g].what);
    };
    std::cout << "\nOpen forms (what the paper leaves open; --free-forms frees them, each under its prior):\n";
    for (const std::string& name : identify::FormTerms()) form(identify::GlobalFromName(name, 0));
    std::cout << "\nOpen forms freed by name only (--free NAME; docs/model.md):\n";
    for (int g = model::kTIIKnot1Shift; g <= model::kTIISmooth; ++g) form(g);
    std::cout << "\nParameters (for --free / --fix):\n";
    for (int g = 0; g < identify::NumGlobal(0); ++g) {
      const auto info = identify::InfoOf(g, 0);
      std::cout << fmt::format("  {:<28} {:<7} [{}, {}]\n", info.name, info.unit, info.lower, info.upper);
    }
  });
}

}  // namespace ejectid::cli
